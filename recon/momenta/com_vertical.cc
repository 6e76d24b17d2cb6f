#include "recon/momenta/com_vertical.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace forcecap {

ComVerticalModel::ComVerticalModel(const ComVerticalParams& params, double mass_kg)
    : params_(params), mass_(mass_kg) {
  if (!(mass_kg > 0)) {
    throw std::invalid_argument("ComVertical: mass must be positive, got " +
                                std::to_string(mass_kg));
  }
  if (!(params_.dt > 0) || !(params_.accel_sd_mps2 > 0) || !(params_.initial_height_sd_m > 0) ||
      !(params_.zero_velocity_sd_mps > 0) || !(params_.board_gap_s > 0) ||
      !(params_.long_gap_s > 0)) {
    throw std::invalid_argument("ComVertical: dt, board_gap_s, long_gap_s and every SD must be positive");
  }
  if (!(params_.off_boards_s >= 0) || params_.off_boards_s / params_.dt > kComVerticalHistory - 2 ||
      !(params_.on_boards_s >= 0) || !(params_.steady_s > 0) ||
      params_.steady_s / params_.dt > kComVerticalHistory - 1) {
    throw std::invalid_argument("ComVertical: off_boards_s must be in [0, " +
                                std::to_string((kComVerticalHistory - 2) * params_.dt) +
                                "] s, on_boards_s non-negative, steady_s positive and no longer");
  }
  if (params_.weight_bias &&
      (!(params_.weight_bias_prior_fraction > 0) || !(params_.weight_bias_meas_sd_mps2 > 0) ||
       !(params_.weight_bias_walk_sd_mps2 >= 0) || !(params_.steady_range_fraction > 0))) {
    throw std::invalid_argument(
        "ComVertical: the weight bias's prior, measurement SD and steady range must be positive, "
        "its walk non-negative");
  }
  // constant acceleration over one frame, acceleration noise entering through [h^2/2, h]
  const double h = params_.dt;
  transition_ << 1, h, 0, 1;
  input_ << h * h / 2, h;
  process_cov_ = input_ * input_.transpose() * (params_.accel_sd_mps2 * params_.accel_sd_mps2);
}

void ComVerticalModel::reset(ComVerticalData& d, double c0) const {
  d.state = ComVerticalState{};
  d.state.c = c0;
  d.rest = c0;
  d.height_leak_s = params_.height_leak_s;
  d.velocity_leak_s = params_.velocity_leak_s;
  d.state.cov(0, 0) = params_.initial_height_sd_m * params_.initial_height_sd_m;
  // the subject starts at rest on the boards
  d.state.cov(1, 1) = params_.zero_velocity_sd_mps * params_.zero_velocity_sd_mps;
  const double bias_sd = params_.weight_bias_prior_fraction * params_.g;
  d.state.bias_var = bias_sd * bias_sd;
  d.totals_next = 0;
  d.totals_count = 0;
  d.history_next = 0;
  d.history_count = 0;
  d.lower = -std::numeric_limits<double>::infinity();
  d.upper = std::numeric_limits<double>::infinity();
  d.fz_before_gap = 0;
  d.gap_frames = 0;
  d.was_silent = false;
  d.gap_held = false;
}

void ComVerticalModel::push_history(ComVerticalData& d) const {
  d.history[d.history_next] = d.state;
  d.history_next = (d.history_next + 1) % kComVerticalHistory;
  if (d.history_count < kComVerticalHistory) ++d.history_count;
}

namespace {

// zero velocity and acceleration, stillness bookkeeping cleared (the off-board hold)
void stop(ComVerticalState& s) {
  s.v = 0;
  s.a = 0;
  s.decaying = false;
  s.still_s = 0;
}

}  // namespace

void ComVerticalModel::hold(ComVerticalData& d, double fz_total) const {
  // off the boards: the height stays, the velocity is zero, until the load is back
  ComVerticalState& st = d.state;
  const double weight = mass_ * params_.g;
  if (fz_total >= params_.on_boards_fraction * weight) {
    st.high_s += params_.dt;
  } else {
    st.high_s = 0;
  }
  stop(st);
  if (st.high_s > params_.on_boards_s) {
    st.off_boards = false;
    st.high_s = 0;
    st.low_s = 0;
  }
}

