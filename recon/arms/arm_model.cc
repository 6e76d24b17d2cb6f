#include "recon/arms/arm_model.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace forcecap {

namespace {

void check_net(const CascorNet& net, const char* which) {
  if (net.n_in != kArmNetInputs || net.n_out != kArmJoints)
    throw std::invalid_argument(std::string("ArmModel: ") + which + " net maps " +
                                std::to_string(net.n_in) + " to " + std::to_string(net.n_out) +
                                ", expected " + std::to_string(kArmNetInputs) + " to " +
                                std::to_string(kArmJoints));
}

}  // namespace

const std::array<const char*, kArmJoints>& arm_joint_names(int hand) {
  static const std::array<const char*, kArmJoints> left = {"lshoulder_x", "lshoulder_y",
                                                           "lshoulder_z", "lelbow"};
  static const std::array<const char*, kArmJoints> right = {"rshoulder_x", "rshoulder_y",
                                                            "rshoulder_z", "relbow"};
  return hand == 0 ? left : right;
}

ArmModel::ArmModel(const BodyModel& body, const ArmOptions& options, const WiimoteArmNets* nets)
    : body_(body), options_(options), nets_(nets) {
  // options
  const auto bad = [](double v) { return !(v >= 0) || !std::isfinite(v); };
  if (!(options.frame_dt > 0) || bad(options.frame_dt) || bad(options.stale_s) || bad(options.move_latency_s) || bad(options.kinect_min_confidence) ||
      bad(options.wiimote_weight) || bad(options.g) || bad(options.tilt_gain) ||
      options.tilt_gain > 1 || bad(options.tilt_accel_tolerance) ||
      bad(options.pointing_damping) || options.pointing_iterations < 1)
    throw std::invalid_argument("ArmModel: options must be finite and non-negative "
                                "(tilt_gain <= 1, pointing_iterations >= 1)");
  if (options.wiimote == WiimoteMethod::kNet) {
    if (nets == nullptr) throw std::invalid_argument("ArmModel: the kNet method needs nets");
    if (!(std::abs(nets->frame_dt - options.frame_dt) <= 0.01 * options.frame_dt))
      throw std::invalid_argument("ArmModel: nets trained at frame_dt " +
                                  std::to_string(nets->frame_dt) + " s, pipeline runs at " +
                                  std::to_string(options.frame_dt) + " s");
    if (!(nets->gain >= 0) || !std::isfinite(nets->gain) || !(nets->max_correction_rad >= 0) ||
        !std::isfinite(nets->max_correction_rad))
      throw std::invalid_argument("ArmModel: net gain and correction bound must be finite and "
                                  "non-negative");
    check_net(nets->net[0], "left");
    check_net(nets->net[1], "right");
    scratch_size_ = std::max(cascor_scratch_size(nets->net[0]), cascor_scratch_size(nets->net[1]));
  }
  // indices and limits
  const mjModel* m = body.model();
  for (int h = 0; h < 2; ++h) {
    move_site_[h] = body.site(h == 0 ? "lhand_move" : "rhand_move");
    imu_site_[h] = body.site(h == 0 ? "lhand_imu" : "rhand_imu");
    for (int j = 0; j < kArmJoints; ++j) {
      const char* name = arm_joint_names(h)[static_cast<std::size_t>(j)];
      qpos_[h][j] = body.qpos_index(name);
      dof_[h][j] = body.dof_index(name);
      const int id = mj_name2id(m, mjOBJ_JOINT, name);
      lower_[h](j) = m->jnt_range[2 * id];
      upper_[h](j) = m->jnt_range[2 * id + 1];
    }
  }
}

}  // namespace forcecap
