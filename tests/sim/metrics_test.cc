#include "sim/metrics.h"

#include <cmath>

#include <Eigen/Geometry>

#include <gtest/gtest.h>

namespace forcecap {
namespace {

class MetricsTest : public ::testing::Test {
 protected:
  MetricsTest() : humanoid_(make_humanoid(Subject{})), body_(humanoid_) {}

  Eigen::VectorXd standing() const {
    Eigen::VectorXd q = Eigen::VectorXd::Zero(body_.nq());
    q(2) = humanoid_.standing_root_height;
    q(3) = 1.0;
    return q;
  }

  // a still subject: truth and poses at 100 Hz, identical
  void make_still(int frames) {
    truth_.clear();
    poses_.clear();
    for (int k = 0; k < frames; ++k) {
      TruthRecord tr;
      tr.t = 0.01 * k;
      tr.qpos = standing();
      tr.com = Eigen::Vector3d(0.01, 0.0, 0.95);
      tr.lcontact = tr.rcontact = true;
      truth_.push_back(tr);
      PoseRecord p;
      p.t = tr.t;
      p.qpos = tr.qpos;
      p.com = tr.com;
      poses_.push_back(p);
    }
  }

  Humanoid humanoid_;
  BodyModel body_;
  std::vector<TruthRecord> truth_;
  std::vector<PoseRecord> poses_;
};

TEST_F(MetricsTest, IdenticalStreamsScoreZero) {
  make_still(50);
  const Metrics m = score_poses(body_, truth_, poses_);
  EXPECT_EQ(m.frames, 50);
  EXPECT_DOUBLE_EQ(m.com_rmse_cm_horizontal, 0.0);
  EXPECT_DOUBLE_EQ(m.mpjpe_cm, 0.0);
  EXPECT_DOUBLE_EQ(m.joint_angle_err_deg, 0.0);
  EXPECT_DOUBLE_EQ(m.footskate_cm_s, 0.0);
  EXPECT_NEAR(m.jitter, 0.0, 1e-6);
}

TEST_F(MetricsTest, RootOffsetShowsInEveryPositionError) {
  make_still(20);
  for (auto& p : poses_) {
    p.qpos(0) += 0.03;
    p.qpos(1) -= 0.04;  // 5 cm horizontal offset of the whole body
    p.com += Eigen::Vector3d(0.03, -0.04, 0.02);
  }
  const Metrics m = score_poses(body_, truth_, poses_);
  EXPECT_NEAR(m.com_rmse_cm_horizontal, 5.0, 1e-9);
  EXPECT_NEAR(m.com_rmse_cm_vertical, 2.0, 1e-9);
  EXPECT_NEAR(m.mpjpe_cm, 5.0, 1e-9);
  EXPECT_NEAR(m.hand_err_cm, 5.0, 1e-9);
  EXPECT_NEAR(m.foot_err_cm, 5.0, 1e-9);
  EXPECT_NEAR(m.joint_angle_err_deg, 0.0, 1e-9);
}

TEST_F(MetricsTest, OneHingeErrorAveragesOverTheJoints) {
  make_still(10);
  const int elbow = body_.qpos_index("lelbow");
  for (auto& p : poses_) p.qpos(elbow) += 12.0 * M_PI / 180;
  int groups = 0;
  std::string last;
  for (const auto& j : humanoid_.joints) {
    if (j.body != last) ++groups;
    last = j.body;
  }
  const Metrics m = score_poses(body_, truth_, poses_);
  EXPECT_NEAR(m.joint_angle_err_deg, 12.0 / groups, 1e-9);
  EXPECT_GT(m.hand_err_cm, 1.0);  // the forearm swings the hand
}

TEST_F(MetricsTest, GeodesicAngleOfComposedHinges) {
  const Eigen::Matrix3d a = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix3d b = a * Eigen::AngleAxisd(0.2, Eigen::Vector3d(0, 0.6, 0.8)).toRotationMatrix();
  EXPECT_NEAR(rotation_angle_between(a, b), 0.2, 1e-12);
}

TEST_F(MetricsTest, DriftIsTheSlopeOfTheError) {
  make_still(201);
  for (auto& p : poses_) p.com.x() += 0.01 * p.t;  // error grows 1 cm/s = 60 cm/min
  const Metrics m = score_poses(body_, truth_, poses_);
  EXPECT_NEAR(m.com_drift_cm_per_min, 60.0, 1e-6);
}

TEST_F(MetricsTest, JitterAndFootskateOfAKnownMotion) {
  make_still(100);
  // the reconstructed body moves as x = a t^3: jerk 6a everywhere, foot speed 3 a t^2
  const double a = 0.5;
  for (auto& p : poses_) p.qpos(0) += a * p.t * p.t * p.t;
  const Metrics m = score_poses(body_, truth_, poses_);
  EXPECT_NEAR(m.jitter, 6 * a, 1e-4);
  // mean over frames 1..99 of the backward-difference speed
  double expect = 0;
  for (int k = 1; k < 100; ++k) {
    const double t1 = 0.01 * k, t0 = 0.01 * (k - 1);
    expect += a * (t1 * t1 * t1 - t0 * t0 * t0) / 0.01;
  }
  expect /= 99;
  EXPECT_NEAR(m.footskate_cm_s, 100 * expect, 1e-6);
}

TEST_F(MetricsTest, UnpairedOrMalformedInputIsAnError) {
  make_still(5);
  auto far = poses_;
  for (auto& p : far) p.t += 10.0;
  EXPECT_THROW(score_poses(body_, truth_, far), std::invalid_argument);
  auto bad = poses_;
  bad[0].qpos.resize(3);
  EXPECT_THROW(score_poses(body_, truth_, bad), std::invalid_argument);
}

TEST(MetricMap, NamesEveryMetricAsScenarioThresholdsDo) {
  Metrics m;
  m.com_rmse_cm_horizontal = 1;
  m.mpjpe_cm = 2;
  m.jitter = 3;
  const std::map<std::string, double> map = metric_map(m);
  EXPECT_EQ(map.size(), 11u);
  EXPECT_EQ(map.at("com_rmse_cm_horizontal"), 1);
  EXPECT_EQ(map.at("mpjpe_cm"), 2);
  EXPECT_EQ(map.at("jitter"), 3);
  EXPECT_EQ(map.at("footskate_cm_s"), 0);
}

}  // namespace
}  // namespace forcecap
