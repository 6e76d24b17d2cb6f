#include "recon/arms/wiimote.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "recon/body/humanoid.h"
#include "recon/body/kinematics.h"
#include "sim/rig.h"
#include "sim/scenario.h"
#include "tests/recon/arms/arms_test_helpers.h"

namespace forcecap {
namespace {

TEST_F(Arms, IdealImuReadsGravityAtRestAndMatchesFiniteDifferences) {
  // at rest the accelerometer reads +g along world up, expressed in the site frame
  ArmMotion still(1, 0);
  for (auto& a : still.amp) a.setZero();
  const ImuSample rest = ideal_imu(0, still, 0.3);
  const Eigen::Matrix3d r0 = site_rotation(0, still.q(0.3));
  EXPECT_LT((rest.accel - r0.transpose() * Eigen::Vector3d(0, 0, kG)).norm(), 1e-6);
  EXPECT_LT(rest.gyro.norm(), 1e-12);
  // moving: the gyro against the finite-difference rotation R(t)^T R(t + e) = I + [w] e
  const ArmMotion m(2, 0);
  const double t = 1.7, e = 1e-6;
  const ImuSample s = ideal_imu(0, m, t);
  const Eigen::Matrix3d dr =
      (site_rotation(0, m.q(t)).transpose() * site_rotation(0, m.q(t + e)) -
       site_rotation(0, m.q(t)).transpose() * site_rotation(0, m.q(t - e))) /
      (2 * e);
  const Eigen::Vector3d w(dr(2, 1), dr(0, 2), dr(1, 0));
  EXPECT_LT((w - s.gyro).norm(), 1e-5 * std::max(1.0, s.gyro.norm()));
  // the site acceleration against a second difference of the site position
  const int site = body.site("lhand_imu");
  const auto pos = [&](double tt) {
    set_state(body, data, pose(0, m.q(tt)));
    return site_position(body, data, site);
  };
  const double h = 1e-3;
  const Eigen::Vector3d a = (pos(t + h) - 2 * pos(t) + pos(t - h)) / (h * h);
  const Eigen::Vector3d accel = site_rotation(0, m.q(t)).transpose() * (a + Eigen::Vector3d(0, 0, kG));
  EXPECT_LT((accel - s.accel).norm(), 1e-3);
}

TEST_F(Arms, NetCorrectsTheBaselineWithinItsBound) {
  // the nets only add a bounded correction to the baseline of the same frame: gain 0 is the
  // baseline bit for bit, and a gain > 0 stays within max_correction_rad of it per angle
  WiimoteArmNets nets = small_nets(21, 10.0, 30);
  nets.max_correction_rad = 0.02;
  const ArmSequence test = sequence(0, 23, 5.0);
  // the training baseline (canonical trunk) against the streaming stage on this trunk
  const std::vector<ArmAngles> base = baseline_arm_angles(test);
  ArmOptions opt;
  opt.frame_dt = kFrameDt;
  opt.wiimote = WiimoteMethod::kGyroGravity;
  const ArmModel base_model(body, opt);
  opt.wiimote = WiimoteMethod::kNet;
  WiimoteArmNets off = nets;
  off.gain = 0;
  const ArmModel off_model(body, opt, &off);
  nets.gain = 1;
  const ArmModel net_model(body, opt, &nets);
  ArmTracker b(base_model), o(off_model), n(net_model);
  b.reset(base_model, pose(0, test.q[0]));
  o.reset(off_model, pose(0, test.q[0]));
  n.reset(net_model, pose(0, test.q[0]));
  std::size_t i = 0;
  double worst_train = 0, worst_bound = 0;
  for (std::size_t k = 0; k < test.q.size(); ++k) {
    const std::size_t begin = i;
    while (i < test.imu.size() && test.imu[i].t <= static_cast<double>(k) * kFrameDt + 1e-9) ++i;
    ArmFrameInput in;
    in.t = static_cast<double>(k) * kFrameDt;
    in.imu = test.imu.data() + begin;
    in.imu_count = static_cast<int>(i - begin);
    const ArmAngles qb = b.step(base_model, in).arm_angles[0];
    EXPECT_EQ(o.step(off_model, in).arm_angles[0], qb) << k;
    const ArmAngles qn = n.step(net_model, in).arm_angles[0];
    worst_bound = std::max(worst_bound, (qn - qb).cwiseAbs().maxCoeff());
    if (k > 0) worst_train = std::max(worst_train, (base[k] - qb).cwiseAbs().maxCoeff());
  }
  // the net moves the angles, and never farther than the bound
  EXPECT_GT(worst_bound, 0.0);
  EXPECT_LE(worst_bound, 0.02 + 1e-12);
  // the same angles up to rounding (the trunks differ by a root height only)
  EXPECT_LT(worst_train, 1e-9);
}

TEST_F(Arms, WiimoteNetClosedLoopOnUnseenMotionAndBaseline) {
  // train the left arm on 3 x 40 s, test on an unseen 30 s motion
  std::vector<ArmSequence> train;
  for (std::uint64_t s = 0; s < 3; ++s) train.push_back(sequence(0, 100 + s, 40.0));
  const ArmSequence test = sequence(0, 999, 30.0);
  ArmTrainOptions topt;
  topt.cascor.max_hidden = 8;
  topt.cascor.seed = 7;
  CascorReport report;
  WiimoteArmNets nets;
  nets.frame_dt = kFrameDt;
  nets.net[0] = train_arm_net(train, 0, topt, &report);
  // only the left arm is evaluated; the file needs a right net too
  nets.net[1] = nets.net[0];
  std::printf("arm net: %d hidden units, validation MSE %.3g (linear %.3g)\n", report.kept_hidden,
              report.validation_mse[static_cast<std::size_t>(report.kept_hidden)],
              report.validation_mse[0]);

  ArmOptions opt;
  opt.frame_dt = kFrameDt;
  opt.wiimote = WiimoteMethod::kNet;
  const ArmModel net_model(body, opt, &nets);
  const Errors net = run(net_model, test);
  // holding the first pose: the error of an arm stage that ignores the IMU
  double hold = 0;
  for (const ArmAngles& q : test.q) hold += (q - test.q[0]).squaredNorm();
  const double hold_deg = std::sqrt(hold / (test.q.size() * kArmJoints)) * kDeg;

  opt.wiimote = WiimoteMethod::kGyroGravity;
  const ArmModel base_model(body, opt);
  const Errors base = run(base_model, test);
  std::printf("closed loop, 30 s unseen: net %.2f deg RMSE; baseline %.2f deg RMSE, pointing "
              "%.2f deg mean %.2f deg max; holding the start pose %.2f deg\n",
              net.angle_rmse_deg, base.angle_rmse_deg, base.pointing_mean_deg,
              base.pointing_max_deg, hold_deg);
  // measured: net 11.3 deg (15.5 holding the start pose, baseline 13.0 deg), baseline pointing
  // 0.95 deg mean, 3.05 deg max (docs/arms.md)
  EXPECT_LT(net.angle_rmse_deg, 13.5);
  EXPECT_LT(net.angle_rmse_deg, 0.85 * hold_deg);
  EXPECT_LT(base.pointing_mean_deg, 1.5);
  EXPECT_LT(base.pointing_max_deg, 4.5);

  // a saved and reloaded file predicts the same
  const std::filesystem::path file =
      std::filesystem::path(FORCECAP_TEST_TMP) / "arms_test_nets.json";
  save_wiimote_arm_nets(nets, file);
  const WiimoteArmNets loaded = load_wiimote_arm_nets(file);
  EXPECT_EQ(cascor_checksum(loaded.net[0]), cascor_checksum(nets.net[0]));
  EXPECT_EQ(loaded.frame_dt, nets.frame_dt);
}

// The arm stage alone over a rig session, with the true body pose as the trunk: RMSE of the 8 arm
// angles (deg) and mean distance of the two Move-site hands (cm); and the same of the trivial arm
// stage that holds still, on the true trunk, the better of the first frame's arms (the calibration
// T-pose) and the arms hanging (every arm angle zero).
struct RigErrors {
  double angle_deg = 0;
  double hand_cm = 0;
  double hold_angle_deg = 0;
  double hold_hand_cm = 0;
};

RigErrors run_on_session(const Session& s, const WiimoteArmNets* nets, WiimoteMethod method) {
  const Humanoid humanoid = make_humanoid(s.meta.subject);
  const BodyModel body(humanoid);
  ArmOptions opt;
  opt.wiimote = method;
  const ArmModel model(body, opt, nets);
  ArmTracker arms(model);
  BodyData data(body);
  std::size_t ti = 0, ii = 0;
  double sa = 0, sh = 0;
  std::array<double, 2> hold_sa{}, hold_sh{};  // holding the first frame's arms, the hanging arms
  long na = 0, nh = 0;
  const Eigen::VectorXd first = s.truth.front().qpos;
  BodyData hold_first(body), hold_hanging(body);
  const std::array<BodyData*, 2> hold_data = {&hold_first, &hold_hanging};
  std::vector<ImuSample> frame;
  const long frames = static_cast<long>(std::floor(s.truth.back().t / kFrameDt));
  for (long k = 0; k <= frames; ++k) {
    const double t = static_cast<double>(k) * kFrameDt;
    while (ti + 1 < s.truth.size() &&
           std::abs(s.truth[ti + 1].t - t) <= std::abs(s.truth[ti].t - t))
      ++ti;
    const TruthRecord& r = s.truth[ti];
    if (k == 0) arms.reset(model, r.qpos);
    frame.clear();
    while (ii < s.imu.size() && s.imu[ii].t <= t + 1e-9) frame.push_back(s.imu[ii++]);
    ArmFrameInput in;
    in.t = t;
    in.imu = frame.data();
    in.imu_count = static_cast<int>(frame.size());
    in.body_pose = &r.qpos;
    const ArmTargets& a = arms.step(model, in);
    set_state(body, data, r.qpos);
    std::array<Eigen::VectorXd, 2> hold = {r.qpos, r.qpos};
    for (int h = 0; h < 2; ++h) {
      for (int j = 0; j < kArmJoints; ++j) {
        hold[0](model.qpos_index(h)[j]) = first(model.qpos_index(h)[j]);
        hold[1](model.qpos_index(h)[j]) = 0;
      }
    }
    for (int v = 0; v < 2; ++v) set_state(body, *hold_data[v], hold[v]);
    for (int h = 0; h < 2; ++h) {
      for (int j = 0; j < kArmJoints; ++j) {
        const int qi = model.qpos_index(h)[j];
        const double e = a.arm_angles[h](j) - r.qpos(qi);
        sa += e * e;
        for (int v = 0; v < 2; ++v) hold_sa[v] += std::pow(hold[v](qi) - r.qpos(qi), 2);
        ++na;
      }
      const Eigen::Vector3d hand = site_position(body, data, model.move_site(h));
      sh += (a.wiimote_hand[h] - hand).norm();
      for (int v = 0; v < 2; ++v)
        hold_sh[v] += (site_position(body, *hold_data[v], model.move_site(h)) - hand).norm();
      ++nh;
    }
  }
  const double na_d = static_cast<double>(na), nh_d = static_cast<double>(nh);
  return {std::sqrt(sa / na_d) * kDeg, 100 * sh / nh_d,
          std::sqrt(std::min(hold_sa[0], hold_sa[1]) / na_d) * kDeg,
          100 * std::min(hold_sh[0], hold_sh[1]) / nh_d};
}
TEST(ArmsRig, ShippedNetsAgainstTheBaselineOnHeldOutSession) {
  // ci_arms_imu is in no training suite; the shipped nets were trained by forcecap train
  const std::filesystem::path root(FORCECAP_SOURCE_DATA_DIR);
  const Session s = simulate_scenario(load_scenario(root / "scenarios/ci/ci_arms_imu.yaml"));
  ASSERT_FALSE(s.imu.empty());
  const WiimoteArmNets nets = load_wiimote_arm_nets(root / "models/trained/arm_nets.json");
  const RigErrors net = run_on_session(s, &nets, WiimoteMethod::kNet);
  const RigErrors base = run_on_session(s, nullptr, WiimoteMethod::kGyroGravity);
  std::printf("ci_arms_imu, arm stage: net %.2f deg %.2f cm; gyro-gravity baseline %.2f deg "
              "%.2f cm; holding the first frame's arms %.2f deg %.2f cm\n",
              net.angle_deg, net.hand_cm, base.angle_deg, base.hand_cm, net.hold_angle_deg,
              net.hold_hand_cm);
  // measured: net 3.72 deg 5.00 cm, baseline 6.35 deg 4.78 cm (docs/arms.md: the correction
  // halves the arm angle error but not the hand error here); thresholds are the measured values
  // plus 25 %, and the net's angle must stay under the baseline's. Re-measured once with the nets
  // trained on scenarios/train + scenarios/real/train with body variation (issue 11): 4.68 deg
  // 4.68 cm, so the angle's threshold is 5.85
  EXPECT_LT(net.angle_deg, 5.85);
  EXPECT_LT(net.hand_cm, 6.25);
  EXPECT_LT(base.angle_deg, 7.9);
  EXPECT_LT(base.hand_cm, 6.0);
  EXPECT_LT(net.angle_deg, base.angle_deg);
  // both beat the arm stage that ignores the IMU and holds the calibration's arms
  EXPECT_LT(net.angle_deg, 0.5 * net.hold_angle_deg);
  EXPECT_LT(net.hand_cm, 0.5 * net.hold_hand_cm);
  EXPECT_LT(base.angle_deg, 0.5 * base.hold_angle_deg);
  EXPECT_LT(base.hand_cm, 0.5 * base.hold_hand_cm);
}

TEST_F(Arms, BadSequencesAndFilesAreRejected) {
  ArmSequence seq;
  seq.q.resize(1);
  const ArmTrainOptions train_options;
  EXPECT_THROW(train_arm_net({seq}, 0, train_options), std::invalid_argument);
  const std::filesystem::path file = std::filesystem::path(FORCECAP_TEST_TMP) / "arms_bad.json";
  {
    std::ofstream f(file);
    f << R"({"format": "forcecap.wiimote_arm_nets", "version": 1, "frame_dt": 0.01})";
  }
  try {
    (void)load_wiimote_arm_nets(file);
    FAIL() << "no error";
  } catch (const ModelFileError& e) {
    EXPECT_NE(std::string(e.what()).find("arms_bad.json"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace forcecap
