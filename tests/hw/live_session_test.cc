// The live path (hw/live/live_session.h) against the direct one (reconstruct_session): a rig
// session and two-board evemu recordings made from it, replayed; fault injection: a board
// vanishing for 2 s, 10 % of the samples dropped, a NaN burst, a truncated recording, a stalled
// consumer.
#include "hw/live/live_session.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <random>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "hw/live/replay_source.h"
#include "recon/body/humanoid.h"
#include "tests/hw/import_test_util.h"
#include "tests/recon/small_session.h"

namespace forcecap {
namespace {

namespace fs = std::filesystem;
using import_test::evemu_device;
using import_test::evemu_events;

constexpr double kLiveCalibrationS = 1.5;
constexpr std::uint32_t kBoardFlags = kPoseNoLeftBoard | kPoseNoRightBoard | kPoseBoardGap;

const Session& rig() {
  static const Session s = testing::weight_shift_session("live_rig", kLiveCalibrationS, 4.0, 0.1, 0.4, 41);
  return s;
}

const TrainedModels& models() {
  static const TrainedModels m = load_trained_models(fs::path(FORCECAP_SOURCE_DATA_DIR) / "models/trained");
  return m;
}

fs::path fresh(const std::string& name) {
  const fs::path dir = fs::path(FORCECAP_TEST_TMP) / "live" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<BoardSample> live_of_board(const std::vector<BoardSample>& all, int board) {
  std::vector<BoardSample> out;
  for (const BoardSample& s : all)
    if (s.board == board) out.push_back(s);
  return out;
}

// the options of a boards-only replay of evemu recordings, as forcecap live sets them
LiveOptions evemu_options(const fs::path& record) {
  LiveOptions o;
  o.meta.source = "live";
  o.meta.has_rig_fields = false;
  o.meta.devices = {"boards"};
  for (int b = 0; b < kNumBoards; ++b) o.meta.boards[b] = two_board_pose(b);
  o.meta.qpos_names = qpos_names(make_humanoid(Subject{}));
  o.meta.subject_mass_given = false;
  o.meta.stance = kStanceTpose;
  o.calibrate = LiveOptions::Calibrate::kDetect;
  o.reconstruct.pipeline = parse_method("forcecap+no_hands");
  o.record_dir = record;
  return o;
}

// two evemu files of the rig's boards (events of `keep` only), read back as recordings
std::vector<Recording> evemu_recordings(const fs::path& dir, const std::vector<BoardSample>& boards,
                                        std::size_t truncate_right_at = 0) {
  std::vector<Recording> recs;
  for (int b = 0; b < kNumBoards; ++b) {
    std::string text = evemu_device() + evemu_events(live_of_board(boards, b), b);
    // a recording cut mid-line, as a killed evemu-record leaves it
    if (b == 1 && truncate_right_at > 0) text.resize(text.find('\n', truncate_right_at) - 7);
    const fs::path file = dir / (b == 0 ? "left.evemu" : "right.evemu");
    std::ofstream(file, std::ios::binary) << text;
    recs.push_back(evemu_recording(file, b, nullptr));
  }
  return recs;
}

std::vector<BoardSample> boards_of(const std::vector<Recording>& recs) {
  std::vector<BoardSample> out;
  for (const Recording& r : recs)
    for (const LiveSample& s : r.samples) out.push_back(std::get<BoardSample>(s));
  return out;
}

void expect_same_poses(const std::vector<PoseRecord>& live, const std::vector<PoseRecord>& direct) {
  ASSERT_EQ(live.size(), direct.size());
  for (std::size_t i = 0; i < live.size(); ++i) {
    ASSERT_EQ(live[i].t, direct[i].t) << i;
    ASSERT_EQ(live[i].flags, direct[i].flags) << i;
    ASSERT_EQ(live[i].com, direct[i].com) << i << " t " << live[i].t;
    ASSERT_EQ(live[i].qpos, direct[i].qpos) << i;
    ASSERT_EQ(live[i].lfoot, direct[i].lfoot) << i;
  }
}

// every board sample the sources emitted is in the recording, bit for bit, per board in order
void expect_recorded(const fs::path& dir, const std::vector<BoardSample>& emitted) {
  const Session s = read_session(dir);
  for (int b = 0; b < kNumBoards; ++b) {
    const std::vector<BoardSample> want = live_of_board(emitted, b), got = live_of_board(s.boards, b);
    ASSERT_EQ(got.size(), want.size()) << "board " << b;
    for (std::size_t i = 0; i < want.size(); ++i) {
      ASSERT_EQ(got[i].t, want[i].t) << "board " << b << " sample " << i;
      for (int c = 0; c < kNumCorners; ++c) {
        if (std::isnan(want[i].load[c])) {
          ASSERT_TRUE(std::isnan(got[i].load[c]));
        } else {
          ASSERT_EQ(got[i].load[c], want[i].load[c]) << "board " << b << " sample " << i;
        }
      }
    }
  }
}

LiveResult replay(std::vector<Recording> recs, const LiveOptions& o, LiveClock clock) {
  std::vector<std::unique_ptr<SampleSource>> sources = replay_sources(std::move(recs), &clock);
  return run_live(std::move(sources), models(), o, clock);
}

// A UDP receiver on an ephemeral port of 127.0.0.1.
struct UdpReceiver {
  UdpReceiver() {
    fd = socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    socklen_t n = sizeof a;
    getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
    port = ntohs(a.sin_port);
    timeval tv{0, 200000};
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  }
  ~UdpReceiver() { close(fd); }
  // reads datagrams until none comes for 0.2 s
  std::vector<std::string> drain() {
    std::vector<std::string> out;
    char buf[65536];
    for (;;) {
      const ssize_t n = recv(fd, buf, sizeof buf, 0);
      if (n <= 0) break;
      out.emplace_back(buf, static_cast<std::size_t>(n));
    }
    return out;
  }
  int fd = -1;
  int port = 0;
};

// A rig session replayed through the live path, as fast as possible: every pose equals
// reconstruct_session's on the session bit for bit, the recording holds the session's samples,
// and the UDP stream carries the poses.
TEST(LiveSession, SessionReplayEqualsTheDirectPathBitForBit) {
  const fs::path dir = fresh("session_replay");
  LiveOptions o;
  o.meta = rig().meta;
  o.meta.source = "live";
  o.meta.has_rig_fields = false;
  o.meta.devices = {"boards", "hands"};
  o.calibrate = LiveOptions::Calibrate::kSessionPeriod;
  o.reconstruct.pipeline = parse_method(default_method(rig()));
  o.record_dir = dir / "rec";
  UdpReceiver udp;
  o.udp_port = udp.port;
  std::vector<std::string> lines;
  // the receiver reads while the poses come (a socket buffer holds a few hundred)
  std::thread reader([&] { lines = udp.drain(); });
  const LiveResult live = replay(session_recordings(rig()), o, LiveClock::fast_replay());
  reader.join();
  const ReconstructResult direct = reconstruct_session(rig(), models(), o.reconstruct);
  ASSERT_GT(direct.poses.size(), 500u);
  expect_same_poses(live.poses, direct.poses);
  expect_recorded(dir / "rec", rig().boards);
  const Session rec = read_session(dir / "rec");
  ASSERT_EQ(rec.hands.size(), rig().hands.size());
  for (std::size_t i = 0; i < rec.hands.size(); ++i) {
    ASSERT_EQ(rec.hands[i].t, rig().hands[i].t);
    ASSERT_EQ(rec.hands[i].left, rig().hands[i].left);
  }
  EXPECT_EQ(rec.meta.source, "live");
  EXPECT_TRUE(live.latency_ms.empty());  // a fast replay has no clock
  // the header, then the poses in order, each reading back to the same numbers
  ASSERT_GE(lines.size(), 2u);
  const nlohmann::json header = nlohmann::json::parse(lines[0]);
  EXPECT_EQ(header["type"], "header");
  EXPECT_EQ(header["qpos_names"].size(), static_cast<std::size_t>(live.poses[0].qpos.size()));
  std::size_t matched = 0;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const nlohmann::json j = nlohmann::json::parse(lines[i]);
    ASSERT_EQ(j["type"], "pose");
    const double t = j["t"];
    while (matched < live.poses.size() && live.poses[matched].t < t) ++matched;
    ASSERT_LT(matched, live.poses.size());
    EXPECT_EQ(t, live.poses[matched].t);
    EXPECT_EQ(j["com"][0].get<double>(), live.poses[matched].com.x());
    EXPECT_EQ(j["qpos"][3].get<double>(), live.poses[matched].qpos[3]);
    EXPECT_TRUE(j["latency_ms"].is_null());
  }
  // loopback UDP may drop under load; most must arrive
  std::printf("udp: %zu of %zu poses received (%ld sent)\n", lines.size() - 1, live.poses.size(), live.udp_sent);
  EXPECT_GT(lines.size(), live.poses.size() / 2);
}

// Two boards as evemu recordings made from the rig session: the live path finds the calibration
// in the loads, records every corner load and time, and its poses equal reconstruct_session's on
// the recording bit for bit.
TEST(LiveSession, TwoEvemuBoardsEqualTheDirectPathBitForBit) {
  const fs::path dir = fresh("evemu2");
  const std::vector<Recording> recs = evemu_recordings(dir, rig().boards);
  const std::vector<BoardSample> emitted = boards_of(recs);
  const LiveResult live = replay(recs, evemu_options(dir / "rec"), LiveClock::fast_replay());
  ASSERT_TRUE(live.calibrated);
  expect_recorded(dir / "rec", emitted);
  const Session rec = read_session(dir / "rec");
  ASSERT_TRUE(rec.meta.calibration_end_s.has_value());
  // the window lies inside the rig's T-pose
  EXPECT_LE(*rec.meta.calibration_end_s, rig().boards.front().t + kLiveCalibrationS + 0.01);
  const ReconstructResult direct = reconstruct_session(rec, models(), evemu_options("").reconstruct);
  ASSERT_GT(direct.poses.size(), 500u);
  expect_same_poses(live.poses, direct.poses);
  EXPECT_EQ(live.recorded, static_cast<long>(emitted.size()));
}

// 10 % of the board reports dropped (seeded) and the right recording cut mid-line 1.5 s before
// its end: the same poses as the direct path, every emitted sample recorded.
TEST(LiveSession, DroppedSamplesAndTruncatedRecordingMatchTheDirectPath) {
  const fs::path dir = fresh("dropped");
  std::mt19937 rng(5);
  std::vector<BoardSample> kept;
  for (const BoardSample& s : rig().boards)
    if (rng() % 10 != 0) kept.push_back(s);
  const std::string full = evemu_device() + evemu_events(live_of_board(kept, 1), 1);
  const std::vector<Recording> recs = evemu_recordings(dir, kept, full.size() * 3 / 4);
  const std::vector<BoardSample> emitted = boards_of(recs);
  ASSERT_LT(live_of_board(emitted, 1).size(), live_of_board(kept, 1).size() * 9 / 10);
  const LiveResult live = replay(recs, evemu_options(dir / "rec"), LiveClock::fast_replay());
  expect_recorded(dir / "rec", emitted);
  const Session rec = read_session(dir / "rec");
  const ReconstructResult direct = reconstruct_session(rec, models(), evemu_options("").reconstruct);
  expect_same_poses(live.poses, direct.poses);
  // after the right board's end its frames are flagged (it is silent), the left board's are not
  const double right_end = live_of_board(emitted, 1).back().t;
  long flagged_after = 0, left_flagged = 0;
  for (const PoseRecord& p : live.poses) {
    if (p.t > right_end + 0.3) flagged_after += (p.flags & kPoseNoRightBoard) != 0;
    left_flagged += (p.flags & kPoseNoLeftBoard) != 0;
  }
  EXPECT_GT(flagged_after, 50);
  EXPECT_EQ(left_flagged, 0);
}

// A burst of NaN corner loads (0.3 s of the left board) through a session replay: no crash, the
// burst's frames flagged kPoseBadSample, none a second after it, the same poses as the direct
// path, and the NaNs recorded as they came.
TEST(LiveSession, NanBurstIsFlaggedRecordedAndRecoveredFrom) {
  const fs::path dir = fresh("nan");
  Session s = rig();
  const double t0 = s.boards.front().t, burst0 = t0 + 3.0, burst1 = t0 + 3.3;
  for (BoardSample& b : s.boards)
    if (b.board == 0 && b.t >= burst0 && b.t < burst1) b.load[1] = std::nan("");
  LiveOptions o;
  o.meta = s.meta;
  o.meta.source = "live";
  o.meta.has_rig_fields = false;
  o.meta.devices = {"boards", "hands"};
  o.calibrate = LiveOptions::Calibrate::kSessionPeriod;
  o.reconstruct.pipeline = parse_method("forcecap");
  o.record_dir = dir / "rec";
  const LiveResult live = replay(session_recordings(s), o, LiveClock::fast_replay());
  expect_same_poses(live.poses, reconstruct_session(s, models(), o.reconstruct).poses);
  expect_recorded(dir / "rec", s.boards);
  long in_burst = 0, after = 0;
  for (const PoseRecord& p : live.poses) {
    if (p.t >= burst0 && p.t < burst1) in_burst += (p.flags & kPoseBadSample) != 0;
    if (p.t > burst1 + 1.0) after += (p.flags & (kPoseBadSample | kBoardFlags)) != 0;
  }
  EXPECT_GT(in_burst, 10);
  EXPECT_EQ(after, 0);
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// A source that vanishes (kDisconnected) over [from, to) of its recording's time: those samples
// never come, as when a board drops off the Bluetooth link.
class VanishingSource : public SampleSource {
 public:
  VanishingSource(std::unique_ptr<SampleSource> inner, double from, double to)
      : inner_(std::move(inner)), from_(from), to_(to) {}
  std::string name() const override { return inner_->name(); }
  ReadResult read(std::vector<LiveSample>& out, double timeout_s) override {
    std::vector<LiveSample> got;
    const ReadResult r = inner_->read(got, timeout_s);
    bool gone = false;
    for (const LiveSample& s : got) {
      const double t = sample_time(s);
      if (t >= from_ && t < to_) {
        gone = true;
        // a note from the source's own thread, as a board's button press gives one
        if (!noted_) note_ = "test marker at " + std::to_string(t), noted_ = true;
      } else {
        out.push_back(s);
      }
    }
    return gone && out.empty() ? ReadResult::kDisconnected : r;
  }
  SourceStatus status() const override { return inner_->status(); }
  std::vector<std::string> take_notes() override {
    std::vector<std::string> n;
    if (!note_.empty()) n.push_back(std::move(note_)), note_.clear();
    return n;
  }

 private:
  std::unique_ptr<SampleSource> inner_;
  double from_, to_;
  bool noted_ = false;
  std::string note_;
};

// The left board vanishing for 2 s in a replay at 4x the recorded speed: the session goes on with
// the frames flagged, the notes say when it left and came back, every sample it emitted is
// recorded, and the flags clear within 1 s of its return.
TEST(LiveSession, BoardVanishingForTwoSecondsIsFlaggedNotedAndRecovered) {
  const fs::path dir = fresh("vanish");
  std::vector<Recording> recs = evemu_recordings(dir, rig().boards);
  const double t0 = first_time(recs), gone0 = t0 + 2.0, gone1 = t0 + 4.0;
  std::vector<BoardSample> emitted;
  for (const BoardSample& s : boards_of(recs))
    if (s.board == 1 || s.t < gone0 || s.t >= gone1) emitted.push_back(s);
  LiveClock clock = LiveClock::replay(t0, 4.0);
  std::vector<std::unique_ptr<SampleSource>> sources = replay_sources(std::move(recs), &clock);
  sources[0] = std::make_unique<VanishingSource>(std::move(sources[0]), gone0, gone1);
  LiveOptions o = evemu_options(dir / "rec");
  // session.json as it stands 1 s of replay after the board came back, while the session runs
  std::string meta_mid_run;
  o.on_pose = [&](const PoseRecord& p) {
    if (meta_mid_run.empty() && p.t > gone1 + 1.0) meta_mid_run = read_text(dir / "rec" / "session.json");
  };
  const LiveResult live = run_live(std::move(sources), models(), o, clock);
  // the notes were in session.json while the session ran (a recorder killed then keeps them)
  EXPECT_NE(meta_mid_run.find("left board left.evemu disconnected at"), std::string::npos) << meta_mid_run;
  EXPECT_NE(meta_mid_run.find("left board left.evemu reconnected at"), std::string::npos) << meta_mid_run;
  EXPECT_NE(meta_mid_run.find("test marker at "), std::string::npos) << meta_mid_run;
  expect_recorded(dir / "rec", emitted);
  const Session rec = read_session(dir / "rec");
  std::string notes;
  for (const std::string& w : rec.meta.warnings) notes += w + "\n";
  EXPECT_NE(notes.find("left board left.evemu disconnected at"), std::string::npos) << notes;
  EXPECT_NE(notes.find("left board left.evemu reconnected at"), std::string::npos) << notes;
  // the source's own note (a button press on a real board) reaches the recording once
  const std::size_t marker = notes.find("test marker at ");
  EXPECT_NE(marker, std::string::npos) << notes;
  EXPECT_EQ(notes.find("test marker at ", marker + 1), std::string::npos) << notes;
  long gap_flagged = 0, gap_frames = 0, late = 0, late_frames = 0;
  for (const PoseRecord& p : live.poses) {
    if (p.t > gone0 + 0.3 && p.t < gone1) ++gap_frames, gap_flagged += (p.flags & kPoseNoLeftBoard) != 0;
    if (p.t > gone1 + 1.0) ++late_frames, late += (p.flags & kBoardFlags) != 0;
  }
  EXPECT_GT(gap_frames, 100);
  EXPECT_EQ(gap_flagged, gap_frames);
  EXPECT_GT(late_frames, 30);
  EXPECT_EQ(late, 0);
  ASSERT_FALSE(live.latency_ms.empty());
  std::printf("latency at 4x: p50 %.1f ms, p99 %.1f ms (wall)\n", percentile(live.latency_ms, 50),
              percentile(live.latency_ms, 99));
}

// The consumer stalls for 1 s (2 s of data at 2x) with queues of 64 (1.2 s of one board) in a
// longer rig session: the pipeline's queues overflow and count it, the recording still has every
// sample, the frames over the lost data are flagged and the flags clear within 1 s of data after
// the stall.
TEST(LiveSession, StalledConsumerLosesNothingRecorded) {
  const fs::path dir = fresh("stall");
  static const Session long_rig = testing::weight_shift_session("live_rig_long", kLiveCalibrationS, 7.0, 0.1, 0.4, 43);
  const std::vector<Recording> recs = evemu_recordings(dir, long_rig.boards);
  const std::vector<BoardSample> emitted = boards_of(recs);
  const double t0 = first_time(recs);
  LiveClock clock = LiveClock::replay(t0, 2.0);
  LiveOptions o = evemu_options(dir / "rec");
  o.queue_capacity = 64;
  double stall_start = 0, stall_end = 0;
  bool stalled = false;
  o.on_pose = [&](const PoseRecord&) {
    // once the replay is 2.6 s in (the calibration found, its backlog framed)
    if (!stalled && clock.now() > t0 + 2.6) {
      stalled = true;
      stall_start = clock.now();
      std::this_thread::sleep_for(std::chrono::milliseconds(1000));
      stall_end = clock.now();
    }
  };
  std::vector<std::unique_ptr<SampleSource>> sources = replay_sources(recs, &clock);
  const LiveResult live = run_live(std::move(sources), models(), o, clock);
  ASSERT_TRUE(stalled);
  long queue_dropped = 0;
  for (const LiveSourceReport& s : live.sources) queue_dropped += s.queue_dropped;
  EXPECT_GT(queue_dropped, 20);
  expect_recorded(dir / "rec", emitted);
  EXPECT_EQ(live.recorded, static_cast<long>(emitted.size()));
  // after the stall the flags are those of the direct path on the whole recording (the rig's own
  // quiet stretches of a board included)
  const ReconstructResult direct = reconstruct_session(read_session(dir / "rec"), models(), o.reconstruct);
  std::map<double, std::uint32_t> direct_flags;
  for (const PoseRecord& p : direct.poses) direct_flags[p.t] = p.flags & kBoardFlags;
  long flagged = 0, late_differ = 0, late_frames = 0;
  for (const PoseRecord& p : live.poses) {
    if (p.t > stall_start && p.t < stall_end) flagged += (p.flags & kBoardFlags) != 0;
    if (p.t > stall_end + 1.0) {
      ++late_frames;
      const auto it = direct_flags.find(p.t);
      late_differ += it == direct_flags.end() || it->second != (p.flags & kBoardFlags);
    }
  }
  std::printf("stall %.2f .. %.2f s: %ld samples found the queue full, %ld frames flagged\n",
              stall_start - t0, stall_end - t0, queue_dropped, flagged);
  EXPECT_GT(flagged, 20);
  EXPECT_GT(late_frames, 200);
  EXPECT_EQ(late_differ, 0);
}

// forcecap live killed mid-replay: the partial recording reads back, holds the session's samples
// in order, and reaches within a second of the data the last status line (on stderr, twice a
// second) said the session had received.
TEST(LiveSession, KilledLiveLosesAtMostASecond) {
  const fs::path dir = fresh("killed");
  write_session(dir / "src", rig());
  const std::string cmd = "timeout -s KILL 4 " + std::string(FORCECAP_BINARY) + " live --replay " +
                          (dir / "src").string() + " -o " + (dir / "rec").string() + " > " +
                          (dir / "log").string() + " 2>&1";
  std::system(cmd.c_str());
  const Session rec = read_session(dir / "rec");
  ASSERT_FALSE(rec.boards.empty());
  ASSERT_LT(rec.boards.size(), rig().boards.size());
  for (std::size_t i = 0; i < rec.boards.size(); ++i) {
    ASSERT_EQ(rec.boards[i].t, rig().boards[i].t) << i;
    ASSERT_EQ(rec.boards[i].load, rig().boards[i].load) << i;
  }
  // the last status line's "T s |": the session had received T s of data then
  std::ifstream log(dir / "log");
  double seen = -1;
  for (std::string line; std::getline(log, line);) {
    double t = 0;
    if (std::sscanf(line.c_str(), "%lf s |", &t) == 1) seen = t;
  }
  ASSERT_GT(seen, 0.5);
  const double reached = rec.boards.back().t - rig().boards.front().t;
  std::printf("killed: the status line last said %.2f s of data, the recording reaches %.2f s\n", seen, reached);
  EXPECT_GE(reached, seen - 1.0);
}

// The command: without devices and without --replay a clear error; two evemu files replayed as
// fast as possible give the frames the in-process live path gives.
TEST(LiveSession, CommandRefusesWithoutDevicesAndReplaysEvemuFiles) {
  const fs::path dir = fresh("command");
  const std::string bin = FORCECAP_BINARY;
  EXPECT_NE(std::system((bin + " live > " + (dir / "none.log").string() + " 2>&1").c_str()), 0);
  EXPECT_NE(read_text(dir / "none.log").find("forcecap live: no devices: "), std::string::npos)
      << read_text(dir / "none.log");
  const std::vector<Recording> recs = evemu_recordings(dir, rig().boards);
  const LiveResult live = replay(recs, evemu_options(dir / "rec_in_process"), LiveClock::fast_replay());
  const std::string cmd = bin + " live --replay " + (dir / "left.evemu").string() + " " +
                          (dir / "right.evemu").string() + " --fast --quiet --stance tpose -o " +
                          (dir / "rec").string() + " > " + (dir / "log").string() + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << read_text(dir / "log");
  const std::string log = read_text(dir / "log");
  EXPECT_NE(log.find("live: " + std::to_string(live.poses.size()) + " frames"), std::string::npos) << log;
  expect_recorded(dir / "rec", boards_of(recs));
}

}  // namespace
}  // namespace forcecap
