// The live view's feed (app/viewer/live_feed.h) against forcecap view's own reading of the recorded
// session (viewer_data): given the session's board samples and poses in time order, the window's
// data gives the same frames (COMs, COPs, reaction arrows, board outlines, flags, the plotted
// corner loads) at every pose; and fed by the live pipeline itself (a replay through run_live) it
// holds the board samples viewer_data holds, tared alike. The tare is checked a second way: the
// session's calibration carries a known per-corner tare, so the tared loads are the raw ones less it.
#include "app/viewer/live_feed.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <limits>
#include <thread>

#include "hw/live/live_session.h"
#include "hw/live/replay_source.h"
#include "recon/reconstruct.h"
#include "tests/recon/small_session.h"
#include "tests/test_scratch.h"

namespace forcecap::app {
namespace {

namespace fs = std::filesystem;

constexpr double kCalibrationS = 1.5;
// N per corner (TR BR TL BL), left board then right: what the session's calibration subtracts
constexpr std::array<std::array<double, kNumCorners>, kNumBoards> kTare = {
    {{4.0, -3.0, 2.5, -1.5}, {-2.0, 3.5, 1.0, -4.0}}};

const TrainedModels& models() {
  static const TrainedModels m = load_trained_models(fs::path(FORCECAP_SOURCE_DATA_DIR) / "models/trained");
  return m;
}

// A simulated weight shift with its reconstructed poses and a calibration (in session.json) that
// carries kTare, written as a session and read back: what forcecap view and forcecap live --replay
// read.
const Session& recorded() {
  static const Session s = [] {
    Session sim = testing::weight_shift_session("live_feed", kCalibrationS, 2.5, 0.1, 0.4, 23);
    Calibration cal = calibrate_session(sim, ReconstructOptions{});
    cal.tare = kTare;
    sim.meta.calibration_json = calibration_to_json(cal);
    sim.poses = reconstruct_session(sim, models(), ReconstructOptions{}).poses;
    // in the first caller's own folder (tests/test_scratch.h): the tests run in parallel
    const fs::path dir = testing::test_scratch_dir("live_feed") / "recorded";
    write_session(dir, sim);
    return read_session(dir);
  }();
  return s;
}

// the frame of both data at pose k, all of it: markers (kind, place, size, colour), flags, plot
// values. The truth is hidden: a live session has none, the recorded one has.
void expect_same_frame(const ViewerData& live, const ViewerData& view, std::size_t k) {
  ViewerOptions o;
  o.show_truth = false;
  const ViewerFrame a = build_viewer_frame(live, k, o);
  const ViewerFrame b = build_viewer_frame(view, k, o);
  ASSERT_EQ(a.t, b.t) << k;
  EXPECT_EQ(a.flags, b.flags) << k;
  ASSERT_TRUE(a.com_pose && b.com_pose) << k;
  EXPECT_LT((*a.com_pose - *b.com_pose).norm(), 1e-12) << k;
  for (int c = 0; c < kNumBoards * kNumCorners; ++c) EXPECT_NEAR(a.corner_loads[c], b.corner_loads[c], 1e-9) << k;
  for (int i = 0; i < kNumBoards; ++i) {
    EXPECT_NEAR(a.board_load[i], b.board_load[i], 1e-9) << k;
    ASSERT_EQ(a.cop[i].has_value(), b.cop[i].has_value()) << k;
    if (a.cop[i]) {
      EXPECT_LT((*a.cop[i] - *b.cop[i]).norm(), 1e-12) << k;
    }
  }
  ASSERT_EQ(a.markers.size(), b.markers.size()) << k;
  for (std::size_t i = 0; i < a.markers.size(); ++i) {
    const ViewerMarker &x = a.markers[i], &y = b.markers[i];
    EXPECT_EQ(x.kind, y.kind) << k;
    EXPECT_EQ(x.side, y.side) << k;
    EXPECT_EQ(x.type, y.type) << k;
    EXPECT_LT((x.from - y.from).norm() + (x.to - y.to).norm(), 1e-9) << k << " marker " << i;
    EXPECT_EQ(x.size, y.size) << k;
    EXPECT_EQ(x.rgba, y.rgba) << k;
  }
}

// the loads of one board's samples: the same times, and loads within 1e-9 N of `expected`
void expect_same_samples(const std::vector<BoardSample>& got, const std::vector<BoardSample>& expected) {
  ASSERT_EQ(got.size(), expected.size());
  for (std::size_t j = 0; j < got.size(); ++j) {
    ASSERT_EQ(got[j].t, expected[j].t) << j;
    for (int c = 0; c < kNumCorners; ++c) ASSERT_NEAR(got[j].load[c], expected[j].load[c], 1e-9) << j;
  }
}

TEST(LiveViewFeed, FedInTimeOrderItDrawsWhatViewDrawsFromTheFile) {
  const Session& file = recorded();
  const ViewerData view = viewer_data(file);
  ASSERT_TRUE(view.calibrated);
  ASSERT_GT(file.poses.size(), 200u);
  // the second way: viewer_data's loads are the file's raw ones less the known tare
  for (int b = 0; b < kNumBoards; ++b) {
    std::vector<BoardSample> raw_less_tare;
    for (BoardSample s : file.boards) {
      if (s.board != b) continue;
      for (int c = 0; c < kNumCorners; ++c) s.load[c] -= kTare[b][c];
      raw_less_tare.push_back(s);
    }
    expect_same_samples(view.boards[b], raw_less_tare);
  }

  // the session as the live consumer hands it over: boards and poses in time order, the calibration
  // once the board data has passed the calibration period (the samples before it come in raw)
  LiveViewFeed feed;
  ViewerData live;
  live.meta = file.meta;
  std::size_t ib = 0, ip = 0;
  int events = 0, checked_while_running = 0;
  bool calibrated = false;
  while (ib < file.boards.size() || ip < file.poses.size()) {
    const bool board = ip >= file.poses.size() || (ib < file.boards.size() && file.boards[ib].t <= file.poses[ip].t);
    if (board) {
      feed.add_board(file.boards[ib]);
      if (!calibrated && file.boards[ib].t > kCalibrationS + 0.05) {
        Session so_far;
        so_far.meta = file.meta;
        so_far.boards.assign(file.boards.begin(), file.boards.begin() + static_cast<long>(ib) + 1);
        feed.set_calibration(calibrate_session(so_far, ReconstructOptions{}));
        calibrated = true;
      }
      ++ib;
    } else {
      feed.add_pose(file.poses[ip++]);
    }
    // the window drains every so often; a pose whose time both boards' samples have passed is
    // drawn as forcecap view draws it
    if (++events % 11 != 0) continue;
    ASSERT_TRUE(feed.drain(live));
    EXPECT_EQ(live.calibrated, calibrated);
    if (!live.calibrated || live.poses.empty() || live.boards[0].empty() || live.boards[1].empty()) continue;
    const double known = std::min(live.boards[0].back().t, live.boards[1].back().t);
    std::size_t k = live.poses.size();
    while (k > 0 && live.poses[k - 1].t > known) --k;
    if (k == 0) continue;
    expect_same_frame(live, view, k - 1);
    ++checked_while_running;
  }
  feed.finish();
  EXPECT_FALSE(feed.drain(live));
  EXPECT_GT(checked_while_running, 40);
  ASSERT_EQ(live.poses.size(), file.poses.size());
  for (int b = 0; b < kNumBoards; ++b) expect_same_samples(live.boards[b], view.boards[b]);
  for (std::size_t k = 0; k < live.poses.size(); k += 7) expect_same_frame(live, view, k);
  EXPECT_EQ(feed.dropped_board_samples(), 0);
}

// A sample out of time order, of no board, or at no time is left out (the scene builder searches
// the samples by time), and counted.
TEST(LiveViewFeed, LeavesOutSamplesItCannotPlace) {
  LiveViewFeed feed;
  ViewerData d;
  BoardSample s;
  s.board = 0;
  s.load = {10, 20, 30, 40};
  s.t = 1.0;
  feed.add_board(s);
  s.t = 0.5;  // backwards
  feed.add_board(s);
  s.t = std::numeric_limits<double>::quiet_NaN();
  feed.add_board(s);
  s.t = 2.0;
  s.board = 2;  // no such board
  feed.add_board(s);
  s.board = 0;
  feed.add_board(s);
  EXPECT_TRUE(feed.drain(d));
  ASSERT_EQ(d.boards[0].size(), 2u);
  EXPECT_EQ(d.boards[0][0].t, 1.0);
  EXPECT_EQ(d.boards[0][1].t, 2.0);
  EXPECT_TRUE(d.boards[1].empty());
  EXPECT_EQ(feed.dropped_board_samples(), 3);
  EXPECT_FALSE(d.calibrated);
  EXPECT_EQ(d.boards[0][0].load[2], 30);  // as read before a calibration
}

// The real path: forcecap live --replay's consumer (run_live, a fast replay of the recorded
// session) calls the hooks on its thread while this thread drains the feed as the window does.
TEST(LiveViewFeed, TheLivePipelineHandsOverTheSamplesViewReads) {
  const Session& file = recorded();
  const ViewerData view = viewer_data(file);
  LiveViewFeed feed;
  LiveOptions o;
  o.meta = file.meta;
  o.meta.source = "live";
  o.meta.has_rig_fields = false;
  o.calibrate = LiveOptions::Calibrate::kSessionPeriod;
  o.reconstruct.pipeline = parse_method(default_method(file));
  o.on_pose = [&](const PoseRecord& p) { feed.add_pose(p); };
  o.on_board = [&](const BoardSample& b) { feed.add_board(b); };
  o.on_calibration = [&](const Calibration& c) { feed.set_calibration(c); };
  LiveClock clock = LiveClock::fast_replay();
  LiveResult result;
  std::thread live([&] {
    result = run_live(replay_sources(session_recordings(file), &clock), models(), o, clock);
    feed.finish();
  });
  ViewerData d;
  d.meta = o.meta;
  int drains = 0;
  while (feed.drain(d)) {
    ++drains;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  live.join();
  EXPECT_GT(drains, 0);
  ASSERT_TRUE(result.calibrated);
  ASSERT_TRUE(d.calibrated);
  EXPECT_EQ(d.calibration.tare, kTare);
  EXPECT_EQ(static_cast<long>(d.poses.size()), result.frames);
  EXPECT_GT(d.poses.size(), 200u);
  for (int b = 0; b < kNumBoards; ++b) expect_same_samples(d.boards[b], view.boards[b]);
  EXPECT_EQ(feed.dropped_board_samples(), 0);
}

}  // namespace
}  // namespace forcecap::app
