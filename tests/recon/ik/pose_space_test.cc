#include "recon/ik/pose_space.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <gtest/gtest.h>

#include "recon/learn/cascor.h"
#include "tests/recon/alloc_counter.h"

namespace forcecap {
namespace {

std::vector<std::string> names(int n) {
  std::vector<std::string> v;
  char buf[16];
  for (int i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof buf, "q%d", i);
    v.emplace_back(buf);
  }
  return v;
}

Eigen::MatrixXd gaussian(int rows, int cols, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, 1);
  Eigen::MatrixXd m(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) m(r, c) = g(rng);
  return m;
}

// poses mean + z B^T with B (n_dof x 3) orthonormal and z of standard deviations 1, 0.5, 0.2
Eigen::MatrixXd subspace_poses(int frames, int n_dof, Eigen::MatrixXd* basis, std::uint64_t seed) {
  const Eigen::MatrixXd raw = gaussian(n_dof, 3, seed);
  *basis = Eigen::HouseholderQR<Eigen::MatrixXd>(raw).householderQ() * Eigen::MatrixXd::Identity(n_dof, 3);
  Eigen::MatrixXd z = gaussian(frames, 3, seed + 1);
  z.col(1) *= 0.5;
  z.col(2) *= 0.2;
  const Eigen::RowVectorXd mean = Eigen::RowVectorXd::LinSpaced(n_dof, -0.3, 0.4);
  return (z * basis->transpose()).rowwise() + mean;
}

TEST(PoseSpace, RecoversAKnownThreeDimensionalSubspace) {
  Eigen::MatrixXd basis;
  const Eigen::MatrixXd poses = subspace_poses(500, 12, &basis, 1);
  const PoseSpace space = fit_pose_space(poses, names(12));
  ASSERT_EQ(space.n_kept(), 3);
  // every example is reproduced by its 3 coordinates
  Eigen::VectorXd z(3), q(12);
  double worst = 0;
  for (Eigen::Index r = 0; r < poses.rows(); ++r) {
    pose_project(space, poses.row(r).transpose(), z);
    pose_reconstruct(space, z, q);
    worst = std::max(worst, (q - poses.row(r).transpose()).cwiseAbs().maxCoeff());
  }
  std::printf("3-D subspace: worst reconstruction error %.3e rad\n", worst);
  EXPECT_LT(worst, 1e-10);
  // the kept components span the generating subspace: all principal angles are zero
  const Eigen::VectorXd cosines = Eigen::JacobiSVD<Eigen::MatrixXd>(basis.transpose() * space.components).singularValues();
  EXPECT_NEAR(cosines.minCoeff(), 1.0, 1e-10);
  EXPECT_LT(space.explained.tail(9).sum(), 1e-20);
}

TEST(PoseSpace, VariancesMatchTheCovarianceEigenvalues) {
  // correlated full-rank data
  const Eigen::MatrixXd mix = gaussian(10, 10, 5);
  const Eigen::MatrixXd poses = gaussian(400, 10, 6) * mix;
  PoseSpaceOptions all;
  all.variance_fraction = 1.0;
  const PoseSpace space = fit_pose_space(poses, names(10), all);
  ASSERT_EQ(space.n_kept(), 10);
  // second route: eigenvalues of the sample covariance, in decreasing order
  const Eigen::MatrixXd centred = poses.rowwise() - poses.colwise().mean();
  const Eigen::MatrixXd cov = centred.transpose() * centred / (poses.rows() - 1.0);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  const Eigen::VectorXd eigen_var = eig.eigenvalues().reverse();
  for (int c = 0; c < 10; ++c) EXPECT_NEAR(space.variance(c), eigen_var(c), 1e-10 * eigen_var(0));
  EXPECT_NEAR(space.explained.sum(), 1.0, 1e-12);

  // a space cut to 4 components leaves a squared error equal to the dropped eigenvalues
  PoseSpaceOptions four;
  four.max_components = 4;
  const PoseSpace cut = fit_pose_space(poses, names(10), four);
  ASSERT_EQ(cut.n_kept(), 4);
  Eigen::VectorXd z(4), q(10);
  double sq = 0;
  for (Eigen::Index r = 0; r < poses.rows(); ++r) {
    pose_project(cut, poses.row(r).transpose(), z);
    pose_reconstruct(cut, z, q);
    sq += (q - poses.row(r).transpose()).squaredNorm();
  }
  const double expected = eigen_var.tail(6).sum() * (poses.rows() - 1.0);
  std::printf("4 of 10 components: residual %.6e, dropped eigenvalues give %.6e\n", sq, expected);
  EXPECT_NEAR(sq, expected, 1e-9 * expected);
}