void ComVerticalModel::correct(ComVerticalData& d, double delta_acc, int frames_ago) const {
  ComVerticalState& st = d.state;
  if (st.off_boards || !std::isfinite(delta_acc) || frames_ago < 0) return;
  const double h = params_.dt;
  st.v += delta_acc * h;
  st.c += delta_acc * h * h * (0.5 + frames_ago);
}

void ComVerticalModel::detect_off_boards(ComVerticalData& d, double fz_total) const {
  ComVerticalState& st = d.state;
  // a total load that stays well under the weight: part of it rests off the boards
  if (fz_total < params_.off_boards_fraction * mass_ * params_.g) {
    st.low_s += params_.dt;
  } else {
    st.low_s = 0;
  }
  if (params_.off_boards_hold && st.low_s > params_.off_boards_s) {
    // rewind to the last frame before the low load began
    const int back = static_cast<int>(std::lround(st.low_s / params_.dt));
    if (back <= d.history_count) {
      const int i = ((d.history_next - back) % kComVerticalHistory + kComVerticalHistory) %
                    kComVerticalHistory;
      const ComVerticalState before = d.history[i];
      st.c = before.c;
      st.cov = before.cov;
    }
    st.off_boards = true;
    st.high_s = 0;
    stop(st);
  }
}

void ComVerticalModel::update_bias(ComVerticalData& d, double fz_total, double a_raw,
                                   bool measure) const {
  ComVerticalState& st = d.state;
  st.steady = false;
  if (!params_.weight_bias) return;
  const double walk = params_.weight_bias_walk_sd_mps2;
  st.bias_var += walk * walk * params_.dt;
  // a reporting gap's held total is constant and says nothing: neither tested nor measured (the
  // board reports on change, so short gaps are common while standing still; the window spans them)
  if (!measure) return;
  d.totals[d.totals_next] = fz_total;
  d.totals_next = (d.totals_next + 1) % kComVerticalHistory;
  if (d.totals_count < kComVerticalHistory) ++d.totals_count;
  const int n = static_cast<int>(std::lround(params_.steady_s / params_.dt)) + 1;
  if (d.totals_count < n) return;
  double lo = fz_total, hi = fz_total;
  for (int i = 1; i <= n; ++i) {
    const double f = d.totals[((d.totals_next - i) % kComVerticalHistory + kComVerticalHistory) %
                              kComVerticalHistory];
    lo = std::min(lo, f);
    hi = std::max(hi, f);
  }
  if (hi - lo > params_.steady_range_fraction * mass_ * params_.g) return;
  // standing still: no lasting vertical acceleration, so the raw one is the bias plus noise
  st.steady = true;
  const double r = params_.weight_bias_meas_sd_mps2 * params_.weight_bias_meas_sd_mps2;
  const double k = st.bias_var / (st.bias_var + r);
  st.bias += k * (a_raw - st.bias);
  st.bias_var *= 1 - k;
}

