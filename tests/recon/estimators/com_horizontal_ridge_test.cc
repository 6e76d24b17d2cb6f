#include "recon/estimators/com_horizontal_ridge.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "recon/learn/cascor.h"
#include "recon/estimators/com_horizontal_physics.h"
#include "recon/contract/samples.h"
#include "tests/recon/alloc_counter.h"

namespace forcecap {
namespace {

constexpr double kGRidge = 9.81;
constexpr double kComZRidge = 0.95;
constexpr double kWeight = 700.0;

ComRidgeInput still_input(const Eigen::Vector2d& cop) {
  ComRidgeInput in;
  in.cop = cop;
  in.cop_valid = true;
  in.fz_left = 350;
  in.fz_right = 350;
  in.weight_n = kWeight;
  in.zmp_com = cop;
  in.feet_mid = Eigen::Vector2d(0.01, -0.02);
  return in;
}

TEST(ComRidgeFeatures, MovingAveragesFollowTheirClosedForm) {
  ComRidgeParams p;
  ComRidgeFeatures f(p);
  // the first frame starts every average at its COP; a COP step then decays as (1 - alpha)^n
  const Eigen::Vector2d c0(0.0, 0.0), c1(0.04, -0.03);
  f.step(still_input(c0));
  const int n = 37;
  for (int k = 0; k < n; ++k) f.step(still_input(c1));
  const ComRidgeInput in = still_input(c1);
  for (int a = 0; a < 2; ++a) {
    const ComRidgeRow& r = f.rows()[static_cast<std::size_t>(a)];
    EXPECT_NEAR(r[0], c1(a) - in.feet_mid(a), 1e-15);
    for (int i = 0; i < 3; ++i) {
      const double alpha = p.dt / (p.cop_tau_s[static_cast<std::size_t>(i)] + p.dt);
      const double expected = c1(a) + (c0(a) - c1(a)) * std::pow(1 - alpha, n) - in.feet_mid(a);
      EXPECT_NEAR(r[static_cast<std::size_t>(3 + i)], expected, 1e-12) << "axis " << a << " tau " << i;
    }
  }
}

TEST(ComRidgeFeatures, MissingShareSlotsAndSide) {
  ComRidgeParams p;
  ComRidgeFeatures f(p);
  // a foot steps off: the boards carry 420 of 700 N, the left board more
  ComRidgeInput in = still_input(Eigen::Vector2d(0.02, 0.15));
  in.fz_left = 400;
  in.fz_right = 20;
  in.zmp_com = Eigen::Vector2d(0.01, 0.12);
  in.zmp_vel = Eigen::Vector2d(-0.1, 0.2);
  in.hands_valid = true;
  in.hands_mid = Eigen::Vector2d(-0.2, 0.05);
  const int n = 25;
  for (int k = 0; k < n; ++k) f.step(in);
  const double alpha = p.dt / (p.missing_tau_s + p.dt);
  const double u = 0.4 * (1 - std::pow(1 - alpha, n));
  const auto& r = f.rows();
  for (int a = 0; a < 2; ++a) {
    const ComRidgeRow& x = r[static_cast<std::size_t>(a)];
    const double m = in.feet_mid(a);
    EXPECT_NEAR(x[1], in.zmp_com(a) - m, 1e-15);
    EXPECT_NEAR(x[2], in.zmp_vel(a), 1e-15);
    EXPECT_NEAR(x[6], u * (in.cop(a) - m), 1e-12);
    EXPECT_NEAR(x[7], u * in.zmp_vel(a), 1e-12);
    EXPECT_NEAR(x[8], u * (in.zmp_com(a) - m), 1e-12);
    EXPECT_NEAR(x[9], u * (in.hands_mid(a) - m), 1e-12);
  }
  EXPECT_EQ(r[0][10], 1.0);
  EXPECT_NEAR(r[1][10], u, 1e-12);  // the left board carries more: s = +1
  // hands not tracked: the hands' slot takes the ZMP filter's COM
  in.hands_valid = false;
  f.step(in);
  const double u2 = 0.4 + (u - 0.4) * (1 - alpha);
  EXPECT_NEAR(f.rows()[1][9], u2 * (in.zmp_com.y() - in.feet_mid.y()), 1e-12);
}

// Mirror the input left-right (y -> -y about the feet's midpoint, the boards swapped): every y
// feature changes sign and every x feature keeps its value, frame after frame.
TEST(ComRidgeFeatures, MirrorEquivariant) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.1, 0.1), load(0, 400);
  ComRidgeFeatures f({}), g({});
  for (int k = 0; k < 300; ++k) {
    ComRidgeInput in;
    in.cop = Eigen::Vector2d(u(rng), u(rng));
    in.cop_valid = k % 7 != 3;
    in.fz_left = load(rng);
    in.fz_right = k % 11 == 4 ? in.fz_left : load(rng);  // ties too (both boards empty at k % 22 == 4)
    if (k % 22 == 4) in.fz_left = in.fz_right = 0;
    in.weight_n = kWeight;
    in.zmp_com = Eigen::Vector2d(u(rng), u(rng));
    in.zmp_vel = Eigen::Vector2d(u(rng), u(rng));
    in.feet_mid = Eigen::Vector2d(0.03, 0.0);
    in.hands_valid = k % 5 != 0;
    in.hands_mid = Eigen::Vector2d(u(rng), u(rng));
    ComRidgeInput mir = in;
    const auto flip = [](Eigen::Vector2d v) { return Eigen::Vector2d(v.x(), -v.y()); };
    mir.cop = flip(in.cop);
    mir.zmp_com = flip(in.zmp_com);
    mir.zmp_vel = flip(in.zmp_vel);
    mir.hands_mid = flip(in.hands_mid);
    std::swap(mir.fz_left, mir.fz_right);
    const auto a = f.step(in);
    const auto b = g.step(mir);
    for (int i = 0; i < kComRidgeFeatures; ++i) {
      EXPECT_NEAR(a[0][static_cast<std::size_t>(i)], b[0][static_cast<std::size_t>(i)], 1e-15) << "x slot " << i;
      EXPECT_NEAR(a[1][static_cast<std::size_t>(i)], -b[1][static_cast<std::size_t>(i)], 1e-15) << "y slot " << i;
    }
  }
}

