// Videos (app/video.h): the codecs by extension, a file read back frame by frame, the output
// times, and a session without truth rendered as the reconstruction alone.
#include "app/video.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "app/commands.h"
#include "tests/app/video_container.h"
#include "tests/test_scratch.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

namespace forcecap::app {
namespace {

namespace fs = std::filesystem;

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(Video, CodecsByExtension) {
  const fs::path video_dir = testing::test_scratch_dir("video");  // this test's own (tests/test_scratch.h)
  EXPECT_EQ(video_codecs("a.mp4"), (std::vector<std::string>{"avc1", "mp4v"}));
  EXPECT_EQ(video_codecs("a.MP4"), (std::vector<std::string>{"avc1", "mp4v"}));
  EXPECT_EQ(video_codecs("a.webm"), (std::vector<std::string>{"VP80"}));
  EXPECT_EQ(video_codecs("a.avi"), (std::vector<std::string>{"MJPG"}));
  EXPECT_TRUE(video_codecs("a.gif").empty());
  EXPECT_THROW(VideoFile(video_dir / "a.gif", 25, cv::Size(64, 48)), std::runtime_error);
  EXPECT_THROW(VideoFile(video_dir / "a.mp4", 0, cv::Size(64, 48)), std::runtime_error);
}

// each codec's file holds the frames written, of the size written, and their content: a bright
// square that moves one step per frame is found where it was put
TEST(Video, EveryCodecReadsBackFrameByFrame) {
  const fs::path video_dir = testing::test_scratch_dir("video");  // this test's own (tests/test_scratch.h)
  for (const char* name : {"clip.mp4", "clip.webm", "clip.avi"}) {
    const fs::path path = video_dir / name;
    const int n = 12;
    {
      VideoFile file(path, 10, cv::Size(96, 64));
      for (int i = 0; i < n; ++i) {
        cv::Mat frame(64, 96, CV_8UC3, cv::Scalar(40, 40, 40));
        frame(cv::Rect(6 * i, 20, 16, 16)).setTo(cv::Scalar(240, 240, 240));
        file.write(frame);
      }
      EXPECT_THROW(file.write(cv::Mat(10, 10, CV_8UC3)), std::invalid_argument);
      file.close();
    }
    cv::VideoCapture in(path.string());
    ASSERT_TRUE(in.isOpened()) << name;
    int read = 0;
    cv::Mat frame;
    while (in.read(frame)) {
      ASSERT_EQ(frame.cols, 96) << name;
      ASSERT_EQ(frame.rows, 64) << name;
      cv::Mat gray;
      cv::cvtColor(frame, gray, cv::COLOR_BGR2GRAY);
      cv::Point at;
      cv::minMaxLoc(cv::Mat(gray > 140), nullptr, nullptr, nullptr, &at);
      EXPECT_NEAR(at.x, 6 * read, 2) << name << " frame " << read;
      ++read;
    }
    EXPECT_EQ(read, n) << name;
  }
}

TEST(Video, ClipTimesCoverTheSpanAtTheRate) {
  std::vector<PoseRecord> poses(101);
  for (int i = 0; i <= 100; ++i) poses[i].t = 0.01 * i;  // 0 .. 1 s
  ClipOptions o;
  o.fps = 20;
  const auto all = clip_times({}, poses, o);
  ASSERT_EQ(all.size(), 21u);
  EXPECT_DOUBLE_EQ(all.front(), 0);
  EXPECT_NEAR(all.back(), 1.0, 1e-12);
  o.start_s = 0.5;
  o.end_s = 0.75;
  const auto part = clip_times({}, poses, o);
  ASSERT_EQ(part.size(), 6u);
  EXPECT_DOUBLE_EQ(part.front(), 0.5);
  o.start_s = 2;
  o.end_s = 3;
  EXPECT_TRUE(clip_times({}, poses, o).empty());
  EXPECT_TRUE(clip_times({}, {}, ClipOptions{}).empty());
  EXPECT_EQ(nearest_record(poses, 0.456), 46u);
  EXPECT_EQ(nearest_record(poses, -1.0), 0u);
  EXPECT_EQ(nearest_record(poses, 9.0), 100u);
}

// the default subject standing with every joint at zero, and a small scene and renderer to draw it
struct SmallComparison {
  Humanoid h = make_humanoid(Subject{});
  PoseComparisonScene scene{Subject{}, qpos_names(h)};
  OffscreenRenderer renderer{80, 104};
  Eigen::VectorXd q;
  SmallComparison() : q(Eigen::VectorXd::Zero(scene.body_nq())) {
    renderer.set_shadows(false);
    q(2) = h.standing_root_height;
    q(3) = 1;
  }
};

// without truth: one panel (the reconstruction), and the video has its frames
TEST(Video, ASessionWithoutTruthIsTheReconstructionAlone) {
  const fs::path video_dir = testing::test_scratch_dir("video");  // this test's own (tests/test_scratch.h)
  SmallComparison c;
  PoseComparisonScene& scene = c.scene;
  OffscreenRenderer& renderer = c.renderer;
  const Eigen::VectorXd& q = c.q;
  const cv::Mat alone = scene.render(renderer, nullptr, &q, "no truth");
  EXPECT_EQ(alone.cols, 80);
  const cv::Mat both = scene.render(renderer, &q, &q, "both");
  EXPECT_EQ(both.cols, 3 * 80);
  EXPECT_THROW(scene.render(renderer, nullptr, nullptr, ""), std::invalid_argument);
  // the reconstruction alone is orange, and its panel equals the middle panel of a comparison
  cv::Mat diff;
  cv::absdiff(alone(cv::Rect(0, 30, 80, 45)), both(cv::Rect(80, 30, 80, 45)), diff);  // between label and caption
  EXPECT_LT(cv::norm(diff, cv::NORM_L1) / diff.total(), 1.0);

  std::vector<PoseRecord> poses(11);
  for (int i = 0; i <= 10; ++i) {
    poses[i].t = 0.1 * i;
    poses[i].qpos = q;
  }
  ClipOptions o;
  o.fps = 10;
  const VideoResult v = write_comparison_video(video_dir / "alone.avi", scene, renderer, {}, poses, "x", o);
  EXPECT_EQ(v.frames, 11);
  EXPECT_EQ(v.size, cv::Size(80, 104));
  EXPECT_EQ(v.fourcc, "MJPG");
  // a render that fails part way (here its progress callback throws at frame 4) leaves the video
  // that was there as it was, and no partial file beside it
  const std::string before = read_bytes(video_dir / "alone.avi");
  EXPECT_THROW(write_comparison_video(video_dir / "alone.avi", scene, renderer, {}, poses, "x", o,
                                      [](int done, int) {
                                        if (done == 4) throw std::runtime_error("disk full");
                                      }),
               std::runtime_error);
  EXPECT_EQ(read_bytes(video_dir / "alone.avi"), before);
  EXPECT_FALSE(fs::exists(video_dir / "alone.partial.avi"));
}

// the caption runs across the whole picture, not one panel: a long one is drawn on into the second
// panel (it used to be drawn into the first before the panels were joined, and cut at its edge)
TEST(Video, TheCaptionRunsAcrossEveryPanel) {
  SmallComparison c;
  const cv::Mat plain = c.scene.render(c.renderer, &c.q, &c.q, "");
  const cv::Mat captioned = c.scene.render(c.renderer, &c.q, &c.q, "a_long_scenario_name  frame 700  t = 7.00 s");
  const cv::Rect second_bottom(80, plain.rows - 24, 80, 24);
  cv::Mat diff;
  cv::absdiff(plain(second_bottom), captioned(second_bottom), diff);
  EXPECT_GT(cv::norm(diff, cv::NORM_L1), 0.0);
}

// the fourcc OpenCV reads back (empty for WebM, whose Matroska entry has none)
std::string capture_fourcc(const fs::path& p) {
  cv::VideoCapture in(p.string());
  const int f = static_cast<int>(in.get(cv::CAP_PROP_FOURCC));
  std::string s;
  for (int k = 0; k < 4; ++k)
    if (const char c = static_cast<char>((f >> (8 * k)) & 0xff)) s += c;
  return s;
}

// every browser format is written here as what it says, read back two ways: the container's own
// codec entry and OpenCV's reader; mp4v and MJPG are not browser formats
TEST(Video, BrowserFormatsAreWrittenAsTheirCodec) {
  const fs::path video_dir = testing::test_scratch_dir("video");  // this test's own (tests/test_scratch.h)
  EXPECT_EQ(browser_video_format("mp4v"), nullptr);
  EXPECT_EQ(browser_video_format("MJPG"), nullptr);
  const std::pair<const char*, const char*> want[] = {{"avc1", "avc1"}, {"VP80", "V_VP8"}, {"VP90", "V_VP9"}};
  ASSERT_EQ(browser_video_formats().size(), 3u);
  for (const auto& [fourcc, in_container] : want) {
    const BrowserVideoFormat* f = browser_video_format(fourcc);
    ASSERT_NE(f, nullptr) << fourcc;
    EXPECT_EQ(first_browser_video_format(video_dir, {"mp4v", fourcc}).fourcc, fourcc);
    const fs::path path = video_dir / (std::string("browser_") + fourcc + f->extension);
    {
      VideoFile file(path, 10, cv::Size(96, 64), f->fourcc);
      for (int i = 0; i < 5; ++i) file.write(cv::Mat(64, 96, CV_8UC3, cv::Scalar(40 * i, 90, 160)));
    }
    const std::string bytes = read_bytes(path);
    EXPECT_EQ(testing::container_codec(bytes), in_container) << path;
    EXPECT_EQ(f->mime, f->extension == ".mp4" ? "video/mp4" : "video/webm");
    if (f->extension == ".mp4") {
      EXPECT_EQ(capture_fourcc(path), "avc1");
    }
    cv::VideoCapture in(path.string());
    int frames = 0;
    for (cv::Mat m; in.read(m);) ++frames;
    EXPECT_EQ(frames, 5) << path;
  }
  // the probe leaves no file behind
  for (const auto& entry : fs::directory_iterator(video_dir))
    EXPECT_EQ(entry.path().filename().string().find("codec_probe"), std::string::npos) << entry.path();
  try {
    first_browser_video_format(video_dir, {"mp4v", "MJPG"});
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not played by browsers: mp4v, MJPG"), std::string::npos) << e.what();
  }
  // an mp4v file is what its name says too (the check above would see it)
  {
    VideoFile file(video_dir / "mpeg4.mp4", 10, cv::Size(96, 64), "mp4v");
    file.write(cv::Mat(64, 96, CV_8UC3, cv::Scalar(1, 2, 3)));
  }
  EXPECT_EQ(testing::container_codec(read_bytes(video_dir / "mpeg4.mp4")), "mp4v");
}

// render --time on a video is refused before the session is read, saying what to give instead
TEST(Video, RenderTimeForAVideoSaysToUseStart) {
  const fs::path video_dir = testing::test_scratch_dir("video");  // this test's own (tests/test_scratch.h)
  for (const app::Command& c : app::commands()) {
    if (std::string(c.name) != "render") continue;
    ::testing::internal::CaptureStderr();
    const int code = c.run({"/nonexistent-session", "-o", (video_dir / "t.mp4").string(), "--time", "1.5"});
    const std::string err = ::testing::internal::GetCapturedStderr();
    EXPECT_EQ(code, 2);
    EXPECT_NE(err.find("--start 1.5 for a video from 1.5 s"), std::string::npos) << err;
    EXPECT_FALSE(fs::exists(video_dir / "t.mp4"));
    return;
  }
  FAIL() << "no render command";
}

TEST(Video, RenderFrameAndTimeTogetherAreRefused) {
  const fs::path video_dir = testing::test_scratch_dir("video");  // this test's own (tests/test_scratch.h)
  for (const app::Command& c : app::commands()) {
    if (std::string(c.name) != "render") continue;
    ::testing::internal::CaptureStderr();
    const int code =
        c.run({"/nonexistent-session", "-o", (video_dir / "t.png").string(), "--frame", "3", "--time", "1.5"});
    const std::string err = ::testing::internal::GetCapturedStderr();
    EXPECT_EQ(code, 2);  // a usage error before the session is read
    EXPECT_NE(err.find("--frame and --time both pick the still: give one"), std::string::npos) << err;
    EXPECT_FALSE(fs::exists(video_dir / "t.png"));
    return;
  }
  FAIL() << "no render command";
}

}  // namespace
}  // namespace forcecap::app
