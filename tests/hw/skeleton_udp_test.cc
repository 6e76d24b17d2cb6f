#include "hw/skeleton_udp.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace forcecap {
namespace {

SkeletonSample make_skeleton(double t, int seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pos(-2.0, 2.0), conf(0.0, 1.0);
  SkeletonSample s;
  s.t = t;
  for (int i = 0; i < kNumSkeletonJoints; ++i) {
    s.pos[i] = Eigen::Vector3d(pos(rng), pos(rng), pos(rng) + 1.0);
    s.confidence[i] = conf(rng);
  }
  return s;
}

TEST(SkeletonPacket, FormatThenParseIsExact) {
  const SkeletonSample s = make_skeleton(1234.5678901234, 3);
  const SkeletonPacketResult r = parse_skeleton_packet(format_skeleton_packet(s));
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_EQ(r.sample.t, s.t);
  for (int i = 0; i < kNumSkeletonJoints; ++i) {
    EXPECT_EQ(r.sample.pos[i], s.pos[i]) << i;
    EXPECT_EQ(r.sample.confidence[i], s.confidence[i]) << i;
  }
}

TEST(SkeletonPacket, DocumentedExampleParses) {
  // the example of docs/live_hands.md, built from its one joint pattern
  std::string joints;
  for (const char* n : skeleton_joint_names()) {
    if (!joints.empty()) joints += ", ";
    joints += std::string("\"") + n + "\": {\"pos\": [0.01, 0.10, 1.62], \"conf\": 0.95}";
  }
  const std::string packet =
      "{\"version\": 1, \"time\": 12.345, \"frame\": \"world_z_up\", \"joints\": {" + joints + "}}";
  const SkeletonPacketResult r = parse_skeleton_packet(packet);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_DOUBLE_EQ(r.sample.t, 12.345);
  EXPECT_DOUBLE_EQ(r.sample.pos[static_cast<int>(SkeletonJoint::kRFoot)].z(), 1.62);
  EXPECT_DOUBLE_EQ(r.sample.confidence[0], 0.95);
}

// replaces the first occurrence of `from` in the formatted packet of a fixed sample
std::string edited(const std::string& from, const std::string& to) {
  std::string p = format_skeleton_packet(make_skeleton(5.0, 1));
  const auto at = p.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) p.replace(at, from.size(), to);
  return p;
}

TEST(SkeletonPacket, MalformedPacketsNameTheirReason) {
  struct Case {
    std::string packet;
    std::string reason_part;
  };
  const std::vector<Case> cases = {
      {"", "not JSON"},
      {"[1, 2]", "not a JSON object"},
      {"{\"version\": 1", "not JSON"},
      {edited("\"version\":1", "\"version\":2"), "version 2 is not 1"},
      {edited("\"version\":1", "\"version\":\"1\""), "is not 1"},
      {edited("\"time\":5", "\"time\":\"5\""), "time is not a finite number"},
      {edited("\"frame\":\"world_z_up\"", "\"frame\":\"camera\""), "frame \"camera\""},
      {edited("\"head\"", "\"nose\""), "unknown joint 'nose'"},
      {edited("\"conf\":", "\"conf\":1.5,\"c\":"), "unknown key 'c'"},
      {edited("\"version\":1", "\"version\":1,\"extra\":0"), "unknown key 'extra'"},
      {edited("\"pos\":[", "\"pos\":[1e9,"), "is not [x, y, z]"},
      {edited("\"pos\":[", "\"pos\":[11,0,0],\"x\":["), "unknown key 'x'"},
  };
  for (const Case& c : cases) {
    const SkeletonPacketResult r = parse_skeleton_packet(c.packet);
    EXPECT_FALSE(r.ok) << c.packet;
    EXPECT_NE(r.reason.find(c.reason_part), std::string::npos)
        << "reason '" << r.reason << "' lacks '" << c.reason_part << "'";
  }
  // a single field out of range, built directly
  SkeletonSample s = make_skeleton(5.0, 2);
  s.confidence[7] = 1.25;
  EXPECT_NE(parse_skeleton_packet(format_skeleton_packet(s)).reason.find("joint 'lhand': conf 1.25"),
            std::string::npos);
  s = make_skeleton(5.0, 2);
  s.pos[2].y() = -10.5;
  EXPECT_NE(parse_skeleton_packet(format_skeleton_packet(s)).reason.find("joint 'torso': pos[1]"),
            std::string::npos);
  s = make_skeleton(5.0, 2);
  s.pos[0].x() = NAN;  // printed as nan: not JSON
  EXPECT_FALSE(parse_skeleton_packet(format_skeleton_packet(s)).ok);
  std::string missing = format_skeleton_packet(make_skeleton(5.0, 2));
  const auto at = missing.find(",\"rfoot\"");
  missing = missing.substr(0, at) + "}}";
  EXPECT_NE(parse_skeleton_packet(missing).reason.find("joint 'rfoot' missing"), std::string::npos);
  EXPECT_NE(parse_skeleton_packet(std::string(kMaxSkeletonPacketBytes + 1, ' ')).reason.find("limit"),
            std::string::npos);
  EXPECT_NE(parse_skeleton_packet("{}\n{}").reason.find("more than one line"), std::string::npos);
}

