// forcecap's joint-space Levenberg-Marquardt IK (recon/ik/joint_lm_ik.h): its prior is the
// Gaussian of the examples (checked against the examples' own covariance, eigen-decomposed), its
// solutions stay inside the joint limits when the targets ask for more (some hinge then ends on one), and it lowers the cost it
// minimizes.
#include "recon/ik/joint_lm_ik.h"

#include <cmath>
#include <cstdio>
#include <random>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "recon/body/humanoid.h"
#include "recon/body/kinematics.h"
#include "recon/ik/ik.h"
#include "recon/ik/pose_space.h"
#include "tests/recon/ik/ik_test_helpers.h"

namespace forcecap {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// examples: a mean, 5 correlated directions of 0.1-0.4 rad and 0.01 rad of independent noise
MatrixXd examples(int hinges, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0, 1);
  MatrixXd a(hinges, 5);
  for (Eigen::Index i = 0; i < a.size(); ++i) a.data()[i] = n(rng);
  const VectorXd scale = (VectorXd(5) << 0.4, 0.3, 0.2, 0.15, 0.1).finished();
  MatrixXd x(600, hinges);
  for (int r = 0; r < x.rows(); ++r) {
    VectorXd u(5);
    for (int k = 0; k < 5; ++k) u(k) = scale(k) * n(rng);
    for (int j = 0; j < hinges; ++j) x(r, j) = 0.05 * std::sin(j) + a.row(j).dot(u) / std::sqrt(5.0) + 0.01 * n(rng);
  }
  return x;
}

class JointLmTest : public ::testing::Test {
 protected:
  JointLmTest() : model(make_humanoid(Subject{})), rng(5) {
    data = examples(static_cast<int>(model.humanoid().joints.size()), rng);
    PoseSpaceOptions o;
    o.variance_fraction = 0.97;
    space = fit_pose_space(data, hinge_names(model.humanoid()), o);
  }
  BodyModel model;
  std::mt19937_64 rng;
  MatrixXd data;
  PoseSpace space;
};

TEST_F(JointLmTest, PriorIsTheExamplesGaussian) {
  IkOptions options;
  options.solver = IkOptions::kJointLm;
  options.joint_lm.prior_weight = 1.5;
  options.joint_lm.min_sigma_perp = 1e-3;  // below the noise: the discarded variance governs
  const JointLmModel jm(model, space, options);
  JointLmIk ik(model, space, options);
  // second way: the sample covariance's eigenvectors; the kept ones by their eigenvalues, the
  // rest by the mean of the discarded eigenvalues
  const MatrixXd centred = data.rowwise() - data.colwise().mean();
  const MatrixXd cov = centred.transpose() * centred / static_cast<double>(data.rows() - 1);
  Eigen::SelfAdjointEigenSolver<MatrixXd> eig(cov);
  const int n = space.n_dof();
  const int k = space.n_kept();
  const VectorXd values = eig.eigenvalues().reverse();
  const MatrixXd vectors = eig.eigenvectors().rowwise().reverse();
  const double discarded = values.tail(n - k).mean();
  MatrixXd precision = MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    const double var = i < k ? values(i) : discarded;
    precision += vectors.col(i) * vectors.col(i).transpose() / var;
  }
  std::printf("kept %d of %d, sigma off the space %.4f rad (sqrt of the mean discarded eigenvalue %.4f)\n",
              k, n, jm.sigma_perp, std::sqrt(discarded));
  EXPECT_NEAR(jm.sigma_perp, std::sqrt(discarded), 1e-9);
  std::normal_distribution<double> g(0, 0.2);
  for (int trial = 0; trial < 5; ++trial) {
    VectorXd q = VectorXd::Zero(model.nq());
    q(model.qpos_index("root") + 3) = 1;
    VectorXd d(n);
    for (int j = 0; j < n; ++j) {
      d(j) = g(rng);
      q(model.qpos_index(space.joint_names[static_cast<std::size_t>(j)])) = space.mean(j) + d(j);
    }
    const double expected = 0.5 * 1.5 * 1.5 * d.dot(precision * d);
    EXPECT_NEAR(ik.prior_cost(jm, q), expected, 1e-9 * expected);
  }
}

