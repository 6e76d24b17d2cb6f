#include "recon/momenta/calibration.h"

#include <cmath>
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "recon/contract/board_geometry.h"

namespace forcecap {
namespace {

const std::array<BoardPose, kNumBoards> kRig = {BoardPose{0.0, 0.16, 0.0},
                                                BoardPose{0.02, -0.17, 0.05}};

// frames at 100 Hz of a still subject: per board a vertical load at a board-frame COP, plus a
// tare on every corner and white noise per corner
std::vector<ResampledFrame> standing_frames(double seconds, std::array<double, 2> fz,
                                            std::array<Eigen::Vector2d, 2> cop, double tare_n,
                                            double noise_n, std::uint64_t seed,
                                            double sway_n = 0) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_n);
  std::vector<ResampledFrame> frames;
  for (int k = 0; k < static_cast<int>(seconds * 100); ++k) {
    ResampledFrame f;
    f.t = k * 0.01;
    const double sway = sway_n * std::sin(2 * M_PI * 1.0 * f.t);
    for (int b = 0; b < 2; ++b) {
      const auto load = corner_loads_from_cop(fz[b] + sway / 2, cop[b]);
      for (int c = 0; c < kNumCorners; ++c) f.load[b][c] = load[c] + tare_n + noise(rng);
      f.fresh[b] = f.has_data[b] = true;
    }
    frames.push_back(f);
  }
  return frames;
}

TEST(Calibration, WeightMassAndFootCops) {
  const std::array<Eigen::Vector2d, 2> cop = {Eigen::Vector2d(0.02, -0.03),
                                              Eigen::Vector2d(-0.01, 0.015)};
  const auto frames = standing_frames(5.0, {360.0, 330.0}, cop, 0.0, 0.4, 1);
  const Calibration cal = calibrate_tpose({}, kRig, frames);
  // 0.4 N per corner over 500 frames: the mean of the total is good to about 0.04 N
  EXPECT_NEAR(cal.weight_n, 690.0, 0.15);
  EXPECT_NEAR(cal.mass_kg, cal.weight_n / 9.81, 1e-12);
  EXPECT_FALSE(cal.single_board);
  for (int b = 0; b < 2; ++b) {
    const Eigen::Vector3d expected = board_to_world(kRig[b], {cop[b].x(), cop[b].y(), 0.0});
    EXPECT_NEAR((cal.cop_world[b].head<2>() - expected.head<2>()).norm(), 0.0, 5e-4) << b;
    EXPECT_EQ(cal.cop_world[b].z(), kBoardSurfaceHeight);
    EXPECT_EQ(cal.foot_world[b], cal.cop_world[b]);
    EXPECT_EQ(cal.tare[b][kTR], 0.0);
  }
  // the left foot is on the left board (y > 0)
  EXPECT_GT(cal.foot_world[0].y(), 0.0);
  EXPECT_LT(cal.foot_world[1].y(), 0.0);
}

TEST(Calibration, TareFromAnEmptyPeriod) {
  const std::array<Eigen::Vector2d, 2> cop = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  const auto empty = standing_frames(2.0, {0.0, 0.0}, cop, 3.0, 0.4, 2);
  const auto standing = standing_frames(5.0, {350.0, 350.0}, cop, 3.0, 0.4, 3);
  const Calibration with = calibrate_tpose({}, kRig, standing, empty);
  EXPECT_NEAR(with.tare[0][kBL], 3.0, 0.1);
  EXPECT_NEAR(with.weight_n, 700.0, 0.3);
  // without the empty period the 8 x 3 N offset stays in the weight
  const Calibration without = calibrate_tpose({}, kRig, standing);
  EXPECT_NEAR(without.weight_n, 724.0, 0.3);
  const auto loaded = standing_frames(2.0, {40.0, 0.0}, cop, 3.0, 0.4, 4);
  EXPECT_THROW(calibrate_tpose({}, kRig, standing, loaded), CalibrationError);
}

TEST(Calibration, RejectsASwayingSubject) {
  const std::array<Eigen::Vector2d, 2> cop = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  // a 20 N, 1 Hz oscillation of the total: SD 20 / sqrt(2) = 14 N over whole periods
  const auto frames = standing_frames(5.0, {350.0, 350.0}, cop, 0.0, 0.4, 5, 20.0);
  try {
    calibrate_tpose({}, kRig, frames);
    FAIL() << "a swaying window was accepted";
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("not still"), std::string::npos) << e.what();
  }
  // the same oscillation at 5 N passes
  EXPECT_NO_THROW(
      calibrate_tpose({}, kRig, standing_frames(5.0, {350.0, 350.0}, cop, 0, 0.4, 5, 5.0)));
}

TEST(Calibration, RejectsShortEmptyAndSilentWindows) {
  const std::array<Eigen::Vector2d, 2> cop = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  EXPECT_THROW(calibrate_tpose({}, kRig, standing_frames(0.5, {350, 350}, cop, 0, 0.4, 6)),
               CalibrationError);
  EXPECT_THROW(calibrate_tpose({}, kRig, standing_frames(3.0, {0, 0}, cop, 0, 0.4, 7)),
               CalibrationError);
  auto frames = standing_frames(3.0, {350, 350}, cop, 0, 0.4, 8);
  frames[120].fresh[1] = false;
  EXPECT_THROW(calibrate_tpose({}, kRig, frames), CalibrationError);
}

