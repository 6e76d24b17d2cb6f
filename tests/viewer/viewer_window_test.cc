// forcecap view in a real window under Xvfb (registered only when xvfb-run was found at configure
// time): the window opens, frames advance, the screenshot is neither empty nor uniform, and the
// ghost is drawn exactly when the session has truth (in the scene's geoms and in the pixels).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include <sys/wait.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace fs = std::filesystem;

namespace {

const fs::path kDir = fs::path(FORCECAP_TEST_TMP) / "viewer_window";

std::string read(const fs::path& file) {
  std::ifstream in(file);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// the command's exit code (-1 when it did not exit normally)
int run(const std::string& command, const fs::path& log) {
  const int status = std::system((command + " > " + log.string() + " 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

struct ViewRun {
  int code = -1;
  std::string log;
  int window_frames = 0, body_geoms = -1, ghost_geoms = -1;
  double t0 = 0, t1 = 0;
  cv::Mat image;
};

// forcecap view SESSION --screenshot under xvfb-run, and what it printed
ViewRun view(const fs::path& session, const std::string& name, const std::string& options) {
  const fs::path shot = kDir / (name + ".png");
  fs::remove(shot);
  ViewRun r;
  r.code = run(std::string(XVFB_RUN) + " -a -s \"-screen 0 1024x768x24\" " + FORCECAP_BINARY + " view " +
                   session.string() + " --size 640x480 --screenshot " + shot.string() + " " + options,
               kDir / (name + ".log"));
  r.log = read(kDir / (name + ".log"));
  std::smatch m;
  const std::regex line(R"(view: (\d+) window frames, session frame \d+ -> \d+ \(t ([-0-9.]+) -> ([-0-9.]+) s\); )"
                        R"(bodies: reconstructed (\d+) geoms, ghost (\d+) geoms)");
  if (std::regex_search(r.log, m, line)) {
    r.window_frames = std::stoi(m[1]);
    r.t0 = std::stod(m[2]);
    r.t1 = std::stod(m[3]);
    r.body_geoms = std::stoi(m[4]);
    r.ghost_geoms = std::stoi(m[5]);
  }
  r.image = cv::imread(shot.string(), cv::IMREAD_COLOR);
  return r;
}

// pixels that differ by more than a little between two screenshots, over the 3D view below the
// text overlay and above the timeline
int changed_pixels(const cv::Mat& a, const cv::Mat& b) {
  const cv::Rect view(0, 260, a.cols, a.rows - 260 - 30);
  cv::Mat diff;
  cv::absdiff(a(view), b(view), diff);
  cv::Mat gray;
  cv::transform(diff, gray, cv::Matx13f(1, 1, 1));
  return cv::countNonZero(gray > 24);
}

class ViewerWindow : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    fs::remove_all(kDir);
    fs::create_directories(kDir);
    const std::string bin = FORCECAP_BINARY;
    ASSERT_EQ(run(bin + " simulate " + FORCECAP_SOURCE_DATA_DIR "/scenarios/ci/ci_squat.yaml -o " +
                      (kDir / "truth").string(), kDir / "simulate.log"), 0) << read(kDir / "simulate.log");
    ASSERT_EQ(run(bin + " reconstruct " + (kDir / "truth").string(), kDir / "reconstruct.log"), 0)
        << read(kDir / "reconstruct.log");
    // the same recording as a live session has it: no truth.csv
    fs::create_directories(kDir / "recorded");
    for (const char* f : {"session.json", "boards.csv", "hands.csv", "poses.csv"}) {
      fs::copy_file(kDir / "truth" / f, kDir / "recorded" / f);
    }
  }
};

TEST_F(ViewerWindow, OpensAdvancesAndShowsTheGhostOnlyWithTruth) {
  const ViewRun with = view(kDir / "truth", "with_truth", "--time 3 --frames 4 --no-plots");
  ASSERT_EQ(with.code, 0) << with.log;
  EXPECT_EQ(with.window_frames, 4) << with.log;
  // four frames at speed 1 advance 3/60 s of session time
  EXPECT_NEAR(with.t0, 3.0, 0.006) << with.log;
  EXPECT_NEAR(with.t1 - with.t0, 3.0 / 60, 0.011) << with.log;
  ASSERT_FALSE(with.image.empty()) << "no screenshot: " << with.log;
  EXPECT_EQ(with.image.cols, 640);
  EXPECT_EQ(with.image.rows, 480);
  cv::Scalar mean, sd;
  cv::meanStdDev(with.image, mean, sd);
  EXPECT_GT(sd[0] + sd[1] + sd[2], 30.0) << "a uniform screenshot";
  EXPECT_GT(with.body_geoms, 10) << with.log;
  EXPECT_EQ(with.ghost_geoms, with.body_geoms) << "the ghost is the same humanoid";

  const ViewRun hidden = view(kDir / "truth", "ghost_hidden", "--time 3 --frames 4 --no-plots --no-truth");
  const ViewRun recorded = view(kDir / "recorded", "no_truth", "--time 3 --frames 4 --no-plots");
  ASSERT_EQ(hidden.code, 0) << hidden.log;
  ASSERT_EQ(recorded.code, 0) << recorded.log;
  EXPECT_EQ(hidden.ghost_geoms, 0);
  EXPECT_EQ(recorded.ghost_geoms, 0) << recorded.log;
  EXPECT_EQ(recorded.body_geoms, with.body_geoms);
  ASSERT_FALSE(hidden.image.empty());
  ASSERT_FALSE(recorded.image.empty());
  // the ghost changes the 3D view; a session without truth looks like the ghost hidden
  const int ghost = changed_pixels(with.image, hidden.image);
  const int same = changed_pixels(recorded.image, hidden.image);
  std::printf("ghost pixels %d; pixels that differ without a ghost %d\n", ghost, same);
  EXPECT_GT(ghost, 2000) << "ghost pixels";
  EXPECT_LT(same, 50) << "pixels that differ without a ghost";
}

// forcecap live --view: the same window fed from the live pipeline (a replay at the recorded speed
// of the recorded session): it opens, draws the poses as they come, and closing it (here: the
// screenshot's last frame) ends the live session, whose recording is then finished normally.
TEST_F(ViewerWindow, LiveViewShowsThePosesAsTheyComeAndClosingItEndsTheSession) {
  const fs::path shot = kDir / "live.png";
  const fs::path rec = kDir / "live_rec";
  fs::remove(shot);
  fs::remove_all(rec);
  const int code = run(std::string(XVFB_RUN) + " -a -s \"-screen 0 1024x768x24\" " + FORCECAP_BINARY +
                           " live --replay " + (kDir / "recorded").string() + " -o " + rec.string() +
                           " --quiet --view --screenshot " + shot.string() + " --frames 40",
                       kDir / "live.log");
  const std::string log = read(kDir / "live.log");
  ASSERT_EQ(code, 0) << log;
  const cv::Mat image = cv::imread(shot.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty()) << "no screenshot: " << log;
  cv::Scalar mean, sd;
  cv::meanStdDev(image, mean, sd);
  EXPECT_GT(sd[0] + sd[1] + sd[2], 30.0) << "a uniform screenshot";
  // the session ran (poses were made) and its recording was finished when the window closed
  std::smatch m;
  ASSERT_TRUE(std::regex_search(log, m, std::regex(R"(live: (\d+) frames)"))) << log;
  EXPECT_GT(std::stoi(m[1]), 0) << log;
  // the window drew the reconstructed body (its geoms in the scene), not only a background
  ASSERT_TRUE(std::regex_search(log, m, std::regex(R"(body geoms (\d+))"))) << log;
  EXPECT_GT(std::stoi(m[1]), 10) << log;
  EXPECT_TRUE(fs::exists(rec / "session.json")) << log;
  EXPECT_TRUE(fs::exists(rec / "boards.csv")) << log;
}

// pixels of the reaction arrows' and COP markers' green (kReactionColour, kCopColour, lit): green
// well over red and blue, which nothing else in the 3D view is (grey floor, blue sky, orange body,
// black outlines, white boards); the text overlay's corner is left out
int arrow_pixels(const cv::Mat& bgr) {
  int n = 0;
  for (int y = 0; y < bgr.rows; ++y) {
    for (int x = 0; x < bgr.cols; ++x) {
      if (x < 360 && y < 260) continue;
      const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
      n += p[1] > 80 && p[1] > 1.5 * p[2] && p[1] > 1.3 * p[0];
    }
  }
  return n;
}

// forcecap live --view draws the board data as forcecap view does: each board's COP and reaction
// arrow (in the scene's geoms and in the pixels), none with the markers off (--no-markers)
TEST_F(ViewerWindow, LiveViewDrawsEachBoardsCopAndReaction) {
  struct LiveShot {
    std::string log;
    cv::Mat image;
    int cop = -1, arrows = -1;
  };
  auto live = [&](const std::string& name, const std::string& options) {
    const fs::path shot = kDir / (name + ".png");
    fs::remove(shot);
    LiveShot r;
    const int code = run(std::string(XVFB_RUN) + " -a -s \"-screen 0 1024x768x24\" " + FORCECAP_BINARY +
                             " live --replay " + (kDir / "recorded").string() +
                             " --fast --quiet --view --no-plots --screenshot " + shot.string() + " --frames 3 " + options,
                         kDir / (name + ".log"));
    r.log = read(kDir / (name + ".log"));
    EXPECT_EQ(code, 0) << r.log;
    std::smatch m;
    if (std::regex_search(r.log, m, std::regex(R"(markers \d+ \(COP (\d+), reaction arrows (\d+)\))"))) {
      r.cop = std::stoi(m[1]);
      r.arrows = std::stoi(m[2]);
    }
    r.image = cv::imread(shot.string(), cv::IMREAD_COLOR);
    return r;
  };
  const LiveShot on = live("live_markers", "--xray");
  const LiveShot off = live("live_no_markers", "--xray --no-markers");
  ASSERT_FALSE(on.image.empty()) << on.log;
  ASSERT_FALSE(off.image.empty()) << off.log;
  // both feet on their boards at the end of the squat
  EXPECT_EQ(on.cop, 2) << on.log;
  EXPECT_EQ(on.arrows, 2) << on.log;
  EXPECT_EQ(off.cop, 0) << off.log;
  EXPECT_EQ(off.arrows, 0) << off.log;
  const int with = arrow_pixels(on.image), without = arrow_pixels(off.image);
  std::printf("arrow-green pixels: %d with the markers, %d without\n", with, without);
  EXPECT_GT(with, 300);
  EXPECT_EQ(without, 0);
}

TEST_F(ViewerWindow, RefusesAMissingSessionClearly) {
  const ViewRun r = view(kDir / "absent", "absent", "--frames 1");
  EXPECT_EQ(r.code, 1);
  // the session reader's message, whole: the path and the reason, before any window opens
  EXPECT_NE(r.log.find("forcecap view: error: " + (kDir / "absent").string() + ":0: session directory does not exist"),
            std::string::npos)
      << r.log;
  EXPECT_FALSE(fs::exists(kDir / "absent.png"));
}

}  // namespace