void ComVerticalModel::step(ComVerticalData& d, double fz_total, int gap_frames) const {
  ComVerticalState& st = d.state;
  if (st.off_boards) {
    hold(d, fz_total);
    st.steady = false;
    d.totals_count = 0;
    push_history(d);
    return;
  }
  // predict with Eq. 2's acceleration, less the weight bias
  const double a_raw = (fz_total - mass_ * params_.g) / mass_;
  update_bias(d, fz_total, a_raw, gap_frames == 0);
  const double a = a_raw - st.bias;
  Eigen::Vector2d x(st.c, st.v);
  x = transition_ * x + input_ * a;
  if (d.velocity_leak_s > 0) x(1) -= x(1) * params_.dt / d.velocity_leak_s;
  if (d.height_leak_s > 0) x(0) -= (x(0) - d.rest) * params_.dt / d.height_leak_s;
  Eigen::Matrix2d p = transition_ * st.cov * transition_.transpose() + process_cov_;
  if (gap_frames > 0) {
    // a force error constant over the gap: its integral's variance grows with the gap squared
    const double s = params_.gap_force_sd_n / mass_;
    p += input_ * input_.transpose() * (s * s * (2.0 * gap_frames - 1.0));
  }
  // the leaks shrink the spread they pull in
  const double lv = d.velocity_leak_s > 0 ? 1 - params_.dt / d.velocity_leak_s : 1;
  const double lh = d.height_leak_s > 0 ? 1 - params_.dt / d.height_leak_s : 1;
  p(0, 0) *= lh * lh;
  p(1, 1) *= lv * lv;
  p(0, 1) *= lh * lv;
  p(1, 0) = p(0, 1);

  // how long the acceleration has stayed near zero; a reporting gap measures nothing (the held
  // total is constant, so it would look still), so it neither counts nor ends a stillness
  const bool gap_blind = gap_frames > 0;
  if (!gap_blind) st.still_s = std::abs(a) < params_.still_accel_mps2 ? st.still_s + params_.dt : 0;
  st.decaying = params_.decay && !gap_blind && st.still_s > params_.still_hold_s;
  const double gate = params_.zero_velocity_gate;
  st.gated = st.decaying && gate > 0 &&
             x(1) * x(1) > gate * gate * (p(1, 1) + params_.zero_velocity_sd_mps * params_.zero_velocity_sd_mps);
  if (st.gated) st.decaying = false;
  if (st.decaying) {
    // the update touches the velocity alone: a Kalman update would also move the height by
    // cov(c, v) / var(v) times the velocity, which after a few seconds without stillness is
    // several decimetres, and the detector fires falsely at a motion's peak speed, where the
    // acceleration crosses zero (measured on scenarios/train: 65 cm jumps in fast squats)
    const double r = params_.zero_velocity_sd_mps * params_.zero_velocity_sd_mps;
    const double k = p(1, 1) / (p(1, 1) + r);
    x(1) -= k * x(1);
    p(1, 1) *= 1 - k;
    p(0, 1) *= 1 - k;
    p(1, 0) = p(0, 1);
  }

  // the body's kinematic bounds: the height stops at a bound, with no speed beyond it
  if (x(0) > d.upper) {
    x(0) = d.upper;
    x(1) = std::min(x(1), 0.0);
  } else if (x(0) < d.lower) {
    x(0) = d.lower;
    x(1) = std::max(x(1), 0.0);
  }

  st.c = x(0);
  st.v = x(1);
  st.a = a;
  st.cov = p;

  detect_off_boards(d, fz_total);
  push_history(d);
}

void ComVerticalModel::step_boards(ComVerticalData& d, const std::array<double, kNumBoards>& fz,
                                   const std::array<double, kNumBoards>& age, bool first_frame) const {
  bool silent = false;
  for (int b = 0; b < kNumBoards; ++b) silent = silent || age[b] > params_.board_gap_s;
  // the frame in which the board reports again still holds its stale load until the report
  const bool in_gap = silent || d.was_silent;
  d.was_silent = silent;
  double longest = 0;
  for (int b = 0; b < kNumBoards; ++b) longest = std::max(longest, age[b]);
  if (first_frame || !in_gap) {
    const double fz_after = fz[0] + fz[1];
    // a gap just ended: its frames took the total before it; blend them to the total after it,
    // unless the gap was long and the height held
    const int blended = d.gap_held ? 0 : d.gap_frames;
    for (int j = 1; j <= blended; ++j) {
      const double delta = (fz_after - d.fz_before_gap) * j / (d.gap_frames + 1) / mass_;
      correct(d, delta, d.gap_frames - j);
    }
    d.gap_frames = 0;
    d.gap_held = false;
    d.fz_before_gap = fz_after;
  } else {
    ++d.gap_frames;
    if (silent && longest > params_.long_gap_s) d.gap_held = true;
  }
  if (d.gap_held) {
    // a lost link: the height stays where it was, nothing integrates the stale total
    ComVerticalState& st = d.state;
    stop(st);
    st.low_s = 0;
    st.steady = false;
    d.totals_count = 0;
    push_history(d);
    return;
  }
  step(d, d.fz_before_gap, d.gap_frames);
}

}  // namespace forcecap