// The offset that moves a CLOCK_REALTIME stamp onto CLOCK_MONOTONIC: a wall time read between two
// monotonic reads maps between them. The median over 200 tries is held to 50 us (a single try may
// be preempted on a loaded machine, which is what the function's own bracketing guards against).
TEST(MonotonicMinusRealtime, MapsAWallTimeBetweenTheMonotonicReadsAroundIt) {
  std::vector<double> errors;
  for (int k = 0; k < 200; ++k) {
    const double before = monotonic_now_s();
    const double real = clock_now_s(CLOCK_REALTIME);
    const double after = monotonic_now_s();
    const double mapped = real + monotonic_minus_realtime_s();
    errors.push_back(std::max({before - mapped, mapped - after, 0.0}));
  }
  std::nth_element(errors.begin(), errors.begin() + 100, errors.end());
  EXPECT_LT(errors[100], 50e-6);
}

TEST(SenderClockMap, RecoversTheOffsetFromTheSmallestDelay) {
  // sender clock = monotonic - 1000 s; delays of 50 us .. 20 ms, one stall of 0.5 s
  std::mt19937 rng(11);
  std::exponential_distribution<double> delay(1.0 / 0.003);
  SenderClockMap map(10.0);
  const double offset = 1000.0;
  double worst_after_1s = 0;
  double previous = -1e300;
  for (int k = 0; k < 300; ++k) {
    const double send_mono = 50.0 + k / 30.0;
    double d = 50e-6 + std::min(delay(rng), 0.02);
    if (k >= 100 && k < 115) d += 0.5;  // the receiver stalled: these arrive late together
    const double mapped = map.map(send_mono - offset, send_mono + d);
    EXPECT_LE(mapped, send_mono + d + 1e-12);  // never after its receive time
    EXPECT_GE(mapped, previous);
    previous = mapped;
    if (k >= 30) worst_after_1s = std::max(worst_after_1s, std::abs(mapped - send_mono));
  }
  // after a second of packets the mapped time is the send time to within the smallest delay seen
  // (plus 50 us), far below the 0.5 s stall the bare receive time would carry
  EXPECT_LT(worst_after_1s, 2e-3);
}

TEST(SenderClockMap, ARestartNeverMapsBeforeTheLastTime) {
  // the last packet before a sender restart and the first after it arrive 10 us apart, and the
  // second's arrival stamp came out 5 us before the first's (each stamp's conversion to
  // CLOCK_MONOTONIC is measured on its own): the source's times still do not go back
  SenderClockMap map(10.0);
  const double before = map.map(100.0, 20.0);
  EXPECT_DOUBLE_EQ(before, 20.0);
  map.reset();
  const double after = map.map(3.0, 20.0 - 5e-6);
  EXPECT_GE(after, before);
  // the new clock's offset is the new packet's own: a later packet 1 s on maps 1 s on
  EXPECT_NEAR(map.map(4.0, 21.0), 21.0 - 5e-6, 1e-9);
}

