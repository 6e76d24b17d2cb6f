#include "recon/momenta/com_vertical.h"

#include <array>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "tests/recon/alloc_counter.h"

namespace forcecap {
namespace {

constexpr double kVerticalMass = 70.0;
constexpr double kGVertical = 9.81;
constexpr double kC0 = 1.0;

// the filter without leaks, off-board hold, innovation gate or weight bias: Eq. 2 and the paper's
// zero-velocity rule alone, which the analytic trajectories below test exactly
ComVerticalParams pure() {
  ComVerticalParams p;
  p.weight_bias = false;
  p.velocity_leak_s = 0;
  p.height_leak_s = 0;
  p.off_boards_hold = false;
  p.zero_velocity_gate = 0;
  return p;
}

// c_z(t) = c0 - A (1 - cos(w t)): the frame's force is the exact mean of m (g + c_z'') over the
// frame it is integrated across, plus 0.8 N white noise (the measured sample-to-sample noise).
// constant_rmse, when given, receives the RMSE of the best constant answer (the truth's mean).
double bounce_rmse(const ComVerticalParams& p, double amp, double w, std::uint64_t seed,
                   double* max_err, double* constant_rmse = nullptr) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.8);
  ComVertical f(p, kVerticalMass, kC0);
  const double h = p.dt;
  double se = 0, sum_truth = 0, sq_truth = 0;
  *max_err = 0;
  const int n = 400;
  for (int k = 0; k < n; ++k) {
    const double t0 = k * h, t1 = t0 + h;
    // mean of c'' over [t0, t1] = (c'(t1) - c'(t0)) / h, c' = -A w sin(w t)
    const double mean_acc = (-amp * w * std::sin(w * t1) + amp * w * std::sin(w * t0)) / h;
    f.step(kVerticalMass * (kGVertical + mean_acc) + noise(rng));
    const double truth = kC0 - amp * (1 - std::cos(w * t1));
    const double err = f.state().c - truth;
    se += err * err;
    sum_truth += truth;
    sq_truth += truth * truth;
    *max_err = std::max(*max_err, std::abs(err));
  }
  if (constant_rmse != nullptr) *constant_rmse = std::sqrt(sq_truth / n - std::pow(sum_truth / n, 2));
  return std::sqrt(se / n);
}

TEST(ComVertical, TracksAnAnalyticBounce) {
  // 10 cm amplitude, 0.5 Hz, two periods (4 s): peak acceleration 0.99 m/s^2, peak speed
  // 0.31 m/s. The acceleration crosses the still band in 32 ms, under the hold time, so the decay
  // never acts and the error is the double-integrated force noise.
  const double amp = 0.10, w = 2 * M_PI * 0.5;
  double worst_rmse = 0, constant = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    double max_err = 0;
    const double rmse = bounce_rmse(pure(), amp, w, seed, &max_err, &constant);
    ComVerticalParams off = pure();
    off.decay = false;
    double max_off = 0;
    EXPECT_DOUBLE_EQ(bounce_rmse(off, amp, w, seed, &max_off), rmse) << "decay acted mid-motion";
    worst_rmse = std::max(worst_rmse, rmse);
  }
  std::printf("bounce, 20 seeds: worst RMSE %.2f mm; the best constant %.2f mm\n", worst_rmse * 1e3,
              constant * 1e3);
  EXPECT_LT(worst_rmse, 0.010);
  // and far better than the best constant (the truth's mean: A / sqrt(2) over whole periods)
  EXPECT_NEAR(constant, amp / std::sqrt(2.0), 1e-3);
  EXPECT_LT(worst_rmse, 0.2 * constant);
}

// drift of the height after 10 s at rest with a constant force bias
double bias_drift(bool decay, double bias_n) {
  ComVerticalParams p = pure();
  p.decay = decay;
  ComVertical f(p, kVerticalMass, kC0);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.8);
  for (int k = 0; k < 1000; ++k) f.step(kVerticalMass * kGVertical + bias_n + noise(rng));
  return std::abs(f.state().c - kC0);
}

