// The viewer fed frame by frame (the seam a live session uses: ViewerFeed), in a real window:
// run under xvfb-run (the test's CROSSCOMPILING_EMULATOR), registered only when it is found.
#include "app/viewer/viewer.h"

#include "app/viewer/live_feed.h"

#include <gtest/gtest.h>

#include <filesystem>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace forcecap::app {
namespace {

TEST(ViewerFeed, KeepsToTheNewestFrameWhileFramesArrive) {
  const Humanoid h = make_humanoid(Subject{});
  ViewerData data;
  data.meta.subject = Subject{};
  data.meta.qpos_names = qpos_names(h);
  data.meta.boards[0] = {0.0, 0.17, 1.5707963267948966};
  data.meta.boards[1] = {0.0, -0.17, -1.5707963267948966};
  Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<int>(data.meta.qpos_names.size()));
  q(2) = h.standing_root_height;
  q(3) = 1;
  int sent = 0;
  const int total = 20;
  ViewerFeed feed = [&](ViewerData& d) {
    if (sent < total) {
      PoseRecord p;
      p.t = 0.01 * sent;
      p.qpos = q;
      p.com = Eigen::Vector3d(0, 0, 0.95);
      d.poses.push_back(p);
      ++sent;
    }
    return sent < total;
  };
  ViewerSettings s;
  s.width = 320;
  s.height = 240;
  s.frames = 30;  // more frames than arrive: the last ten show the last frame
  s.screenshot = (std::filesystem::path(FORCECAP_TEST_TMP) / "viewer_feed.png").string();
  std::filesystem::remove(s.screenshot);
  const ViewerStats st = run_viewer(std::move(data), s, feed);
  EXPECT_EQ(sent, total);
  EXPECT_EQ(st.window_frames, 30);
  EXPECT_EQ(st.first_index, 0u);
  EXPECT_EQ(st.last_index, static_cast<std::size_t>(total - 1));
  EXPECT_GT(st.body_geoms, 10);
  EXPECT_EQ(st.ghost_geoms, 0) << "no truth was fed";
  const cv::Mat image = cv::imread(s.screenshot);
  ASSERT_FALSE(image.empty());
  EXPECT_EQ(image.cols, 320);
}

// A live session that stops with an error says so in the window at once, bottom left, while the
// window stays open on its last frame (the command prints the error when the window closes).
TEST(ViewerFeed, SaysInTheWindowWhyTheLiveSessionStopped) {
  const Humanoid h = make_humanoid(Subject{});
  ViewerData data;
  data.meta.subject = Subject{};
  data.meta.qpos_names = qpos_names(h);
  data.meta.boards[0] = {0.0, 0.17, 1.5707963267948966};
  data.meta.boards[1] = {0.0, -0.17, -1.5707963267948966};
  PoseRecord p;
  p.qpos = Eigen::VectorXd::Zero(static_cast<int>(data.meta.qpos_names.size()));
  p.qpos(2) = h.standing_root_height;
  p.qpos(3) = 1;
  p.com = Eigen::Vector3d(0, 0, 0.95);
  // the feed of five poses, finished with `error` (or left open when `finish` is false)
  auto run = [&](bool finish, const std::string& error, const std::string& name) {
    LiveViewFeed feed;
    for (int k = 0; k < 5; ++k) {
      p.t = 0.01 * k;
      feed.add_pose(p);
    }
    if (finish) feed.finish(error);
    ViewerSettings s;
    s.width = 480;
    s.height = 320;
    s.frames = 3;
    s.plots = false;
    s.screenshot = (std::filesystem::path(FORCECAP_TEST_TMP) / (name + ".png")).string();
    const ViewerStats st = run_viewer(data, s, [&](ViewerData& d) { return feed.drain(d); });
    return std::make_pair(st, cv::imread(s.screenshot));
  };
  const std::string why = "hw/live: the left board vanished (no report for 5 s) and did not come back";
  const auto [stopped, stopped_image] = run(true, why, "viewer_feed_stopped");
  const auto [ended, ended_image] = run(true, "", "viewer_feed_ended");
  const auto [open, open_image] = run(false, "", "viewer_feed_open");
  EXPECT_EQ(stopped.ended_note, "the live session stopped: " + why);
  EXPECT_EQ(ended.ended_note, "the live session ended");
  EXPECT_EQ(open.ended_note, "");
  EXPECT_EQ(stopped.last_index, 4u);
  ASSERT_FALSE(stopped_image.empty());
  ASSERT_FALSE(ended_image.empty());
  ASSERT_FALSE(open_image.empty());
  // the note is drawn: against the window of the feed still open, the bottom-left half changes
  // where the note stands (its text and its shaded box), more for the six lines of the error
  // than for the one line of a normal end
  auto changed = [&](const cv::Mat& image) {
    const cv::Rect half(0, image.rows / 2, image.cols / 2, image.rows / 2 - 24);
    cv::Mat diff, gray, mask;
    cv::absdiff(image(half), open_image(half), diff);
    cv::cvtColor(diff, gray, cv::COLOR_BGR2GRAY);
    cv::threshold(gray, mask, 60, 255, cv::THRESH_BINARY);
    return cv::countNonZero(mask);
  };
  EXPECT_GT(changed(ended_image), 100);
  EXPECT_GT(changed(stopped_image), changed(ended_image) + 2000)  // measured 13244 against 9105
      << changed(stopped_image) << " vs " << changed(ended_image);
}

TEST(ViewerFeed, RefusesNoFramesAndNoFeed) {
  EXPECT_THROW(run_viewer(ViewerData{}, ViewerSettings{}), std::runtime_error);
}

}  // namespace
}  // namespace forcecap::app
