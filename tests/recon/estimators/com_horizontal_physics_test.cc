#include "recon/estimators/com_horizontal_physics.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "tests/recon/alloc_counter.h"

namespace forcecap {
namespace {

constexpr double kGPhysics = 9.81;
constexpr double kComZ = 0.95;

// each board's COP is the total COP (a common COP: the split does not matter to the estimator)
ComHorizontalPhysicsInput input_at(const Eigen::Vector2d& cop) {
  ComHorizontalPhysicsInput in;
  in.cop = {Eigen::Vector3d(cop.x(), cop.y(), kBoardSurfaceHeight),
            Eigen::Vector3d(cop.x(), cop.y(), kBoardSurfaceHeight)};
  in.fz = {340.0, 350.0};
  in.com_z = kComZ;
  return in;
}

// sway c = A sin(w t) in x and A/2 sin(w t + 1) in y; the COP from the ZMP relation plus white
// COP noise. RMSE of the estimate, of the raw COP as an estimate and of the best constant (the
// truth's mean), over the last 30 s of 40 s.
struct SwayErrors {
  double filter = 0, cop = 0, constant = 0;
};
SwayErrors sway_rmse(const ComHorizontalPhysicsParams& p, double amp, double freq_hz,
                     double noise_m, std::uint64_t seed) {
  const double w = 2 * M_PI * freq_hz;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_m);
  ComHorizontalPhysics f(p, Eigen::Vector2d(0.0, amp / 2 * std::sin(1.0)));
  SwayErrors e;
  int n = 0;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (int k = 1; k <= 4000; ++k) {
    const double t = k * p.dt;
    const Eigen::Vector2d c(amp * std::sin(w * t), amp / 2 * std::sin(w * t + 1));
    // c - c_z / g * c'' with c'' = -w^2 c
    const Eigen::Vector2d cop =
        c * (1 + kComZ * w * w / kGPhysics) + Eigen::Vector2d(noise(rng), noise(rng));
    f.step(input_at(cop));
    if (t > 10.0) {
      e.filter += (f.state().c - c).squaredNorm() / 2;
      e.cop += (cop - c).squaredNorm() / 2;
      e.constant += c.squaredNorm() / 2;
      sum += c;
      ++n;
    }
  }
  e.filter = std::sqrt(e.filter / n);
  e.cop = std::sqrt(e.cop / n);
  e.constant = std::sqrt(e.constant / n - (sum / n).squaredNorm() / 2);
  return e;
}

TEST(ComHorizontalPhysics, TracksASinusoidalSway) {
  // 1 cm sway, 2 mm COP noise; at 0.1 Hz the COP swings 4 % wider than the COM, at 0.2 Hz 15 %,
  // at 0.5 Hz 96 %
  const SwayErrors e01 = sway_rmse({}, 0.01, 0.1, 0.002, 1);
  const SwayErrors e02 = sway_rmse({}, 0.01, 0.2, 0.002, 2);
  const SwayErrors e05 = sway_rmse({}, 0.01, 0.5, 0.002, 3);
  std::printf("sway RMSE (filter / raw COP / best constant): 0.1 Hz %.2f / %.2f / %.2f mm, "
              "0.2 Hz %.2f / %.2f / %.2f mm, 0.5 Hz %.2f / %.2f / %.2f mm\n", e01.filter * 1e3,
              e01.cop * 1e3, e01.constant * 1e3, e02.filter * 1e3, e02.cop * 1e3,
              e02.constant * 1e3, e05.filter * 1e3, e05.cop * 1e3, e05.constant * 1e3);
  // measured 0.61, 1.28 and 7.46 mm
  EXPECT_LT(e01.filter, 0.0010);
  EXPECT_LT(e02.filter, 0.0020);
  EXPECT_LT(e01.filter, 0.5 * e01.cop);
  EXPECT_LT(e02.filter, e02.cop);
  // the sway itself: the best constant is off by A sqrt(5/16) = 5.6 mm; the filter beats it
  EXPECT_LT(e01.filter, 0.2 * e01.constant);
  EXPECT_LT(e02.filter, 0.4 * e02.constant);
  // the causal limit of the right-half-plane zero (see the header): worse than the COP here, and
  // worse than the constant (measured 7.46 against 5.59 mm): the filter alone is no estimate of a
  // sway this fast, which is why the pipeline's default is the ridge it feeds (com_horizontal_ridge)
  EXPECT_LT(e05.filter, 0.012);
}

TEST(ComHorizontalPhysics, QuietStandingStaysAtTheCopMean) {
  // the COP wanders 2 mm (white) around a fixed point; the estimate must stay within a few mm
  const Eigen::Vector2d mean(0.012, -0.004);
  ComHorizontalPhysics f({}, mean + Eigen::Vector2d(0.003, 0.0));
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.002);
  double worst = 0;
  for (int k = 0; k < 3000; ++k) {
    f.step(input_at(mean + Eigen::Vector2d(noise(rng), noise(rng))));
    if (k > 100) worst = std::max(worst, (f.state().c - mean).norm());
  }
  std::printf("quiet standing: worst distance from the COP mean %.2f mm\n", worst * 1e3);
  EXPECT_LT(worst, 0.003);
}

TEST(ComHorizontalPhysics, TotalCopIsLoadWeighted) {
  Eigen::Vector2d cop;
  const std::array<Eigen::Vector3d, 2> cops = {Eigen::Vector3d(0.1, 0.2, 0.05),
                                               Eigen::Vector3d(-0.1, -0.2, 0.05)};
  ASSERT_TRUE(total_cop(cops, {300.0, 100.0}, &cop, 20.0));
  EXPECT_NEAR(cop.x(), (0.1 * 300 - 0.1 * 100) / 400, 1e-15);
  EXPECT_NEAR(cop.y(), (0.2 * 300 - 0.2 * 100) / 400, 1e-15);
  EXPECT_FALSE(total_cop(cops, {5.0, 5.0}, &cop, 20.0));
}

TEST(ComHorizontalPhysics, NoAllocationPerFrame) {
  ComHorizontalPhysics f({}, Eigen::Vector2d::Zero());
  const long before = testing::allocation_count();
  for (int k = 0; k < 10000; ++k) {
    f.step(input_at(Eigen::Vector2d(0.02 * std::sin(k * 0.03), 0.0)));
  }
  EXPECT_EQ(testing::allocation_count() - before, 0);
}

}  // namespace
}  // namespace forcecap