TEST(ComVertical, DecayBoundsTheDriftOfAForceBias) {
  // a 2 N bias (0.029 m/s^2, inside the still band): without decay 0.5 a t^2 = 1.43 m in 10 s
  const double on = bias_drift(true, 2.0), off = bias_drift(false, 2.0);
  std::printf("2 N bias, 10 s: drift %.2f mm with decay, %.0f mm without\n", on * 1e3, off * 1e3);
  EXPECT_NEAR(off, 0.5 * (2.0 / kVerticalMass) * 10.0 * 10.0, 0.05);
  // with decay the velocity is reset every frame, so the height creeps by about bias / m * dt^2 / 2
  // per frame, 1.5 mm, plus the frames the noise lifts |a| over the still band
  EXPECT_LT(on, 0.008);
  EXPECT_GT(off, 100 * on);
}

TEST(ComVertical, StaysPutAtRest) {
  ComVertical f({}, kVerticalMass, kC0);
  std::mt19937_64 rng(9);
  std::normal_distribution<double> noise(0.0, 0.8);
  double worst = 0;
  for (int k = 0; k < 6000; ++k) {
    f.step(kVerticalMass * kGVertical + noise(rng));
    worst = std::max(worst, std::abs(f.state().c - kC0));
  }
  std::printf("60 s at rest: worst height error %.3f mm\n", worst * 1e3);
  EXPECT_LT(worst, 0.002);
  EXPECT_TRUE(f.state().decaying);
  EXPECT_LT(std::abs(f.state().v), 1e-4);
}

TEST(ComVertical, FreeFallIsExactWithoutDecay) {
  // no board force: c'' = -g exactly, and the filter reproduces c0 - g t^2 / 2
  ComVertical f(pure(), kVerticalMass, kC0);
  for (int k = 0; k < 30; ++k) f.step(0.0);
  const double t = 0.30;
  EXPECT_NEAR(f.state().c, kC0 - 0.5 * kGVertical * t * t, 1e-12);
  EXPECT_NEAR(f.state().v, -kGVertical * t, 1e-12);
  EXPECT_FALSE(f.state().decaying);
}

TEST(ComVertical, HeightBoundsStopTheIntegralWithoutSpeedBeyondThem) {
  // free fall from c0 toward a floor 0.1 m below: exact until the bound, then held with v = 0
  ComVertical fall(pure(), kVerticalMass, kC0);
  fall.set_height_bounds(kC0 - 0.1, kC0 + 1.0);
  for (int k = 0; k < 10; ++k) fall.step(0.0);
  EXPECT_NEAR(fall.state().c, kC0 - 0.5 * kGVertical * 0.1 * 0.1, 1e-12);  // 4.9 cm: still inside
  for (int k = 0; k < 20; ++k) fall.step(0.0);
  EXPECT_DOUBLE_EQ(fall.state().c, kC0 - 0.1);
  EXPECT_DOUBLE_EQ(fall.state().v, 0.0);
  // a push upward (1.5 times the weight) against a ceiling 2 cm up: held there, and it leaves the
  // ceiling at once when the push turns into a pull
  ComVertical push(pure(), kVerticalMass, kC0);
  push.set_height_bounds(kC0 - 1.0, kC0 + 0.02);
  for (int k = 0; k < 50; ++k) push.step(1.5 * kVerticalMass * kGVertical);
  EXPECT_DOUBLE_EQ(push.state().c, kC0 + 0.02);
  EXPECT_DOUBLE_EQ(push.state().v, 0.0);
  push.step(0.5 * kVerticalMass * kGVertical);
  EXPECT_NEAR(push.state().c, kC0 + 0.02 - 0.5 * 0.5 * kGVertical * 0.01 * 0.01, 1e-12);
  // reset clears the bounds
  push.reset(kC0);
  for (int k = 0; k < 30; ++k) push.step(0.0);
  EXPECT_NEAR(push.state().c, kC0 - 0.5 * kGVertical * 0.3 * 0.3, 1e-12);
}

TEST(ComVertical, LeaksBoundTheDriftOfABiasAtTheirSteadyState) {
  // with the decay off, a constant bias b reaches v = b tau_v and c - c0 = b tau_v tau_h (the
  // steady state of the two first-order leaks); without leaks it grows as b t^2 / 2. The weight
  // bias state off: it would remove the bias the leaks are tested against
  ComVerticalParams p;
  p.decay = false;
  p.weight_bias = false;
  ComVertical f(p, kVerticalMass, kC0);
  const double bias_n = 2.0, b = bias_n / kVerticalMass;
  for (int k = 0; k < 6000; ++k) f.step(kVerticalMass * kGVertical + bias_n);
  const double expect = b * p.velocity_leak_s * p.height_leak_s;
  std::printf("2 N bias, 60 s, leaks %.1f s / %.1f s: offset %.2f mm, steady state %.2f mm\n",
              p.velocity_leak_s, p.height_leak_s, (f.state().c - kC0) * 1e3, expect * 1e3);
  // the discrete leaks differ from the continuous ones by O(dt / tau), 1 % here
  EXPECT_NEAR(f.state().c - kC0, expect, 0.03 * expect);
  EXPECT_NEAR(f.state().v, b * p.velocity_leak_s, 0.03 * b * p.velocity_leak_s);
}

