// The vertical COM (docs/algorithms.md, "Vertical COM") on four short simulated motions in which the
// hands do what the height prior's features read badly: both hands overhead, the hands hanging
// down, a squat with the arms raised overhead, and a bow (the trunk flexed forward). Each runs
// through the rig on the nominal body (variation off) and the shipped models; the reconstruction's vertical COM must
// beat the trivial answer (the calibrated standing height held) and stay under a measured
// threshold, and with both hands overhead it must not stand more than a few centimetres above the
// truth (the prior alone put it 15 cm too high on the real held-out clips).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "recon/contract/data_paths.h"
#include "recon/pipeline.h"
#include "recon/reconstruct.h"
#include "sim/rig.h"
#include "sim/scenario.h"

namespace forcecap {
namespace {

constexpr double kCalibrationS = 3.0;

// One motion segment after the calibration T-pose and a second of quiet standing.
Session simulate_motion(const std::string& name, MotionSegment motion, std::uint64_t seed) {
  Scenario scenario;
  scenario.name = name;
  scenario.calibration_s = kCalibrationS;
  MotionSegment stand;
  stand.type = "quiet_stand";
  stand.duration = 1.0;
  scenario.motion.push_back(stand);
  scenario.motion.push_back(std::move(motion));
  scenario.seed = seed;
  // the nominal body: what is tested is the response to the hands, not the standing height's
  // offset on a body the reconstruction does not know (on seed 41's varied body the calibrated
  // standing height alone is 1.7 cm under the truth's)
  scenario.variation.enabled = false;
  return simulate_scenario(scenario);
}

MotionSegment segment(const char* type, double duration, std::map<std::string, double> params,
                      std::map<std::string, std::string> words) {
  MotionSegment s;
  s.type = type;
  s.duration = duration;
  s.params = std::move(params);
  s.text = std::move(words);
  return s;
}

// The shipped models, loaded once per test process, and each motion simulated the first time a
// test scores it: ctest runs every test in a process of its own, so a test simulates only its own
// motion (all four in each process were three quarters of the file's time, two minutes of the
// sanitizer stage).
const TrainedModels& height_models() {
  static const TrainedModels m = load_trained_models(data_dir() / "models" / "trained");
  return m;
}

Session simulate_named(const std::string& motion) {
  if (motion == "hands_overhead")
    return simulate_motion("height_test_hands_overhead", segment("reach", 6.0, {{"rate", 0.2}}, {{"side", "both"}}), 41);
  if (motion == "hands_down")
    return simulate_motion("height_test_hands_down", segment("quiet_stand", 6.0, {}, {}), 42);
  if (motion == "squat_arms_up")
    return simulate_motion(
        "height_test_squat_arms_up", segment("squat", 6.0, {{"depth", 0.25}, {"rate", 0.3}}, {{"arms", "up"}}), 43);
  if (motion == "bow")
    return simulate_motion(
        "height_test_bow", segment("lean", 6.0, {{"amplitude", 25.0}, {"rate", 0.2}}, {{"direction", "forward"}}), 44);
  throw std::invalid_argument("pipeline_height_test: no motion named '" + motion + "'");
}

const Session& motion_session(const std::string& motion) {
  static std::map<std::string, Session> sessions;
  auto it = sessions.find(motion);
  if (it == sessions.end()) it = sessions.emplace(motion, simulate_named(motion)).first;
  return it->second;
}

struct HeightScore {
  double rmse = 0;          // vertical COM RMSE, m
  double worst_high = 0;    // largest estimate minus truth, m
  double standing_rmse = 0; // RMSE of the calibrated standing height held, m
  double truth_range = 0;   // the truth's highest minus lowest COM height, m
};

// Scored as forcecap evaluate scores: every frame from the end of the calibration on, against the
// nearest truth record.
HeightScore score(const std::string& motion, const char* method) {
  const Session& session = motion_session(motion);
  ReconstructOptions options;
  options.pipeline = parse_method(method);
  const ReconstructResult r = reconstruct_session(session, height_models(), options);
  const double standing = r.poses.front().com.z();
  HeightScore s;
  double sq = 0, standing_sq = 0, lo = 1e9, hi = -1e9;
  long n = 0;
  std::size_t j = 0;
  const std::vector<TruthRecord>& truth = session.truth;
  for (const PoseRecord& p : r.poses) {
    if (p.t < kCalibrationS) continue;
    while (j + 1 < truth.size() && std::abs(truth[j + 1].t - p.t) <= std::abs(truth[j].t - p.t)) ++j;
    const double z = truth[j].com.z();
    sq += std::pow(p.com.z() - z, 2);
    standing_sq += std::pow(standing - z, 2);
    s.worst_high = std::max(s.worst_high, p.com.z() - z);
    lo = std::min(lo, z);
    hi = std::max(hi, z);
    ++n;
  }
  EXPECT_GT(n, 500) << motion;
  s.rmse = std::sqrt(sq / n);
  s.standing_rmse = std::sqrt(standing_sq / n);
  s.truth_range = hi - lo;
  std::printf("%-15s %-28s RMSE %.2f cm, worst high %.2f cm; standing height held %.2f cm; truth range %.2f cm\n",
              motion.c_str(), method, 100 * s.rmse, 100 * s.worst_high, 100 * s.standing_rmse,
              100 * s.truth_range);
  return s;
}

TEST(PipelineHeight, HandsOverheadDoNotLiftTheCom) {
  const HeightScore s = score("hands_overhead", "paper_ik");
  // the arms overhead lift the true COM a few centimetres
  EXPECT_GT(s.truth_range, 0.03);
  // measured: RMSE 1.26 cm, at most 0.35 cm above the truth, against 2.10 cm for the standing
  // height held
  EXPECT_LT(s.rmse, 0.016);
  EXPECT_LT(s.worst_high, 0.015);
  EXPECT_LT(s.rmse, 0.7 * s.standing_rmse);
}

TEST(PipelineHeight, HandsDown) {
  const HeightScore s = score("hands_down", "paper_ik");
  // measured: 0.26 cm against 2.88 cm for the standing height held (the arms come down from the
  // calibration's T-pose)
  EXPECT_LT(s.rmse, 0.005);
  EXPECT_LT(s.rmse, 0.5 * s.standing_rmse);
}

TEST(PipelineHeight, SquatWithArmsRaised) {
  const HeightScore s = score("squat_arms_up", "paper_ik");
  const HeightScore unbounded = score("squat_arms_up", "paper_ik+no_height_bounds");
  EXPECT_GT(s.truth_range, 0.15);
  // measured: 2.86 cm against 13.39 cm for the standing height held
  EXPECT_LT(s.rmse, 0.036);
  EXPECT_LT(s.rmse, 0.5 * s.standing_rmse);
  EXPECT_LE(s.rmse, unbounded.rmse + 1e-4);
}

TEST(PipelineHeight, Bow) {
  const HeightScore s = score("bow", "paper_ik");
  EXPECT_GT(s.truth_range, 0.02);
  // measured: 0.30 cm against 3.19 cm for the standing height held
  EXPECT_LT(s.rmse, 0.005);
  EXPECT_LT(s.rmse, 0.5 * s.standing_rmse);
}

}  // namespace
}  // namespace forcecap
