// The Eq. 6 objective: zero cost at the true pose, the closed-form root translation, and every row
// block of the tangent-space Jacobian against central finite differences.
#include "recon/ik/ik_objective.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "recon/body/humanoid.h"
#include "recon/body/kinematics.h"
#include "recon/ik/pose_space.h"
#include "tests/recon/ik/ik_test_helpers.h"

namespace forcecap {
namespace {

using Eigen::VectorXd;

// a random pose: every hinge uniform in the middle half of its range, a tilted root
VectorXd random_pose(const BodyModel& model, std::mt19937_64& rng) {
  const Humanoid& h = model.humanoid();
  VectorXd q = VectorXd::Zero(model.nq());
  std::uniform_real_distribution<double> u(-1, 1);
  q.head<3>() << 0.1 * u(rng), 0.1 * u(rng), h.standing_root_height;
  Eigen::Vector4d quat(1, 0.1 * u(rng), 0.1 * u(rng), 0.3 * u(rng));
  q.segment<4>(3) = quat.normalized();
  for (const HumanoidJoint& j : h.joints) {
    const double mid = 0.5 * (j.lower + j.upper);
    q(model.qpos_index(j.name)) = mid + 0.25 * (j.upper - j.lower) * u(rng);
  }
  return q;
}

// a pose space fitted to random poses, so that the mean rows have something to test
PoseSpace random_space(const BodyModel& model, std::mt19937_64& rng) {
  const Humanoid& h = model.humanoid();
  Eigen::MatrixXd poses(40, static_cast<Eigen::Index>(h.joints.size()));
  for (Eigen::Index r = 0; r < poses.rows(); ++r) {
    const VectorXd q = random_pose(model, rng);
    poses.row(r) = q.tail(poses.cols()).transpose();
  }
  return fit_pose_space(poses, hinge_names(h));
}

// the previous pose: q moved back by a random tangent step of the given size
VectorXd previous_of(const BodyModel& model, const VectorXd& q, double step, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0, 1);
  VectorXd v(model.nv());
  for (Eigen::Index i = 0; i < v.size(); ++i) v(i) = step * n(rng);
  VectorXd q_prev = q;
  qpos_integrate(model, q_prev, v, -1.0);
  return q_prev;
}

// central differences of f (a vector function of the pose) along every tangent direction
template <typename F>
Eigen::MatrixXd central_differences(const BodyModel& model, const VectorXd& q, F f) {
  constexpr double kStep = 1e-6;
  Eigen::MatrixXd j;
  VectorXd dv = VectorXd::Zero(model.nv());
  for (int i = 0; i < model.nv(); ++i) {
    dv.setZero();
    dv(i) = kStep;
    VectorXd plus = q;
    VectorXd minus = q;
    qpos_integrate(model, plus, dv);
    qpos_integrate(model, minus, dv, -1.0);
    const VectorXd fp = f(plus);
    const VectorXd fm = f(minus);
    if (i == 0) j.resize(fp.size(), model.nv());
    j.col(i) = (fp - fm) / (2 * kStep);
  }
  return j;
}

// central differences of the weighted residual along every tangent direction
Eigen::MatrixXd numeric_jacobian(IkObjective& objective, const VectorXd& q) {
  return central_differences(objective.model(), q, [&](const VectorXd& x) -> VectorXd {
    objective.evaluate(x);
    return objective.residual();
  });
}

// default weights with the plain quadratic angular momentum term
IkWeights quadratic_weights() {
  IkWeights w;
  w.angular_momentum_saturation = std::numeric_limits<double>::infinity();
  return w;
}

struct Block {
  const char* name;
  int row;
  int rows;
};

class IkObjectiveTest : public ::testing::Test {
 protected:
  IkObjectiveTest() : model(make_humanoid(Subject{})), rng(20261212), space(random_space(model, rng)) {}

  std::vector<Block> blocks() const {
    return {{"com", IkObjective::kComRow, 3},
            {"linear momentum", IkObjective::kLinearMomentumRow, 3},
            {"angular momentum", IkObjective::kAngularMomentumRow, 3},
            {"sites", IkObjective::kSiteRow, 3 * kIkSiteCount},
            {"previous", IkObjective::kPreviousRow, model.nv()},
            {"mean", IkObjective::kPreviousRow + model.nv(), space.n_dof()}};
  }