TEST(ComRidgeFeatures, RejectsBadParamsAndAllocatesNothing) {
  ComRidgeParams bad;
  bad.cop_tau_s[1] = 0;
  EXPECT_THROW(ComRidgeFeatures{bad}, std::invalid_argument);
  bad = {};
  bad.dt = -1;
  EXPECT_THROW(ComRidgeFeatures{bad}, std::invalid_argument);
  ComRidgeFeatures f({});
  ComRidge model;
  model.rows = 100;
  model.weight[0][1] = 1;
  model.weight[1][1] = 1;
  const ComRidgeInput in = still_input(Eigen::Vector2d(0.01, 0.02));
  const auto before = testing::allocation_count();
  double sum = 0;
  for (int k = 0; k < 1000; ++k) sum += model.predict(f.step(in), in.feet_mid).sum();
  EXPECT_EQ(testing::allocation_count(), before);
  EXPECT_NEAR(sum, 1000 * 0.03, 1e-9);
}

ComRidgeData random_data(const std::array<ComRidgeRow, 2>& w, int n, double noise, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> x(0, 0.1), e(0, noise);
  ComRidgeData d;
  for (int i = 0; i < n; ++i) {
    for (std::size_t a = 0; a < 2; ++a) {
      ComRidgeRow r{};
      for (int k = 0; k < kComRidgeFeatures; ++k) r[static_cast<std::size_t>(k)] = x(rng);
      if (a == 0) r[10] = 1.0;
      double y = e(rng);
      for (int k = 0; k < kComRidgeFeatures; ++k) y += w[a][static_cast<std::size_t>(k)] * r[static_cast<std::size_t>(k)];
      d.rows[a].push_back(r);
      d.targets[a].push_back(y);
    }
  }
  return d;
}

std::array<ComRidgeRow, 2> known_weights() {
  std::array<ComRidgeRow, 2> w{};
  for (int k = 0; k < kComRidgeFeatures; ++k) {
    w[0][static_cast<std::size_t>(k)] = 0.3 * std::sin(k + 1.0);
    w[1][static_cast<std::size_t>(k)] = 0.2 * std::cos(k + 2.0);
  }
  return w;
}

