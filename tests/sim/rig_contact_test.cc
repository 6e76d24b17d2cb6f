// The rig's foot contacts without MuJoCo's no-slip pass (sim/scene.cc, docs/rig.md): a loaded foot
// creeps over the plate by no more than a fraction of a millimetre and does not rock between its
// corner contacts. Both were what the pass removed on a pushed box; the thresholds are measured on
// the humanoid at the default 2 ms step.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "sim/rig.h"
#include "sim/scenario.h"

namespace forcecap {
namespace {

// a still stand and a slow weight shift on the CI board layout, board noise off
Scenario stand_then_shift() {
  Scenario s;
  s.name = "test_contact";
  s.file = "test_contact.yaml";
  s.boards = {{{0.0, 0.17, M_PI / 2}, {0.0, -0.17, -M_PI / 2}}};
  s.calibration_s = 1.0;
  s.seed = 17;
  s.sensors.boards.noise_scale = 0;
  MotionSegment stand;
  stand.type = "quiet_stand";
  stand.duration = 2.0;
  MotionSegment shift;
  shift.type = "weight_shift";
  shift.duration = 2.5;
  shift.params = {{"amplitude", 0.1}, {"rate", 0.4}};  // both feet stay loaded
  s.motion = {stand, shift};
  return s;
}

TEST(RigContact, LoadedFeetNeitherCreepNorRockWithoutNoSlip) {
  const Scenario scenario = stand_then_shift();
  SimulateOptions options;
  options.truth_rate_hz = 1.0 / scenario.timestep;  // one truth row per step
  const Session session = simulate_scenario(scenario, options);
  ASSERT_FALSE(session.meta.physics.fell) << session.meta.physics.failure;
  ASSERT_FALSE(session.meta.physics.foot_slid) << session.meta.physics.failure;
  ASSERT_GT(session.truth.size(), 1000u);

  // creep: each foot stays loaded throughout; its sole centre's horizontal travel from the first row
  const TruthRecord& first = session.truth.front();
  double creep = 0;
  for (const TruthRecord& r : session.truth) {
    ASSERT_TRUE(r.lcontact && r.rcontact) << "t = " << r.t;
    creep = std::max({creep, (r.lfoot - first.lfoot).head<2>().norm(), (r.rfoot - first.rfoot).head<2>().norm()});
  }
  // rocking: the step-to-step second difference of each board's vertical force, RMS, against the
  // force's own excursion about its mean (a rocking foot alternates corners every few steps)
  double jitter_sq = 0, mean = 0, swing_sq = 0;
  const std::size_t n = session.truth.size();
  for (const TruthRecord& r : session.truth) mean += r.lgrf.z() / static_cast<double>(n);
  for (std::size_t i = 1; i + 1 < n; ++i) {
    for (int f = 0; f < 2; ++f) {
      const auto z = [&](std::size_t k) { return f == 0 ? session.truth[k].lgrf.z() : session.truth[k].rgrf.z(); };
      jitter_sq += std::pow(z(i + 1) - 2 * z(i) + z(i - 1), 2) / static_cast<double>(2 * (n - 2));
    }
    swing_sq += std::pow(session.truth[i].lgrf.z() - mean, 2) / static_cast<double>(n - 2);
  }
  const double jitter = std::sqrt(jitter_sq), swing = std::sqrt(swing_sq);
  std::printf("feet creep %.4f mm; vertical GRF second difference %.4f N RMS, left swing %.1f N RMS\n",
              1000 * creep, jitter, swing);
  // measured without the pass 0.196 mm of creep over the 5.5 s (0.006 mm with five no-slip
  // iterations) and 0.167 N of second difference (the same with the pass), while the weight shift
  // swings the left load by 60 N RMS; each threshold the measured value plus 50 %
  EXPECT_LT(creep, 0.0003);
  EXPECT_LT(jitter, 0.25);
  EXPECT_GT(swing, 40.0);
}

}  // namespace
}  // namespace forcecap
