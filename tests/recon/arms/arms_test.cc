#include "recon/arms/arms.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "recon/body/humanoid.h"
#include "recon/body/kinematics.h"
#include "sim/rig.h"
#include "sim/scenario.h"
#include "tests/recon/alloc_counter.h"

namespace forcecap {
namespace {

constexpr double kFrameDt = 0.01;   // pipeline rate 100 Hz
constexpr int kImuPerFrame = 2;     // IMU at 200 Hz
constexpr double kG = 9.81;
constexpr double kDeg = 180.0 / std::numbers::pi;

// Smooth random arm motion: per joint a centre plus three sinusoids of 0.1 .. 0.6 Hz whose
// amplitudes sum to the joint's half range. Left arm ranges; the right arm mirrors x and z.
struct ArmMotion {
  ArmAngles centre = ArmAngles::Zero();
  std::array<ArmAngles, 3> amp{}, freq{}, phase{};

  ArmMotion(std::uint64_t seed, int hand) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    const ArmAngles c(0.5, -0.6, 0.2, -0.9);
    const ArmAngles half(0.35, 0.5, 0.35, 0.5);
    centre = c;
    if (hand == 1) {
      centre(0) = -c(0);
      centre(2) = -c(2);
    }
    for (int j = 0; j < kArmJoints; ++j) {
      std::array<double, 3> w{};
      double total = 0;
      for (double& x : w) total += (x = 0.2 + u(rng));
      for (int k = 0; k < 3; ++k) {
        amp[k](j) = half(j) * w[k] / total;
        freq[k](j) = 0.1 + 0.5 * u(rng);
        phase[k](j) = 2 * std::numbers::pi * u(rng);
      }
    }
  }
  ArmAngles q(double t) const {
    ArmAngles r = centre;
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < kArmJoints; ++j)
        r(j) += amp[k](j) * std::sin(2 * std::numbers::pi * freq[k](j) * t + phase[k](j));
    return r;
  }
  ArmAngles qd(double t) const {
    ArmAngles r = ArmAngles::Zero();
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < kArmJoints; ++j) {
        const double w = 2 * std::numbers::pi * freq[k](j);
        r(j) += amp[k](j) * w * std::cos(w * t + phase[k](j));
      }
    return r;
  }
};

class Arms : public ::testing::Test {
 protected:
  Arms() : humanoid(make_humanoid({1.75, 70.0, Sex::kMale})), body(humanoid), data(body) {
    q0 = Eigen::VectorXd::Zero(body.nq());
    q0(2) = humanoid.standing_root_height;
    q0(3) = 1.0;
  }