// height offset after 90 s standing still with the calibrated weight off by `error` (a fraction:
// the boards read (1 - error) of it) and 0.8 N of noise, with the default leaks and rules; the
// worst |offset| over the last 60 s into *worst_late
double weight_error_offset(double error, bool bias_state, double* worst_late, double* bias = nullptr) {
  ComVerticalParams p;
  p.weight_bias = bias_state;
  ComVertical f(p, kVerticalMass, kC0);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 0.8);
  *worst_late = 0;
  for (int k = 0; k < 9000; ++k) {
    f.step(kVerticalMass * kGVertical * (1 - error) + noise(rng));
    if (k >= 3000) *worst_late = std::max(*worst_late, std::abs(f.state().c - kC0));
  }
  if (bias != nullptr) *bias = f.state().bias;
  return f.state().c - kC0;
}

TEST(ComVertical, WeightBiasStateRemovesACalibrationWeightError) {
  for (double error : {0.01, 0.03}) {
    double worst_with = 0, worst_without = 0, bias = 0;
    const double with = weight_error_offset(error, true, &worst_with, &bias);
    const double without = weight_error_offset(error, false, &worst_without);
    // without the state the leaks' steady state b tau_v tau_h, b = error g (the stillness band
    // of 0.05 m/s^2 is under 0.1 m/s^2 = 1 % of g: the zero-velocity rule never fires)
    const double steady = error * kGVertical * 1.0 * 2.0;
    std::printf("weight %.0f %% off, 90 s still: height %.1f mm with the bias state (b %.4f m/s^2, "
                "truth %.4f), %.1f mm without (steady state %.1f mm); worst after 30 s %.2f / %.1f mm\n",
                error * 100, with * 1e3, bias, -error * kGVertical, without * 1e3, -steady * 1e3,
                worst_with * 1e3, worst_without * 1e3);
    EXPECT_NEAR(without, -steady, 0.03 * steady);
    // the bias is the weight error's acceleration, and the height stays within 2 mm of the start
    // after 30 s (measured 0.02 mm for 1 % and 3 %)
    EXPECT_NEAR(bias, -error * kGVertical, 0.005);
    EXPECT_LT(worst_with, 0.002);
    EXPECT_GT(worst_without, 50 * worst_with);
  }
}

TEST(ComVertical, WeightBiasIsNotLearntInMotionOrAGap) {
  // a bounce (1 m/s^2 peak, never steady) and a held total through a reporting gap leave the bias
  // at its start; the same total standing still moves it
  ComVertical f({}, kVerticalMass, kC0);
  for (int k = 0; k < 300; ++k) f.step(kVerticalMass * (kGVertical + std::sin(k * 0.05)));
  EXPECT_FALSE(f.state().steady);
  EXPECT_DOUBLE_EQ(f.state().bias, 0.0);
  for (int k = 1; k <= 100; ++k) f.step(kVerticalMass * kGVertical * 0.98, k);
  EXPECT_DOUBLE_EQ(f.state().bias, 0.0);
  for (int k = 0; k < 100; ++k) f.step(kVerticalMass * kGVertical * 0.98);
  EXPECT_TRUE(f.state().steady);
  EXPECT_LT(f.state().bias, -0.1);
}