// reads until `want` samples arrived or 2 s passed
std::vector<SkeletonSample> read_samples(SkeletonUdpSource& source, std::size_t want) {
  std::vector<LiveSample> out;
  const double until = monotonic_now_s() + 2.0;
  while (out.size() < want && monotonic_now_s() < until) {
    EXPECT_EQ(source.read(out, 0.05), ReadResult::kOk);
  }
  std::vector<SkeletonSample> s;
  for (const LiveSample& l : out) s.push_back(std::get<SkeletonSample>(l));
  return s;
}

TEST(SkeletonUdpSource, ReceivesOverLocalhostCountsAndDropsMalformedPackets) {
  SkeletonUdpOptions options;
  options.port = 0;
  SkeletonUdpSource source(options);
  ASSERT_GT(source.port(), 0);
  EXPECT_FALSE(source.status().connected);
  SkeletonUdpSender sender(source.port());
  // 20 good packets stamped with a sender clock 500 s behind the monotonic one, 6 malformed ones
  // and 1 reordered one between them
  std::vector<SkeletonSample> sent;
  std::vector<double> send_mono;
  int bad = 0;
  for (int k = 0; k < 20; ++k) {
    send_mono.push_back(monotonic_now_s());
    SkeletonSample s = make_skeleton(send_mono.back() - 500.0, 100 + k);
    sender.send(s);
    sent.push_back(s);
    if (k % 4 == 1) {
      sender.send_bytes(k % 8 == 1 ? "{\"version\": 1, \"time\": 1}" : "not json at all");
      ++bad;
    }
    if (k == 10) {
      sender.send(make_skeleton(s.t - 0.5, 7));  // before the previous
      ++bad;
    }
  }
  sender.send_bytes(std::string(kMaxSkeletonPacketBytes + 100, '{'));  // over the limit, cut by recv
  ++bad;
  const std::vector<SkeletonSample> got = read_samples(source, sent.size());
  ASSERT_EQ(got.size(), sent.size());
  // let the oversized datagram be read too
  std::vector<LiveSample> rest;
  source.read(rest, 0.05);
  EXPECT_TRUE(rest.empty());
  const SourceStatus st = source.status();
  EXPECT_EQ(st.samples, static_cast<long>(sent.size()));
  EXPECT_EQ(st.dropped, bad);
  EXPECT_TRUE(st.connected);
  EXPECT_NE(st.detail.find("last dropped"), std::string::npos);
  const double t_end = monotonic_now_s();
  for (std::size_t k = 0; k < got.size(); ++k) {
    EXPECT_EQ(got[k].pos, sent[k].pos);
    EXPECT_EQ(got[k].confidence, sent[k].confidence);
    // the sender's clock is mapped onto the monotonic one: not before the packet was sent (a
    // delay is never negative) and not after it was read
    EXPECT_GE(got[k].t, send_mono[k] - 1e-9);
    EXPECT_LE(got[k].t, t_end);
  }
}

// Whether the kernel stamps datagrams on arrival yet. It turns its receive timestamps on for the
// whole system when a first socket asks (SO_TIMESTAMPNS) from a deferred work item; until that has
// run, a datagram carries no stamp and recvmsg stamps it with the time it is read (seen in a
// fresh-clone run: all ten packets of the test below at the read time, 0.2 s late). A probe sent
// 20 ms before its read tells which: stamped on arrival, it is more than 10 ms older than the read.
bool arrival_stamps_on(SkeletonUdpSource& probe_source, SkeletonUdpSender& probe_sender) {
  for (int attempt = 0; attempt < 100; ++attempt) {
    probe_sender.send(make_skeleton(monotonic_now_s() + 100.0, attempt));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const double read_at = monotonic_now_s();
    const std::vector<SkeletonSample> got = read_samples(probe_source, 1);
    if (got.size() == 1 && got[0].t < read_at - 0.010) return true;
  }
  return false;
}