TEST(ComRidgeFit, RecoversAKnownModel) {
  const auto w = known_weights();
  const ComRidgeData d = random_data(w, 2000, 0.0, 5);
  const ComRidge m = fit_com_ridge(d, 1e-12);
  for (std::size_t a = 0; a < 2; ++a)
    for (std::size_t k = 0; k < static_cast<std::size_t>(kComRidgeFeatures); ++k)
      EXPECT_NEAR(m.weight[a][k], w[a][k], 1e-8) << "axis " << a << " slot " << k;
  EXPECT_LT(m.residual_rms, 1e-9);
  EXPECT_EQ(m.rows, 2000);
  // the residual is the RMS of the horizontal error: sqrt(2) times the per-axis noise
  const ComRidge noisy = fit_com_ridge(random_data(w, 20000, 0.01, 6), 1e-12);
  EXPECT_NEAR(noisy.residual_rms, 0.01 * std::sqrt(2.0), 0.0005);
  EXPECT_NEAR(com_ridge_rms(noisy, random_data(w, 20000, 0.0, 7)), 0.0, 0.001);
}

// the static gain: the sum of the weights of slots 0, 1, 3, 4, 5
double gain_of(const ComRidgeRow& w) { return w[0] + w[1] + w[3] + w[4] + w[5]; }

// Constrained to a unit static gain, the fit recovers a model that has one exactly, and on data
// of a model that has not it still returns a gain of exactly 1 (the constraint is a
// reparametrization, not a penalty).
TEST(ComRidgeFit, UnitStaticGainRecoversAUnitGainModel) {
  auto w = known_weights();
  for (auto& r : w) r[0] += 1.0 - gain_of(r);
  const ComRidge m = fit_com_ridge(random_data(w, 2000, 0.0, 5), 1e-12, true);
  for (std::size_t a = 0; a < 2; ++a) {
    for (std::size_t k = 0; k < static_cast<std::size_t>(kComRidgeFeatures); ++k)
      EXPECT_NEAR(m.weight[a][k], w[a][k], 1e-8) << "axis " << a << " slot " << k;
    EXPECT_NEAR(m.static_gain(static_cast<int>(a)), 1.0, 1e-12);
  }
  const auto shrunk = known_weights();
  ASSERT_GT(std::abs(gain_of(shrunk[0]) - 1.0), 0.1);
  const ComRidge c = fit_com_ridge(random_data(shrunk, 2000, 0.01, 6), 1e-3, true);
  const ComRidge u = fit_com_ridge(random_data(shrunk, 2000, 0.01, 6), 1e-3, false);
  for (int a = 0; a < 2; ++a) {
    EXPECT_NEAR(c.static_gain(a), 1.0, 1e-12) << a;
    EXPECT_NEAR(u.static_gain(a), gain_of(shrunk[static_cast<std::size_t>(a)]), 0.02) << a;
  }
  // the unconstrained fit is the least-squares optimum on its own rows
  EXPECT_LE(u.residual_rms, c.residual_rms);
}

// A still body (the COP held at p, the ZMP filter at rest on it, nothing off the boards): the
// model as fitted puts the COM at m + G (p - m); with_unit_static_gain puts it over the COP (plus
// the x intercept), and leaves a unit-gain model as it is.
TEST(ComRidgeFit, UnitStaticGainPutsAStillComOverTheCop) {
  ComRidge m;
  m.weight = known_weights();
  m.rows = 100;
  const ComRidge unit = with_unit_static_gain(m);
  const Eigen::Vector2d mid(0.01, -0.02), p(0.06, 0.03);
  ComRidgeFeatures feats({});
  ComRidgeInput in;
  in.cop = p;
  in.cop_valid = true;
  in.fz_left = in.fz_right = kWeight / 2;
  in.weight_n = kWeight;
  in.zmp_com = p;
  in.zmp_vel.setZero();
  in.feet_mid = mid;
  for (int k = 0; k < 10; ++k) feats.step(in);
  const Eigen::Vector2d fitted = m.predict(feats.rows(), mid), still = unit.predict(feats.rows(), mid);
  for (int a = 0; a < 2; ++a) {
    const double intercept = a == 0 ? m.weight[0][10] : 0.0;
    EXPECT_NEAR(fitted(a), mid(a) + m.static_gain(a) * (p(a) - mid(a)) + intercept, 1e-12) << a;
    EXPECT_NEAR(still(a), p(a) + intercept, 1e-12) << a;
    EXPECT_NEAR(unit.static_gain(a), 1.0, 1e-12) << a;
    // only the slowest average's weight moved
    for (std::size_t k = 0; k < static_cast<std::size_t>(kComRidgeFeatures); ++k) {
      if (k != 5) {
        EXPECT_EQ(unit.weight[static_cast<std::size_t>(a)][k], m.weight[static_cast<std::size_t>(a)][k]);
      }
    }
  }
  const ComRidge again = with_unit_static_gain(unit);
  for (std::size_t a = 0; a < 2; ++a)
    for (std::size_t k = 0; k < static_cast<std::size_t>(kComRidgeFeatures); ++k)
      EXPECT_NEAR(again.weight[a][k], unit.weight[a][k], 1e-15);
}