TEST(ComVertical, LongGapHoldsTheHeightAndEndsWithoutABlend) {
  // both boards rising at 0.5 m/s^2 when they fall silent for 2 s, then reporting 10 % more load
  // than before: the filter carries on with the total before the gap for long_gap_s, then holds
  // the height with zero velocity, and the gap's end is not blended (the blend of a short gap
  // would add the 10 % over the whole gap, 0.98 m/s^2 for 2 s)
  ComVerticalParams p = pure();
  ComVerticalModel model(p, kVerticalMass);
  ComVerticalData d;
  model.reset(d, kC0);
  const double half = kVerticalMass * kGVertical / 2;
  std::array<double, kNumBoards> fz = {half * 1.05, half * 1.05};
  for (int k = 0; k < 20; ++k) model.step_boards(d, fz, {0.0, 0.0}, k == 0);
  double held = 0;
  for (int k = 1; k <= 200; ++k) {
    const double age = k * p.dt;
    model.step_boards(d, fz, {age, age}, false);
    if (age <= p.long_gap_s) {
      EXPECT_FALSE(d.gap_held) << k;
      held = d.state.c;
    } else {
      EXPECT_TRUE(d.gap_held) << k;
      EXPECT_EQ(d.state.v, 0.0) << k;
      EXPECT_NEAR(d.state.c, held, 1e-12) << k;
    }
  }
  fz = {half * 1.1, half * 1.1};
  model.step_boards(d, fz, {0.001, 0.001}, false);  // still holds the stale load: a gap frame
  model.step_boards(d, fz, {0.002, 0.002}, false);
  EXPECT_FALSE(d.gap_held);
  // one frame of the new load's 0.98 m/s^2 after the hold, nothing of the gap's
  EXPECT_NEAR(d.state.c, held, 1e-3);
  EXPECT_NEAR(d.state.v, 0.1 * kGVertical * p.dt, 1e-9);
}

TEST(ComVertical, ZeroVelocityUpdateLeavesTheHeight) {
  // 0.2 s at 1 m/s^2 up, then zero acceleration: the body coasts at 0.2 m/s, the stillness rule
  // fires 0.05 s later and stops the velocity, but the height must not jump in that frame (a full
  // Kalman update would move it by cov(c, v) / var(v) * v)
  ComVertical f(pure(), kVerticalMass, kC0);
  for (int k = 0; k < 20; ++k) f.step(kVerticalMass * (kGVertical + 1.0));
  const double v_coast = f.state().v;
  EXPECT_NEAR(v_coast, 0.2, 1e-9);
  double prev = f.state().c;
  bool fired = false;
  for (int k = 0; k < 20 && !fired; ++k) {
    f.step(kVerticalMass * kGVertical);
    fired = f.state().decaying;
    // each frame moves the height by at most the coasting speed times the frame
    EXPECT_LE(std::abs(f.state().c - prev), v_coast * 0.01 + 1e-12) << k;
    EXPECT_GE(f.state().c - prev, -1e-12) << k;
    prev = f.state().c;
  }
  EXPECT_TRUE(fired);
  EXPECT_LT(std::abs(f.state().v), 0.01 * v_coast);
}

TEST(ComVertical, GateRefusesAStillnessAtSpeedButNotADrift) {
  // the coast of the test above: 0.2 m/s against a velocity SD of a few mm/s is a motion at
  // constant speed (a squat's peak speed), not a stillness; 2 mm/s of drift is within the gate
  ComVerticalParams p = pure();
  p.zero_velocity_gate = 3;
  for (const double accel : {1.0, 0.01}) {
    ComVertical f(p, kVerticalMass, kC0);
    for (int k = 0; k < 20; ++k) f.step(kVerticalMass * (kGVertical + accel));
    const double v_coast = f.state().v;
    bool fired = false, gated = false;
    for (int k = 0; k < 20; ++k) {
      f.step(kVerticalMass * kGVertical);
      fired = fired || f.state().decaying;
      gated = gated || f.state().gated;
    }
    const double sd = std::sqrt(f.state().cov(1, 1));
    std::printf("coast %.3f m/s, velocity SD %.4f m/s: %s\n", v_coast, sd, fired ? "stopped" : "refused");
    if (accel > 0.5) {
      EXPECT_TRUE(gated);
      EXPECT_FALSE(fired);
      EXPECT_NEAR(f.state().v, v_coast, 1e-9);
    } else {
      EXPECT_TRUE(fired);
      EXPECT_LT(std::abs(f.state().v), 0.01 * v_coast);
    }
  }
}