TEST(SkeletonUdpSource, AReaderLateToReadStillSeesWhenEachPacketCame) {
  SkeletonUdpOptions options;
  options.port = 0;
  // kept open through the test, so that the kernel's stamping stays on
  SkeletonUdpSource probe_source(options);
  SkeletonUdpSender probe_sender(probe_source.port());
  ASSERT_TRUE(arrival_stamps_on(probe_source, probe_sender))
      << "the kernel did not stamp a datagram on arrival within 100 tries";
  SkeletonUdpSource source(options);
  SkeletonUdpSender sender(source.port());
  // 10 packets 10 + 5 k ms apart, read only after the last. Their sender times are 1 s apart, so
  // each packet's offset (arrival - sender time) is the smallest yet and the sender-clock map
  // passes its arrival stamp through: got[k].t is packet k's arrival. The uneven spacing tells
  // the packets apart, so a stamp of the wrong packet fails as well as one taken at the read.
  const double offset_before = monotonic_minus_realtime_s();
  std::vector<double> sent_at, sent_by;
  for (int k = 0; k < 10; ++k) {
    sent_at.push_back(monotonic_now_s());
    sender.send(make_skeleton(100.0 + k, k));
    sent_by.push_back(monotonic_now_s());
    std::this_thread::sleep_for(std::chrono::milliseconds(10 + 5 * k));
  }
  const double read_at = monotonic_now_s();
  const std::vector<SkeletonSample> got = read_samples(source, 10);
  const double offset_after = monotonic_minus_realtime_s();
  ASSERT_EQ(got.size(), 10u);
  // The kernel stamps on CLOCK_REALTIME and the receiver maps the stamp to CLOCK_MONOTONIC with
  // the clocks' offset at the read, so a step of the wall clock between arrival and read would
  // move the stamps by as much. (The fresh-clone run at 1ed9a2e, with the previous form of this
  // test, saw the first packet stamped before its send() call began; the cause was not found.)
  // The bounds widen by the offset's measured move, plus 2 us: a CLOCK_REALTIME time near 1.8e9 s
  // rounds to 0.24 us as a double, and the offset's estimate is half its bracket.
  const double moved = offset_after - offset_before;
  const double slack = std::abs(moved) + 2e-6;
  for (std::size_t k = 0; k < got.size(); ++k) {
    // a loopback packet arrives inside its send() call, not at the late read, which comes at
    // least 55 ms after the last send and 0.3 s after the first. The window is the call's own
    // (the sender's formatting is in it), with 0.1 ms for the kernel's path after it.
    EXPECT_GE(got[k].t, sent_at[k] - slack)
        << "packet " << k << ": stamped " << 1e6 * (got[k].t - sent_at[k])
        << " us after its send() began; the clocks' offset moved " << 1e6 * moved << " us";
    EXPECT_LE(got[k].t, sent_by[k] + 1e-4 + slack)
        << "packet " << k << ": stamped " << 1e6 * (got[k].t - sent_by[k])
        << " us after its send() returned; the clocks' offset moved " << 1e6 * moved << " us";
    EXPECT_LT(got[k].t, read_at - 0.015)
        << "packet " << k << ": stamped " << 1e3 * (read_at - got[k].t) << " ms before the read";
  }
}

TEST(SkeletonUdpSource, AppliesTheTransformAndFollowsASenderRestart) {
  SkeletonUdpOptions options;
  options.port = 0;
  // a tracker with y up and z toward the subject: +90 deg about x, then lifted 0.5 m
  options.transform.rotation << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  options.transform.translation = Eigen::Vector3d(0, 0, 0.5);
  SkeletonUdpSource source(options);
  SkeletonUdpSender sender(source.port());
  const SkeletonSample a = make_skeleton(100.0, 1);
  const SkeletonSample b = make_skeleton(3.0, 2);  // the sender restarted: its clock went back
  sender.send(a);
  sender.send(b);
  const std::vector<SkeletonSample> got = read_samples(source, 2);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(source.restarts(), 1);
  EXPECT_EQ(source.status().dropped, 0);
  for (int i = 0; i < kNumSkeletonJoints; ++i) {
    const Eigen::Vector3d p = a.pos[i];
    EXPECT_NEAR((got[0].pos[i] - Eigen::Vector3d(p.x(), -p.z(), p.y() + 0.5)).norm(), 0, 1e-12);
  }
  EXPECT_GE(got[1].t, got[0].t);
}

TEST(SkeletonUdpSource, PortInUseIsAClearError) {
  SkeletonUdpOptions options;
  options.port = 0;
  SkeletonUdpSource first(options);
  options.port = first.port();
  try {
    SkeletonUdpSource second(options);
    FAIL() << "bound twice";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("127.0.0.1:" + std::to_string(first.port())), std::string::npos) << what;
    EXPECT_NE(what.find("bind"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace forcecap
