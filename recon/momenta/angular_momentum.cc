#include "recon/momenta/angular_momentum.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

namespace forcecap {

AngularMomentumModel::AngularMomentumModel(const AngularMomentumParams& params, double mass_kg)
    : params_(params), mass_(mass_kg), decay_factor_(std::exp(-params.dt / params.decay_tau_s)) {
  if (!(mass_kg > 0)) {
    throw std::invalid_argument("AngularMomentum: mass must be positive, got " +
                                std::to_string(mass_kg));
  }
  if (!(params_.dt > 0) || !(params_.decay_tau_s > 0) || !(params_.highpass_s >= 0)) {
    throw std::invalid_argument("AngularMomentum: dt and decay_tau_s must be positive, highpass_s >= 0");
  }
}

void AngularMomentumModel::step(AngularMomentumData& d, const AngularMomentumInput& in) const {
  // vertical load of the boards that carry any
  double total = 0;
  for (int b = 0; b < kNumBoards; ++b) {
    if (in.fz[b] >= params_.min_board_load_n) total += in.fz[b];
  }

  // the horizontal COM acceleration: given, or the second difference of the COM
  if (params_.acc_from_com) {
    const Eigen::Vector2d c = in.com.head<2>();
    d.com_acc = d.com_frames >= 2
                    ? Eigen::Vector2d((c - 2 * d.com_prev[0] + d.com_prev[1]) / (params_.dt * params_.dt))
                    : Eigen::Vector2d::Zero();
    d.com_prev[1] = d.com_prev[0];
    d.com_prev[0] = c;
    if (d.com_frames < 2) ++d.com_frames;
  } else {
    d.com_acc = in.com_acc.head<2>();
  }

  // horizontal force m c''_xy shared by load; torque of each board's force about the COM
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();
  for (int b = 0; b < kNumBoards; ++b) {
    Eigen::Vector3d& f = d.force[b];
    if (in.fz[b] < params_.min_board_load_n || total <= 0) {
      f.setZero();
      continue;
    }
    const double share = in.fz[b] / total;
    f << share * mass_ * d.com_acc.x(), share * mass_ * d.com_acc.y(), in.fz[b];
    torque += (in.cop[b] - in.com).cross(f);
  }
  d.torque = torque;
  d.l += torque * params_.dt;

  // decay once the rate has stayed near zero for the hold time
  if (torque.norm() < params_.still_torque_nm) {
    d.still_s += params_.dt;
  } else {
    d.still_s = 0;
  }
  d.decaying = params_.decay && d.still_s > params_.still_hold_s;
  if (d.decaying) d.l *= decay_factor_;

  // the high-pass bounds what a constant torque bias integrates to
  d.l_out = d.l;
  if (params_.highpass_s > 0) {
    d.l_low += params_.dt / (params_.highpass_s + params_.dt) * (d.l_out - d.l_low);
    d.l_out -= d.l_low;
  }
}

}  // namespace forcecap