TEST(ComVertical, ReportingGapIsNoStillness) {
  // a body coasting at 0.2 m/s whose boards fall silent: the held total gives zero acceleration,
  // which must neither start nor continue a stillness while the gap lasts
  ComVertical f(pure(), kVerticalMass, kC0);
  for (int k = 0; k < 20; ++k) f.step(kVerticalMass * (kGVertical + 1.0));
  for (int k = 1; k <= 30; ++k) {
    f.step(kVerticalMass * kGVertical, k);
    EXPECT_FALSE(f.state().decaying) << k;
  }
  EXPECT_NEAR(f.state().v, 0.2, 1e-9);
  // once the boards report again, the still input is a stillness after the hold time
  bool fired = false;
  for (int k = 0; k < 10; ++k) {
    f.step(kVerticalMass * kGVertical, 0);
    fired = fired || f.state().decaying;
  }
  EXPECT_TRUE(fired);
}

TEST(ComVertical, LateCorrectionEqualsTheTrueStream) {
  // a ramp of the force over frames 100..119 that a filter saw held at its start value, then
  // corrected frame by frame once the ramp was known, ends where the filter that saw the ramp
  // ends (no decay, no leaks: both are linear in the inputs)
  ComVerticalParams p = pure();
  p.decay = false;
  ComVertical truth(p, kVerticalMass, kC0), held(p, kVerticalMass, kC0);
  auto force = [](int k) { return k < 100 ? kVerticalMass * kGVertical : kVerticalMass * kGVertical + 3.0 * (k - 99); };
  for (int k = 0; k < 120; ++k) {
    truth.step(force(k));
    held.step(k < 100 ? force(k) : force(99));
  }
  for (int k = 100; k < 120; ++k) held.correct((force(k) - force(99)) / kVerticalMass, 119 - k);
  EXPECT_NEAR(held.state().v, truth.state().v, 1e-12);
  EXPECT_NEAR(held.state().c, truth.state().c, 1e-12);
  EXPECT_GT(std::abs(truth.state().c - kC0), 1e-3);
}

TEST(ComVertical, HoldsTheHeightWhileWeightIsOffTheBoards) {
  // 2 s standing, 1.5 s with 40 % of the weight on the floor beside the boards, 2 s back on
  ComVerticalParams p;
  ComVertical f(p, kVerticalMass, kC0);
  ComVerticalParams no_hold = p;
  no_hold.off_boards_hold = false;
  ComVertical g(no_hold, kVerticalMass, kC0);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.8);
  double worst = 0, worst_g = 0;
  bool flagged = false;
  for (int k = 0; k < 550; ++k) {
    const bool off = k >= 200 && k < 350;
    const double fz = kVerticalMass * kGVertical * (off ? 0.6 : 1.0) + noise(rng);
    f.step(fz);
    g.step(fz);
    // from the rewind on (the 0.2 s before the detection fall as Eq. 2 says)
    if (k > 200 + 21) worst = std::max(worst, std::abs(f.state().c - kC0));
    worst_g = std::max(worst_g, std::abs(g.state().c - kC0));
    if (off && k > 200 + 25) {
      flagged = flagged || f.state().off_boards;
      EXPECT_TRUE(f.state().off_boards) << k;
    }
  }
  std::printf("40 %% of the weight off the boards for 1.5 s: worst %.2f mm held, %.0f mm not\n",
              worst * 1e3, worst_g * 1e3);
  EXPECT_TRUE(flagged);
  // back on the boards for longer than on_boards_s: integrating again
  EXPECT_FALSE(f.state().off_boards);
  // the rewind takes back the 0.2 s of false fall before the detection
  EXPECT_LT(worst, 0.005);
  EXPECT_GT(worst_g, 0.05);
}

TEST(ComVertical, RejectsBadSettings) {
  EXPECT_THROW(ComVertical({}, 0.0, 1.0), std::invalid_argument);
  ComVerticalParams p;
  p.dt = 0;
  EXPECT_THROW(ComVertical(p, kVerticalMass, 1.0), std::invalid_argument);
  ComVerticalParams q;
  q.off_boards_s = kComVerticalHistory * q.dt;
  EXPECT_THROW(ComVertical(q, kVerticalMass, 1.0), std::invalid_argument);
}

TEST(ComVertical, NoAllocationPerFrame) {
  ComVertical f({}, kVerticalMass, kC0);
  const long before = testing::allocation_count();
  for (int k = 0; k < 10000; ++k) f.step(kVerticalMass * kGVertical + std::sin(k * 0.01) * 50);
  EXPECT_EQ(testing::allocation_count() - before, 0);
}

}  // namespace
}  // namespace forcecap
