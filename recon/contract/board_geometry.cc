#include "recon/contract/board_geometry.h"

#include <cmath>

#include <Eigen/Geometry>

namespace forcecap {

namespace {
constexpr double kHalfX = kBoardSensorSpanX / 2;
constexpr double kHalfY = kBoardSensorSpanY / 2;
}  // namespace

Eigen::Vector2d corner_position(int corner) {
  switch (corner) {
    case kTR: return {kHalfX, kHalfY};
    case kBR: return {kHalfX, -kHalfY};
    case kTL: return {-kHalfX, kHalfY};
    default: return {-kHalfX, -kHalfY};
  }
}

Eigen::Matrix3d board_rotation(const BoardPose& pose) {
  // board +y (top) -> world +x at yaw 0; board +x (right) -> world -y
  return Eigen::AngleAxisd(pose.yaw - M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

Eigen::Vector3d board_to_world(const BoardPose& pose, const Eigen::Vector3d& p_board) {
  return board_rotation(pose) * p_board + Eigen::Vector3d(pose.x, pose.y, 0);
}

Eigen::Vector3d world_to_board(const BoardPose& pose, const Eigen::Vector3d& p_world) {
  return board_rotation(pose).transpose() * (p_world - Eigen::Vector3d(pose.x, pose.y, 0));
}

double total_load(const std::array<double, kNumCorners>& load) {
  return load[kTR] + load[kBR] + load[kTL] + load[kBL];
}

bool board_cop(const std::array<double, kNumCorners>& load, Eigen::Vector2d* cop,
               double min_total_n) {
  const double f = total_load(load);
  if (!(f >= min_total_n)) return false;
  (*cop)(0) = kHalfX * ((load[kTR] + load[kBR]) - (load[kTL] + load[kBL])) / f;
  (*cop)(1) = kHalfY * ((load[kTR] + load[kTL]) - (load[kBR] + load[kBL])) / f;
  return true;
}

std::array<double, kNumCorners> corner_loads_from_cop(double fz, const Eigen::Vector2d& cop) {
  // equal springs: no twist mode, so TR - BR - TL + BL = 0 closes the three statics equations
  const double u = cop(0) / kHalfX, v = cop(1) / kHalfY;
  std::array<double, kNumCorners> load{};
  load[kTR] = fz / 4 * (1 + u + v);
  load[kBR] = fz / 4 * (1 + u - v);
  load[kTL] = fz / 4 * (1 - u + v);
  load[kBL] = fz / 4 * (1 - u - v);
  return load;
}

}  // namespace forcecap
