#include "recon/ik/lm_step.h"

#include <cmath>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "tests/recon/alloc_counter.h"

namespace forcecap {
namespace {

// Runs lm_step on 0.5 |r(x)|^2 until it accepts no step or `iterations` are spent; returns the
// number of accepted steps.
template <typename Residual, typename Jacobian>
int minimize(Residual residual, Jacobian jacobian, Eigen::VectorXd& x, const LmSettings& settings,
             int iterations, double damping = 1e-3) {
  const Eigen::Index n = x.size();
  LmWorkspace workspace(static_cast<int>(n));
  Eigen::MatrixXd hessian(n, n);
  Eigen::VectorXd gradient(n);
  Eigen::VectorXd trial(n);
  double cost = 0.5 * residual(x).squaredNorm();
  int accepted = 0;
  for (int i = 0; i < iterations; ++i) {
    const Eigen::MatrixXd j = jacobian(x);
    hessian = j.transpose() * j;
    gradient = j.transpose() * residual(x);
    const bool ok = lm_step(
        hessian, gradient, settings, workspace, damping, cost,
        [&](const Eigen::VectorXd& step) {
          trial = x + step;
          return 0.5 * residual(trial).squaredNorm();
        },
        [&] { x = trial; });
    if (!ok) break;
    ++accepted;
  }
  return accepted;
}

TEST(LmStep, LinearLeastSquaresReachesTheClosedFormSolution) {
  Eigen::MatrixXd a(6, 3);
  a << 1, 2, 0, -1, 0.5, 3, 2, 1, 1, 0, -2, 1, 4, 0, -1, 1, 1, 1;
  Eigen::VectorXd b(6);
  b << 1, -2, 0.5, 3, 1, -1;
  const Eigen::VectorXd exact = (a.transpose() * a).ldlt().solve(a.transpose() * b);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(3);
  const int accepted = minimize([&](const Eigen::VectorXd& v) -> Eigen::VectorXd { return a * v - b; },
                                [&](const Eigen::VectorXd&) -> Eigen::MatrixXd { return a; }, x,
                                LmSettings{}, 50);
  EXPECT_GE(accepted, 1);
  EXPECT_LT((x - exact).norm(), 1e-8);
}

TEST(LmStep, RosenbrockReachesItsMinimum) {
  // 0.5 |r|^2 with r = (10 (y - x^2), 1 - x): the Rosenbrock function, minimum 0 at (1, 1)
  const auto residual = [](const Eigen::VectorXd& v) -> Eigen::VectorXd {
    return Eigen::Vector2d(10 * (v(1) - v(0) * v(0)), 1 - v(0));
  };
  const auto jacobian = [](const Eigen::VectorXd& v) -> Eigen::MatrixXd {
    Eigen::Matrix2d j;
    j << -20 * v(0), 10, -1, 0;
    return j;
  };
  Eigen::VectorXd x(2);
  x << -1.2, 1.0;
  LmSettings settings;
  settings.max_retries = 10;
  minimize(residual, jacobian, x, settings, 200);
  EXPECT_NEAR(x(0), 1.0, 1e-6);
  EXPECT_NEAR(x(1), 1.0, 1e-6);
}

TEST(LmStep, DampingFallsByThreeOnAcceptAndRisesByFourOnReject) {
  const Eigen::MatrixXd hessian = Eigen::MatrixXd::Identity(2, 2);
  const Eigen::VectorXd gradient = Eigen::VectorXd::Ones(2);
  LmWorkspace workspace(2);
  LmSettings settings;
  settings.max_retries = 2;
  settings.min_damping = 1e-7;
  settings.max_damping = 1.0;
  double damping = 0.3;
  double cost = 1.0;
  int trials = 0;
  // every trial is worse: three trials, damping 0.3 -> 1.2 capped to 1 -> 1 -> 1
  EXPECT_FALSE(lm_step(
      hessian, gradient, settings, workspace, damping, cost,
      [&](const Eigen::VectorXd&) { ++trials; return 2.0; }, [] { FAIL(); }));
  EXPECT_EQ(trials, 3);
  EXPECT_EQ(damping, 1.0);
  EXPECT_EQ(cost, 1.0);
  // the first trial is better: accepted, the cost taken, damping / 3
  bool called = false;
  EXPECT_TRUE(lm_step(
      hessian, gradient, settings, workspace, damping, cost,
      [&](const Eigen::VectorXd& step) {
        // (I + 1 (1 + 1e-9) I) d = -g
        EXPECT_NEAR(step(0), -1.0 / (2.0 + 1e-9), 1e-15);
        return 0.5;
      },
      [&] { called = true; }));
  EXPECT_TRUE(called);
  EXPECT_EQ(cost, 0.5);
  EXPECT_EQ(damping, 1.0 / 3.0);
  // the damping floor
  damping = 1e-7;
  lm_step(hessian, gradient, settings, workspace, damping, cost,
          [](const Eigen::VectorXd&) { return 0.0; }, [] {});
  EXPECT_EQ(damping, 1e-7);
}

TEST(LmStep, RequireFactorizationRejectsAFailedCholesky) {
  // a negative definite matrix stays negative definite under Marquardt damping
  const Eigen::MatrixXd hessian = -Eigen::MatrixXd::Identity(2, 2);
  const Eigen::VectorXd gradient = Eigen::VectorXd::Ones(2);
  LmWorkspace workspace(2);
  LmSettings settings;
  settings.max_retries = 1;
  double damping = 1e-3;
  double cost = 1.0;
  EXPECT_FALSE(lm_damped_solve(hessian, gradient, damping, workspace));
  settings.require_factorization = true;
  int trials = 0;
  EXPECT_FALSE(lm_step(
      hessian, gradient, settings, workspace, damping, cost,
      [&](const Eigen::VectorXd&) { ++trials; return 0.0; }, [] {}));
  EXPECT_EQ(trials, 2);  // every trial is still evaluated
  settings.require_factorization = false;
  EXPECT_TRUE(lm_step(hessian, gradient, settings, workspace, damping, cost,
                      [](const Eigen::VectorXd&) { return 0.0; }, [] {}));
}

TEST(LmStep, AllocatesNothing) {
  Eigen::MatrixXd hessian = Eigen::MatrixXd::Identity(8, 8);
  const Eigen::VectorXd gradient = Eigen::VectorXd::Ones(8);
  LmWorkspace workspace(8);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(8);
  Eigen::VectorXd trial = x;
  double damping = 1e-3;
  double cost = 100.0;
  const long before = testing::allocation_count();
  lm_step(
      hessian, gradient, LmSettings{}, workspace, damping, cost,
      [&](const Eigen::VectorXd& step) {
        trial = x + step;
        return trial.squaredNorm();
      },
      [&] { x = trial; });
  EXPECT_EQ(testing::allocation_count() - before, 0);
  EXPECT_LT(cost, 100.0);
}

}  // namespace
}  // namespace forcecap
