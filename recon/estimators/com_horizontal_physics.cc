#include "recon/estimators/com_horizontal_physics.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace forcecap {

bool total_cop(const std::array<Eigen::Vector3d, kNumBoards>& cop,
               const std::array<double, kNumBoards>& fz, Eigen::Vector2d* out,
               double min_load_n) {
  double total = 0;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (int b = 0; b < kNumBoards; ++b) {
    // an unloaded board's COP is undefined; its load is (near) zero anyway
    if (!(fz[b] > 0)) continue;
    total += fz[b];
    sum += fz[b] * cop[b].head<2>();
  }
  if (!(total >= min_load_n)) return false;
  *out = sum / total;
  return true;
}

ComHorizontalPhysicsModel::ComHorizontalPhysicsModel(const ComHorizontalPhysicsParams& params)
    : params_(params) {
  if (!(params_.dt > 0) || !(params_.g > 0) || !(params_.jerk_sd_mps3 > 0) ||
      !(params_.cop_sd_m > 0) || !(params_.initial_sd_m > 0) ||
      !(params_.com_over_cop_sd_m > 0)) {
    throw std::invalid_argument("ComHorizontalPhysics: dt, g and every SD must be positive");
  }
  // constant acceleration over a frame, white jerk
  const double h = params_.dt, h2 = h * h, h3 = h2 * h;
  transition_ << 1, h, h2 / 2, 0, 1, h, 0, 0, 1;
  process_cov_ << h3 * h2 / 20, h2 * h2 / 8, h3 / 6,
                  h2 * h2 / 8, h3 / 3, h2 / 2,
                  h3 / 6, h2 / 2, h;
  process_cov_ *= params_.jerk_sd_mps3 * params_.jerk_sd_mps3;
}

void ComHorizontalPhysicsModel::reset(ComHorizontalPhysicsData& d, const Eigen::Vector2d& c0) const {
  d = ComHorizontalPhysicsData{};
  d.c = c0;
  d.cop = c0;
  for (auto& p : d.cov) {
    p.setZero();
    p(0, 0) = params_.initial_sd_m * params_.initial_sd_m;
    // at rest: small velocity and acceleration uncertainty
    p(1, 1) = 0.01 * 0.01;
    p(2, 2) = 0.1 * 0.1;
  }
}

void ComHorizontalPhysicsModel::step(ComHorizontalPhysicsData& d, const ComHorizontalPhysicsInput& in) const {
  Eigen::Vector2d cop;
  d.measured = total_cop(in.cop, in.fz, &cop, params_.min_load_n);
  if (d.measured) d.cop = cop;
  // ZMP lever: c_z / (g + c_z''), the vertical acceleration kept above -0.9 g
  const double lever =
      std::max(in.com_z, 0.0) / std::max(params_.g + in.com_z_acc, 0.1 * params_.g);
  const Eigen::RowVector3d h_row(1.0, 0.0, -lever);
  const double r = params_.cop_sd_m * params_.cop_sd_m;

  for (int axis = 0; axis < 2; ++axis) {
    // predict
    Eigen::Vector3d x(d.c(axis), d.v(axis), d.a(axis));
    Eigen::Matrix3d& p = d.cov[axis];
    x = transition_ * x;
    p = transition_ * p * transition_.transpose() + process_cov_;

    // update with the COP through the ZMP relation
    if (d.measured) {
      const double innovation = cop(axis) - h_row * x;
      const Eigen::Vector3d ph = p * h_row.transpose();
      const double s = h_row * ph + r;
      const Eigen::Vector3d k = ph / s;
      x += k * innovation;
      p -= k * ph.transpose();
      p = 0.5 * (p + p.transpose());
      // the weak prior: the COM is over the COP (H = [1 0 0])
      const double s0 = p(0, 0) + params_.com_over_cop_sd_m * params_.com_over_cop_sd_m;
      const Eigen::Vector3d k0 = p.col(0) / s0;
      x += k0 * (cop(axis) - x(0));
      p -= k0 * p.row(0);
      p = 0.5 * (p + p.transpose());
    }
    d.c(axis) = x(0);
    d.v(axis) = x(1);
    d.a(axis) = x(2);
  }
}

}  // namespace forcecap
