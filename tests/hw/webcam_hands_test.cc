// The webcam hand sources: the replay of an image folder and of a video file through the tracker
// (spheres drawn at known positions, tests/hw/sphere_scene.h), and the V4L2 source's handling of a
// device that is not there (no camera on these machines: the capture itself is not run).
#include "hw/webcam_hands.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <variant>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "sphere_scene.h"

namespace forcecap {
namespace {

namespace fs = std::filesystem;

std::string webcam_tmp_dir(const std::string& name) {
  const fs::path d = fs::path(FORCECAP_TEST_TMP) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

// Frame i's true sphere centres, camera frame: the hands swing apart and back, 1.6..2.1 m away.
Eigen::Vector3d left_at(int i) { return Eigen::Vector3d(-0.2 - 0.04 * i, 0.05, 1.6 + 0.1 * i); }
Eigen::Vector3d right_at(int i) { return Eigen::Vector3d(0.25 + 0.03 * i, -0.1, 2.1 - 0.08 * i); }

WebcamHandsConfig config() {
  WebcamHandsConfig c;
  c.intrinsics = test::webcam_640();
  return c;
}

TEST(WebcamHands, ReplayFolderGivesTimedHandsAndSkipsABrokenFrame) {
  const std::string dir = webcam_tmp_dir("camera_replay_frames");
  for (int i = 0; i < 6; ++i) {
    const std::string name = dir + "/frame" + std::to_string(100 + i) + ".png";
    if (i == 3) {
      std::ofstream(name) << "truncated";
      continue;
    }
    cv::imwrite(
        name, test::hands_image(test::webcam_640(), left_at(i), right_at(i), 300 + static_cast<unsigned long long>(i)));
  }
  ReplayHands replay(dir, config(), 30.0, 12.0);
  std::vector<LiveSample> out;
  while (replay.read(out, 0.1) == ReadResult::kOk) {
  }
  EXPECT_EQ(replay.read(out, 0.1), ReadResult::kEnded);
  ASSERT_EQ(out.size(), 5u);
  const std::vector<int> frames = {0, 1, 2, 4, 5};
  for (std::size_t k = 0; k < out.size(); ++k) {
    const HandSample& h = std::get<HandSample>(out[k]);
    const int i = frames[k];
    EXPECT_DOUBLE_EQ(h.t, 12.0 + i / 30.0);  // the broken frame keeps its slot in time
    ASSERT_TRUE(h.left_valid && h.right_valid);
    EXPECT_LT((h.left - left_at(i)).norm(), 0.06) << "frame " << i;
    EXPECT_LT((h.right - right_at(i)).norm(), 0.06) << "frame " << i;
  }
  const SourceStatus s = replay.status();
  EXPECT_EQ(s.samples, 5);
  EXPECT_EQ(s.dropped, 1);
  EXPECT_NE(s.detail.find("frame103.png: cannot be read"), std::string::npos) << s.detail;
  EXPECT_FALSE(s.connected);
}

TEST(WebcamHands, ReplayVideoFile) {
  const std::string path = webcam_tmp_dir("camera_replay_video") + "/hands.avi";
  {
    // OpenCV's own MJPEG writer: present in every build, whatever else videoio has
    cv::VideoWriter w(path, cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0,
                      cv::Size(640, 480));
    ASSERT_TRUE(w.isOpened());
    for (int i = 0; i < 4; ++i)
      w.write(test::hands_image(test::webcam_640(), left_at(i), right_at(i), 400 + static_cast<unsigned long long>(i)));
  }
  ReplayHands replay(path, config());
  std::vector<LiveSample> out;
  while (replay.read(out, 0.1) == ReadResult::kOk) {
  }
  ASSERT_EQ(out.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    const HandSample& h = std::get<HandSample>(out[static_cast<std::size_t>(i)]);
    EXPECT_DOUBLE_EQ(h.t, i / 25.0);  // the file's frame rate
    ASSERT_TRUE(h.left_valid && h.right_valid) << "frame " << i;
    // JPEG's 4:2:0 chroma subsampling blurs the saturation edge over 2 px (as a webcam's MJPEG or
    // YUYV stream does): measured 8.6 to 15.0 cm here against 1 to 4 cm for lossless frames
    EXPECT_LT((h.left - left_at(i)).norm(), 0.20) << "frame " << i;
    EXPECT_LT((h.right - right_at(i)).norm(), 0.20) << "frame " << i;
    std::printf("mjpeg frame %d: left %.1f cm, right %.1f cm\n", i, 100 * (h.left - left_at(i)).norm(),
                100 * (h.right - right_at(i)).norm());
  }
}

TEST(WebcamHands, ReplayRefusesWhatItCannotPlay) {
  EXPECT_THROW(ReplayHands(std::string(FORCECAP_TEST_TMP) + "/no_such_video.avi", config()), std::runtime_error);
  const std::string empty = webcam_tmp_dir("camera_replay_empty");
  EXPECT_THROW(ReplayHands(empty, config(), 30), std::runtime_error);
  const std::string one = webcam_tmp_dir("camera_replay_nofps");
  cv::imwrite(one + "/a.png", test::background(test::webcam_640()));
  EXPECT_THROW(ReplayHands(one, config(), 0), std::runtime_error);
  // a frame of another size than the intrinsics' is a set-up error, named
  const std::string small = webcam_tmp_dir("camera_replay_small");
  cv::imwrite(small + "/a.png", cv::Mat(240, 320, CV_8UC3, cv::Scalar(90, 90, 90)));
  ReplayHands replay(small, config(), 30);
  std::vector<LiveSample> out;
  try {
    replay.read(out, 0);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("a.png: frame is 320x240, the intrinsics are for 640x480"), std::string::npos)
        << e.what();
  }
}

TEST(WebcamHands, MissingDeviceIsDisconnectedAndNamed) {
  WebcamHands cam("/dev/video_forcecap_absent", config());
  std::vector<LiveSample> out;
  EXPECT_EQ(cam.read(out, 0.0), ReadResult::kDisconnected);
  SourceStatus s = cam.status();
  EXPECT_FALSE(s.connected);
  EXPECT_NE(s.detail.find("/dev/video_forcecap_absent: no such device"), std::string::npos) << s.detail;
  // the next attempt waits a second: a call with a short timeout returns without trying, promptly
  const double t0 = monotonic_now_s();
  EXPECT_EQ(cam.read(out, 0.05), ReadResult::kDisconnected);
  EXPECT_LT(monotonic_now_s() - t0, 0.5);
  EXPECT_TRUE(out.empty());
  // a node that exists but is no capture device
  const std::string fake = webcam_tmp_dir("camera_fake_dev") + "/video9";
  std::ofstream(fake) << "x";
  WebcamHands bad(fake, config());
  EXPECT_EQ(bad.read(out, 0.0), ReadResult::kDisconnected);
  EXPECT_NE(bad.status().detail.find("V4L2 open failed"), std::string::npos) << bad.status().detail;
}

}  // namespace
}  // namespace forcecap
