// Fault injection over a rig session in the real format (issue 13): a board silent for 2 s and 9 s
// (and the real board's 2.5 s and 8.7 s), 10 % of the board samples dropped, a NaN burst, huge
// loads, a truncated file, a duplicate timestamp, out-of-range tracker values. Each run must not
// crash, must keep every frame, must set the flags of its cause and must come back within 1 s of
// the fault's end to the fault-free run's COM (the tolerances are measured, stated at each test).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "recon/pipeline.h"
#include "recon/reconstruct.h"
#include "tests/recon/small_session.h"

namespace forcecap {
namespace {

namespace fs = std::filesystem;

// the default method with the Move hands; the fault-free run of every fixture session
constexpr const char* kMethod = "forcecap";

struct Fixture {
  Session session;
  TrainedModels models;
  ReconstructResult clean;
};

// 3 s of T-pose and a 12 s slow weight shift (0.2 Hz): long enough for a 9 s gap and the
// second after it
const Fixture& fixture() {
  static const std::unique_ptr<Fixture> f = [] {
    auto out = std::make_unique<Fixture>();
    out->session = testing::weight_shift_session("fault_injection_weight_shift", 3.0, 12.0, 0.3, 0.2, 31);
    out->models = testing::small_models(out->session);
    ReconstructOptions options;
    options.pipeline = parse_method(kMethod);
    out->clean = reconstruct_session(out->session, out->models, options);
    return out;
  }();
  return *f;
}

ReconstructResult run(const Session& s, const std::string& method = kMethod, double long_gap_s = 0) {
  ReconstructOptions options;
  options.pipeline = parse_method(method);
  if (long_gap_s > 0) options.pipeline.vertical.long_gap_s = long_gap_s;
  // the fault-free run's calibration: a fault inside the calibration window is not what is tested
  options.use_session_calibration = true;
  Session with_cal = s;
  with_cal.meta.calibration_json = calibration_to_json(fixture().clean.calibration);
  return reconstruct_session(with_cal, fixture().models, options);
}

// every frame kept and finite, the COM inside the room and at a human height
void expect_sound(const ReconstructResult& r) {
  ASSERT_EQ(r.poses.size(), fixture().clean.poses.size());
  for (const PoseRecord& p : r.poses) {
    ASSERT_TRUE(p.com.allFinite() && p.qpos.allFinite()) << p.t;
    ASSERT_LT(p.com.head<2>().norm(), 1.0) << p.t;
    ASSERT_GT(p.com.z(), 0.3) << p.t;
    ASSERT_LT(p.com.z(), 1.6) << p.t;
  }
}

// the largest distance of the COM from the fault-free run's over the frames from t0 on, m
double worst_after(const ReconstructResult& r, double t0) {
  const std::vector<PoseRecord>& clean = fixture().clean.poses;
  double worst = 0;
  for (std::size_t i = 0; i < r.poses.size(); ++i)
    if (r.poses[i].t >= t0) worst = std::max(worst, (r.poses[i].com - clean[i].com).norm());
  return worst;
}

// frames with t in [t0, t1] that carry every bit of `flags`, and the frames in that range
int flagged(const ReconstructResult& r, std::uint32_t flags, double t0, double t1, int* frames = nullptr) {
  int n = 0, all = 0;
  for (const PoseRecord& p : r.poses) {
    if (p.t < t0 || p.t > t1) continue;
    ++all;
    if ((p.flags & flags) == flags) ++n;
  }
  if (frames != nullptr) *frames = all;
  return n;
}

// the truth's COM at time t (the last record at or before it)
Eigen::Vector3d truth_com(double t) {
  const std::vector<TruthRecord>& truth = fixture().session.truth;
  std::size_t j = 0;
  while (j + 1 < truth.size() && truth[j + 1].t <= t + 1e-9) ++j;
  return truth[j].com;
}

// the largest one-frame COM change over [t0, t1], m
double largest_step(const ReconstructResult& r, double t0, double t1) {
  double worst = 0;
  for (std::size_t i = 1; i < r.poses.size(); ++i)
    if (r.poses[i].t >= t0 && r.poses[i].t <= t1)
      worst = std::max(worst, (r.poses[i].com - r.poses[i - 1].com).norm());
  return worst;
}

std::string file_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// the board samples of `boards` (bit 0 left, bit 1 right) in [t0, t1) removed
Session silent(double t0, double t1, int boards) {
  Session s = fixture().session;
  std::vector<BoardSample> kept;
  for (const BoardSample& b : s.boards)
    if (!((boards >> b.board) & 1) || b.t < t0 || b.t >= t1) kept.push_back(b);
  s.boards = kept;
  return s;
}

struct GapCase {
  double gap_s;
  int boards;  // bit 0 left, bit 1 right
};

// the parameter in the test's name by its fields: gtest's default prints the struct's bytes,
// padding included, so the names ctest discovers would change with the memory they came from
void PrintTo(const GapCase& g, std::ostream* os) { *os << "gap" << g.gap_s << "s_boards" << g.boards; }

class BoardSilence : public ::testing::TestWithParam<GapCase> {};

TEST_P(BoardSilence, HoldsFlagsAndReturnsWithoutAJump) {
  const GapCase g = GetParam();
  const double t0 = 4.0, t1 = t0 + g.gap_s;
  const ReconstructResult r = run(silent(t0, t1, g.boards));
  expect_sound(r);
  // the long-gap flag from 0.5 s into the gap (one frame of slack) to its end, and never before
  int frames = 0;
  const int gap_flagged = flagged(r, kPoseBoardGap, t0 + 0.52, t1 - 0.01, &frames);
  EXPECT_EQ(gap_flagged, frames);
  EXPECT_EQ(flagged(r, kPoseBoardGap, 0, t0 + 0.45), 0);
  std::uint32_t silent_bits = 0;
  if (g.boards & 1) silent_bits |= kPoseNoLeftBoard;
  if (g.boards & 2) silent_bits |= kPoseNoRightBoard;
  int stale_frames = 0;
  EXPECT_EQ(flagged(r, silent_bits, t0 + 0.27, t1 - 0.01, &stale_frames), stale_frames);
  // the return: no one-frame change larger than the fault-free run's largest one-frame change
  // plus what the truth moved over the gap spread over the return time (measured: 5.4-7.0 mm
  // against 9.2-10.0 mm fault-free; without the hold 12-17 cm after 2-2.5 s, 1.2 m after 9 s)
  const double moved = (truth_com(t1) - truth_com(t0)).norm();
  const double clean_step = largest_step(fixture().clean, t0 - 1, t1 + 1);
  const double return_step = largest_step(r, t1 - 0.02, t1 + 1.0);
  const double recovered = worst_after(r, t1 + 1.0);
  // the same gap without the long-gap hold (long_gap_s beyond the session): the gap rule alone
  const ReconstructResult old = run(silent(t0, t1, g.boards), kMethod, 1e9);
  const double old_step = largest_step(old, t1 - 0.02, t1 + 1.0);
  std::printf("boards %d silent %.1f s: truth moved %.1f cm; largest step after %.2f mm (fault-free "
              "%.2f mm, without the hold %.2f mm); off the fault-free COM by %.1f mm from 1 s after "
              "(%.1f mm without the hold)\n",
              g.boards, g.gap_s, moved * 100, return_step * 1e3, clean_step * 1e3, old_step * 1e3,
              recovered * 1e3, worst_after(old, t1 + 1.0) * 1e3);
  // the held COM returns over gap_return_s: one frame carries dt / gap_return_s of the distance
  // the truth moved over the gap (plus 2 cm of estimate error) on top of the run's own motion
  const PipelineOptions o = parse_method(kMethod);
  const double allowed = clean_step + (moved + 0.02) / (o.gap_return_s * o.rate_hz) + 0.002;
  EXPECT_LT(return_step, allowed);
  EXPECT_LT(recovered, 0.02);
}

TEST(FaultInjection, TenPercentOfTheBoardSamplesDropped) {
  // every board report dropped with probability 0.1 (seeded): the board reports on change, so the
  // resampler's held value covers most of them
  Session s = fixture().session;
  std::mt19937_64 rng(13);
  std::bernoulli_distribution drop(0.1);
  std::vector<BoardSample> kept;
  for (const BoardSample& b : s.boards)
    if (b.t < 3.0 || b.t > 14.0 || !drop(rng)) kept.push_back(b);
  const std::size_t dropped = s.boards.size() - kept.size();
  s.boards = kept;
  const ReconstructResult r = run(s);
  expect_sound(r);
  const double worst = worst_after(r, 3.0);
  std::printf("10 %% of %zu board samples dropped: COM off the fault-free run by %.1f mm at most\n",
              s.boards.size() + dropped, worst * 1e3);
  EXPECT_GT(dropped, 100u);
  // measured 4.6 mm at most over the whole session
  EXPECT_LT(worst, 0.02);
}

TEST(FaultInjection, NanBurstIsDroppedFlaggedAndForgotten) {
  // 0.3 s of NaN in every corner of the left board
  Session s = fixture().session;
  long nans = 0;
  for (BoardSample& b : s.boards) {
    if (b.board == 0 && b.t >= 5.0 && b.t < 5.3) {
      b.load.fill(std::nan(""));
      ++nans;
    }
  }
  const ReconstructResult r = run(s);
  expect_sound(r);
  EXPECT_EQ(r.dropped_samples, nans);
  EXPECT_GT(flagged(r, kPoseBadSample, 5.0, 5.31), 5);
  EXPECT_EQ(flagged(r, kPoseBadSample, 0, 4.99), 0);
  const double recovered = worst_after(r, 6.3);
  std::printf("0.3 s NaN burst (%ld samples): off the fault-free COM by %.1f mm from 1 s after\n", nans,
              recovered * 1e3);
  // measured 0.1 mm
  EXPECT_LT(recovered, 0.02);
}

// loads of `newtons` on the left board's top-right corner over [t0, t1)
Session huge(double t0, double t1, double newtons) {
  Session s = fixture().session;
  for (BoardSample& b : s.boards)
    if (b.board == 0 && b.t >= t0 && b.t < t1) b.load[kTR] = newtons;
  return s;
}

TEST(FaultInjection, HugeLoadsAreDroppedAndTheComStaysPhysical) {
  // one report of 1e12 N, then 1 s of 1e9 N, then 1 s of 3000 N on one corner: the first two are
  // outside the board's range (6429 N a corner), the third is a corner the board can report but
  // more than three body weights on the board
  struct Case {
    double t0, t1, newtons;
  };
  for (const Case c : {Case{5.0, 5.02, 1e12}, Case{5.0, 6.0, 1e9}, Case{5.0, 6.0, 3000.0}}) {
    const Session s = huge(c.t0, c.t1, c.newtons);
    long injected = 0;
    for (const BoardSample& b : s.boards) injected += b.board == 0 && b.t >= c.t0 && b.t < c.t1;
    const ReconstructResult r = run(s);
    expect_sound(r);
    EXPECT_EQ(r.dropped_samples, injected) << c.newtons;
    EXPECT_GT(flagged(r, kPoseBadSample, c.t0, c.t1 + 0.011), 0) << c.newtons;
    const double recovered = worst_after(r, c.t1 + 1.0);
    std::printf("%.0e N on one corner for %.2f s (%ld reports): off the fault-free COM by %.1f mm "
                "from 1 s after, %.1f mm at most\n", c.newtons, c.t1 - c.t0, injected,
                recovered * 1e3, worst_after(r, 0) * 1e3);
    // measured 0.0 mm after the single report, 1.5 mm after the 1 s runs (63.7 mm at most while
    // the board's reports are dropped: a 1 s silence, held from 0.5 s on)
    EXPECT_LT(recovered, 0.02) << c.newtons;
  }
}

TEST(FaultInjection, DuplicateTimestampChangesNothing) {
  // a report sent twice with one timestamp (equal times are allowed within a board's stream in
  // memory; the resampler keeps the later)
  Session s = fixture().session;
  std::vector<BoardSample> doubled;
  for (const BoardSample& b : s.boards) {
    doubled.push_back(b);
    if (b.t > 5.0 && b.t < 5.5) doubled.push_back(b);
  }
  s.boards = doubled;
  const ReconstructResult r = run(s);
  expect_sound(r);
  EXPECT_EQ(r.dropped_samples, 0);
  EXPECT_LT(worst_after(r, 0), 1e-6);
  // in boards.csv a repeated time is kept too (docs/session_format.md, "Reader rules"): the file
  // with line 2 written twice reads back one row longer and reconstructs as in memory
  const fs::path dir = fs::path(FORCECAP_TEST_TMP) / "forcecap_fault_injection_duplicate";
  fs::remove_all(dir);
  write_session(dir, fixture().session);
  const fs::path boards = dir / "boards.csv";
  std::string text = file_bytes(boards);
  const std::size_t second = text.find('\n', text.find('\n') + 1);  // end of line 2
  const std::string line2 = text.substr(text.find('\n') + 1, second - text.find('\n'));
  text.insert(second + 1, line2);
  {
    std::ofstream out(boards, std::ios::binary | std::ios::trunc);
    out << text;
  }
  const Session back = read_session(dir);
  EXPECT_EQ(back.boards.size(), fixture().session.boards.size() + 1);
  EXPECT_EQ(back.boards[1].t, back.boards[0].t);
  expect_sound(run(back));
  fs::remove_all(dir);
}

TEST(FaultInjection, TruncatedFileLosesOnlyItsLastLine) {
  // the session on disk with boards.csv cut in the middle of a line, as a killed writer leaves it
  const fs::path dir = fs::path(FORCECAP_TEST_TMP) / "forcecap_fault_injection_truncated";
  fs::remove_all(dir);
  write_session(dir, fixture().session);
  const fs::path boards = dir / "boards.csv";
  std::string text = file_bytes(boards);
  ASSERT_GT(text.size(), 100u);
  const std::size_t last_line = text.rfind('\n', text.size() - 2);
  text.resize(last_line + 1 + (text.size() - last_line - 1) / 2);
  {
    std::ofstream out(boards, std::ios::binary | std::ios::trunc);
    out << text;
  }
  const Session s = read_session(dir);
  ASSERT_EQ(s.warnings.size(), 1u);
  EXPECT_NE(s.warnings[0].reason.find("truncated"), std::string::npos);
  EXPECT_EQ(s.boards.size(), fixture().session.boards.size() - 1);
  const ReconstructResult r = run(s);
  for (const PoseRecord& p : r.poses) ASSERT_TRUE(p.com.allFinite()) << p.t;
  // the last frames may go: the session ends one report earlier
  EXPECT_GE(r.poses.size() + 2, fixture().clean.poses.size());
  fs::remove_all(dir);
}

TEST(FaultInjection, OutOfRangeTrackerValuesAreDroppedAndFlagged) {
  // a hand 1 km away, an IMU reading of 100 g, a skeleton joint at 20 m
  Session s = fixture().session;
  ASSERT_GT(s.hands.size(), 400u);
  s.hands[300].left.x() = 1000;
  const double bad_t = s.hands[300].t;
  const ReconstructResult r = run(s);
  expect_sound(r);
  EXPECT_GT(flagged(r, kPoseBadSample, bad_t - 0.011, bad_t + 0.011), 0);
  EXPECT_LT(worst_after(r, bad_t + 1.0), 0.005);
  // the pipeline alone, one frame each, for the IMU and the skeleton
  const Fixture& f = fixture();
  const PipelineModel model(f.session.meta.subject, f.clean.calibration, f.models.com_nets,
                            f.models.pose_space, f.models.arm_nets, parse_method(kMethod),
                            f.models.height_prior, f.models.com_ridge);
  Pipeline pipeline(model);
  ImuSample imu;
  imu.t = 0.01;
  imu.accel = Eigen::Vector3d(0, 0, 100 * 9.81);
  SkeletonSample skeleton;
  skeleton.t = 0.02;
  skeleton.pos[0] = Eigen::Vector3d(20, 0, 0);
  skeleton.confidence.fill(1);
  FrameInput a;
  a.t = 0.01;
  a.imu = &imu;
  a.imu_count = 1;
  EXPECT_TRUE(pipeline.step(a).flags & kPoseBadSample);
  FrameInput b;
  b.t = 0.02;
  b.skeleton = &skeleton;
  b.skeleton_count = 1;
  EXPECT_TRUE(pipeline.step(b).flags & kPoseBadSample);
  FrameInput c;
  c.t = 0.03;
  EXPECT_FALSE(pipeline.step(c).flags & kPoseBadSample);
}

TEST(FaultInjection, OneBoardModeIsNoFault) {
  // the whole load on the left board, the right one silent after its first report: no frame after
  // the calibration carries a board flag
  Session s = fixture().session;
  std::vector<BoardSample> merged;
  bool right_reported = false;
  for (BoardSample b : s.boards) {
    if (b.board == 0) {
      for (int c = 0; c < kNumCorners; ++c) b.load[c] *= 2;
    } else {
      if (right_reported) continue;
      b.load.fill(0);
      right_reported = true;
    }
    merged.push_back(b);
  }
  s.boards = merged;
  ReconstructOptions options;
  options.pipeline = parse_method(kMethod);
  const ReconstructResult r = reconstruct_session(s, fixture().models, options);
  ASSERT_TRUE(r.calibration.single_board);
  // the unused board never flags; the used one flags where it does in the two-board run (the
  // rig's left board has one 0.26 s silence at 4.3 s), no more
  const std::vector<PoseRecord>& clean = fixture().clean.poses;
  // (the session may end a frame earlier: the right board's last report is gone)
  const std::size_t n = std::min(r.poses.size(), clean.size());
  ASSERT_GE(n + 1, clean.size());
  int left = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t f = r.poses[i].flags;
    EXPECT_FALSE(f & kPoseNoRightBoard) << r.poses[i].t;
    EXPECT_EQ(f & (kPoseNoLeftBoard | kPoseBoardGap), clean[i].flags & (kPoseNoLeftBoard | kPoseBoardGap))
        << r.poses[i].t;
    left += (f & kPoseNoLeftBoard) != 0;
  }
  EXPECT_LT(left, static_cast<int>(r.poses.size()) / 100);
  // and the used board falling silent for 2 s still is a gap
  Session gap = s;
  std::vector<BoardSample> kept;
  for (const BoardSample& b : gap.boards)
    if (b.t < 5.0 || b.t >= 7.0) kept.push_back(b);
  gap.boards = kept;
  const ReconstructResult g = reconstruct_session(gap, fixture().models, options);
  int frames = 0;
  EXPECT_EQ(flagged(g, kPoseNoLeftBoard | kPoseBoardGap, 5.52, 6.99, &frames), frames);
  EXPECT_EQ(flagged(g, kPoseNoRightBoard, 0, 100), 0);
}

TEST(FaultInjection, MethodNeedingAMissingStreamIsRefused) {
  Session s = fixture().session;
  s.hands.clear();
  s.imu.clear();
  s.skeleton.clear();
  ReconstructOptions options;
  for (const auto& [method, stream] : {std::pair<const char*, const char*>{"forcecap", "hands.csv"},
                                       {"forcecap+wiimote_gyro", "imu.csv"},
                                       {"paper_ik+kinect", "skeleton.csv"}}) {
    options.pipeline = parse_method(method);
    try {
      reconstruct_session(s, fixture().models, options);
      ADD_FAILURE() << method << " ran without " << stream;
    } catch (const ReconstructError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(std::string("'") + method + "'"), std::string::npos) << what;
      EXPECT_NE(what.find(stream), std::string::npos) << what;
    }
  }
  options.pipeline = parse_method("forcecap+no_hands");
  EXPECT_EQ(reconstruct_session(s, fixture().models, options).poses.size(), fixture().clean.poses.size());
}