TEST(PoseSpace, KeepsComponentsUpToTheVarianceFraction) {
  const Eigen::MatrixXd mix = gaussian(8, 8, 7);
  const Eigen::MatrixXd poses = gaussian(300, 8, 8) * mix;
  for (double fraction : {0.5, 0.9, 0.99}) {
    PoseSpaceOptions o;
    o.variance_fraction = fraction;
    const PoseSpace space = fit_pose_space(poses, names(8), o);
    const int k = space.n_kept();
    EXPECT_GE(space.explained.head(k).sum(), fraction - 1e-12);
    if (k > 1) {
      EXPECT_LT(space.explained.head(k - 1).sum(), fraction);
    }
    // components are orthonormal and in decreasing order of variance
    EXPECT_LT((space.components.transpose() * space.components -
               Eigen::MatrixXd::Identity(k, k)).cwiseAbs().maxCoeff(), 1e-12);
    for (int c = 1; c < k; ++c) EXPECT_LE(space.variance(c), space.variance(c - 1));
  }
}

TEST(PoseSpace, SaveLoadRoundTripIsExact) {
  Eigen::MatrixXd basis;
  const Eigen::MatrixXd poses = subspace_poses(200, 6, &basis, 9);
  PoseSpaceOptions o;
  o.description = "pose_space_test subspace";
  const PoseSpace space = fit_pose_space(poses, names(6), o);
  const std::filesystem::path file = std::filesystem::path(FORCECAP_TEST_TMP) / "pose_space_rt.json";
  save_pose_space(space, file);
  const PoseSpace back = load_pose_space(file);
  EXPECT_EQ(back.joint_names, space.joint_names);
  EXPECT_EQ(back.description, space.description);
  EXPECT_TRUE((back.mean.array() == space.mean.array()).all());
  ASSERT_EQ(back.n_kept(), space.n_kept());
  EXPECT_TRUE((back.components.array() == space.components.array()).all());
  EXPECT_TRUE((back.variance.array() == space.variance.array()).all());
  EXPECT_TRUE((back.explained.array() == space.explained.array()).all());

  // one changed number is caught by the checksum, naming the file
  nlohmann::json j = pose_space_to_json(space);
  j["mean"][0] = j["mean"][0].get<double>() * (1 + 1e-15) + 1e-300;
  const std::filesystem::path bad = std::filesystem::path(FORCECAP_TEST_TMP) / "pose_space_bad.json";
  write_model_json(j, bad);
  try {
    load_pose_space(bad);
    FAIL() << "tampered pose space loaded";
  } catch (const ModelFileError& e) {
    EXPECT_NE(std::string(e.what()).find("pose_space_bad.json"), std::string::npos);
  }
  nlohmann::json k = pose_space_to_json(space);
  k.erase("components");
  write_model_json(k, bad);
  EXPECT_THROW(load_pose_space(bad), ModelFileError);
}

TEST(PoseSpace, ProjectAndReconstructAllocateNothing) {
  Eigen::MatrixXd basis;
  const Eigen::MatrixXd poses = subspace_poses(200, 20, &basis, 10);
  const PoseSpace space = fit_pose_space(poses, names(20));
  Eigen::VectorXd q = poses.row(7).transpose(), z(space.n_kept()), back(20);
  const long before = testing::allocation_count();
  for (int i = 0; i < 100; ++i) {
    pose_project(space, q, z);
    pose_reconstruct(space, z, back);
  }
  EXPECT_EQ(testing::allocation_count(), before);
  EXPECT_LT((back - q).norm(), 1e-10);
}

TEST(PoseSpace, RejectsBadExamples) {
  EXPECT_THROW(fit_pose_space(Eigen::MatrixXd::Zero(1, 3), names(3)), std::invalid_argument);
  EXPECT_THROW(fit_pose_space(Eigen::MatrixXd::Zero(5, 3), names(2)), std::invalid_argument);
  Eigen::MatrixXd nan = Eigen::MatrixXd::Zero(5, 3);
  nan(2, 1) = std::nan("");
  EXPECT_THROW(fit_pose_space(nan, names(3)), std::invalid_argument);
}

}  // namespace
}  // namespace forcecap
