#include "recon/com_vertical.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "tests/recon/alloc_counter.h"

namespace forcecap {
namespace {

constexpr double kMass = 70.0;
constexpr double kG = 9.81;
constexpr double kC0 = 1.0;

// c_z(t) = c0 - A (1 - cos(w t)): the frame's force is the exact mean of m (g + c_z'') over the
// frame it is integrated across, plus 0.8 N white noise (the measured sample-to-sample noise)
double bounce_rmse(const ComVerticalParams& p, double amp, double w, std::uint64_t seed,
                   double* max_err) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.8);
  ComVertical f(p, kMass, kC0);
  const double h = p.dt;
  double se = 0;
  *max_err = 0;
  const int n = 400;
  for (int k = 0; k < n; ++k) {
    const double t0 = k * h, t1 = t0 + h;
    // mean of c'' over [t0, t1] = (c'(t1) - c'(t0)) / h, c' = -A w sin(w t)
    const double mean_acc = (-amp * w * std::sin(w * t1) + amp * w * std::sin(w * t0)) / h;
    f.step(kMass * (kG + mean_acc) + noise(rng));
    const double err = f.state().c - (kC0 - amp * (1 - std::cos(w * t1)));
    se += err * err;
    *max_err = std::max(*max_err, std::abs(err));
  }
  return std::sqrt(se / n);
}

TEST(ComVertical, TracksAnAnalyticBounce) {
  // 10 cm amplitude, 0.5 Hz, two periods (4 s): peak acceleration 0.99 m/s^2, peak speed
  // 0.31 m/s. The acceleration crosses the still band in 32 ms, under the hold time, so the decay
  // never acts and the error is the double-integrated force noise.
  const double amp = 0.10, w = 2 * M_PI * 0.5;
  double worst_rmse = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    double max_err = 0;
    const double rmse = bounce_rmse({}, amp, w, seed, &max_err);
    ComVerticalParams off;
    off.decay = false;
    double max_off = 0;
    EXPECT_DOUBLE_EQ(bounce_rmse(off, amp, w, seed, &max_off), rmse) << "decay acted mid-motion";
    worst_rmse = std::max(worst_rmse, rmse);
  }
  std::printf("bounce, 20 seeds: worst RMSE %.2f mm\n", worst_rmse * 1e3);
  EXPECT_LT(worst_rmse, 0.010);
}

// drift of the height after 10 s at rest with a constant force bias
double bias_drift(bool decay, double bias_n) {
  ComVerticalParams p;
  p.decay = decay;
  ComVertical f(p, kMass, kC0);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.8);
  for (int k = 0; k < 1000; ++k) f.step(kMass * kG + bias_n + noise(rng));
  return std::abs(f.state().c - kC0);
}

TEST(ComVertical, DecayBoundsTheDriftOfAForceBias) {
  // a 2 N bias (0.029 m/s^2, inside the still band): without decay 0.5 a t^2 = 1.43 m in 10 s
  const double on = bias_drift(true, 2.0), off = bias_drift(false, 2.0);
  std::printf("2 N bias, 10 s: drift %.2f mm with decay, %.0f mm without\n", on * 1e3, off * 1e3);
  EXPECT_NEAR(off, 0.5 * (2.0 / kMass) * 10.0 * 10.0, 0.05);
  // with decay the velocity is reset every frame: about bias / m * dt^2 / 2 per frame, 1.5 mm
  EXPECT_LT(on, 0.004);
  EXPECT_GT(off, 100 * on);
}

TEST(ComVertical, StaysPutAtRest) {
  ComVertical f({}, kMass, kC0);
  std::mt19937_64 rng(9);
  std::normal_distribution<double> noise(0.0, 0.8);
  double worst = 0;
  for (int k = 0; k < 6000; ++k) {
    f.step(kMass * kG + noise(rng));
    worst = std::max(worst, std::abs(f.state().c - kC0));
  }
  std::printf("60 s at rest: worst height error %.3f mm\n", worst * 1e3);
  EXPECT_LT(worst, 0.002);
  EXPECT_TRUE(f.state().decaying);
  EXPECT_LT(std::abs(f.state().v), 1e-4);
}

TEST(ComVertical, FreeFallIsExactWithoutDecay) {
  // no board force: c'' = -g exactly, and the filter reproduces c0 - g t^2 / 2
  ComVertical f({}, kMass, kC0);
  for (int k = 0; k < 30; ++k) f.step(0.0);
  const double t = 0.30;
  EXPECT_NEAR(f.state().c, kC0 - 0.5 * kG * t * t, 1e-12);
  EXPECT_NEAR(f.state().v, -kG * t, 1e-12);
  EXPECT_FALSE(f.state().decaying);
}

TEST(ComVertical, RejectsBadSettings) {
  EXPECT_THROW(ComVertical({}, 0.0, 1.0), std::invalid_argument);
  ComVerticalParams p;
  p.dt = 0;
  EXPECT_THROW(ComVertical(p, kMass, 1.0), std::invalid_argument);
}

TEST(ComVertical, NoAllocationPerFrame) {
  ComVertical f({}, kMass, kC0);
  const long before = testing::allocation_count();
  for (int k = 0; k < 10000; ++k) f.step(kMass * kG + std::sin(k * 0.01) * 50);
  EXPECT_EQ(testing::allocation_count() - before, 0);
}

}  // namespace
}  // namespace forcecap
