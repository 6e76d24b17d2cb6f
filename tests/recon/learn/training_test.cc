// Tests of the training data and the model files: the COM sequences line up with the truth one
// frame back, the pose examples are truth poses, and the same sessions give the same bytes, also
// when Eigen's cache sizes are another machine's (its product blocking pinned).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "recon/learn/training.h"
#include "sim/rig.h"
#include "sim/scenario.h"

namespace forcecap {
namespace {

namespace fs = std::filesystem;

Session short_session(std::uint64_t seed = 5) {
  Scenario scenario;
  scenario.name = "training_test_squat";
  scenario.calibration_s = 2.5;
  MotionSegment squat;
  squat.type = "squat";
  squat.duration = 3.0;
  scenario.motion.push_back(squat);
  scenario.seed = seed;
  scenario.sensors.imu.enabled = true;
  return simulate_scenario(scenario);
}

std::string read_all(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TrainingOptions small_options() {
  TrainingOptions o;
  o.com.cascor.max_hidden = 2;
  o.com.cascor.pool_size = 2;
  o.com.cascor.candidate_epochs = 30;
  o.arms.cascor = o.com.cascor;
  o.pose_examples_s = 3;
  return o;
}

TEST(TrainingTest, SequencesFollowTheTruthOneFrameBack) {
  const Session s = short_session();
  const TrainingSet set = build_training_set({s}, small_options());
  ASSERT_EQ(set.com.size(), 1u);
  const ComSequence& seq = set.com[0];
  ASSERT_GT(seq.loads.size(), 400u);
  // frame k is at k / 100 s from the first board sample (t = 0); its COM is the truth at k - 1
  for (std::size_t k = 1; k < seq.com.size(); k += 37) {
    const double t = static_cast<double>(k - 1) * 0.01;
    const TruthRecord* nearest = &s.truth.front();
    for (const TruthRecord& r : s.truth)
      if (std::abs(r.t - t) < std::abs(nearest->t - t)) nearest = &r;
    EXPECT_EQ((seq.com[k] - nearest->com).norm(), 0.0) << k;
  }
  // the total load of a frame is the body weight within the force noise while standing still
  double total = 0;
  for (double v : seq.loads[100]) total += v;
  EXPECT_NEAR(total, seq.body_weight_n, 0.02 * seq.body_weight_n);
  // 3 s of example poses at 100 Hz, each a row of hinge angles of some truth record
  EXPECT_EQ(set.poses.rows(), 300);
  EXPECT_EQ(static_cast<std::size_t>(set.poses.cols()), set.joint_names.size());
  EXPECT_EQ(set.arms.size(), 2u);
  // the ridge's rows: one per frame and axis; the targets are the truth at the frame itself,
  // relative to the calibrated feet's midpoint, and the intercept slot of x is 1
  ASSERT_EQ(set.com_ridge.size(), 1u);
  const ComRidgeData& rd = set.com_ridge[0];
  ASSERT_EQ(rd.rows[0].size(), seq.loads.size());
  ASSERT_EQ(rd.targets[1].size(), seq.loads.size());
  for (std::size_t k = 1; k + 1 < rd.targets[0].size(); k += 53) {
    EXPECT_EQ(rd.rows[0][k][10], 1.0);
    // standing in the T-pose (the first 2 s), the COM is within 1 cm of the feet's midpoint
    if (k < 200) {
      EXPECT_LT(std::hypot(rd.targets[0][k], rd.targets[1][k]), 0.01) << k;
    }
  }
  // frame k of the ridge is the truth at k (the nets' is at k - 1): the same steps, one frame
  // apart, during the squat
  for (std::size_t k = 260; k + 1 < seq.com.size(); k += 41) {
    for (int a = 0; a < 2; ++a) {
      const double step = rd.targets[static_cast<std::size_t>(a)][k] - rd.targets[static_cast<std::size_t>(a)][k - 1];
      EXPECT_NEAR(step, seq.com[k + 1](a) - seq.com[k](a), 1e-12) << k;
    }
  }
}

// Eigen sizes the blocks of a product's sums from the cache sizes it reads off the processor, so
// the same product gives other bits on a processor with other caches; pinned, it gives the same
// bits whatever the caches are.
TEST(TrainingTest, PinnedEigenBlockingMakesProductsIndependentOfTheCaches) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::MatrixXd a(200, 3000), b(3000, 50);
  for (Eigen::Index i = 0; i < a.size(); ++i) a.data()[i] = u(rng);
  for (Eigen::Index i = 0; i < b.size(); ++i) b.data()[i] = u(rng);
  const auto product = [&](std::ptrdiff_t l1, std::ptrdiff_t l2, std::ptrdiff_t l3, bool pin) {
    Eigen::setCpuCacheSizes(l1, l2, l3);  // a machine with these caches
    if (pin) pin_eigen_blocking();
    const Eigen::MatrixXd c = a * b;
    return c;
  };
  const auto same_bits = [](const Eigen::MatrixXd& x, const Eigen::MatrixXd& y) {
    return std::memcmp(x.data(), y.data(), sizeof(double) * static_cast<std::size_t>(x.size())) == 0;
  };
  // the two machines of session 22's finding (the first has the pinned caches), and a small one
  const std::ptrdiff_t kib = 1024, mib = 1024 * kib;
  const auto& [l1, l2, l3] = kEigenBlockingCaches;
  const Eigen::MatrixXd old_machine = product(l1, l2, l3, false);
  const Eigen::MatrixXd new_machine = product(48 * kib, 1 * mib, 508 * mib, false);
  const Eigen::MatrixXd small = product(16 * kib, 256 * kib, 4 * mib, false);
  EXPECT_FALSE(same_bits(old_machine, new_machine));  // the finding: other caches, other bits
  EXPECT_FALSE(same_bits(small, new_machine));
  EXPECT_LT((old_machine - new_machine).cwiseAbs().maxCoeff(), 1e-11);  // rounding, no more
  const Eigen::MatrixXd pinned_new = product(48 * kib, 1 * mib, 508 * mib, true);
  const Eigen::MatrixXd pinned_small = product(16 * kib, 256 * kib, 4 * mib, true);
  EXPECT_TRUE(same_bits(pinned_new, pinned_small));
  EXPECT_TRUE(same_bits(pinned_new, old_machine));  // the pinned sizes are those of the first
  EXPECT_EQ(Eigen::l1CacheSize(), kEigenBlockingCaches[0]);
  EXPECT_EQ(Eigen::l2CacheSize(), kEigenBlockingCaches[1]);
  EXPECT_EQ(Eigen::l3CacheSize(), kEigenBlockingCaches[2]);
}

TEST(TrainingTest, SameSessionsGiveSameBytes) {
  // two sessions: the Wiimote arm nets hold one out per hand to choose their gain
  const std::vector<Session> sessions = {short_session(5), short_session(6)};
  const TrainingOptions options = small_options();
  const fs::path a = fs::path(FORCECAP_TEST_TMP) / "training_a";
  const fs::path b = fs::path(FORCECAP_TEST_TMP) / "training_b";
  fs::remove_all(a);
  fs::remove_all(b);
  write_trained_models(train_models(build_training_set(sessions, options), options), a);
  // the second time on a machine with other caches: train_models pins Eigen's blocking
  Eigen::setCpuCacheSizes(16 * 1024, 256 * 1024, 4 * 1024 * 1024);
  write_trained_models(train_models(build_training_set(sessions, options), options), b);
  EXPECT_EQ(Eigen::l1CacheSize(), kEigenBlockingCaches[0]);
  for (const char* name :
       {"com_nets.json", "com_ridge.json", "pose_space.json", "arm_nets.json", "manifest.json"}) {
    ASSERT_TRUE(fs::exists(a / name)) << name;
    EXPECT_EQ(read_all(a / name), read_all(b / name)) << name;
  }
  const nlohmann::json manifest = nlohmann::json::parse(read_all(a / "manifest.json"));
  EXPECT_EQ(manifest["training_set"][0]["scenario"], "training_test_squat");
  EXPECT_EQ(manifest["training_set"][0]["seed"], 5);
  // the files load back and match the manifest's checksums
  const TrainedModels loaded = load_trained_models(a);
  EXPECT_EQ(manifest["files"]["pose_space.json"], pose_space_checksum(loaded.pose_space));
  EXPECT_EQ(manifest["files"]["com_nets.json"]["x"], cascor_checksum(loaded.com_nets.net[0]));
  ASSERT_TRUE(loaded.com_ridge.has_value());
  EXPECT_EQ(manifest["files"]["com_ridge.json"], com_ridge_checksum(*loaded.com_ridge));
  // each session's held-out error is in the manifest
  EXPECT_EQ(manifest["options"]["com_ridge"]["held_out_rms_m"].size(), 1u);
  // the ridge is fitted as it comes (the estimator makes its static gain 1 at run time), and the
  // manifest says so
  EXPECT_EQ(manifest["options"]["com_ridge"]["unit_static_gain"], false);
  EXPECT_NEAR(with_unit_static_gain(*loaded.com_ridge).static_gain(0), 1.0, 1e-12);
  EXPECT_NEAR(with_unit_static_gain(*loaded.com_ridge).static_gain(1), 1.0, 1e-12);
}

}  // namespace
}  // namespace forcecap
