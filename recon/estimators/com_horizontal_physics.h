// Physics estimator of the horizontal centre of mass: the inverted-pendulum / ZMP relation
// COP = c_xy - c_z / (g + c_z'') * c''_xy, with the total COP of both boards as the measurement,
// in a Kalman filter per horizontal axis with state [c, c', c''] driven by white jerk, plus a weak
// prior that the COM stays over the COP (which bounds the pendulum's falling mode). It stands
// beside the paper's cascade-correlation nets (section 4.2) for comparison and fusion.
//
// Limit: the map from COM to COP, 1 + (c_z / g) w^2, has a zero in the right half plane at
// s = sqrt(g / c_z) (about 0.5 Hz), so no causal filter can invert it well near and above that
// frequency: the estimate beats the raw COP for slow sway (0.1-0.2 Hz, the band of quiet
// standing) and is worse than it at 0.5 Hz (tests/recon/estimators/com_horizontal_physics_test.cc).
#pragma once

#include <array>

#include <Eigen/Core>

#include "recon/contract/samples.h"

namespace forcecap {

// ZMP filter settings.
struct ComHorizontalPhysicsParams {
  // Frame period, s.
  double dt = 0.01;
  // Gravity, m/s^2.
  double g = 9.81;
  // SD of the white jerk driving [c, c', c''], m/s^3 (tuned on the sway tests; docs/algorithms.md).
  double jerk_sd_mps3 = 10.0;
  // SD of the total COP, m: the boards' COP accuracy across boards plus the ZMP model's neglect of
  // angular momentum change.
  double cop_sd_m = 0.004;
  // SD of the initial COM position, m.
  double initial_sd_m = 0.02;
  // SD of a pseudo-measurement "the COM is above the COP", m: the ZMP relation alone cannot see
  // the falling mode c ~ exp(t sqrt(g / c_z)), whose covariance would grow without bound.
  double com_over_cop_sd_m = 0.01;
  // Below this total vertical load there is no COP to measure, N; the filter only predicts.
  double min_load_n = 20.0;
};

// One frame of input, world frame.
struct ComHorizontalPhysicsInput {
  std::array<Eigen::Vector3d, kNumBoards> cop{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  std::array<double, kNumBoards> fz{};  // N
  double com_z = 1.0;                   // COM height above the COP plane's floor, m
  double com_z_acc = 0.0;               // vertical COM acceleration, m/s^2
};

// The filter's state after a step.
struct ComHorizontalPhysicsState {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();  // c_xy, m
  Eigen::Vector2d v = Eigen::Vector2d::Zero();  // c'_xy, m/s
  Eigen::Vector2d a = Eigen::Vector2d::Zero();  // c''_xy, m/s^2
  std::array<Eigen::Matrix3d, 2> cov{Eigen::Matrix3d::Zero(), Eigen::Matrix3d::Zero()};  // per axis
  Eigen::Vector2d cop = Eigen::Vector2d::Zero();  // the total COP measured in the last frame
  bool measured = false;  // the last frame had a COP
};

// Total COP of the boards that carry at least min_load_n between them, load-weighted (x, y).
// Returns false and leaves cop untouched when the total is under min_load_n.
bool total_cop(const std::array<Eigen::Vector3d, kNumBoards>& cop,
               const std::array<double, kNumBoards>& fz, Eigen::Vector2d* out,
               double min_load_n);

// The mutable part of the ZMP filter: its state.
using ComHorizontalPhysicsData = ComHorizontalPhysicsState;

// The constant part of the per-axis ZMP Kalman filter of the horizontal COM: settings and the
// filter's matrices. Neither it nor a step allocates.
class ComHorizontalPhysicsModel {
 public:
  // Throws std::invalid_argument for a non-positive dt, g or SD.
  explicit ComHorizontalPhysicsModel(const ComHorizontalPhysicsParams& params);

  // Restarts at c0 (the calibrated COP, the subject standing still), at rest.
  void reset(ComHorizontalPhysicsData& d, const Eigen::Vector2d& c0) const;

  // One frame: predict, then update with the total COP when there is one. The COP plane is taken
  // as the boards' surface: com_z is measured from it.
  void step(ComHorizontalPhysicsData& d, const ComHorizontalPhysicsInput& in) const;

  const ComHorizontalPhysicsParams& params() const { return params_; }

 private:
  ComHorizontalPhysicsParams params_;
  Eigen::Matrix3d transition_;
  Eigen::Matrix3d process_cov_;
};

// A model with its own data, for tools and tests that run the filter alone.
class ComHorizontalPhysics {
 public:
  ComHorizontalPhysics(const ComHorizontalPhysicsParams& params, const Eigen::Vector2d& c0) : model_(params) {
    model_.reset(data_, c0);
  }
  void reset(const Eigen::Vector2d& c0) { model_.reset(data_, c0); }
  void step(const ComHorizontalPhysicsInput& in) { model_.step(data_, in); }
  const ComHorizontalPhysicsState& state() const { return data_; }
  const ComHorizontalPhysicsParams& params() const { return model_.params(); }

 private:
  ComHorizontalPhysicsModel model_;
  ComHorizontalPhysicsData data_;
};

}  // namespace forcecap
