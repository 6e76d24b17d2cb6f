// Shared by the arm stage's tests (tests/recon/arms/{arms,move,wiimote,kinect}_test.cc): smooth
// random arm motion, the ideal IMU of the humanoid's hand sites, training sequences and small
// nets, and a closed-loop run of the tracker. Its definitions are inline: several files of one
// test program include it.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "recon/arms/arms.h"
#include "recon/body/humanoid.h"
#include "recon/body/kinematics.h"

namespace forcecap {

inline constexpr double kFrameDt = 0.01;   // pipeline rate 100 Hz
inline constexpr int kImuPerFrame = 2;     // IMU at 200 Hz
inline constexpr double kG = 9.81;
inline constexpr double kDeg = 180.0 / std::numbers::pi;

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
    arms.reset(model, pose(seq.hand, seq.q[0]));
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
      const ArmTargets& out = arms.step(model, in);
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

}  // namespace forcecap
