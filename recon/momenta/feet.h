// Foot positions from the boards (paper section 4.4). A foot's position changes only by lifting
// it: a noticeable period of (near) zero load on its board marks a lift; on lift the heel and toe
// targets rise by the lift height (10 cm); on landing they blend to the new COP-based position, the board's COP plus
// the foot's offset from that COP at calibration. With one board under both feet (the
// balance-study set-up) the feet stay where the calibration put them, both in contact.
//
// A foot's heel-to-toe direction is the board axis nearest the subject's front (world +x): the
// board's top when the board faces the subject (yaw near 0, the balance-study set-up), its long
// side when the board is turned across (yaw near +-90 degrees, one foot per board, the default
// rig), the board's own yaw beyond that (a board turned by 10 degrees turns the foot by 10).
#pragma once

#include <array>

#include <Eigen/Core>

#include "recon/momenta/calibration.h"
#include "recon/contract/samples.h"

namespace forcecap {

// Foot tracker settings.
struct FeetParams {
  // Frame period, s.
  double dt = 0.01;
  // A board load under this counts as "zero load", N: well above the sample noise, under the load
  // a resting but unweighted foot keeps.
  double lift_threshold_n = 20.0;
  // The load must stay under lift_threshold_n for longer than this to be a lift, s: a weight shift
  // or a board's reporting gap is shorter; a step takes longer.
  double lift_min_s = 0.10;
  // A lifted foot lands when its board carries at least this, N (hysteresis above the lift
  // threshold so that noise around it does not land and lift the foot again).
  double land_threshold_n = 40.0;
  // Rise of the sole, heel and toe targets while lifted, m: the rig's lifts, lower than the
  // paper's 15 cm.
  double lift_height_m = 0.10;
  // Time to blend from the lifted target to the new position on landing, s.
  double land_blend_s = 0.20;
  // The blend's profile: smoothstep 3 s^2 - 2 s^3 (no velocity jump at either end), or linear in
  // time (false), the paper's "interpolate to the new COP".
  bool smoothstep_landing = true;
  // Heel-to-toe distance of the targets, m (about 0.15 of body height).
  double foot_length_m = 0.26;
};

// One frame of input: each board's COP in the world (ignored when unloaded) and vertical load.
struct FeetInput {
  std::array<Eigen::Vector3d, kNumBoards> cop{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  std::array<double, kNumBoards> fz{};
};

// Phase of one foot.
enum class FootPhase : int { kStance, kLifted, kLanding };

// One foot's output and bookkeeping.
struct FootState {
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();   // sole centre target, m
  Eigen::Vector3d heel = Eigen::Vector3d::Zero();  // heel target, m
  Eigen::Vector3d toe = Eigen::Vector3d::Zero();   // toe target, m
  bool contact = true;
  FootPhase phase = FootPhase::kStance;
  int low_frames = 0;     // consecutive frames under lift_threshold_n
  int blend_frames = 0;   // frames into the landing blend
  Eigen::Vector3d blend_from = Eigen::Vector3d::Zero();  // where the landing blend started
  Eigen::Vector3d target = Eigen::Vector3d::Zero();      // where the landing blend ends
};

// Output of the foot tracker, indexed by BoardSide (left foot first).
struct FeetState {
  std::array<FootState, kNumBoards> foot{};
};

// Unit heel-to-toe direction (world, z = 0) of a foot standing on a board at this pose: of the
// board's four in-plane axes (+-x, +-y of the board frame), the one nearest the world +x.
Eigen::Vector3d foot_forward_on_board(const BoardPose& pose);

// The mutable part of the foot tracker: each foot's state.
using FeetData = FeetState;

// The constant part of the COP-driven foot tracker: settings, calibration and what follows from
// them. Neither it nor a step allocates.
class FeetModel {
 public:
  // Foot b is on board b (left foot on the left board) unless cal.single_board. Throws
  // std::invalid_argument for a non-positive dt or blend time.
  FeetModel(const FeetParams& params, const Calibration& cal);

  // Back to the calibrated stance.
  void reset(FeetData& d) const;

  // One frame.
  void step(FeetData& d, const FeetInput& in) const;

  // Unit heel-to-toe direction of foot b (foot_forward_on_board of its board).
  const Eigen::Vector3d& forward(int b) const { return forward_[b]; }
  const FeetParams& params() const { return params_; }

 private:
  void set_targets(FeetData& d, int b, const Eigen::Vector3d& pos) const;

  FeetParams params_;
  Calibration cal_;
  int lift_frames_ = 0;   // a lift needs more than this many low frames
  int blend_total_ = 1;   // frames of the landing blend
  std::array<Eigen::Vector3d, kNumBoards> offset_{};   // foot minus COP at calibration
  std::array<Eigen::Vector3d, kNumBoards> forward_{};  // unit heel-to-toe direction per foot
};

// A model with its own data, for tools and tests that run the tracker alone.
class Feet {
 public:
  Feet(const FeetParams& params, const Calibration& cal) : model_(params, cal) { model_.reset(data_); }
  void reset() { model_.reset(data_); }
  void step(const FeetInput& in) { model_.step(data_, in); }
  const FeetState& state() const { return data_; }
  const Eigen::Vector3d& forward(int b) const { return model_.forward(b); }
  const FeetParams& params() const { return model_.params(); }

 private:
  FeetModel model_;
  FeetData data_;
};

}  // namespace forcecap
