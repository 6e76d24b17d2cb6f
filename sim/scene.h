// The rig scene: floor, two world-fixed balance boards, and the humanoid with motors and hand IMUs,
// as MJCF text, plus the compiler that turns MJCF text into an mjModel without touching the disk.
#pragma once

#include <array>
#include <memory>
#include <string>

#include <mujoco/mujoco.h>

#include "recon/body/humanoid.h"
#include "recon/contract/samples.h"
#include "recon/contract/session.h"
#include "sim/scenario.h"

namespace forcecap {

// Names of the board plate geoms, left board first.
inline constexpr std::array<const char*, kNumBoards> kBoardPlateGeoms = {"lboard_plate",
                                                                        "rboard_plate"};

// Contact parameters shared by the plates, the floor and (through the scene's default class) the
// feet. Chosen in docs/rig.md, "Boards".
struct ContactParams {
  double friction = 1.1;          // sliding friction coefficient
  double solref_timeconst = 0.005;  // s: stiff, and at least twice the largest allowed timestep
  double solref_dampratio = 1.0;    // critical damping: no bounce
  double solimp_dmin = 0.95;
  double solimp_dmax = 0.99;
  double solimp_width = 0.001;    // m
};

// Whether two board plates overlap (a separating-axis test; touching edges do not count).
bool board_plates_overlap(const BoardPose& a, const BoardPose& b);

// MJCF <body> elements of the two boards: world-fixed bodies lboard/rboard (no joint) whose plate
// geoms have their top surface at z = kBoardSurfaceHeight and their centre at the board pose.
// Throws std::invalid_argument when the two plates overlap.
std::string boards_mjcf(const std::array<BoardPose, kNumBoards>& boards,
                        const ContactParams& contact = {});

// The complete scene of a scenario: options (scenario.timestep, gravity), floor, boards, the
// humanoid's body subtree with its root placed so that the soles rest on the board tops, a motor
// on every hinge (ctrlrange +-max_torque), and accelerometer + gyro sensors at lhand_imu and
// rhand_imu (sensor names lhand_accel, lhand_gyro, rhand_accel, rhand_gyro).
std::string scene_mjcf(const Humanoid& humanoid, const Scenario& scenario);

struct MjModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct MjDataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, MjModelDeleter>;
using DataPtr = std::unique_ptr<mjData, MjDataDeleter>;

// Compiles MJCF text through an in-memory VFS. Throws std::runtime_error with MuJoCo's message.
ModelPtr compile_mjcf(const std::string& xml);

}  // namespace forcecap
