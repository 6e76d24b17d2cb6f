// Vertical centre of mass from the total vertical board force (paper section 4.1, Eq. 2): double
// integration of c_z'' = (F_z - m g) / m in a Kalman filter with state [c_z, v_z]. The only
// measurements are the calibrated initial height and a zero-velocity pseudo-measurement applied
// while the acceleration stays near zero for longer than a hold time, which removes the drift of
// the double integral; the update moves the velocity alone. Slow leaks of the velocity to zero and
// of the height to a rest height bound what the rule misses; optional hard bounds on the height
// (set_height_bounds) come from the body's kinematics. When part of the weight rests off
// the boards (a foot on the floor), Eq. 2 no longer holds: the filter rewinds to the frame before
// the low load began and holds the height until the load is back. Through a board's reporting gap
// the pipeline's step (step_boards) takes the total before the gap and corrects the gap's frames
// when it ends. Why each rule and how its default was measured: docs/algorithms.md, "Vertical COM".
//
//   const ComVerticalModel model(params, mass_kg);   // constants
//   ComVerticalData data;                            // state
//   model.reset(data, c0);
//   for each frame: model.step(data, fz_total);      // or step_boards(data, fz, age, first)
#pragma once

#include <array>
#include <limits>

#include <Eigen/Core>

#include "recon/contract/samples.h"

namespace forcecap {

// Vertical COM filter settings.
struct ComVerticalParams {
  // Gravity, m/s^2.
  double g = 9.81;
  // Frame period, s (the resampled board clock).
  double dt = 0.01;
  // Process noise: SD of the acceleration error, m/s^2 (force noise plus model error).
  double accel_sd_mps2 = 0.05;
  // SD of the initial calibrated height, m.
  double initial_height_sd_m = 0.01;
  // |c_z''| below this counts as "near zero", m/s^2 (about 4 SD of the force noise).
  double still_accel_mps2 = 0.05;
  // The acceleration must stay near zero this long before velocity is pulled to zero, s (the
  // paper's 0.05 s).
  double still_hold_s = 0.05;
  // SD of the zero-velocity pseudo-measurement, m/s: small, so the velocity is gone within a frame
  // or two.
  double zero_velocity_sd_mps = 1e-4;
  // Turns the zero-velocity decay off (for comparisons).
  bool decay = true;
  // Innovation gate of the zero-velocity pseudo-measurement, in SDs of the filter's own velocity
  // (0: off): a "stillness" at a motion's peak speed is refused.
  double zero_velocity_gate = 3.0;
  // SD of a board's load error held through a reporting gap, N (correlated over the gap).
  double gap_force_sd_n = 10.0;
  // Leaks, s (0: off): the velocity decays to zero with velocity_leak_s and the height to the rest
  // height with height_leak_s, bounding what the zero-velocity rule misses.
  double velocity_leak_s = 1.0;
  double height_leak_s = 2.0;
  // Weight partly off the boards: the total stays under off_boards_fraction of the weight for
  // longer than off_boards_s; the height is held until it is back at on_boards_fraction for
  // on_boards_s.
  double off_boards_fraction = 0.85;
  double off_boards_s = 0.20;
  double on_boards_fraction = 0.95;
  double on_boards_s = 0.30;
  // Turns the off-board hold off (for comparisons).
  bool off_boards_hold = true;
  // A board silent for longer than this, s, is in a reporting gap (step_boards): the filter takes
  // the total of the last frame before the gap, since a held board load is stale while the load
  // moves between the boards. 2.5 times the median report interval.
  double board_gap_s = 0.025;
  // A reporting gap longer than this, s, is a lost link, not a board that reports on change: the
  // total before the gap says nothing about the load seconds later (the real board's gaps of 2.5
  // and 8.7 s moved the COM 14 and 34 cm in one frame when they ended). From then on the height is
  // held with zero velocity until every board reports again, and the gap's end brings no
  // correction (step_boards; the frames are flagged kPoseBoardGap by the pipeline). 0.5 s: twice
  // the resampler's stale_s and under the 0.73 s longest gap measured in quiet standing on the rig
  // (docs/sensors.md) only where nothing moves.
  double long_gap_s = 0.5;
  // forcecap's weight bias state (not the paper's): a calibrated weight that is off by a fraction
  // e puts a constant e g into Eq. 2's acceleration, above the stillness band from e = 0.5 %
  // on, so the zero-velocity rule never fires and the leaks hold the height b tau_v tau_h low
  // (20 cm for 1 % with the default leaks). The filter estimates the bias b, m/s^2, subtracted from
  // every acceleration: while the total load has stayed within steady_range_fraction of the
  // weight for steady_s (the subject standing still; a steady total means no lasting vertical
  // acceleration, whatever its mean), the frame's raw acceleration is a measurement of b with SD
  // weight_bias_meas_sd_mps2. b is a random walk of weight_bias_walk_sd_mps2 per sqrt(s), starting
  // at 0 with SD weight_bias_prior_fraction g. Off for paper_published.
  bool weight_bias = true;
  double weight_bias_prior_fraction = 0.03;
  double weight_bias_meas_sd_mps2 = 0.2;
  double weight_bias_walk_sd_mps2 = 0.002;
  double steady_s = 0.5;
  double steady_range_fraction = 0.015;
};

// Frames of filter history kept for the off-board rewind and the steadiness test; off_boards_s
// and steady_s must fit in it.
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
  double bias = 0;      // the weight bias b (weight_bias), m/s^2: subtracted from Eq. 2's acceleration
  double bias_var = 0;  // its variance, (m/s^2)^2
  bool steady = false;  // the total load was steady over steady_s in the last step (b measured)
};

