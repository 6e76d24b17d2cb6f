// The paper as published (method word paper_published, docs/architecture.md "The paper as
// published: paper_published"): every option the word sets, against the default method's value,
// and a run through a short simulated session scored against the trivial answer.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "recon/pipeline.h"
#include "recon/reconstruct.h"
#include "sim/metrics.h"
#include "sim/rig.h"
#include "sim/scenario.h"

namespace forcecap {
namespace {

// one option of the table: its name, its reading, the paper's value
struct Setting {
  const char* name;
  std::function<double(const PipelineOptions&)> get;
  double published;
};

double flag(bool b) { return b ? 1.0 : 0.0; }

TEST(PaperPublished, SetsEveryOptionOfThePaper) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const std::vector<Setting> table = {
      {"com = nets", [](const PipelineOptions& o) { return flag(o.com == PipelineOptions::HorizontalCom::kNets); }, 1},
      {"nets_max_gap_m", [](const PipelineOptions& o) { return o.nets_max_gap_m; }, kInf},
      {"height_prior", [](const PipelineOptions& o) { return flag(o.height_prior); }, 0},
      {"arm_rest_height", [](const PipelineOptions& o) { return flag(o.arm_rest_height); }, 0},
      {"stance_com_offset_m", [](const PipelineOptions& o) { return o.stance_com_offset_m; }, 0},
      {"vertical.velocity_leak_s", [](const PipelineOptions& o) { return o.vertical.velocity_leak_s; }, 0},
      {"vertical.height_leak_s", [](const PipelineOptions& o) { return o.vertical.height_leak_s; }, 0},
      {"vertical.zero_velocity_gate", [](const PipelineOptions& o) { return o.vertical.zero_velocity_gate; }, 0},
      {"vertical.off_boards_hold", [](const PipelineOptions& o) { return flag(o.vertical.off_boards_hold); }, 0},
      {"vertical.weight_bias", [](const PipelineOptions& o) { return flag(o.vertical.weight_bias); }, 0},
      {"angular.acc_from_com", [](const PipelineOptions& o) { return flag(o.angular.acc_from_com); }, 1},
      {"angular.highpass_s", [](const PipelineOptions& o) { return o.angular.highpass_s; }, 0},
      {"feet.lift_height_m", [](const PipelineOptions& o) { return o.feet.lift_height_m; }, 0.15},
      {"feet.smoothstep_landing", [](const PipelineOptions& o) { return flag(o.feet.smoothstep_landing); }, 0},
      {"arms.stale_s", [](const PipelineOptions& o) { return o.arms.stale_s; }, std::numeric_limits<double>::max()},
      {"ik_options.weights.angular_momentum_saturation",
       [](const PipelineOptions& o) { return o.ik_options.weights.angular_momentum_saturation; }, kInf},
      {"ik_options.weights.mean", [](const PipelineOptions& o) { return o.ik_options.weights.mean; }, 0},
      {"ik_options.weights.previous", [](const PipelineOptions& o) { return o.ik_options.weights.previous; }, 0},
      {"ik_options.fibonacci.sweeps", [](const PipelineOptions& o) { return o.ik_options.fibonacci.sweeps; }, 1},
  };
  const PipelineOptions published = parse_method("paper_published");
  const PipelineOptions paper_ik = parse_method("paper_ik");
  for (const Setting& s : table) {
    EXPECT_EQ(s.get(published), s.published) << s.name;
    // each is a change: paper_ik keeps forcecap's value
    EXPECT_NE(s.get(paper_ik), s.published) << s.name << " is not a deviation of paper_ik";
  }
  // what the paper keeps on
  EXPECT_TRUE(published.angular_momentum);
  EXPECT_TRUE(published.footskate_cleanup);
  EXPECT_TRUE(published.vertical.decay);
  EXPECT_TRUE(published.angular.decay);
  EXPECT_EQ(published.vertical.board_gap_s, paper_ik.vertical.board_gap_s);  // input conditioning
  EXPECT_EQ(published.vertical.long_gap_s, paper_ik.vertical.long_gap_s);
  EXPECT_EQ(published.ik, PipelineOptions::Ik::kFibonacci);
  EXPECT_EQ(published.hands, PipelineOptions::Hands::kMove);
  EXPECT_TRUE(method_needs_com_nets(published));
  EXPECT_FALSE(method_needs_com_ridge(published));
  // a word after it still modifies it
  EXPECT_FALSE(parse_method("paper_published+no_angmom").angular_momentum);
  EXPECT_EQ(parse_method("paper_published+no_angmom").feet.lift_height_m, 0.15);
}

// the poses at or after t0 s
std::vector<PoseRecord> published_after(const std::vector<PoseRecord>& poses, double t0) {
  std::vector<PoseRecord> out;
  for (const PoseRecord& p : poses)
    if (p.t >= t0) out.push_back(p);
  return out;
}

// A weight shift the shipped models have not seen (its own seed), reconstructed by the paper as
// published with the shipped models: finite, and its MPJPE after the calibration under that of
// the trivial answer, the calibration T-pose (the first reconstructed frame) held throughout.
TEST(PaperPublished, RunsASimulatedSessionAndBeatsTheHeldTPose) {
  constexpr double kCalibrationS = 2.0;
  Scenario scenario;
  scenario.name = "paper_published_test_weight_shift";
  scenario.calibration_s = kCalibrationS;
  MotionSegment shift;
  shift.type = "weight_shift";
  shift.duration = 5.0;
  shift.params["amplitude"] = 0.3;
  shift.params["rate"] = 0.4;
  scenario.motion.push_back(shift);
  scenario.seed = 47;
  const Session session = simulate_scenario(scenario);
  ASSERT_FALSE(session.meta.physics.fell) << session.meta.physics.failure;
  const TrainedModels models =
      load_trained_models(std::filesystem::path(FORCECAP_SOURCE_DATA_DIR) / "models" / "trained");
  ReconstructOptions options;
  options.pipeline = parse_method("paper_published");
  const ReconstructResult r = reconstruct_session(session, models, options);
  ASSERT_FALSE(r.poses.empty());
  for (const PoseRecord& p : r.poses) {
    ASSERT_TRUE(p.qpos.allFinite()) << "t = " << p.t;
    ASSERT_TRUE(p.com.allFinite()) << "t = " << p.t;
    ASSERT_TRUE(p.l.allFinite()) << "t = " << p.t;
  }
  const BodyModel body(make_humanoid(session.meta.subject));
  const BodyModel truth_body(simulated_humanoid(scenario));
  const std::vector<PoseRecord> scored = published_after(r.poses, kCalibrationS);
  ASSERT_GT(scored.size(), 300u);
  std::vector<PoseRecord> held = scored;
  for (PoseRecord& p : held) p.qpos = r.poses.front().qpos;
  const Metrics m = score_poses(truth_body, body, session.truth, scored);
  const Metrics trivial = score_poses(truth_body, body, session.truth, held);
  std::printf("paper_published on an unseen weight shift: MPJPE %.2f cm (T-pose held %.2f), "
              "COM h %.2f v %.2f cm, angles %.1f deg, footskate %.2f cm/s\n",
              m.mpjpe_cm, trivial.mpjpe_cm, m.com_rmse_cm_horizontal, m.com_rmse_cm_vertical,
              m.joint_angle_err_deg, m.footskate_cm_s);
  // measured (gcc release, the shipped models): MPJPE 7.70 cm against 19.72 for the held T-pose;
  // COM h 2.31 and v 5.09 cm, angles 22.1 deg (the T-pose's arms are the error of the held pose)
  EXPECT_LT(m.mpjpe_cm, 0.6 * trivial.mpjpe_cm);
}

}  // namespace
}  // namespace forcecap