TEST(ComRidgeFit, RidgeShrinksTheWeights) {
  const ComRidgeData d = random_data(known_weights(), 500, 0.01, 8);
  double prev = std::numeric_limits<double>::infinity();
  for (const double ridge : {1e-6, 1e-2, 1.0, 100.0}) {
    const ComRidge m = fit_com_ridge(d, ridge);
    double norm = 0;
    for (const auto& r : m.weight)
      for (const double v : r) norm += v * v;
    EXPECT_LT(norm, prev) << "ridge " << ridge;
    prev = norm;
  }
}

TEST(ComRidgeFit, RejectsBadData) {
  ComRidgeData d = random_data(known_weights(), 50, 0.0, 9);
  EXPECT_THROW(fit_com_ridge(d, 0.0), std::invalid_argument);
  EXPECT_THROW(fit_com_ridge(d, std::nan("")), std::invalid_argument);
  ComRidgeData few = random_data(known_weights(), kComRidgeFeatures - 1, 0.0, 9);
  EXPECT_THROW(fit_com_ridge(few, 1e-3), std::invalid_argument);
  ComRidgeData odd = d;
  odd.targets[1].pop_back();
  EXPECT_THROW(fit_com_ridge(odd, 1e-3), std::invalid_argument);
  ComRidgeData nan = d;
  nan.rows[0][7][3] = std::nan("");
  try {
    fit_com_ridge(nan, 1e-3);
    FAIL() << "a NaN row was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("row 7"), std::string::npos) << e.what();
  }
}

// The physics the estimator is for: a subject swaying by the inverted pendulum, the COP from the
// ZMP relation p = c - c_z / g c'' plus board noise, at sway frequencies where the ZMP filter
// alone lags (0.3-0.6 Hz). Trained on a sum of two sines, the ridge tracks a held-out sum of two
// other sines better than the ZMP filter and far better than the raw COP.
struct SwayRun {
  ComRidgeData data;
  double zmp_sq = 0, cop_sq = 0, truth_sq = 0;
  Eigen::Vector2d truth_sum = Eigen::Vector2d::Zero();
  int n = 0;
  // RMS error of the best constant answer, the truth's mean
  double constant_rms() const { return std::sqrt(truth_sq / n - (truth_sum / n).squaredNorm()); }
};
SwayRun sway(const std::array<double, 2>& freq_hz, std::uint64_t seed) {
  ComHorizontalPhysicsParams pp;
  ComHorizontalPhysics zmp(pp, Eigen::Vector2d::Zero());
  ComRidgeFeatures feats({});
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, 0.002);
  SwayRun run;
  const double amp = 0.03;
  for (int k = 0; k < 6000; ++k) {
    const double t = k * pp.dt;
    Eigen::Vector2d c(0, 0), acc(0, 0);
    for (int i = 0; i < 2; ++i) {
      const double w = 2 * M_PI * freq_hz[static_cast<std::size_t>(i)];
      const double s = std::sin(w * t + i), sy = std::sin(w * t + 2 * i + 0.5);
      c += Eigen::Vector2d(amp * s, 2 * amp * sy);
      acc -= w * w * Eigen::Vector2d(amp * s, 2 * amp * sy);
    }
    const Eigen::Vector2d p = c - kComZRidge / kGRidge * acc + Eigen::Vector2d(noise(rng), noise(rng));
    // the load splits between the boards by the lateral COP (0.34 m apart)
    const double left = std::clamp(0.5 + p.y() / 0.34, 0.0, 1.0) * kWeight;
    ComHorizontalPhysicsInput pin;
    pin.cop = {Eigen::Vector3d(p.x(), p.y(), kBoardSurfaceHeight), Eigen::Vector3d(p.x(), p.y(), kBoardSurfaceHeight)};
    pin.fz = {left, kWeight - left};
    pin.com_z = kComZRidge;
    zmp.step(pin);
    ComRidgeInput in;
    in.cop = p;
    in.cop_valid = true;
    in.fz_left = left;
    in.fz_right = kWeight - left;
    in.weight_n = kWeight;
    in.zmp_com = zmp.state().c;
    in.zmp_vel = zmp.state().v;
    const auto& rows = feats.step(in);
    if (t < 5) continue;  // the filters settle
    for (std::size_t a = 0; a < 2; ++a) {
      run.data.rows[a].push_back(rows[a]);
      run.data.targets[a].push_back(c(static_cast<Eigen::Index>(a)));
    }
    run.zmp_sq += (zmp.state().c - c).squaredNorm();
    run.cop_sq += (p - c).squaredNorm();
    run.truth_sq += c.squaredNorm();
    run.truth_sum += c;
    ++run.n;
  }
  return run;
}

