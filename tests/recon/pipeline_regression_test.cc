// Closed-loop regression of the whole reconstruction: every scenario of scenarios/ci is simulated
// (body variation on), reconstructed by the default method (forcecap; before issue 12 paper_ik,
// then named paper) with the shipped models (models/trained), scored over the frames after the
// calibration against the rig's truth (the varied person's joints), and each score checked against
// the scenario's `thresholds:` (measured values plus the margin stated in the file, only ever
// lowered: scenarios/ci/thresholds.ledger), and each accuracy score against the trivial
// reconstruction: the better of the calibration T-pose and the standing pose with the arms hanging
// held still, the COM held where the calibration put it, zero momenta.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "recon/body/kinematics.h"
#include "recon/reconstruct.h"
#include "sim/metrics.h"
#include "sim/rig.h"
#include "sim/scenario.h"

namespace forcecap {
namespace {

namespace fs = std::filesystem;

// the poses at or after t0 s
std::vector<PoseRecord> regression_after(const std::vector<PoseRecord>& poses, double t0) {
  std::vector<PoseRecord> out;
  for (const PoseRecord& p : poses)
    if (p.t >= t0) out.push_back(p);
  return out;
}

// the poses held at `q` with the COM, feet and contacts of `first`, zero momenta
std::vector<PoseRecord> held(const std::vector<PoseRecord>& poses, const PoseRecord& first,
                             const Eigen::VectorXd& q) {
  std::vector<PoseRecord> out = poses;
  for (PoseRecord& p : out) {
    const double t = p.t;
    p = first;
    p.t = t;
    p.qpos = q;
    p.p.setZero();
    p.l.setZero();
  }
  return out;
}

// metric -> the trivial reconstruction's score: per metric the better of the held T-pose (the
// first reconstructed frame, the calibration) and the standing pose (every hinge at zero: arms
// hanging) at the same root
std::map<std::string, double> trivial_scores(const BodyModel& truth_body, const BodyModel& body,
                                             const Session& session,
                                             const std::vector<PoseRecord>& scored,
                                             const PoseRecord& first) {
  Eigen::VectorXd standing = first.qpos;
  for (std::size_t i = 0; i < session.meta.qpos_names.size(); ++i)
    if (session.meta.qpos_names[i].rfind("root_", 0) != 0) standing(static_cast<Eigen::Index>(i)) = 0;
  std::map<std::string, double> best =
      metric_map(score_poses(truth_body, body, session.truth, held(scored, first, first.qpos)));
  const std::map<std::string, double> s =
      metric_map(score_poses(truth_body, body, session.truth, held(scored, first, standing)));
  for (auto& [name, value] : best) value = std::min(value, s.at(name));
  return best;
}

// The accuracy scores of every ci scenario, after its calibration, against the trivial
// reconstruction's: each must be at most `share` of the trivial score (the largest measured ratio
// over the suite, in the commit that added the check, is in the comment).
struct TrivialBound {
  const char* metric;
  double share;
};
constexpr TrivialBound kTrivialBounds[] = {
    // re-measured once with body variation on, after-calibration scoring and the models trained on
    // scenarios/train + scenarios/real/train (issue 11); the worst ratio among the scenarios that
    // win is in the comment
    {"mpjpe_cm", 0.95},                // 0.87 (ci_arms_imu)
    {"joint_angle_err_deg", 0.9},      // 0.72 (ci_weight_shift)
    {"hand_err_cm", 0.5},              // 0.11 (ci_squat)
    {"foot_err_cm", 0.98},             // 0.94 (ci_squat)
    {"com_rmse_cm_horizontal", 0.9},   // 0.81 (ci_squat)
    {"com_rmse_cm_vertical", 0.75},    // 0.62 (ci_arms_imu)
    {"linmom_rmse", 0.95},             // 0.82 (ci_arms_imu)
    {"angmom_rmse", 0.9},              // none beats L = 0: every scenario is a known loss
};

// The scores that do not beat the trivial one today (models/trained; reported in issue 11 with the
// numbers of paper_ik, then named paper, measured when this list was written, reconstruction /
// trivial; issue 12 moved the test to the default method forcecap, which took the two joint-angle
// losses off and put ci_squat's foot error, 0.3 % short of its 2 % bound, on). Each must still
// lose: one that now beats the trivial score by its bound fails the test until it is taken off this
// list, so the list only shrinks while the method stays.
struct KnownLoss {
  const char* scenario;
  const char* metric;
};
constexpr KnownLoss kKnownLosses[] = {
    // reconstruction / trivial, after calibration, body variation on, the shipped models
    {"ci_arms_imu", "com_rmse_cm_horizontal"},  // 0.233 / 0.184 cm: the COM hardly moves
    {"ci_arms_imu", "angmom_rmse"},             // 0.998 / 0.998 kg m^2/s
    {"ci_one_leg", "angmom_rmse"},              // 10.74 / 0.813
    {"ci_one_leg", "foot_err_cm"},              // 2.186 / 1.134 cm: the lifted foot
    {"ci_squat", "angmom_rmse"},                // 1.703 / 0.415
    {"ci_squat", "linmom_rmse"},                // 15.93 / 11.60 kg m/s: the vertical momentum
    {"ci_weight_shift", "angmom_rmse"},         // 5.444 / 0.890
    {"ci_weight_shift", "foot_err_cm"},         // 1.634 / 0.911 cm
    {"ci_weight_shift", "com_rmse_cm_vertical"},  // 3.432 / 1.387 cm: the varied body's height
};

bool known_loss(const std::string& scenario, const std::string& metric) {
  for (const KnownLoss& k : kKnownLosses)
    if (scenario == k.scenario && metric == k.metric) return true;
  return false;
}

TEST(PipelineRegressionTest, CiSuiteWithinThresholds) {
  const fs::path root = FORCECAP_SOURCE_DATA_DIR;
  const TrainedModels models = load_trained_models(root / "models" / "trained");
  const std::vector<fs::path> files = list_suite(root / "scenarios" / "ci");
  ASSERT_FALSE(files.empty());
  ReconstructOptions options;
  options.pipeline = parse_method("forcecap");
  for (const fs::path& file : files) {
    SCOPED_TRACE(file.string());
    const Scenario scenario = load_scenario(file);
    const Session session = simulate_scenario(scenario);
    ASSERT_FALSE(session.meta.physics.fell) << session.meta.physics.failure;
    const ReconstructResult r = reconstruct_session(session, models, options);
    const BodyModel body(make_humanoid(session.meta.subject));
    const BodyModel truth_body(simulated_humanoid(scenario));  // the varied person's own joints
    // scored after the calibration, as forcecap evaluate scores (the T-pose flatters short clips)
    const std::vector<PoseRecord> scored = regression_after(r.poses, scenario.calibration_s);
    ASSERT_FALSE(scored.empty());
    const std::map<std::string, double> scores =
        metric_map(score_poses(truth_body, body, session.truth, scored));
    const std::map<std::string, double>& late = scores;
    const std::map<std::string, double> trivial =
        trivial_scores(truth_body, body, session, scored, r.poses.front());
    std::printf("%s after calibration, reconstruction / trivial:", scenario.name.c_str());
    for (const auto& [name, value] : late)
      std::printf(" %s %.3f / %.3f", name.c_str(), value, trivial.at(name));
    std::printf(" p50 %.0f us p99 %.0f us\n", percentile(r.step_us, 50), percentile(r.step_us, 99));
    for (const TrivialBound& b : kTrivialBounds) {
      const double value = late.at(b.metric), bound = b.share * trivial.at(b.metric);
      if (known_loss(scenario.name, b.metric)) {
        EXPECT_FALSE(value <= bound) << b.metric << " " << value << " now beats the trivial "
                                     << trivial.at(b.metric) << " by its bound: take it off kKnownLosses";
      } else {
        EXPECT_LE(value, bound) << b.metric << " " << value << " against the trivial reconstruction's "
                                << trivial.at(b.metric) << " (bound " << b.share << " of it)";
      }
    }
    EXPECT_FALSE(scenario.thresholds.empty()) << "no thresholds: block";
    for (const auto& [name, limit] : scenario.thresholds) {
      const auto it = scores.find(name);
      ASSERT_NE(it, scores.end()) << "unknown threshold metric " << name;
      EXPECT_LE(it->second, limit) << name;
    }
  }
}

}  // namespace
}  // namespace forcecap
