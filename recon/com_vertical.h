// Vertical centre of mass from the total vertical board force (paper section 4.1, Eq. 2): double
// integration of c_z'' = (F_z - m g) / m in a Kalman filter with state [c_z, v_z]. The only
// measurements are the calibrated initial height and a zero-velocity pseudo-measurement applied
// while the acceleration stays near zero for longer than a hold time, which removes the drift of
// the double integral (the paper: under 0.5 % of motion keeps a constant non-zero COM velocity for
// longer than 0.05 s).
#pragma once

#include <Eigen/Core>

namespace forcecap {

// Vertical COM filter settings.
struct ComVerticalParams {
  // Gravity, m/s^2.
  double g = 9.81;
  // Frame period, s (the resampled board clock, 100 Hz).
  double dt = 0.01;
  // Process noise: SD of the acceleration error, m/s^2. The measured force noise is 0.8 N, about
  // 0.011 m/s^2 for 70 kg; the board's force accuracy (4.5 N within a board) and the resampling
  // lag make the model error larger, so 0.05 m/s^2.
  double accel_sd_mps2 = 0.05;
  // SD of the initial calibrated height, m.
  double initial_height_sd_m = 0.01;
  // |c_z''| below this counts as "near zero", m/s^2: about 4 SD of the measured force noise for a
  // 70 kg subject (0.8 N), yet small enough that a 0.5 Hz, 10 cm bounce crosses the band in
  // 32 ms, under the hold time.
  double still_accel_mps2 = 0.05;
  // The acceleration must stay near zero this long before velocity is pulled to zero, s (the
  // paper's 0.05 s).
  double still_hold_s = 0.05;
  // SD of the zero-velocity pseudo-measurement, m/s. Small against the velocity noise one frame
  // adds (accel_sd_mps2 * dt = 5e-4 m/s), so the gain is about 0.96 and the velocity is gone
  // within one or two frames; a slower decay lets a force bias under the threshold drift the
  // height linearly at bias * dt / gain.
  double zero_velocity_sd_mps = 1e-4;
  // Turns the zero-velocity decay off (for comparisons).
  bool decay = true;
};

// The filter's state, written by every step.
struct ComVerticalState {
  double c = 0;    // c_z, m
  double v = 0;    // c_z', m/s
  double a = 0;    // c_z'' used in the last step, m/s^2
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();  // covariance of [c, v]
  double still_s = 0;   // how long |a| has stayed under still_accel_mps2, s
  bool decaying = false;  // the zero-velocity pseudo-measurement was applied in the last step
};

// Kalman double integrator of the vertical COM. Allocates nothing after construction.
class ComVertical {
 public:
  // mass_kg is the calibrated mass; c0 the calibrated standing COM height. Throws
  // std::invalid_argument for a non-positive mass, dt or SD.
  ComVertical(const ComVerticalParams& params, double mass_kg, double c0);

  // Restarts at height c0 with zero velocity.
  void reset(double c0);

  // One frame: fz_total is the sum of the vertical loads of both boards, N (tare removed).
  void step(double fz_total);

  const ComVerticalState& state() const { return state_; }
  const ComVerticalParams& params() const { return params_; }

 private:
  const ComVerticalParams params_;
  const double mass_;
  Eigen::Matrix2d transition_;
  Eigen::Vector2d input_;
  Eigen::Matrix2d process_cov_;
  ComVerticalState state_;
};

}  // namespace forcecap