TEST(ComRidgeFit, BeatsTheZmpFilterOnAHeldOutSway) {
  const SwayRun train = sway({0.3, 0.55}, 11);
  const SwayRun test = sway({0.4, 0.6}, 12);
  const ComRidge m = fit_com_ridge(train.data, 1e-3);
  const double ridge = com_ridge_rms(m, test.data);
  const double zmp = std::sqrt(test.zmp_sq / test.n);
  const double cop = std::sqrt(test.cop_sq / test.n);
  const double constant = test.constant_rms();
  std::printf("held-out sway RMS: ridge %.2f cm, ZMP filter %.2f cm, raw COP %.2f cm, best constant "
              "%.2f cm\n", 100 * ridge, 100 * zmp, 100 * cop, 100 * constant);
  // measured: ridge 0.90 cm, ZMP filter 9.9 cm (it overshoots above 0.3 Hz), raw COP 7.2 cm;
  // thresholds at the measured value plus a third. The best constant (the sway's mean) is off by
  // 6.7 cm: here the ZMP filter and the raw COP are both worse than a constant, the ridge is not
  EXPECT_LT(ridge, 0.25 * constant) << "ridge " << ridge << " constant " << constant;
  EXPECT_LT(ridge, 0.012) << "ridge " << ridge;
  EXPECT_LT(ridge, 0.17 * cop) << "ridge " << ridge << " cop " << cop;
  EXPECT_LT(ridge, 0.12 * zmp) << "ridge " << ridge << " zmp " << zmp;
}

std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("forcecap_ridge_" + std::to_string(::getpid()) + "_" + name);
}

TEST(ComRidgeFile, RoundTripsAndRejectsDamage) {
  ComRidge m = fit_com_ridge(random_data(known_weights(), 200, 0.01, 13), 1e-3);
  m.description = "test model";
  const auto file = temp_file("ok.json");
  save_com_ridge(m, file);
  const ComRidge back = load_com_ridge(file);
  EXPECT_EQ(back.weight, m.weight);
  EXPECT_EQ(back.rows, m.rows);
  EXPECT_EQ(back.ridge, m.ridge);
  EXPECT_EQ(back.residual_rms, m.residual_rms);
  EXPECT_EQ(back.description, "test model");
  EXPECT_EQ(com_ridge_checksum(back), com_ridge_checksum(m));

  nlohmann::json j;
  std::ifstream(file) >> j;
  const auto expect_error = [&](const nlohmann::json& bad, const std::string& what) {
    const auto f = temp_file("bad.json");
    std::ofstream(f) << bad.dump();
    try {
      load_com_ridge(f);
      ADD_FAILURE() << "accepted: " << what;
    } catch (const ModelFileError& e) {
      EXPECT_NE(std::string(e.what()).find(f.string()), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
    std::filesystem::remove(f);
  };
  nlohmann::json edited = j;
  edited["x"][3] = edited["x"][3].get<double>() + 1e-6;
  expect_error(edited, "checksum");
  nlohmann::json short_y = j;
  short_y["y"].erase(0);
  expect_error(short_y, "'y' must hold 11");
  nlohmann::json other = j;
  other["format"] = "forcecap.pose_space";
  expect_error(other, "not a horizontal COM ridge file");
  nlohmann::json old = j;
  old["version"] = 1;
  expect_error(old, "retrain");
  nlohmann::json no_rows = j;
  no_rows.erase("rows");
  expect_error(no_rows, "malformed");
  std::filesystem::remove(file);
  EXPECT_THROW(load_com_ridge(temp_file("missing.json")), ModelFileError);
}

}  // namespace
}  // namespace forcecap