  Eigen::VectorXd pose(int hand, const ArmAngles& a) const {
    Eigen::VectorXd q = q0;
    for (int j = 0; j < kArmJoints; ++j)
      q(body.qpos_index(arm_joint_names(hand)[static_cast<std::size_t>(j)])) = a(j);
    return q;
  }
  Eigen::VectorXd velocity(int hand, const ArmAngles& ad) const {
    Eigen::VectorXd v = Eigen::VectorXd::Zero(body.nv());
    for (int j = 0; j < kArmJoints; ++j)
      v(body.dof_index(arm_joint_names(hand)[static_cast<std::size_t>(j)])) = ad(j);
    return v;
  }
  // world velocity of the IMU site from the MuJoCo Jacobian
  Eigen::Vector3d site_velocity(int hand, const ArmMotion& m, double t) {
    const int site = body.site(hand == 0 ? "lhand_imu" : "rhand_imu");
    set_state(body, data, pose(hand, m.q(t)));
    Jacobian3 jp(3, body.nv());
    site_jacobian(body, data, site, jp);
    return jp * velocity(hand, m.qd(t));
  }
  Eigen::Matrix3d site_rotation(int hand, const ArmAngles& a) {
    const int site = body.site(hand == 0 ? "lhand_imu" : "rhand_imu");
    set_state(body, data, pose(hand, a));
    const double* x = data.d->site_xmat + 9 * site;
    Eigen::Matrix3d r;
    r << x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], x[8];
    return r;
  }
  // ideal IMU at time t: gyro = R^T Jr qdot, accel = R^T (a_site - g) with the site acceleration
  // by a central difference of the Jacobian velocity along the analytic trajectory
  ImuSample ideal_imu(int hand, const ArmMotion& m, double t) {
    const int site = body.site(hand == 0 ? "lhand_imu" : "rhand_imu");
    constexpr double eps = 1e-4;
    const Eigen::Vector3d a = (site_velocity(hand, m, t + eps) - site_velocity(hand, m, t - eps)) /
                              (2 * eps);
    set_state(body, data, pose(hand, m.q(t)));
    Jacobian3 jp(3, body.nv()), jr(3, body.nv());
    site_jacobian(body, data, site, jp, &jr);
    const Eigen::Matrix3d r = site_rotation(hand, m.q(t));
    ImuSample s;
    s.t = t;
    s.hand = hand;
    s.gyro = r.transpose() * (jr * velocity(hand, m.qd(t)));
    s.accel = r.transpose() * (a + Eigen::Vector3d(0, 0, kG));
    return s;
  }
  // two-unit arm nets for both hands, trained on one sequence per hand (seeds left_seed and
  // left_seed + 1) of `seconds`
  WiimoteArmNets small_nets(std::uint64_t left_seed, double seconds, int candidate_epochs) {
    const std::vector<ArmSequence> train = {sequence(0, left_seed, seconds),
                                            sequence(1, left_seed + 1, seconds)};
    ArmTrainOptions topt;
    topt.cascor.max_hidden = 2;
    topt.cascor.candidate_epochs = candidate_epochs;
    WiimoteArmNets nets;
    nets.frame_dt = kFrameDt;
    nets.net[0] = train_arm_net(train, 0, topt);
    nets.net[1] = train_arm_net(train, 1, topt);
    return nets;
  }
  ArmSequence sequence(int hand, std::uint64_t seed, double seconds) {
    const ArmMotion m(seed, hand);
    ArmSequence seq;
    seq.hand = hand;
    seq.dt = kFrameDt;
    const int n = static_cast<int>(std::lround(seconds / kFrameDt));
    for (int k = 0; k < n; ++k) {
      const double t = k * kFrameDt;
      seq.q.push_back(m.q(t));
      for (int i = kImuPerFrame - 1; i >= 0; --i)
        seq.imu.push_back(ideal_imu(hand, m, t - i * kFrameDt / kImuPerFrame));
    }
    return seq;
  }

  // closed-loop run of the streaming stage over a sequence; per frame the stage's angles and
  // pointing direction against the truth
  struct Errors {
    double angle_rmse_deg = 0;
    double pointing_mean_deg = 0;
    double pointing_max_deg = 0;
  };
  Errors run(const ArmModel& model, const ArmSequence& seq) {
    ArmTracker arms(model);
    arms.reset(pose(seq.hand, seq.q[0]));
    double se = 0, pe = 0, pmax = 0;
    std::size_t i = 0;
    const int n = static_cast<int>(seq.q.size());
    for (int k = 1; k < n; ++k) {
      const std::size_t begin = i;
      while (i < seq.imu.size() && seq.imu[i].t <= k * kFrameDt + 1e-9) ++i;
      ArmFrameInput in;
      in.t = k * kFrameDt;
      in.imu = seq.imu.data() + begin;
      in.imu_count = static_cast<int>(i - begin);
      const ArmTargets& out = arms.step(in);
      se += (out.arm_angles[seq.hand] - seq.q[k]).squaredNorm();
      if (model.options().wiimote == WiimoteMethod::kGyroGravity) {
        const Eigen::Vector3d truth = site_rotation(seq.hand, seq.q[k]).col(0);
        const double err = std::acos(std::clamp(out.pointing[seq.hand].dot(truth), -1.0, 1.0));
        pe += err;
        pmax = std::max(pmax, err);
      }
    }
    Errors e;
    e.angle_rmse_deg = std::sqrt(se / ((n - 1) * kArmJoints)) * kDeg;
    e.pointing_mean_deg = pe / (n - 1) * kDeg;
    e.pointing_max_deg = pmax * kDeg;
    return e;
  }

  Humanoid humanoid;
  BodyModel body;
  BodyData data;
  Eigen::VectorXd q0;
};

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

