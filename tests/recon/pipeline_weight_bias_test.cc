// The vertical COM with a calibrated weight that is off by 1 % and 3 % (issue 13: 700.5 N against
// a true 693.2 N held the vertical COM 20 cm low for 90 s): forcecap's weight bias state
// (ComVerticalParams::weight_bias) against the filter without it, on a simulated quiet stand.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "recon/pipeline.h"
#include "recon/reconstruct.h"
#include "sim/rig.h"
#include "sim/scenario.h"
#include "tests/recon/small_session.h"

namespace forcecap {
namespace {

constexpr double kBiasCalibrationS = 3.0;
constexpr double kBiasStandS = 30.0;

struct BiasFixture {
  Session session;
  TrainedModels models;
  Calibration calibration;
};

const BiasFixture& bias_fixture() {
  static const std::unique_ptr<BiasFixture> f = [] {
    auto out = std::make_unique<BiasFixture>();
    Scenario scenario;
    scenario.name = "pipeline_weight_bias_quiet_stand";
    scenario.calibration_s = kBiasCalibrationS;
    MotionSegment stand;
    stand.type = "quiet_stand";
    stand.duration = kBiasStandS;
    stand.params["sway_cm"] = 1.0;
    scenario.motion.push_back(stand);
    scenario.seed = 41;
    out->session = simulate_scenario(scenario);
    out->models = testing::small_models(out->session);
    out->calibration = calibrate_session(out->session, ReconstructOptions{});
    return out;
  }();
  return *f;
}

// vertical COM error against the truth from `from_s` on: RMS and worst, m
struct VerticalError {
  double rms = 0;
  double worst = 0;
};

VerticalError vertical_error(double weight_error, bool bias_state, const char* method, double from_s) {
  const BiasFixture& f = bias_fixture();
  Calibration cal = f.calibration;
  cal.weight_n *= 1 + weight_error;
  cal.mass_kg *= 1 + weight_error;
  Session s = f.session;
  s.meta.calibration_json = calibration_to_json(cal);
  ReconstructOptions options;
  options.pipeline = parse_method(method);
  options.pipeline.vertical.weight_bias = bias_state;
  const ReconstructResult r = reconstruct_session(s, f.models, options);
  const std::vector<TruthRecord>& truth = s.truth;
  VerticalError e;
  double se = 0;
  int n = 0;
  std::size_t j = 0;
  for (const PoseRecord& p : r.poses) {
    while (j + 1 < truth.size() && truth[j + 1].t <= p.t + 1e-9) ++j;
    if (p.t < from_s) continue;
    const double d = p.com.z() - truth[j].com.z();
    se += d * d;
    e.worst = std::max(e.worst, std::abs(d));
    ++n;
  }
  e.rms = std::sqrt(se / std::max(1, n));
  return e;
}

TEST(PipelineWeightBias, CalibrationWeightErrorIsEstimatedAway) {
  // after 10 s of standing (the bias state converges in about 1 s, the leaks then take the height
  // back with their 2 s time constant)
  const double from = kBiasCalibrationS + 10.0;
  for (const char* method : {"forcecap+no_hands", "forcecap"}) {
    const VerticalError exact = vertical_error(0.0, true, method, from);
    for (double error : {0.01, 0.03}) {
      const VerticalError with = vertical_error(error, true, method, from);
      const VerticalError without = vertical_error(error, false, method, from);
      std::printf("%s, weight %.0f %% high: vertical COM RMSE %.2f cm (worst %.2f) with the bias "
                  "state, %.2f cm (worst %.2f) without; exact weight %.2f cm (worst %.2f)\n",
                  method, error * 100, with.rms * 100, with.worst * 100, without.rms * 100,
                  without.worst * 100, exact.rms * 100, exact.worst * 100);
      // measured: the bias state leaves the error of the exact weight (no_hands 0.21 cm RMSE with
      // 1 % and 3 %, as exact; forcecap 0.03 cm), where without it no_hands is 19.9 and 57.2 cm
      // low (the 20 cm for 1 %) and forcecap, whose height prior from the Move hands pulls
      // back, 2.7 and 7.7 cm
      EXPECT_LT(with.rms, exact.rms + 0.002) << method << " " << error;
      EXPECT_LT(with.worst, exact.worst + 0.005) << method << " " << error;
      EXPECT_GT(without.rms, 20 * with.rms) << method << " " << error;
    }
  }
}

}  // namespace
}  // namespace forcecap