TEST_F(JointLmTest, StaysInsideTheJointLimits) {
  // targets of a pose with the left knee and elbow bent 0.4 rad past their limits
  const mjModel* m = model.model();
  VectorXd truth = VectorXd::Zero(model.nq());
  truth(model.qpos_index("root") + 2) = model.humanoid().standing_root_height;
  truth(model.qpos_index("root") + 3) = 1;
  for (int j = 0; j < space.n_dof(); ++j) {
    truth(model.qpos_index(space.joint_names[static_cast<std::size_t>(j)])) = space.mean(j);
  }
  for (const char* name : {"lknee", "lelbow"}) {
    const int joint = mj_name2id(m, mjOBJ_JOINT, name);
    ASSERT_TRUE(m->jnt_limited[joint] != 0) << name;
    const double lo = m->jnt_range[2 * joint];
    const double hi = m->jnt_range[2 * joint + 1];
    truth(model.qpos_index(name)) = std::abs(lo) > std::abs(hi) ? hi + 0.4 : lo - 0.4;
  }
  IkOptions options;
  options.solver = IkOptions::kJointLm;
  options.joint_lm.prior_weight = 0.01;
  options.joint_lm.iterations = 10;
  options.weights.mean = 0.01;
  const IkModel ik_model(model, space, options);
  IkSolver ik(ik_model);
  VectorXd start = truth;
  for (const char* name : {"lknee", "lelbow"}) {
    const int joint = mj_name2id(m, mjOBJ_JOINT, name);
    start(model.qpos_index(name)) = 0.5 * (m->jnt_range[2 * joint] + m->jnt_range[2 * joint + 1]);
  }
  ik.reset(ik_model, start);
  IkTargets t = targets_of(model, truth, truth, 1.0 / 60.0);
  const VectorXd q = ik.solve(ik_model, t);
  int at_limit = 0;
  for (int joint = 0; joint < m->njnt; ++joint) {
    if (m->jnt_type[joint] != mjJNT_HINGE || m->jnt_limited[joint] == 0) continue;
    const double v = q(m->jnt_qposadr[joint]);
    EXPECT_GE(v, m->jnt_range[2 * joint] - 1e-12) << mj_id2name(m, mjOBJ_JOINT, joint);
    EXPECT_LE(v, m->jnt_range[2 * joint + 1] + 1e-12) << mj_id2name(m, mjOBJ_JOINT, joint);
    const double gap = std::min(v - m->jnt_range[2 * joint], m->jnt_range[2 * joint + 1] - v);
    if (gap < 1e-9) ++at_limit;
  }
  // the targets pull past the limits: the box is active (other hinges share the reach, so which
  // end on a limit is the solver's choice; measured 2)
  std::printf("hinges on a limit: %d\n", at_limit);
  EXPECT_GE(at_limit, 1);
}

TEST_F(JointLmTest, EachFrameLowersTheCostItMinimizes) {
  IkOptions options;
  options.solver = IkOptions::kJointLm;
  const JointLmModel jm(model, space, options);
  JointLmIk ik(model, space, options);
  std::normal_distribution<double> g(0, 0.1);
  for (int trial = 0; trial < 5; ++trial) {
    VectorXd truth = VectorXd::Zero(model.nq());
    truth(model.qpos_index("root") + 2) = model.humanoid().standing_root_height;
    truth(model.qpos_index("root") + 3) = 1;
    for (int j = 0; j < space.n_dof(); ++j) {
      truth(model.qpos_index(space.joint_names[static_cast<std::size_t>(j)])) = data(trial, j);
    }
    VectorXd previous = truth;
    for (int j = 7; j < model.nq(); ++j) previous(j) += g(rng);
    const IkTargets t = targets_of(model, truth, previous, 1.0 / 60.0);
    VectorXd q = previous;
    ik.solve(jm, t, previous, q);  // sets the frame; the cost of the warm start, then the solve
    VectorXd start = previous;
    const double before = ik.total_cost(jm, start);
    q = previous;
    const double after = ik.solve(jm, t, previous, q);
    EXPECT_NEAR(after, ik.total_cost(jm, q), 1e-9 * after);
    EXPECT_LT(after, 0.2 * before) << trial;
  }
}

}  // namespace
}  // namespace forcecap