TEST_F(Arms, MoveTargetsEqualInputsAndStaleOrInvalidHandsGetWeightZero) {
  ArmOptions opt;
  const ArmModel model(body, opt);
  ArmTracker arms(model);
  arms.reset(q0);
  HandSample hs;
  hs.t = 1.0;
  hs.left = {0.3, 0.25, 1.1};
  hs.right = {0.2, -0.3, 0.9};
  ArmFrameInput in;
  in.t = 1.01;
  in.hands = &hs;
  const ArmTargets& a = arms.step(in);
  EXPECT_EQ(a.move_hand[0], hs.left);
  EXPECT_EQ(a.move_hand[1], hs.right);
  EXPECT_EQ(a.move_weight[0], 1.0);
  EXPECT_EQ(a.hand[0], hs.left);
  EXPECT_EQ(a.hand_weight[1], 1.0);
  EXPECT_EQ(a.flags, kArmSkeletonLost);
  // the right hand invalid: weight 0 and flagged; the left hand, not resent, still fresh
  hs.t = 1.05;
  hs.right_valid = false;
  in.t = 1.15;
  arms.step(in);
  EXPECT_EQ(a.move_weight[0], 1.0);
  EXPECT_EQ(a.move_weight[1], 0.0);
  EXPECT_EQ(a.hand_weight[1], 0.0);
  EXPECT_TRUE(a.flags & kArmRightHandLost);
  EXPECT_FALSE(a.flags & kArmLeftHandLost);
  // no sample for more than 0.2 s: the left hand goes stale
  in.hands = nullptr;
  in.t = 1.05 + 0.2 - 1e-6;
  arms.step(in);
  EXPECT_EQ(a.move_weight[0], 1.0);
  in.t = 1.05 + 0.2 + 1e-6;
  arms.step(in);
  EXPECT_EQ(a.move_weight[0], 0.0);
  EXPECT_TRUE(a.flags & kArmLeftHandLost);
  // NaN positions are invalid
  hs.t = 2.0;
  hs.right_valid = true;
  hs.left.x() = std::nan("");
  in.hands = &hs;
  in.t = 2.0;
  arms.step(in);
  EXPECT_EQ(a.move_weight[0], 0.0);
  EXPECT_EQ(a.move_weight[1], 1.0);
}

TEST_F(Arms, MoveCameraFrameAndLatencyCompensation) {
  ArmOptions opt;
  opt.hands_in_camera_frame = true;
  opt.camera.rotation = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  opt.camera.translation = {0.5, -1.0, 0.8};
  opt.camera.scale = 1.1;
  opt.move_latency_s = 0.05;
  const ArmModel model(body, opt);
  ArmTracker arms(model);
  arms.reset(q0);
  // a hand moving at constant velocity in the camera frame: the extrapolated target is the world
  // position of the camera point one latency ahead
  const Eigen::Vector3d p0(0.1, 0.2, 2.0), v(0.4, -0.2, 0.1);
  HandSample hs;
  ArmFrameInput in;
  in.hands = &hs;
  for (int k = 0; k < 5; ++k) {
    hs.t = 0.03 * k;
    hs.left = p0 + v * hs.t;
    hs.right = p0;
    in.t = hs.t + 0.01;
    arms.step(in);
  }
  const ArmTargets& a = arms.targets();
  const Eigen::Vector3d expected = opt.camera.apply(p0 + v * (hs.t + opt.move_latency_s));
  EXPECT_LT((a.move_hand[0] - expected).norm(), 1e-12);
  EXPECT_LT((a.move_hand[1] - opt.camera.apply(p0)).norm(), 1e-12);
}

