// Closed-loop regression of the whole reconstruction: every scenario of scenarios/ci is simulated,
// reconstructed by the paper's method with the shipped models (models/trained), scored against the
// rig's truth, and each score checked against the scenario's `thresholds:` (measured values plus
// the margin stated in the file).
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "recon/body/kinematics.h"
#include "recon/reconstruct.h"
#include "sim/metrics.h"
#include "sim/rig.h"
#include "sim/scenario.h"

namespace forcecap {
namespace {

namespace fs = std::filesystem;

TEST(PipelineRegressionTest, CiSuiteWithinThresholds) {
  const fs::path root = FORCECAP_SOURCE_DATA_DIR;
  const TrainedModels models = load_trained_models(root / "models" / "trained");
  const std::vector<fs::path> files = list_suite(root / "scenarios" / "ci");
  ASSERT_FALSE(files.empty());
  ReconstructOptions options;
  options.pipeline = parse_method("paper");
  for (const fs::path& file : files) {
    SCOPED_TRACE(file.string());
    const Scenario scenario = load_scenario(file);
    const Session session = simulate_scenario(scenario);
    ASSERT_FALSE(session.meta.physics.fell) << session.meta.physics.failure;
    const ReconstructResult r = reconstruct_session(session, models, options);
    const BodyModel body(make_humanoid(session.meta.subject));
    const BodyModel truth_body(simulated_humanoid(scenario));  // the varied person's own joints
    const std::map<std::string, double> scores =
        metric_map(score_poses(truth_body, body, session.truth, r.poses));
    std::printf("%s:", scenario.name.c_str());
    for (const auto& [name, value] : scores) std::printf(" %s %.3f", name.c_str(), value);
    std::printf(" p50 %.0f us p99 %.0f us\n", percentile(r.step_us, 50), percentile(r.step_us, 99));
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
