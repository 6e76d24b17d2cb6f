#include "recon/momenta/com_vertical.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace forcecap {

ComVertical::ComVertical(const ComVerticalParams& params, double mass_kg, double c0)
    : params_(params), mass_(mass_kg) {
  if (!(mass_kg > 0)) {
    throw std::invalid_argument("ComVertical: mass must be positive, got " +
                                std::to_string(mass_kg));
  }
  if (!(params_.dt > 0) || !(params_.accel_sd_mps2 > 0) || !(params_.initial_height_sd_m > 0) ||
      !(params_.zero_velocity_sd_mps > 0)) {
    throw std::invalid_argument("ComVertical: dt and every SD must be positive");
  }
  if (!(params_.off_boards_s >= 0) || params_.off_boards_s / params_.dt > kComVerticalHistory - 2 ||
      !(params_.on_boards_s >= 0)) {
    throw std::invalid_argument("ComVertical: off_boards_s must be in [0, " +
                                std::to_string((kComVerticalHistory - 2) * params_.dt) +
                                "] s and on_boards_s non-negative");
  }
  // constant acceleration over one frame, acceleration noise entering through [h^2/2, h]
  const double h = params_.dt;
  transition_ << 1, h, 0, 1;
  input_ << h * h / 2, h;
  process_cov_ = input_ * input_.transpose() * (params_.accel_sd_mps2 * params_.accel_sd_mps2);
  reset(c0);
}

void ComVertical::reset(double c0) {
  state_ = ComVerticalState{};
  state_.c = c0;
  rest_ = c0;
  height_leak_s_ = params_.height_leak_s;
  velocity_leak_s_ = params_.velocity_leak_s;
  state_.cov(0, 0) = params_.initial_height_sd_m * params_.initial_height_sd_m;
  // the subject starts at rest on the boards
  state_.cov(1, 1) = params_.zero_velocity_sd_mps * params_.zero_velocity_sd_mps;
  history_next_ = 0;
  history_count_ = 0;
}

void ComVertical::push_history() {
  history_[history_next_] = state_;
  history_next_ = (history_next_ + 1) % kComVerticalHistory;
  if (history_count_ < kComVerticalHistory) ++history_count_;
}

void ComVertical::stop() {
  state_.v = 0;
  state_.a = 0;
  state_.decaying = false;
  state_.still_s = 0;
}

void ComVertical::hold(double fz_total) {
  // off the boards: the height stays, the velocity is zero, until the load is back
  const double weight = mass_ * params_.g;
  if (fz_total >= params_.on_boards_fraction * weight) {
    state_.high_s += params_.dt;
  } else {
    state_.high_s = 0;
  }
  stop();
  if (state_.high_s > params_.on_boards_s) {
    state_.off_boards = false;
    state_.high_s = 0;
    state_.low_s = 0;
  }
}

void ComVertical::correct(double delta_acc, int frames_ago) {
  if (state_.off_boards || !std::isfinite(delta_acc) || frames_ago < 0) return;
  const double h = params_.dt;
  state_.v += delta_acc * h;
  state_.c += delta_acc * h * h * (0.5 + frames_ago);
}

void ComVertical::step(double fz_total, int gap_frames) {
  if (state_.off_boards) {
    hold(fz_total);
    push_history();
    return;
  }
  // predict with Eq. 2's acceleration
  const double a = (fz_total - mass_ * params_.g) / mass_;
  Eigen::Vector2d x(state_.c, state_.v);
  x = transition_ * x + input_ * a;
  if (velocity_leak_s_ > 0) x(1) -= x(1) * params_.dt / velocity_leak_s_;
  if (height_leak_s_ > 0) x(0) -= (x(0) - rest_) * params_.dt / height_leak_s_;
  Eigen::Matrix2d p = transition_ * state_.cov * transition_.transpose() + process_cov_;
  if (gap_frames > 0) {
    // a force error constant over the gap: its integral's variance grows with the gap squared
    const double s = params_.gap_force_sd_n / mass_;
    p += input_ * input_.transpose() * (s * s * (2.0 * gap_frames - 1.0));
  }
  // the leaks shrink the spread they pull in
  const double lv = velocity_leak_s_ > 0 ? 1 - params_.dt / velocity_leak_s_ : 1;
  const double lh = height_leak_s_ > 0 ? 1 - params_.dt / height_leak_s_ : 1;
  p(0, 0) *= lh * lh;
  p(1, 1) *= lv * lv;
  p(0, 1) *= lh * lv;
  p(1, 0) = p(0, 1);

  // how long the acceleration has stayed near zero; a reporting gap measures nothing (the held
  // total is constant, so it would look still), so it neither counts nor ends a stillness
  const bool gap_blind = gap_frames > 0;
  if (!gap_blind) state_.still_s = std::abs(a) < params_.still_accel_mps2 ? state_.still_s + params_.dt : 0;
  state_.decaying = params_.decay && !gap_blind && state_.still_s > params_.still_hold_s;
  const double gate = params_.zero_velocity_gate;
  state_.gated = state_.decaying && gate > 0 &&
                 x(1) * x(1) > gate * gate * (p(1, 1) + params_.zero_velocity_sd_mps * params_.zero_velocity_sd_mps);
  if (state_.gated) state_.decaying = false;
  if (state_.decaying) {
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

  state_.c = x(0);
  state_.v = x(1);
  state_.a = a;
  state_.cov = p;

  // a total load that stays well under the weight: part of it rests off the boards
  if (fz_total < params_.off_boards_fraction * mass_ * params_.g) {
    state_.low_s += params_.dt;
  } else {
    state_.low_s = 0;
  }
  if (params_.off_boards_hold && state_.low_s > params_.off_boards_s) {
    // rewind to the last frame before the low load began
    const int back = static_cast<int>(std::lround(state_.low_s / params_.dt));
    if (back <= history_count_) {
      const int i = ((history_next_ - back) % kComVerticalHistory + kComVerticalHistory) %
                    kComVerticalHistory;
      const ComVerticalState before = history_[i];
      state_.c = before.c;
      state_.cov = before.cov;
    }
    state_.off_boards = true;
    state_.high_s = 0;
    stop();
  }
  push_history();
}

}  // namespace forcecap
