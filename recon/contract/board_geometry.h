// Balance-board geometry: board frame <-> world, corner loads <-> total force and centre of
// pressure (docs/sensors.md). Used by the rig (to make corner loads) and the reconstruction (to read them).
//
// Board frame: origin at the centre of the sensor rectangle (in plan; board_to_world keeps z, so
// its origin maps to floor level and points on the plate carry kBoardSurfaceHeight), x to the board's
// right (TR, BR at x = +0.2165), y to its top (TR, TL at y = +0.119), z up. A board at yaw 0 has
// its top toward the world +x (the subject's front) and its right toward the world -y (the
// subject's right), so a subject standing on it faces the same way as the board.
#pragma once

#include <array>

#include <Eigen/Core>

#include "recon/contract/samples.h"
#include "recon/contract/session.h"

namespace forcecap {

// Corner position in the board frame, z = 0.
Eigen::Vector2d corner_position(int corner);

// Rotation taking board-frame vectors to the world frame.
Eigen::Matrix3d board_rotation(const BoardPose& pose);
// Board-frame point (z up) to world. z is carried over unchanged: the board frame's origin is at
// world z = 0, so callers add kBoardSurfaceHeight for points on the top surface.
Eigen::Vector3d board_to_world(const BoardPose& pose, const Eigen::Vector3d& p_board);
Eigen::Vector3d world_to_board(const BoardPose& pose, const Eigen::Vector3d& p_world);

// Total vertical load, N.
double total_load(const std::array<double, kNumCorners>& load);

// Centre of pressure in the board frame (x, y). Returns false (and leaves cop untouched) when the
// total load is below min_total_n.
bool board_cop(const std::array<double, kNumCorners>& load, Eigen::Vector2d* cop,
               double min_total_n = 1.0);

// Rigid plate on four equal springs: the corner loads that carry vertical force fz applied at
// cop (board frame). They sum to fz and reproduce cop exactly through board_cop.
std::array<double, kNumCorners> corner_loads_from_cop(double fz, const Eigen::Vector2d& cop);

}  // namespace forcecap