// The mutable part of the stage: the filter's state, its leak target and history, and the
// reporting-gap bookkeeping of step_boards.
struct ComVerticalData {
  ComVerticalState state;
  double rest = 0;             // the height the height leak pulls toward, m
  double height_leak_s = 0;    // the leaks in force (set_rest_height)
  double velocity_leak_s = 0;
  // ring of the states after each of the last frames, for the off-board rewind
  std::array<ComVerticalState, kComVerticalHistory> history{};
  int history_next = 0;
  int history_count = 0;
  // bounds on the height, m (set_height_bounds; infinite: none)
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  double fz_before_gap = 0;  // total load of the last frame with no board in a reporting gap, N
  int gap_frames = 0;        // frames of the current reporting gap
  bool was_silent = false;   // a board was in a reporting gap at the previous frame
  bool gap_held = false;     // the current gap outlasted long_gap_s: the height is held
  // ring of the last frames' total loads, N, for the steadiness test of the weight bias
  std::array<double, kComVerticalHistory> totals{};
  int totals_next = 0;
  int totals_count = 0;
};

// The constant part: settings, mass and the filter's matrices. Allocates nothing after
// construction; neither does any step.
class ComVerticalModel {
 public:
  // mass_kg is the calibrated mass. Throws std::invalid_argument for a non-positive mass, dt or
  // SD, or off_boards_s longer than the history.
  ComVerticalModel(const ComVerticalParams& params, double mass_kg);

  // Restarts at height c0 with zero velocity and no gap; c0 is also the rest height, and the
  // params' leaks are in force.
  void reset(ComVerticalData& d, double c0) const;

  // The height the height leak pulls toward from the next step on, m, and the leaks (0: none)
  // that replace those in force.
  static void set_rest_height(ComVerticalData& d, double c, double height_leak_s, double velocity_leak_s) {
    d.rest = c;
    d.height_leak_s = height_leak_s;
    d.velocity_leak_s = velocity_leak_s;
  }

  // Bounds on the height from the next step on, m (forcecap's addition: the body's kinematics,
  // recon/estimators/com_height_prior.h): a step that ends outside them stops there, and the
  // velocity that pushed it out is zeroed. Infinite: no bound (reset sets both so).
  static void set_height_bounds(ComVerticalData& d, double lower_m, double upper_m) {
    d.lower = lower_m;
    d.upper = upper_m;
  }

  // One frame: fz_total is the sum of the vertical loads of both boards, N (tare removed);
  // gap_frames is how many frames a board has been in a reporting gap (0: none).
  void step(ComVerticalData& d, double fz_total, int gap_frames = 0) const;

  // The pipeline's frame: each board's tared load and the time since its last report, s. While a
  // board is silent for longer than board_gap_s (and in the frame it reports again, which still
  // holds the stale load) the filter takes the total before the gap; when the gap ends its frames
  // are corrected to the linear blend between the totals before and after it. The first frame of
  // a sequence is never a gap frame. A gap longer than long_gap_s holds the height from then on
  // (zero velocity) and its end is not blended: the filter resumes from the held height.
  void step_boards(ComVerticalData& d, const std::array<double, kNumBoards>& fz,
                   const std::array<double, kNumBoards>& age, bool first_frame) const;

  // Adds a late-known input correction: the acceleration of `frames_ago` frames back was short by
  // delta_acc (m/s^2). Moves the velocity by delta_acc * dt and the height by the double integral
  // up to now. Ignored while the height is held off the boards.
  void correct(ComVerticalData& d, double delta_acc, int frames_ago) const;

  const ComVerticalParams& params() const { return params_; }
  double mass() const { return mass_; }

 private:
  void push_history(ComVerticalData& d) const;
  void hold(ComVerticalData& d, double fz_total) const;
  // a total load that stays well under the weight: part of it rests off the boards (rewind, hold)
  void detect_off_boards(ComVerticalData& d, double fz_total) const;
  // the weight bias's random walk and, while the total is steady, its measurement a_raw
  void update_bias(ComVerticalData& d, double fz_total, double a_raw, bool measure) const;

  ComVerticalParams params_;
  double mass_;
  Eigen::Matrix2d transition_;
  Eigen::Vector2d input_;
  Eigen::Matrix2d process_cov_;
};

// A model with its own data, for tools and tests that run the filter alone.
class ComVertical {
 public:
  ComVertical(const ComVerticalParams& params, double mass_kg, double c0) : model_(params, mass_kg) {
    model_.reset(data_, c0);
  }
  void reset(double c0) { model_.reset(data_, c0); }
  void set_rest_height(double c, double height_leak_s, double velocity_leak_s) {
    ComVerticalModel::set_rest_height(data_, c, height_leak_s, velocity_leak_s);
  }
  void set_height_bounds(double lower_m, double upper_m) {
    ComVerticalModel::set_height_bounds(data_, lower_m, upper_m);
  }
  double rest_height() const { return data_.rest; }
  void step(double fz_total, int gap_frames = 0) { model_.step(data_, fz_total, gap_frames); }
  void correct(double delta_acc, int frames_ago) { model_.correct(data_, delta_acc, frames_ago); }
  const ComVerticalState& state() const { return data_.state; }
  const ComVerticalParams& params() const { return model_.params(); }
  const ComVerticalModel& model() const { return model_; }
  const ComVerticalData& data() const { return data_; }

 private:
  ComVerticalModel model_;
  ComVerticalData data_;
};

}  // namespace forcecap
