// Scores of a reconstructed pose stream against the rig's truth (docs/metrics.md has every formula).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "recon/body/kinematics.h"
#include "recon/contract/samples.h"

namespace forcecap {

struct Metrics {
  int frames = 0;                     // scored pose frames
  double com_rmse_cm_horizontal = 0;
  double com_rmse_cm_vertical = 0;
  double com_drift_cm_per_min = 0;
  double linmom_rmse = 0;             // kg m/s
  double angmom_rmse = 0;             // kg m^2/s
  double mpjpe_cm = 0;
  double joint_angle_err_deg = 0;
  double hand_err_cm = 0;
  double foot_err_cm = 0;
  double footskate_cm_s = 0;
  double jitter = 0;                  // m/s^3
};

// Scores poses against truth. Each pose is paired with the truth record nearest in time; pairs
// further apart than max_dt_s are skipped. Throws std::invalid_argument when a qpos has the wrong
// size or no frame can be paired.
Metrics score_poses(const BodyModel& body, const std::vector<TruthRecord>& truth,
                    const std::vector<PoseRecord>& poses, double max_dt_s = 0.005);

// The same with the truth's joint, hand and foot positions taken on truth_body (the simulated
// person's own body, sim/rig.h simulated_humanoid) and the reconstruction's on pose_body (the body
// it assumed). The two bodies must have the same joints (the same qpos columns).
Metrics score_poses(const BodyModel& truth_body, const BodyModel& pose_body,
                    const std::vector<TruthRecord>& truth, const std::vector<PoseRecord>& poses,
                    double max_dt_s = 0.005);

// Each metric under the name a scenario's `thresholds:` gives it (com_rmse_cm_horizontal, mpjpe_cm,
// ...; docs/metrics.md), frames left out.
std::map<std::string, double> metric_map(const Metrics& m);

// The geodesic angle between two rotations, rad.
double rotation_angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

}  // namespace forcecap
