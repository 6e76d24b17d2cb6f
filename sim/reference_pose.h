// The parts of the reference generator (sim/reference.h) that its files share and its tests reach:
// the Pose a primitive or a BVH clip asks for, the Stage (body and rig constants), the PoseSolver
// (leg IK and the pelvis under the COM target) and the BVH track. Not an interface for other code.
#pragma once

#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "recon/body/humanoid.h"
#include "recon/body/kinematics.h"
#include "sim/scenario.h"

namespace forcecap {
namespace reference {

constexpr double kDt = 0.01;               // s between reference frames
constexpr double kFootTolerance = 1e-3;    // m: a foot further off its target is an error

// What a primitive or a clip asks for at one instant.
struct Pose {
  Eigen::VectorXd hinges;                 // hinge angles; the leg entries are solved, not taken
  Eigen::Vector3d pelvis_rpy = Eigen::Vector3d::Zero();  // roll (x), pitch (y), yaw (z), rad
  double pelvis_drop = 0;                 // m below the straight-legged standing height
  Eigen::Vector2d com = Eigen::Vector2d::Zero();
  std::array<Eigen::Vector3d, 2> foot;    // sole centre targets, world
  std::array<double, 2> foot_yaw{0.0, 0.0};  // heading of each foot about +z, rad (0: facing +x)
  std::array<double, 2> bearing{1.0, 1.0};  // 1 while the foot carries load
};

// (1 - w) a + w b, field by field.
Pose blend(const Pose& a, const Pose& b, double w);

// Constants of the body and the rig that every primitive reads.
class Stage {
 public:
  Stage(const Scenario& scenario, const Humanoid& humanoid);

  void add(Pose& p, const std::string& joint, double value) const { p.hinges(hinge_.at(joint)) += value; }
  const Scenario& scenario() const { return scenario_; }
  const Humanoid& humanoid() const { return humanoid_; }
  const Pose& neutral() const { return neutral_; }
  const Pose& tpose() const { return tpose_; }
  const Eigen::Vector3d& board_foot(int i) const { return board_foot_[static_cast<std::size_t>(i)]; }
  // where a foot stepping off its board lands on the floor
  Eigen::Vector3d floor_foot(int i, bool out) const;
  // The headings (rad, lowest and highest) at which foot i's sole, turned about its centre on the
  // board centre, stays 1 cm inside the plate edges (or no closer to them than facing +x); at most
  // +-90 degrees.
  const std::array<double, 2>& foot_yaw_range(int i) const { return foot_yaw_range_[static_cast<std::size_t>(i)]; }
  // yaw clamped into foot_yaw_range(i): the identity up to 2 degrees before a bound, then rounded
  // (C1) so that a clip's heading running into the bound puts no kink into the reference
  double bound_foot_yaw(int i, double yaw) const;

 private:
  const Scenario& scenario_;
  const Humanoid& humanoid_;
  std::map<std::string, int> hinge_;
  std::array<Eigen::Vector3d, 2> board_foot_;
  std::array<std::array<double, 2>, 2> foot_yaw_range_{};
  Pose neutral_;
  Pose tpose_;
};

// The pose solver: leg IK for both feet (sole centre on its target, the sole flat at its heading)
// inside a loop that moves the pelvis under the COM target. The pelvis orientation and the upper
// body are set as asked (hinges clamped to their limits).
class PoseSolver {
 public:
  explicit PoseSolver(const Humanoid& humanoid);

  // A standing start: knees slightly bent, feet flat.
  Eigen::VectorXd initial() const;
  // Solves the pose in place, warm-started from q. Returns the largest foot position error, m.
  double solve(const Pose& pose, Eigen::VectorXd& q);
  // Why q (just solved for pose) misses a foot target by more than kFootTolerance, naming the
  // quantity out of reach: the foot's reach (the distance asked from hip to ankle against the leg
  // length), the pelvis yaw against a foot's heading (the hip rotation it needs against the
  // limit), or a leg joint (the angle it needs against its limit). Empty when no foot misses.
  std::string explain(const Pose& pose, const Eigen::VectorXd& q);