TEST_F(Arms, KinectConfidentJointsPassThroughOthersGetWeightZero) {
  const ArmModel model(body, ArmOptions{});
  ArmTracker arms(model);
  arms.reset(q0);
  SkeletonSample sk;
  sk.t = 0.5;
  for (int j = 0; j < kNumSkeletonJoints; ++j) {
    sk.pos[j] = Eigen::Vector3d(0.01 * j, -0.02 * j, 0.1 * j);
    // the upper body confident, the lower body lost (a crouch hides it)
    sk.confidence[j] = j < static_cast<int>(SkeletonJoint::kLHip) ? 0.7 + 0.02 * j : 0.3;
  }
  sk.confidence[static_cast<int>(SkeletonJoint::kRElbow)] = 0.69;
  ArmFrameInput in;
  in.t = 0.55;
  in.skeleton = &sk;
  const ArmTargets& a = arms.step(in);
  for (int j = 0; j < kNumSkeletonJoints; ++j) {
    if (sk.confidence[j] >= 0.7) {
      EXPECT_EQ(a.skeleton[j], sk.pos[j]) << j;
      EXPECT_EQ(a.skeleton_weight[j], sk.confidence[j]) << j;
    } else {
      EXPECT_EQ(a.skeleton_weight[j], 0.0) << j;
    }
  }
  EXPECT_EQ(a.skeleton_weight[static_cast<int>(SkeletonJoint::kRElbow)], 0.0);
  // without Move the confident Kinect hands are the hand targets, and they reach the IK targets
  const int lh = static_cast<int>(SkeletonJoint::kLHand);
  EXPECT_EQ(a.hand[0], sk.pos[lh]);
  EXPECT_EQ(a.hand_weight[0], sk.confidence[lh]);
  IkTargets ik;
  ik.sites[kLeftHeel] = {1, 2, 3};
  apply_arm_targets(a, &ik);
  EXPECT_EQ(ik.sites[kLeftHand], sk.pos[lh]);
  EXPECT_EQ(ik.site_weight[kRightHand], sk.confidence[static_cast<int>(SkeletonJoint::kRHand)]);
  EXPECT_EQ(ik.sites[kLeftHeel], Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(ik.site_weight[kLeftHeel], 1.0);
  // a stale skeleton: every weight 0, flagged, the hands lost
  in.t = 0.5 + 0.21;
  arms.step(in);
  for (int j = 0; j < kNumSkeletonJoints; ++j) EXPECT_EQ(a.skeleton_weight[j], 0.0);
  EXPECT_TRUE(a.flags & kArmSkeletonLost);
  EXPECT_EQ(a.hand_weight[0], 0.0);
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
  for (ArmTracker* t : {&b, &o, &n}) t->reset(pose(0, test.q[0]));
  std::size_t i = 0;
  double worst_train = 0, worst_bound = 0;
  for (std::size_t k = 0; k < test.q.size(); ++k) {
    const std::size_t begin = i;
    while (i < test.imu.size() && test.imu[i].t <= static_cast<double>(k) * kFrameDt + 1e-9) ++i;
    ArmFrameInput in;
    in.t = static_cast<double>(k) * kFrameDt;
    in.imu = test.imu.data() + begin;
    in.imu_count = static_cast<int>(i - begin);
    const ArmAngles qb = b.step(in).arm_angles[0];
    EXPECT_EQ(o.step(in).arm_angles[0], qb) << k;
    const ArmAngles qn = n.step(in).arm_angles[0];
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
// angles (deg) and mean distance of the two Move-site hands (cm).
struct RigErrors {
  double angle_deg = 0;
  double hand_cm = 0;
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
  long na = 0, nh = 0;
  std::vector<ImuSample> frame;
  const long frames = static_cast<long>(std::floor(s.truth.back().t / kFrameDt));
  for (long k = 0; k <= frames; ++k) {
    const double t = static_cast<double>(k) * kFrameDt;
    while (ti + 1 < s.truth.size() &&
           std::abs(s.truth[ti + 1].t - t) <= std::abs(s.truth[ti].t - t))
      ++ti;
    const TruthRecord& r = s.truth[ti];
    if (k == 0) arms.reset(r.qpos);
    frame.clear();
    while (ii < s.imu.size() && s.imu[ii].t <= t + 1e-9) frame.push_back(s.imu[ii++]);
    ArmFrameInput in;
    in.t = t;
    in.imu = frame.data();
    in.imu_count = static_cast<int>(frame.size());
    in.body_pose = &r.qpos;
    const ArmTargets& a = arms.step(in);
    set_state(body, data, r.qpos);
    for (int h = 0; h < 2; ++h) {
      for (int j = 0; j < kArmJoints; ++j) {
        const double e = a.arm_angles[h](j) - r.qpos(model.qpos_index(h)[j]);
        sa += e * e;
        ++na;
      }
      sh += (a.wiimote_hand[h] - site_position(body, data, model.move_site(h))).norm();
      ++nh;
    }
  }
  return {std::sqrt(sa / static_cast<double>(na)) * kDeg, 100 * sh / static_cast<double>(nh)};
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
              "%.2f cm\n",
              net.angle_deg, net.hand_cm, base.angle_deg, base.hand_cm);
  // measured: net 3.72 deg 5.00 cm, baseline 6.35 deg 4.78 cm (docs/arms.md: the correction
  // halves the arm angle error but not the hand error here); thresholds are the measured values
  // plus 25 %, and the net's angle must stay under the baseline's
  EXPECT_LT(net.angle_deg, 4.65);
  EXPECT_LT(net.hand_cm, 6.25);
  EXPECT_LT(base.angle_deg, 7.9);
  EXPECT_LT(base.hand_cm, 6.0);
  EXPECT_LT(net.angle_deg, base.angle_deg);
}

TEST_F(Arms, StepAllocatesNothing) {
  // a small net trained on a short motion: only the step's allocations matter here
  const WiimoteArmNets nets = small_nets(5, 3.0, 20);
  // IMU samples of the training motions (the same seeds)
  const std::vector<ArmSequence> train = {sequence(0, 5, 3.0), sequence(1, 6, 3.0)};
  SkeletonSample sk;
  sk.confidence.fill(0.9);
  HandSample hs;
  for (const WiimoteMethod method : {WiimoteMethod::kNet, WiimoteMethod::kGyroGravity}) {
    ArmOptions opt;
    opt.wiimote = method;
    opt.move_latency_s = 0.03;
    const ArmModel model(body, opt, &nets);
    ArmTracker arms(model);
    arms.reset(q0);
    std::vector<ImuSample> imu = {train[0].imu[10], train[1].imu[10], train[0].imu[11]};
    ArmFrameInput in;
    in.hands = &hs;
    in.skeleton = &sk;
    in.imu = imu.data();
    in.imu_count = static_cast<int>(imu.size());
    in.body_pose = &q0;
    const long before = testing::allocation_count();
    for (int k = 0; k < 50; ++k) {
      hs.t = sk.t = in.t = k * kFrameDt;
      arms.step(in);
    }
    EXPECT_EQ(testing::allocation_count() - before, 0);
  }
}

TEST_F(Arms, BadInputsAndFilesAreRejected) {
  ArmOptions opt;
  opt.wiimote = WiimoteMethod::kNet;
  EXPECT_THROW((void)ArmModel(body, opt), std::invalid_argument);
  WiimoteArmNets nets;
  nets.frame_dt = 0.02;
  EXPECT_THROW((void)ArmModel(body, opt, &nets), std::invalid_argument);
  opt.wiimote = WiimoteMethod::kNone;
  opt.stale_s = -1;
  EXPECT_THROW((void)ArmModel(body, opt), std::invalid_argument);
  const ArmModel model(body, ArmOptions{});
  ArmTracker arms(model);
  EXPECT_THROW(arms.reset(Eigen::VectorXd::Zero(3)), std::invalid_argument);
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