// A subject mass the board disagrees with (the 100 kg on a board that weighs 70.6 kg) is a
// warning naming both masses; the session's own mass (the rig's subject, within the body
// variation's few percent) is none. The weight the filter uses is the board's either way.
TEST(FaultInjection, SubjectMassTheBoardDisagreesWithIsAWarning) {
  EXPECT_TRUE(fixture().clean.warnings.empty()) << fixture().clean.warnings.front();
  Session s = fixture().session;
  const double board_kg = fixture().clean.calibration.mass_kg;
  s.meta.subject.mass = board_kg * 100.0 / 70.6;
  const ReconstructResult r = run(s);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("disagrees with the board's"), std::string::npos) << r.warnings[0];
  EXPECT_NE(r.warnings[0].find("41.6 %"), std::string::npos) << r.warnings[0];
  EXPECT_EQ(mass_disagreement(board_kg * 1.029, board_kg), "");
  EXPECT_NE(mass_disagreement(board_kg * 0.969, board_kg), "");
}

TEST(FaultInjection, FailedWriteLeavesTheSessionAsItWas) {
  const fs::path dir = fs::path(FORCECAP_TEST_TMP) / "forcecap_fault_injection_write";
  fs::remove_all(dir);
  Session s = fixture().session;
  s.poses = fixture().clean.poses;
  write_session(dir, s);
  const std::string poses_before = file_bytes(dir / "poses.csv");
  const std::string meta_before = file_bytes(dir / "session.json");
  ASSERT_GT(poses_before.size(), 1000u);
  // a qpos width error in the last pose: the write fails before any file is touched
  Session bad = s;
  bad.poses.back().qpos.resize(3);
  bad.meta.scenario = "changed";
  EXPECT_THROW(write_session(dir, bad), SessionError);
  EXPECT_EQ(file_bytes(dir / "poses.csv"), poses_before);
  EXPECT_EQ(file_bytes(dir / "session.json"), meta_before);
  // replace_file into a directory that does not exist fails and leaves nothing behind
  EXPECT_THROW(replace_file(dir / "missing" / "poses.csv", "x"), SessionError);
  EXPECT_FALSE(fs::exists(dir / "missing"));
  // a 0-byte poses.csv (an earlier crash) is ignored with a warning, and the session reconstructs
  { std::ofstream truncate(dir / "poses.csv", std::ios::binary | std::ios::trunc); }
  const Session back = read_session(dir);
  EXPECT_TRUE(back.poses.empty());
  ASSERT_EQ(back.warnings.size(), 1u);
  EXPECT_NE(back.warnings[0].reason.find("empty file ignored"), std::string::npos);
  EXPECT_EQ(back.boards.size(), s.boards.size());
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Gaps, BoardSilence,
                         ::testing::Values(GapCase{2.0, 3}, GapCase{9.0, 3}, GapCase{2.5, 3},
                                           GapCase{8.7, 3}, GapCase{2.5, 1}, GapCase{8.7, 1}));

}  // namespace
}  // namespace forcecap