  // largest block error of the analytic Jacobian relative to the block's finite-difference norm
  void compare(IkObjective& objective, const VectorXd& q, double tol_exact, double tol_momentum,
               double tol_previous) {
    const Eigen::MatrixXd numeric = numeric_jacobian(objective, q);
    objective.evaluate_with_jacobian(q);
    const Eigen::MatrixXd analytic = objective.jacobian();
    for (const Block& b : blocks()) {
      const Eigen::MatrixXd n = numeric.middleRows(b.row, b.rows);
      const Eigen::MatrixXd a = analytic.middleRows(b.row, b.rows);
      const double rel = (a - n).norm() / std::max(n.norm(), 1e-12);
      std::printf("  %-17s |J - J_fd| / |J_fd| = %.3e (|J_fd| = %.3e)\n", b.name, rel, n.norm());
      const std::string name = b.name;
      const double tol = name.find("momentum") != std::string::npos ? tol_momentum
                         : name == "previous"                      ? tol_previous
                                                                   : tol_exact;
      EXPECT_LT(rel, tol) << b.name;
    }
  }

  BodyModel model;
  std::mt19937_64 rng;
  PoseSpace space;
};

TEST_F(IkObjectiveTest, CostIsZeroAtTheTruePose) {
  IkWeights w;
  w.previous = 0;
  w.mean = 0;
  IkObjective objective(model, space, w);
  for (int trial = 0; trial < 5; ++trial) {
    const VectorXd q = random_pose(model, rng);
    const VectorXd q_prev = previous_of(model, q, 0.02, rng);
    objective.set_frame(targets_of(model, q, q_prev, 1.0 / 60), q_prev);
    const double cost = objective.evaluate(q);
    std::printf("cost at the true pose: %.3e\n", cost);
    EXPECT_LT(cost, 1e-20);
    // a moved pose costs more
    EXPECT_GT(objective.evaluate(previous_of(model, q, 0.01, rng)), 1e-3);
  }
}

TEST_F(IkObjectiveTest, JacobianIsExactAtRest) {
  // at q = q_prev the momentum rows are exactly A / h and the previous rows the identity (the
  // plain quadratic angular momentum term; SaturatedRowsPointDownTheLoss tests the saturated one)
  IkObjective objective(model, space, quadratic_weights());
  for (int trial = 0; trial < 3; ++trial) {
    const VectorXd q = random_pose(model, rng);
    const VectorXd target_pose = random_pose(model, rng);
    objective.set_frame(targets_of(model, target_pose, q, 1.0 / 60), q);
    std::printf("at rest, trial %d:\n", trial);
    compare(objective, q, 1e-6, 1e-6, 1e-6);
  }
}

TEST_F(IkObjectiveTest, JacobianApproximationIsFirstOrderInTheFrameStep) {
  // moving by about 0.02 rad per DOF in one frame: the neglected dA/dq and quaternion terms
  IkObjective objective(model, space, quadratic_weights());
  for (int trial = 0; trial < 3; ++trial) {
    const VectorXd q = random_pose(model, rng);
    const VectorXd q_prev = previous_of(model, q, 0.02, rng);
    const VectorXd target_pose = random_pose(model, rng);
    objective.set_frame(targets_of(model, target_pose, q_prev, 1.0 / 60), q_prev);
    std::printf("moving, trial %d:\n", trial);
    compare(objective, q, 1e-6, 0.1, 0.02);
  }
}

TEST_F(IkObjectiveTest, BestTranslationIsExactAndOptimal) {
  IkObjective objective(model, space, IkWeights{});
  const VectorXd q = random_pose(model, rng);
  const VectorXd q_prev = previous_of(model, q, 0.02, rng);
  const VectorXd truth = random_pose(model, rng);
  objective.set_frame(targets_of(model, truth, q_prev, 1.0 / 60), q_prev);
  objective.evaluate(q);
  const Eigen::Vector3d d = objective.best_translation();
  const double predicted = objective.cost_translated(d);
  // the translated pose evaluated with kinematics costs what the affine model says
  VectorXd moved = q;
  moved.head<3>() += d;
  const double actual = objective.evaluate(moved);
  std::printf("translated cost: predicted %.12e, evaluated %.12e\n", predicted, actual);
  EXPECT_NEAR(predicted, actual, 1e-9 * actual);
  // and no nearby translation does better
  for (int k = 0; k < 3; ++k) {
    for (const double s : {-1e-4, 1e-4}) {
      VectorXd other = moved;
      other(k) += s;
      EXPECT_GT(objective.evaluate(other), actual);
    }
  }
  // and the translation does not change the angular momentum
  objective.evaluate(q);
  const Eigen::Vector3d l0 = objective.residual().segment<3>(IkObjective::kAngularMomentumRow);
  objective.evaluate(moved);
  EXPECT_LT((objective.residual().segment<3>(IkObjective::kAngularMomentumRow) - l0).norm(), 1e-9);
}

TEST_F(IkObjectiveTest, ZeroWeightsDisableTerms) {
  IkObjective objective(model, space, IkWeights{});
  const VectorXd q = random_pose(model, rng);
  const VectorXd q_prev = previous_of(model, q, 0.02, rng);
  IkTargets t = targets_of(model, random_pose(model, rng), q_prev, 1.0 / 60);
  t.angular_momentum_weight = 0;
  t.site_weight[kLeftHand] = 0;
  objective.set_frame(t, q_prev);
  objective.evaluate_with_jacobian(q);
  EXPECT_EQ(objective.residual().segment<3>(IkObjective::kAngularMomentumRow).norm(), 0.0);
  EXPECT_EQ(objective.residual().segment<3>(IkObjective::kSiteRow).norm(), 0.0);
  EXPECT_EQ(objective.jacobian().middleRows<3>(IkObjective::kAngularMomentumRow).norm(), 0.0);
  EXPECT_GT(objective.residual().segment<3>(IkObjective::kSiteRow + 3).norm(), 0.0);
}

// A disabled term's target may hold anything (a hand without tracking carries NaN; a never-set
// target is whatever the memory held): the cost, the residual and the Jacobian are those of the
// same frame with the target at zero, bit for bit. Before, 0 * NaN made the cost NaN and the
// frame's step was refused: a live session started from the T-pose when the heap held a NaN.
TEST_F(IkObjectiveTest, ADisabledTermsTargetDoesNotReachTheCost) {
  IkObjective objective(model, space, IkWeights{});
  const VectorXd q = random_pose(model, rng);
  const VectorXd q_prev = previous_of(model, q, 0.02, rng);
  IkTargets zero = targets_of(model, random_pose(model, rng), q_prev, 1.0 / 60);
  zero.site_weight[kLeftHand] = 0;
  zero.site_weight[kRightHand] = 0;
  zero.com_weight = 0;
  zero.sites[kLeftHand].setZero();
  zero.sites[kRightHand].setZero();
  zero.com.setZero();
  IkTargets garbage = zero;
  garbage.sites[kLeftHand].setConstant(std::numeric_limits<double>::quiet_NaN());
  garbage.sites[kRightHand].setConstant(std::numeric_limits<double>::infinity());
  garbage.com.setConstant(-std::numeric_limits<double>::quiet_NaN());
  objective.set_frame(zero, q_prev);
  const double zero_cost = objective.evaluate_with_jacobian(q);
  const VectorXd zero_residual = objective.residual();
  const Eigen::MatrixXd zero_jacobian = objective.jacobian();
  objective.set_frame(garbage, q_prev);
  const double cost = objective.evaluate_with_jacobian(q);
  ASSERT_TRUE(std::isfinite(cost));
  EXPECT_EQ(cost, zero_cost);
  EXPECT_EQ(objective.residual(), zero_residual);
  EXPECT_EQ(objective.jacobian(), zero_jacobian);
  EXPECT_EQ(objective.evaluate(q), zero_cost);
  // a default target is zero, not unset memory
  const IkTargets fresh;
  for (const Eigen::Vector3d& site : fresh.sites) EXPECT_EQ(site, Eigen::Vector3d::Zero());
}

TEST_F(IkObjectiveTest, AngularMomentumTermIsTheCauchyLoss) {
  // only the angular momentum term: its cost against 0.5 c^2 log(1 + r^2 / c^2) computed from the
  // body's own angular momentum
  IkWeights w;
  w.com = w.linear_momentum = w.hand = w.foot = w.previous = w.mean = 0;
  const VectorXd q = random_pose(model, rng);
  const VectorXd q_prev = previous_of(model, q, 0.02, rng);
  BodyData data(model);
  VectorXd v(model.nv());
  qpos_difference(model, q, q_prev, v);
  set_state(model, data, q, v * 60.0);
  const Eigen::Vector3d l = angular_momentum(model, data);
  for (const double error : {0.01, 0.3, 3.0, 30.0}) {
    IkTargets t = targets_of(model, q, q_prev, 1.0 / 60);
    t.angular_momentum = l + error * Eigen::Vector3d(0.6, -0.8, 0.0);
    const double r2 = std::pow(w.angular_momentum * error, 2);
    const double c = w.angular_momentum * w.angular_momentum_saturation;
    IkObjective objective(model, space, w);
    objective.set_frame(t, q_prev);
    const double cost = objective.evaluate(q);
    const double cauchy = 0.5 * c * c * std::log1p(r2 / (c * c));
    std::printf("L error %5.2f: cost %.9e, cauchy %.9e, quadratic %.9e\n", error, cost, cauchy,
                0.5 * r2);
    EXPECT_NEAR(cost, cauchy, 1e-9 * cauchy) << error;
    // the saturated residual points along the error
    const Eigen::Vector3d r = objective.residual().segment<3>(IkObjective::kAngularMomentumRow);
    EXPECT_NEAR(r.normalized().dot(Eigen::Vector3d(-0.6, 0.8, 0.0)), 1.0, 1e-9) << error;
    // infinite saturation: the plain quadratic
    IkWeights plain = w;
    plain.angular_momentum_saturation = std::numeric_limits<double>::infinity();
    IkObjective quadratic(model, space, plain);
    quadratic.set_frame(t, q_prev);
    EXPECT_NEAR(quadratic.evaluate(q), 0.5 * r2, 1e-9 * r2) << error;
  }
}

TEST_F(IkObjectiveTest, SaturatedRowsPointDownTheLoss) {
  // an angular momentum target 50 saturations away, only that term weighted: the rows are the
  // quadratic rows times the residual's scale s, so J^T r is the exact gradient of the loss
  // (central differences of the cost) times the positive factor s^2 (1 + r^2 / c^2)
  IkWeights w;
  w.com = w.linear_momentum = w.hand = w.foot = w.previous = w.mean = 0;
  w.angular_momentum_saturation = 0.2;
  IkObjective objective(model, space, w);
  const VectorXd q = random_pose(model, rng);
  IkTargets t = targets_of(model, q, q, 1.0 / 60);
  t.angular_momentum += Eigen::Vector3d(4.0, -8.0, 5.0);
  objective.set_frame(t, q);
  IkWeights plain = w;
  plain.angular_momentum_saturation = std::numeric_limits<double>::infinity();
  IkObjective quadratic(model, space, plain);
  quadratic.set_frame(t, q);
  quadratic.evaluate_with_jacobian(q);
  objective.evaluate_with_jacobian(q);
  const int row = IkObjective::kAngularMomentumRow;
  const double u = quadratic.residual().segment<3>(row).squaredNorm();
  const double c = w.angular_momentum * w.angular_momentum_saturation;
  const double scale = std::sqrt(c * c * std::log1p(u / (c * c)) / u);
  EXPECT_NEAR(objective.residual().segment<3>(row).norm(), scale * std::sqrt(u), 1e-12);
  EXPECT_LT((objective.jacobian().middleRows<3>(row) - scale * quadratic.jacobian().middleRows<3>(row))
                .norm(),
            1e-12 * quadratic.jacobian().norm());
  const VectorXd gradient = objective.jacobian().transpose() * objective.residual();
  const VectorXd numeric = central_differences(model, q, [&](const VectorXd& x) -> VectorXd {
                              return VectorXd::Constant(1, objective.evaluate(x));
                            }).transpose();
  const double factor = scale * scale * (1.0 + u / (c * c));
  const double rel = (gradient - factor * numeric).norm() / (factor * numeric.norm());
  std::printf("saturated rows: |J^T r - k g_fd| / |k g_fd| = %.3e (k = %.3f)\n", rel, factor);
  EXPECT_LT(rel, 1e-6);
}

// forcecap's stance prior: its rows are weight (q - rest) on the hinges, so the cost rises by
// 0.5 sum (weight deviation)^2 over the same objective without it (summed here by joint name), and
// their Jacobian is the weighted identity (against central differences)
TEST_F(IkObjectiveTest, StancePriorAddsWeightedHingeDeviations) {
  const IkWeights plain = quadratic_weights();
  IkWeights w = plain;
  w.stance.rest = random_pose(model, rng);
  w.stance.weight = VectorXd::Zero(model.nv());
  std::uniform_real_distribution<double> u(0.5, 3.0);
  for (const HumanoidJoint& j : model.humanoid().joints) w.stance.weight(model.dof_index(j.name)) = u(rng);
  IkObjective with(model, space, w), without(model, space, plain);
  ASSERT_EQ(with.residual_size(), without.residual_size() + model.nv());
  ASSERT_EQ(with.stance_row(), without.residual_size());
  EXPECT_EQ(without.stance_row(), -1);
  for (int trial = 0; trial < 3; ++trial) {
    const VectorXd target = random_pose(model, rng);
    const VectorXd q_prev = previous_of(model, target, 0.02, rng);
    const IkTargets t = targets_of(model, target, q_prev, 1.0 / 60);
    with.set_frame(t, q_prev);
    without.set_frame(t, q_prev);
    const VectorXd q = random_pose(model, rng);
    double expected = 0;
    for (const HumanoidJoint& j : model.humanoid().joints) {
      const double r = w.stance.weight(model.dof_index(j.name)) *
                       (q(model.qpos_index(j.name)) - w.stance.rest(model.qpos_index(j.name)));
      expected += 0.5 * r * r;
    }
    const double extra = with.evaluate(q) - without.evaluate(q);
    std::printf("stance prior cost %.6f, expected %.6f\n", extra, expected);
    EXPECT_NEAR(extra, expected, 1e-9 * std::max(1.0, expected));
    const Eigen::MatrixXd numeric = numeric_jacobian(with, q).middleRows(with.stance_row(), model.nv());
    with.evaluate_with_jacobian(q);
    const Eigen::MatrixXd analytic = with.jacobian().middleRows(with.stance_row(), model.nv());
    EXPECT_LT((analytic - numeric).norm() / numeric.norm(), 1e-6);
  }
  // a weight on the root, a wrong size, a negative weight
  IkWeights root = w;
  root.stance.weight(model.dof_index("root")) = 1;
  EXPECT_THROW(IkObjective(model, space, root), std::invalid_argument);
  IkWeights size = w;
  size.stance.weight = VectorXd::Ones(3);
  EXPECT_THROW(IkObjective(model, space, size), std::invalid_argument);
  IkWeights negative = w;
  negative.stance.weight(model.dof_index(model.humanoid().joints[0].name)) = -1;
  EXPECT_THROW(IkObjective(model, space, negative), std::invalid_argument);
}

// a frame's stance rest (IkTargets::stance_rest, the board-only pose's ankle lean) replaces the
// prior's own: the cost is that of an objective built with it as the rest, and a wrong size throws
TEST_F(IkObjectiveTest, FrameStanceRestReplacesThePriorsRest) {
  IkWeights w = quadratic_weights();
  w.stance.rest = random_pose(model, rng);
  w.stance.weight = VectorXd::Zero(model.nv());
  for (const HumanoidJoint& j : model.humanoid().joints) w.stance.weight(model.dof_index(j.name)) = 2.0;
  IkWeights other = w;
  other.stance.rest = random_pose(model, rng);
  IkObjective with(model, space, w), built(model, space, other);
  const VectorXd target = random_pose(model, rng);
  const VectorXd q_prev = previous_of(model, target, 0.02, rng);
  IkTargets t = targets_of(model, target, q_prev, 1.0 / 60);
  built.set_frame(t, q_prev);
  const VectorXd q = random_pose(model, rng);
  const double own = (with.set_frame(t, q_prev), with.evaluate(q));
  t.stance_rest = &other.stance.rest;
  with.set_frame(t, q_prev);
  EXPECT_NEAR(with.evaluate(q), built.evaluate(q), 1e-12);
  EXPECT_GT(std::abs(own - built.evaluate(q)), 1e-3);  // the two rests differ
  const VectorXd wrong = VectorXd::Zero(3);
  t.stance_rest = &wrong;
  EXPECT_THROW(with.set_frame(t, q_prev), std::invalid_argument);
}

TEST_F(IkObjectiveTest, RejectsBadInput) {
  IkWeights no_saturation;
  no_saturation.angular_momentum_saturation = 0;
  EXPECT_THROW(IkObjective(model, space, no_saturation), std::invalid_argument);
  IkWeights bad;
  bad.com = -1;
  EXPECT_THROW(IkObjective(model, space, bad), std::invalid_argument);
  PoseSpace wrong = space;
  wrong.joint_names[0] = "no_such_joint";
  EXPECT_THROW(IkObjective(model, wrong, IkWeights{}), std::invalid_argument);
  IkObjective objective(model, space, IkWeights{});
  IkTargets t;
  t.dt = 0;
  EXPECT_THROW(objective.set_frame(t, VectorXd::Zero(model.nq())), std::invalid_argument);
  t.dt = 0.01;
  EXPECT_THROW(objective.set_frame(t, VectorXd::Zero(3)), std::invalid_argument);
}

// The solver shortcuts of Gauss-Newton: the Jacobian at the last evaluation is bit for bit that of
// evaluate_with_jacobian; the residual translated without kinematics is that of the translated
// pose evaluated afresh (the saturated angular momentum term on), and so is its Jacobian, which
// the translation does not change; regularizer_gram is J^T J over the regularizer rows (with a
// stance prior); and neither shortcut runs before an evaluation of the frame.
TEST_F(IkObjectiveTest, ShortcutsMatchAFreshEvaluation) {
  IkWeights w;
  w.stance.rest = random_pose(model, rng);
  w.stance.weight = VectorXd::Zero(model.nv());
  for (const HumanoidJoint& j : model.humanoid().joints) w.stance.weight(model.dof_index(j.name)) = 0.7;
  IkObjective objective(model, space, w);
  for (int trial = 0; trial < 3; ++trial) {
    const VectorXd truth = random_pose(model, rng);
    const VectorXd q_prev = previous_of(model, truth, 0.02, rng);
    objective.set_frame(targets_of(model, truth, q_prev, 1.0 / 60), q_prev);
    EXPECT_THROW(objective.jacobian_at_last_evaluation(), std::logic_error);
    EXPECT_THROW(objective.translate_last_evaluation(Eigen::Vector3d::Zero()), std::logic_error);
    const VectorXd q = random_pose(model, rng);
    const double cost = objective.evaluate_with_jacobian(q);
    const Eigen::MatrixXd fresh = objective.jacobian();
    objective.evaluate(q);
    objective.jacobian_at_last_evaluation();
    EXPECT_EQ((objective.jacobian() - fresh).cwiseAbs().maxCoeff(), 0.0);
    // translated: against the translated pose with kinematics
    const Eigen::Vector3d d = objective.best_translation();
    const double predicted = objective.cost_translated(d);
    const double shifted = objective.translate_last_evaluation(d);
    const VectorXd shifted_residual = objective.residual();
    objective.jacobian_at_last_evaluation();
    const Eigen::MatrixXd shifted_jacobian = objective.jacobian();
    VectorXd moved = q;
    moved.segment<3>(model.qpos_index("root")) += d;
    const double actual = objective.evaluate_with_jacobian(moved);
    std::printf("cost %.9e, translated without kinematics %.12e, with %.12e (|d| %.3f m)\n", cost,
                shifted, actual, d.norm());
    EXPECT_LT(actual, cost);
    EXPECT_NEAR(shifted, actual, 1e-12 * actual);
    EXPECT_NEAR(shifted, predicted, 1e-12 * actual);
    EXPECT_LT((shifted_residual - objective.residual()).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((shifted_jacobian - objective.jacobian()).norm(), 1e-9 * objective.jacobian().norm());
    // the regularizer rows' J^T J is the diagonal regularizer_gram
    const auto& jac = objective.jacobian();
    const Eigen::MatrixXd reg = jac.bottomRows(jac.rows() - IkObjective::kPreviousRow);
    const Eigen::MatrixXd gram = reg.transpose() * reg;
    const VectorXd diagonal = objective.regularizer_gram();
    EXPECT_LT((gram - Eigen::MatrixXd(diagonal.asDiagonal())).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_GT(diagonal.minCoeff(), 0.0);
  }
}

}  // namespace
}  // namespace forcecap
