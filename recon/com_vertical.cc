#include "recon/com_vertical.h"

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
  state_.cov(0, 0) = params_.initial_height_sd_m * params_.initial_height_sd_m;
  // the subject starts at rest on the boards
  state_.cov(1, 1) = params_.zero_velocity_sd_mps * params_.zero_velocity_sd_mps;
}

void ComVertical::step(double fz_total) {
  // predict with Eq. 2's acceleration
  const double a = (fz_total - mass_ * params_.g) / mass_;
  Eigen::Vector2d x(state_.c, state_.v);
  x = transition_ * x + input_ * a;
  Eigen::Matrix2d p = transition_ * state_.cov * transition_.transpose() + process_cov_;

  // how long the acceleration has stayed near zero
  if (std::abs(a) < params_.still_accel_mps2) {
    state_.still_s += params_.dt;
  } else {
    state_.still_s = 0;
  }

  // zero-velocity pseudo-measurement once the hold time has passed
  state_.decaying = params_.decay && state_.still_s > params_.still_hold_s;
  if (state_.decaying) {
    const double r = params_.zero_velocity_sd_mps * params_.zero_velocity_sd_mps;
    const double s = p(1, 1) + r;
    const Eigen::Vector2d k = p.col(1) / s;
    x -= k * x(1);
    p -= k * p.row(1);
    p = 0.5 * (p + p.transpose());
  }

  state_.c = x(0);
  state_.v = x(1);
  state_.a = a;
  state_.cov = p;
}

}  // namespace forcecap