TEST(Calibration, SingleBoardPutsBothFeetOnIt) {
  const std::array<Eigen::Vector2d, 2> cop = {Eigen::Vector2d(0.01, 0.02), Eigen::Vector2d(0, 0)};
  const std::array<BoardPose, kNumBoards> rig = {BoardPose{0.0, 0.0, 0.0}, BoardPose{}};
  const Calibration cal =
      calibrate_tpose({}, rig, standing_frames(3.0, {690.0, 0.0}, cop, 0, 0.4, 9));
  EXPECT_TRUE(cal.single_board);
  EXPECT_TRUE(cal.board_used[0]);
  EXPECT_FALSE(cal.board_used[1]);
  EXPECT_NEAR(cal.weight_n, 690.0, 0.2);
  // at yaw 0 the board's x is world -y: the feet sit 10 cm either side of the COP in y
  EXPECT_NEAR(cal.foot_world[0].y() - cal.cop_world[0].y(), 0.10, 1e-12);
  EXPECT_NEAR(cal.foot_world[1].y() - cal.cop_world[0].y(), -0.10, 1e-12);
  EXPECT_NEAR(cal.foot_world[0].x(), cal.cop_world[0].x(), 1e-12);
}

TEST(Calibration, JsonRoundTrip) {
  const std::array<Eigen::Vector2d, 2> cop = {Eigen::Vector2d(0.02, -0.03),
                                              Eigen::Vector2d(-0.01, 0.015)};
  const auto empty = standing_frames(1.0, {0.0, 0.0}, cop, 2.0, 0.4, 10);
  const Calibration cal =
      calibrate_tpose({}, kRig, standing_frames(3.0, {360.0, 330.0}, cop, 2.0, 0.4, 11), empty);
  const Calibration back = calibration_from_json(calibration_to_json(cal), "session.json");
  EXPECT_EQ(back.weight_n, cal.weight_n);
  EXPECT_EQ(back.mass_kg, cal.mass_kg);
  EXPECT_EQ(back.single_board, cal.single_board);
  for (int b = 0; b < 2; ++b) {
    EXPECT_EQ(back.tare[b], cal.tare[b]);
    EXPECT_EQ(back.boards[b].yaw, cal.boards[b].yaw);
    EXPECT_EQ(back.cop_world[b], cal.cop_world[b]);
    EXPECT_EQ(back.foot_world[b], cal.foot_world[b]);
  }
  try {
    calibration_from_json("{\"weight_n\": 700}", "session.json");
    FAIL() << "a calibration without its fields was accepted";
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("session.json"), std::string::npos) << e.what();
  }
  EXPECT_THROW(calibration_from_json("not json", "session.json"), CalibrationError);
}

TEST(CameraCalibration, RecoversARandomTransform) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    // a known camera -> world transform
    const Eigen::Quaterniond q = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized();
    const Eigen::Matrix3d r = q.toRotationMatrix();
    const Eigen::Vector3d t(2 * u(rng), 2 * u(rng), 2 * u(rng));
    const double s = 1.0 + 0.5 * u(rng);
    auto to_camera = [&](const Eigen::Vector3d& w) -> Eigen::Vector3d {
      return r.transpose() * (w - t) / s;
    };
    // the three poses in the world
    const double d = 0.5 + 0.3 * std::abs(u(rng));
    const Eigen::Vector3d o(0, 0, 0), px(d, 0, 0);
    const Eigen::Vector3d pxy(0.4 * u(rng), 0.3 + 0.2 * std::abs(u(rng)), 0);
    const CameraToWorld cw = calibrate_camera_three_poses(to_camera(o), to_camera(px),
                                                          to_camera(pxy), d);
    EXPECT_NEAR((cw.rotation - r).norm(), 0.0, 1e-9);
    EXPECT_NEAR((cw.translation - t).norm(), 0.0, 1e-9);
    EXPECT_NEAR(cw.scale, s, 1e-9);
    const Eigen::Vector3d any(u(rng), u(rng), u(rng));
    EXPECT_NEAR((cw.apply(to_camera(any)) - any).norm(), 0.0, 1e-9);
  }
}

TEST(CameraCalibration, UnitScaleWithoutADistance) {
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(0.3, -1.2, 0.8);
  auto to_camera = [&](const Eigen::Vector3d& w) -> Eigen::Vector3d {
    return r.transpose() * (w - t);
  };
  const CameraToWorld cw = calibrate_camera_three_poses(
      to_camera({0, 0, 0}), to_camera({0.6, 0, 0}), to_camera({0.2, 0.5, 0}));
  EXPECT_EQ(cw.scale, 1.0);
  EXPECT_NEAR((cw.rotation - r).norm(), 0.0, 1e-12);
  EXPECT_NEAR((cw.translation - t).norm(), 0.0, 1e-12);
}

TEST(CameraCalibration, DegenerateInputIsAnError) {
  const Eigen::Vector3d o(0.1, 0.2, 1.5), x(0.6, 0.2, 1.5);
  // collinear: the third point on the line through the first two
  EXPECT_THROW(calibrate_camera_three_poses(o, x, o + 2.0 * (x - o)), CalibrationError);
  EXPECT_THROW(
      calibrate_camera_three_poses(o, x, o + 0.5 * (x - o) + Eigen::Vector3d(0, 1e-4, 0)),
      CalibrationError);
  // coincident poses
  EXPECT_THROW(calibrate_camera_three_poses(o, o, Eigen::Vector3d(0.1, 0.7, 1.5)),
               CalibrationError);
  try {
    calibrate_camera_three_poses(o, x, o - (x - o));
    FAIL() << "collinear poses were accepted";
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("collinear"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace forcecap
