// The vertical COM's rest height (PipelineOptions::arm_rest_height): after the calibration T-pose
// the simulated subject lowers the arms, which lowers the true COM by a few centimetres. The height
// leak toward the arms' standing height must remove that bias; the leak toward the T-pose height
// keeps it.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include <gtest/gtest.h>

#include "recon/pipeline.h"
#include "recon/reconstruct.h"
#include "tests/recon/small_session.h"

namespace forcecap {
namespace {

constexpr double kRestCalibrationS = 3.0;

struct RestFixture {
  Session session;
  TrainedModels models;
};

const RestFixture& rest_fixture() {
  static const std::unique_ptr<RestFixture> f = [] {
    auto out = std::make_unique<RestFixture>();
    out->session = testing::weight_shift_session("pipeline_rest_test_weight_shift", kRestCalibrationS,
                                                 6.0, 0.25, 0.4, 33);
    out->models = testing::small_models(out->session);
    return out;
  }();
  return *f;
}

struct HeightError {
  double mean = 0;  // estimate minus truth, m
  double rmse = 0;  // m
  double truth_drop = 0;  // T-pose truth height minus the truth's mean after the calibration, m
  double held_rmse = 0;   // RMSE of the T-pose truth height held (the calibration's answer), m
  double constant_rmse = 0;  // RMSE of the best constant, the truth's mean (its spread), m
};

// The vertical COM error against the truth over the frames from 1 s after the calibration on.
HeightError height_error(const char* method) {
  const RestFixture& f = rest_fixture();
  ReconstructOptions options;
  options.pipeline = parse_method(method);
  const ReconstructResult r = reconstruct_session(f.session, f.models, options);
  const std::vector<TruthRecord>& truth = f.session.truth;
  HeightError e;
  double sum = 0, sq = 0, tsum = 0, tsq = 0, held_sq = 0;
  int n = 0;
  std::size_t j = 0;
  for (const PoseRecord& p : r.poses) {
    if (p.t < kRestCalibrationS + 1.0) continue;
    while (j + 1 < truth.size() && truth[j + 1].t <= p.t + 1e-9) ++j;
    const double d = p.com.z() - truth[j].com.z();
    sum += d;
    sq += d * d;
    tsum += truth[j].com.z();
    tsq += truth[j].com.z() * truth[j].com.z();
    held_sq += std::pow(truth[j].com.z() - truth.front().com.z(), 2);
    ++n;
  }
  EXPECT_GT(n, 300);
  e.mean = sum / n;
  e.rmse = std::sqrt(sq / n);
  e.truth_drop = truth.front().com.z() - tsum / n;
  e.held_rmse = std::sqrt(held_sq / n);
  e.constant_rmse = std::sqrt(std::max(0.0, tsq / n - std::pow(tsum / n, 2)));
  return e;
}

TEST(PipelineRestHeight, ArmsStandingHeightRemovesTheLoweredArmsBias) {
  // without the height prior, which would replace the rest height while the Move hands are tracked,
  // and without the kinematic height bounds, whose upper bound is the arms' standing height too
  const HeightError arms = height_error("physics_com+no_cleanup+no_height_prior+no_height_bounds");
  const HeightError tpose = height_error("physics_com+no_cleanup+no_height_prior+no_height_bounds+tpose_rest");
  // the simulated subject's COM drops by the lowered arms after the calibration
  EXPECT_GT(arms.truth_drop, 0.02);
  std::printf("drop %.4f arms %.4f %.4f tpose %.4f %.4f; T-pose height held %.4f, best constant %.4f\n",
              arms.truth_drop, arms.mean, arms.rmse, tpose.mean, tpose.rmse, arms.held_rmse,
              arms.constant_rmse);
  // the leak toward the T-pose height holds the estimate above the truth by most of that drop
  EXPECT_GT(tpose.mean, 0.5 * arms.truth_drop);
  // the arms' standing height removes most of it: measured (drop 3.4 cm) 1.5 cm bias and 1.6 cm
  // RMSE, against 3.6 cm and 3.8 cm with the T-pose rest (the IK's pull toward the PCA mean keeps
  // the arms a little raised in this session's own small pose space, a third of whose examples
  // are the T-pose)
  EXPECT_LT(std::abs(arms.mean), 0.5 * tpose.mean);
  EXPECT_LT(arms.rmse, 0.5 * tpose.rmse);
  // the trivial answer, the calibration's T-pose height held, is off by the drop: the arms' rest
  // height must beat it as it beats the T-pose rest (measured 1.6 against 3.4 cm). It does not beat
  // the best constant, the truth's mean (0.35 cm: the weight shift hardly moves the COM's height),
  // which a reconstruction cannot know; its 1.5 cm bias is the IK's raised arms (above; issue 11)
  EXPECT_LT(arms.rmse, 0.6 * arms.held_rmse);
}

}  // namespace
}  // namespace forcecap
