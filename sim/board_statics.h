// Board statics: what each simulated board feels, from MuJoCo's contacts. The full 3D contact force
// and the point of application of its vertical part are the truth; the four corner loads are what
// the load cells would report, by rigid-plate statics with the cells in a plane below the top.
#pragma once

#include <array>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <mujoco/mujoco.h>

#include "recon/contract/samples.h"
#include "recon/contract/session.h"

namespace forcecap {

// Depth of the load-cell plane below the top surface (docs/rig.md, "Boards").
inline constexpr double kDefaultSensorDepth = 0.02;

// What one board carries at one instant.
struct BoardReading {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();  // sum of contact forces of the plate on the
                                                    // bodies standing on it, world frame, N
  double vertical = 0;                              // vertical part (world z = board z), N
  Eigen::Vector2d cop = Eigen::Vector2d::Zero();    // where the vertical force acts on the top
                                                    // surface, board frame (zero when unloaded)
  Eigen::Vector2d measured_cop = Eigen::Vector2d::Zero();  // the COP the load cells see
  std::array<double, kNumCorners> corners{};        // load-cell forces, N, order TR BR TL BL
  int contacts = 0;                                 // contact points on the plate
};

// Constant part: which geoms are the plates, where the boards are, how deep the cells sit.
struct BoardStaticsModel {
  std::array<int, kNumBoards> plate_geom{{-1, -1}};
  std::array<BoardPose, kNumBoards> boards{};
  double sensor_depth_m = kDefaultSensorDepth;
};

// Looks up the plate geoms (sim/scene.h kBoardPlateGeoms). Throws std::invalid_argument when the
// model lacks them or the depth is negative.
BoardStaticsModel make_board_statics(const mjModel* m, const std::array<BoardPose, kNumBoards>& boards,
                                     double sensor_depth_m = kDefaultSensorDepth);

// World-frame force that contact `contact` applies to the side holding geom `geom` (which must be
// one of its two geoms), N.
Eigen::Vector3d contact_force_on_geom(const mjModel* m, const mjData* d, int contact, int geom);

// Readings of both boards from the contacts in d (valid after mj_forward or mj_step2).
// The horizontal force enters the truth (force) only; the corner loads see it through its moment
// about the load-cell plane, which shifts the measured COP by -depth * F_h / F_z.
void read_boards(const BoardStaticsModel& model, const mjModel* m, const mjData* d,
                 std::array<BoardReading, kNumBoards>* out);

// Sum of all contact forces on the bodies of one kinematic tree (root body id `root_body`, e.g.
// the humanoid's pelvis) and their moment about `point`; contacts inside the tree cancel and are
// left out.
struct ContactWrench {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
};
ContactWrench tree_contact_wrench(const mjModel* m, const mjData* d, int root_body,
                                  const Eigen::Vector3d& point);

}  // namespace forcecap
