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

// A live session that ends says so in the window at once, bottom left, while the window stays
// open on its last frame (the command prints an error when the window closes). One window per
// test process: GLFW started and stopped three times in one process failed now and then.
struct EndedRun {
  ViewerStats stats;
  cv::Mat image;
};

// five poses through a LiveViewFeed finished with `error`, three window frames, the screenshot
EndedRun run_ended_feed(const std::string& error, const std::string& name) {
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
  LiveViewFeed feed;
  for (int k = 0; k < 5; ++k) {
    p.t = 0.01 * k;
    feed.add_pose(p);
  }
  feed.finish(error);
  ViewerSettings s;
  s.width = 480;
  s.height = 320;
  s.frames = 3;
  s.plots = false;
  s.screenshot = (std::filesystem::path(FORCECAP_TEST_TMP) / (name + ".png")).string();
  std::filesystem::remove(s.screenshot);
  EndedRun r;
  r.stats = run_viewer(std::move(data), s, [&](ViewerData& d) { return feed.drain(d); });
  r.image = cv::imread(s.screenshot);
  return r;
}

// white text pixels in the window's bottom-left half, above the timeline: where the note stands.
// The same window with the feed still open (no note) has 135 there (the overlay's bottom labels)
int note_pixels(const cv::Mat& image) {
  const cv::Rect half(0, image.rows / 2, image.cols / 2, image.rows / 2 - 24);
  cv::Mat white;
  cv::inRange(image(half), cv::Scalar(245, 245, 245), cv::Scalar(255, 255, 255), white);
  return cv::countNonZero(white);
}

TEST(ViewerFeed, SaysInTheWindowWhyTheLiveSessionStopped) {
  const std::string why = "hw/live: the left board vanished (no report for 5 s) and did not come back";
  const EndedRun r = run_ended_feed(why, "viewer_feed_stopped");
  EXPECT_EQ(r.stats.ended_note, "the live session stopped: " + why);
  EXPECT_EQ(r.stats.last_index, 4u);
  ASSERT_FALSE(r.image.empty());
  EXPECT_GT(note_pixels(r.image), 1500);  // measured 2676: six lines of text
}

TEST(ViewerFeed, SaysInTheWindowThatTheLiveSessionEnded) {
  const EndedRun r = run_ended_feed("", "viewer_feed_ended");
  EXPECT_EQ(r.stats.ended_note, "the live session ended");
  ASSERT_FALSE(r.image.empty());
  const int n = note_pixels(r.image);
  EXPECT_GT(n, 600);    // measured 1099: one line
  EXPECT_LT(n, 1500);   // not the six lines of an error
}

TEST(ViewerFeed, RefusesNoFramesAndNoFeed) {
  EXPECT_THROW(run_viewer(ViewerData{}, ViewerSettings{}), std::runtime_error);
}

}  // namespace
}  // namespace forcecap::app
