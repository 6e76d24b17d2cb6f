// Vertical centre of mass from the total vertical board force (paper section 4.1, Eq. 2): double
// integration of c_z'' = (F_z - m g) / m in a Kalman filter with state [c_z, v_z]. The only
// measurements are the calibrated initial height and a zero-velocity pseudo-measurement applied
// while the acceleration stays near zero for longer than a hold time, which removes the drift of
// the double integral (the paper: under 0.5 % of motion keeps a constant non-zero COM velocity for
// longer than 0.05 s); the update moves the velocity alone. Slow leaks of the velocity to zero and
// of the height to the standing height bound what the rule misses. When part of the weight rests
// off the boards (a foot on the floor), Eq. 2
// no longer holds: the filter detects it from a total load well under the weight, rewinds to the
// frame before it began and holds the height until the load is back.
#pragma once

#include <array>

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
  // Innovation gate of the zero-velocity pseudo-measurement, in SDs (0: off): a stillness whose
  // velocity estimate lies farther than this from zero, against the filter's own velocity SD, is
  // taken for a motion's peak speed (where the acceleration crosses zero) and not applied.
  // 3: on scenarios/train (paper method with the height prior) mean vertical RMSE / MPJPE 2.53 /
  // 4.80 cm without the gate, 2.25 / 4.57 cm with it (and the leaks' shrinking of the covariance).
  double zero_velocity_gate = 3.0;
  // SD of the load a board carries during a reporting gap beyond what the held total says, N:
  // each gap frame adds to the covariance as if that force error had lasted the whole gap so far
  // (the error of a held load is correlated over the gap, not white).
  double gap_force_sd_n = 10.0;
  // Leaks, s (0: off): the velocity decays to zero with time constant velocity_leak_s and the
  // height to the standing height with height_leak_s. They bound what the zero-velocity rule
  // misses (a force bias b moves the height by at most b * velocity_leak_s * height_leak_s; a
  // false stillness at a motion's peak speed, where the acceleration crosses zero, loses that
  // speed for good without them), at the price of pulling a held squat up. Chosen on
  // scenarios/train (paper method), mean / median vertical RMSE: no leaks 18.1 / 6.0 cm (three
  // scenarios ran away to 40-80 cm), 3 s / 6 s 7.9 / 6.4, 1.5 s / 3 s 6.6 / 5.6, 1 s / 2 s
  // 6.5 / 5.0, 0.7 s / 1.5 s 6.5 / 4.8; 1 s / 2 s had the lowest MPJPE (6.4 cm). A speed gate on
  // the zero-velocity rule (0.1 m/s) measured worse with the leaks (8.1 cm) and is not used.
  double velocity_leak_s = 1.0;
  double height_leak_s = 2.0;
  // Weight partly off the boards (a foot resting on the floor beside them): the total load stays
  // under off_boards_fraction of the weight for longer than off_boards_s. Eq. 2 then no longer
  // holds, since the floor's share of the weight is unmeasured; the filter rewinds to the frame
  // the low load began, zeroes the velocity and holds the height until the total is back at or
  // above on_boards_fraction of the weight for on_boards_s. Staying 15 % under the weight for
  // 0.2 s would take a fall of 0.29 m/s; on scenarios/train the longest run under 0.85 of the
  // weight outside the step-off scenarios is 0.08 s (an arm swing's unloading), and a foot on the
  // floor keeps the total under it for 0.5-2.4 s.
  double off_boards_fraction = 0.85;
  double off_boards_s = 0.20;
  double on_boards_fraction = 0.95;
  double on_boards_s = 0.30;
  // Turns the off-board hold off (for comparisons).
  bool off_boards_hold = true;
};

// Frames of filter history kept for the off-board rewind; off_boards_s must fit in it.
inline constexpr int kComVerticalHistory = 64;

// The filter's state, written by every step.
struct ComVerticalState {
  double c = 0;    // c_z, m
  double v = 0;    // c_z', m/s
  double a = 0;    // c_z'' used in the last step, m/s^2
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();  // covariance of [c, v]
  double still_s = 0;   // how long |a| has stayed under still_accel_mps2, s
  bool decaying = false;  // the zero-velocity pseudo-measurement was applied in the last step
  bool gated = false;     // a stillness was refused by zero_velocity_gate in the last step
  bool off_boards = false;  // weight off the boards: the height is held (off_boards_fraction)
  double low_s = 0;     // how long the total has stayed under off_boards_fraction of the weight, s
  double high_s = 0;    // while off the boards: how long it has stayed above on_boards_fraction, s
};

// Kalman double integrator of the vertical COM. Allocates nothing after construction.
class ComVertical {
 public:
  // mass_kg is the calibrated mass; c0 the calibrated standing COM height. Throws
  // std::invalid_argument for a non-positive mass, dt or SD, or off_boards_s longer than the
  // history.
  ComVertical(const ComVerticalParams& params, double mass_kg, double c0);

  // Restarts at height c0 with zero velocity; c0 is also the rest height.
  void reset(double c0);

  // The height the height leak pulls toward from the next step on, m: the standing height of the
  // body in its current arm pose (the pipeline moves it with the arms; see
  // PipelineOptions::arm_rest_height).
  // height_leak_s and velocity_leak_s replace the params' leaks from then on (0: no leak); reset
  // restores the params' leaks.
  void set_rest_height(double c, double height_leak_s, double velocity_leak_s) {
    rest_ = c;
    height_leak_s_ = height_leak_s;
    velocity_leak_s_ = velocity_leak_s;
  }
  double rest_height() const { return rest_; }

  // One frame: fz_total is the sum of the vertical loads of both boards, N (tare removed);
  // gap_frames is how many frames a board has been in a reporting gap (0: none).
  void step(double fz_total, int gap_frames = 0);

  // Adds a late-known input correction: the acceleration of `frames_ago` frames back was short by
  // delta_acc (m/s^2), e.g. because a board's load was held through a reporting gap. Moves the
  // velocity by delta_acc * dt and the height by the double integral up to now. Ignored while the
  // height is held off the boards.
  void correct(double delta_acc, int frames_ago);

  const ComVerticalState& state() const { return state_; }
  const ComVerticalParams& params() const { return params_; }

 private:
  void push_history();
  // zero velocity and acceleration, stillness bookkeeping cleared (the off-board hold)
  void stop();
  void hold(double fz_total);

  const ComVerticalParams params_;
  const double mass_;
  double rest_ = 0;
  double height_leak_s_ = 0;
  double velocity_leak_s_ = 0;
  Eigen::Matrix2d transition_;
  Eigen::Vector2d input_;
  Eigen::Matrix2d process_cov_;
  ComVerticalState state_;
  // ring of the states after each of the last frames, for the off-board rewind
  std::array<ComVerticalState, kComVerticalHistory> history_{};
  int history_next_ = 0;
  int history_count_ = 0;
};

}  // namespace forcecap