  double leg_length() const { return leg_length_; }

 private:
  bool is_leg(int qpos_index) const;
  // damped Gauss-Newton on the six leg DOFs; limits off for the diagnosis of explain()
  // *at_q (when given) says on entry that data_ already holds the kinematics of q, and on return
  // whether it still does (the solve stopped converged without moving q), so that the caller and
  // the other leg's solve skip recomputing a state that is already there.
  double solve_leg(int f, const Eigen::Vector3d& target, double yaw, Eigen::VectorXd& q, bool limited = true,
                   bool* at_q = nullptr);
  double reachable_root_height(const Pose& pose, const Eigen::Quaterniond& rot, const Eigen::Vector2d& root_xy,
                               double wanted_z) const;
  Eigen::Vector3d ankle_target(const Pose& pose, int f) const;

  const Humanoid& humanoid_;
  BodyModel model_;
  BodyData data_;
  Jacobian3 jacp_, jacr_;
  int foot_site_[2] = {-1, -1};
  int hip_site_[2] = {-1, -1};
  int leg_qpos_[2][6] = {};
  int leg_dof_[2][6] = {};
  double lower_[2][6] = {}, upper_[2][6] = {};
  std::vector<int> hinge_qpos_;
  std::array<Eigen::Vector3d, 2> hip_offset_;
  std::array<Eigen::Vector3d, 2> sole_to_ankle_;
  std::array<double, 2> foot_error_{0.0, 0.0};  // of the last solve
  double leg_length_ = 0;
};

// A retargeted BVH clip as poses at the reference rate (method: docs/rig.md, "bvh").
struct BvhTrack {
  std::vector<Pose> poses;
  std::string clip;        // the clip's path as the scenario names it, for messages
  double clip_s = 0;       // duration of the part played (from clip_start_s to the clip's end), s
  double clip_start_s = 0; // clip time of the track's first frame (`start_s`, to the nearest frame), s
  std::string note;        // "FILE:LINE: bvh clip C: " + what the retargeting chose and measured
};

// Loads, retargets and stages the clip of a bvh segment. Throws ScenarioError naming the
// segment's line.
std::shared_ptr<const BvhTrack> bvh_track(const Stage& st, const MotionSegment& seg);
// The track's pose at time u into the segment (held at both ends).
Pose track_pose(const BvhTrack& track, double u);
// A bvh segment's `smooth_s`: frames of qpos at kDt (root position, root quaternion w x y z, then
// the hinges) low-passed in time by a Gaussian of standard deviation sigma_s, nothing for 0. Each
// coordinate is averaged with weights exp(-t^2 / (2 sigma^2)) over +-3 sigma, summing to 1, the ends
// repeated past the clip; each neighbour's root quaternion is sign-aligned to the frame's own before
// the average (q and -q are one rotation), and the average normalized.
void smooth_frames(std::vector<Eigen::VectorXd>* frames, double sigma_s);

// How a clip opens, from its root height (coordinate 2 of frames at dt_s): the fastest vertical
// root speed over the first kOpeningWindowS; the opening is moving when that is over
// kOpeningMovingMps, and then it settles at the first time, after the window's last step that
// fast, from which the speed stays under kSettledMps for kSettledHoldS (0 when it never does). A
// take caught mid-motion (the Bandai "active" takes rise 7-15 cm at up to 1 m/s in their first
// 0.3 s) asks the rig for a dip and spring out of the quiet stand; the bvh segment's note then
// suggests `start_s` (docs/rig.md, "Reference motions").
inline constexpr double kOpeningWindowS = 0.2;
inline constexpr double kOpeningMovingMps = 0.3;
struct ClipOpening {
  double peak_mps = 0;
  double settles_s = 0;
  bool moving() const { return peak_mps > kOpeningMovingMps; }
};
inline constexpr double kSettledMps = 0.2;
inline constexpr double kSettledHoldS = 0.1;
ClipOpening clip_opening(const std::vector<Eigen::VectorXd>& frames, double dt_s);

}  // namespace reference
}  // namespace forcecap
