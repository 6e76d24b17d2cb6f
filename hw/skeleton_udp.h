// The skeleton stream: 15 joints with confidences as JSON lines over UDP on localhost, from any body
// tracker (NiTE is proprietary and libfreenect gives depth only, so forcecap defines the stream and
// a small adapter on the tracker's side sends it). One datagram carries one JSON object
// (docs/live_hands.md, "Skeleton stream"):
//
//   {"version": 1, "time": 12.345, "frame": "world_z_up",
//    "joints": {"head": {"pos": [0.01, 0.10, 1.62], "conf": 0.95}, "neck": {...}, ...}}
//
// version 1; time in seconds on the sender's clock (any origin, increasing); frame optional and
// "world_z_up" when given (forcecap's world frame: z up, x the subject's anterior, y to the left;
// a tracker in another frame is mapped by SkeletonTransform on the receiver); joints: all 15 names
// of skeleton_joint_names(), each with pos [x, y, z] in metres and conf in 0..1. A trailing newline
// is allowed (JSON lines). Anything else is a malformed packet, counted and dropped.
#pragma once

#include <cstddef>
#include <deque>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "hw/sample_source.h"
#include "recon/contract/samples.h"

namespace forcecap {

inline constexpr int kSkeletonPacketVersion = 1;
// The largest datagram read; a skeleton packet is about 1.5 kB, so anything larger is malformed.
inline constexpr std::size_t kMaxSkeletonPacketBytes = 16384;

// A parsed packet, or the reason it is malformed (sample is then meaningless). sample.t is the
// sender's time.
struct SkeletonPacketResult {
  bool ok = false;
  SkeletonSample sample;
  std::string reason;
};

// Parses one datagram. Never throws: every malformed input gives ok = false and a reason naming the
// field (e.g. "joint 'lhand': conf 1.3 outside 0..1").
SkeletonPacketResult parse_skeleton_packet(std::string_view bytes);

// Formats a sample as a version-1 packet (one line, with its newline), what a sender writes and
// parse_skeleton_packet reads back exactly (doubles printed with 17 significant digits).
std::string format_skeleton_packet(const SkeletonSample& sample);

// Maps the sender's clock to CLOCK_MONOTONIC seconds: t_mono = t_sender + offset, offset the
// smallest (arrival time - sender time) over the last window_s of packets. A packet's arrival time
// is its send time plus a delay that is never negative, so the smallest difference is the offset
// plus the smallest delay seen (on localhost tens of microseconds); unlike the bare arrival time it
// keeps the sender's sample spacing through the jitter of the delays, and a mapped time is never
// after its arrival, except where it is lifted to the previous mapped time (they never
// decrease). The arrival time is the kernel's stamp (SO_TIMESTAMPNS), so a receiver late to read
// (a stalled consumer) still maps each packet to when it came. A sender clock that jumps
// forward is taken up at once (the difference drops); a drift is followed as old packets leave the
// window. The mapped times never decrease, across reset() too. A sender restart (its clock going
// back) is the caller's to detect: reset() forgets the offset.
class SenderClockMap {
 public:
  explicit SenderClockMap(double window_s = 10.0);
  // Adds a packet's sender time and arrival time (monotonic s); returns its monotonic time.
  double map(double sender_t, double arrival_t);
  // A new sender clock: the offset is measured afresh; no mapped time goes before the last one.
  void reset();

 private:
  double window_s_;
  std::deque<std::pair<double, double>> recent_;  // (arrival, arrival - sender), increasing
  double last_mapped_ = -1e300;
};

// A rigid transform from the tracker's frame into forcecap's world frame: p_world = R p + t.
struct SkeletonTransform {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
};
// Applies it to every joint.
void transform_skeleton(const SkeletonTransform& transform, SkeletonSample& sample);

struct SkeletonUdpOptions {
  int port = 7001;  // 0: an ephemeral port (tests), read back with SkeletonUdpSource::port()
  SkeletonTransform transform;
  // no valid packet for this long: status().connected is false (UDP has no connection to lose)
  double silence_s = 1.0;
  // a sender time this far before the previous one is a restarted sender, not a reordered packet
  double restart_s = 1.0;
};

// A SampleSource on a UDP socket bound to 127.0.0.1 (only local trackers: the stream has no
// authentication). Malformed packets, and packets whose sender time is before the previous one
// (UDP may reorder), are counted in status().dropped and the last reason kept in status().detail.
// A packet whose joints leave kMaxTrackerPositionM after the transform is dropped too. A sender
// time more than restart_s before the previous one is a restarted sender: the clock map starts
// again (counted in restarts()), nothing is dropped.
class SkeletonUdpSource : public SampleSource {
 public:
  // Binds the socket; throws std::runtime_error naming the address and the reason (port in use).
  explicit SkeletonUdpSource(const SkeletonUdpOptions& options);
  ~SkeletonUdpSource() override;
  SkeletonUdpSource(const SkeletonUdpSource&) = delete;
  SkeletonUdpSource& operator=(const SkeletonUdpSource&) = delete;

  std::string name() const override;
  // Waits up to timeout_s (poll) for the first datagram, then reads every queued one without
  // blocking. Always kOk: a socket error is counted and kept in detail.
  ReadResult read(std::vector<LiveSample>& out, double timeout_s) override;
  SourceStatus status() const override;
  int port() const { return port_; }
  int restarts() const { return restarts_; }

 private:
  void take_datagram(std::string_view bytes, double arrival_t, std::vector<LiveSample>& out);

  SkeletonUdpOptions options_;
  int fd_ = -1;
  int port_ = 0;
  SenderClockMap clock_;
  double last_sender_t_ = 0;
  bool have_last_ = false;
  double last_arrival_t_ = -1e300;
  long samples_ = 0;
  long dropped_ = 0;
  int restarts_ = 0;
  std::string last_error_;
  std::vector<char> buffer_;
};

// Sends packets to 127.0.0.1:port: what `forcecap skeleton-send` and the tests use, and an
// example for a tracker's adapter.
class SkeletonUdpSender {
 public:
  // Throws std::runtime_error naming the address and the reason.
  explicit SkeletonUdpSender(int port);
  ~SkeletonUdpSender();
  SkeletonUdpSender(const SkeletonUdpSender&) = delete;
  SkeletonUdpSender& operator=(const SkeletonUdpSender&) = delete;
  // Sends one datagram (format_skeleton_packet(sample), or raw bytes); throws std::runtime_error
  // naming the address and the reason when the kernel refuses it.
  void send(const SkeletonSample& sample);
  void send_bytes(std::string_view bytes);

 private:
  int fd_ = -1;
  int port_ = 0;
};


}  // namespace forcecap
