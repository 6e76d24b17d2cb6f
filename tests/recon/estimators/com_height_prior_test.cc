// The COM height prior (recon/estimators/com_height_prior.h): its features against hand-computed values, the
// ridge fit against a known linear model, the clamp, the file round trip and its errors, and in
// closed loop, a prior trained on one simulated squat session lowering the vertical COM error on
// another one.
#include "recon/estimators/com_height_prior.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "recon/learn/cascor.h"
#include "recon/reconstruct.h"
#include "recon/learn/training.h"
#include "sim/rig.h"
#include "sim/scenario.h"

namespace forcecap {
namespace {

namespace fs = std::filesystem;

TEST(HeightPrior, FeaturesByHand) {
  // hands at (0.3, 0.2, 1.0) and (0.3, -0.2, 0.8), feet at (0, +-0.15) (midpoint 0, facing +x),
  // body height 2 m: shoulders at (0, +-0.26), arm 0.76 m
  const Eigen::Vector3d left(0.3, 0.2, 1.0), right(0.3, -0.2, 0.8);
  const Eigen::Vector2d lfoot(0, 0.15), rfoot(0, -0.15);
  const HeightFeatures f = height_prior_features(left, right, lfoot, rfoot, 2.0);
  const double d = std::sqrt(0.3 * 0.3 + 0.2 * 0.2);
  EXPECT_DOUBLE_EQ(f[0], 1.0);
  EXPECT_DOUBLE_EQ(f[1], 0.4);
  EXPECT_DOUBLE_EQ(f[2], 0.5);
  EXPECT_DOUBLE_EQ(f[3], 0.16);
  EXPECT_NEAR(f[4], 2 * d / 2.0, 1e-15);
  EXPECT_NEAR(f[5], 0.4 / 2.0, 1e-15);
  // each hand from its own shoulder: 0.3 forward, 0.06 inward
  const double e2 = 0.3 * 0.3 + 0.06 * 0.06, arm = 0.38 * 2.0;
  const double s_l = (1.0 + std::sqrt(arm * arm - e2)) / 2.0, s_r = (0.8 + std::sqrt(arm * arm - e2)) / 2.0;
  EXPECT_NEAR(f[6], s_r, 1e-15);
  EXPECT_NEAR(f[7], s_l, 1e-15);
  // then every product b_i b_j, i <= j, in order
  std::size_t k = 1 + kHeightPriorBase;
  for (int i = 1; i <= kHeightPriorBase; ++i)
    for (int j = i; j <= kHeightPriorBase; ++j, ++k)
      EXPECT_DOUBLE_EQ(f[k], f[static_cast<std::size_t>(i)] * f[static_cast<std::size_t>(j)]) << i << " " << j;
  EXPECT_EQ(k, static_cast<std::size_t>(kHeightPriorFeatures));
  // a hand beyond the arm's reach counts as a straight arm reaching out (no square root of < 0)
  const HeightFeatures far = height_prior_features(Eigen::Vector3d(1.5, 0.2, 1.2), right, lfoot, rfoot, 2.0);
  EXPECT_NEAR(far[6], 1.2 / 2.0, 1e-15);
  // the mirror image (hands swapped and reflected, feet reflected) gives the same features
  const auto mirror = [](Eigen::Vector3d v) { return Eigen::Vector3d(v.x(), -v.y(), v.z()); };
  const HeightFeatures g = height_prior_features(mirror(right), mirror(left), Eigen::Vector2d(0, 0.15),
                                                 Eigen::Vector2d(0, -0.15), 2.0);
  for (int i = 0; i < kHeightPriorFeatures; ++i)
    EXPECT_NEAR(f[static_cast<std::size_t>(i)], g[static_cast<std::size_t>(i)], 1e-15) << i;
  // and so does a turn of the whole scene about the vertical (nothing depends on the heading)
  const Eigen::Rotation2Dd turn(0.7);
  const auto rot3 = [&](Eigen::Vector3d v) {
    const Eigen::Vector2d xy = turn * v.head<2>();
    return Eigen::Vector3d(xy.x(), xy.y(), v.z());
  };
  const HeightFeatures r = height_prior_features(rot3(left), rot3(right), turn * lfoot, turn * rfoot, 2.0);
  for (int i = 0; i < kHeightPriorFeatures; ++i)
    EXPECT_NEAR(f[static_cast<std::size_t>(i)], r[static_cast<std::size_t>(i)], 1e-14) << i;
  // both feet at one point (one board under both): the shoulders stand above it, no NaN
  const HeightFeatures one = height_prior_features(left, right, Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 0), 2.0);
  for (const double v : one) EXPECT_TRUE(std::isfinite(v));
  EXPECT_THROW(height_prior_features(left, right, lfoot, rfoot, 0.0), std::invalid_argument);
}

std::vector<HeightFeatures> random_rows(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.2, 1.2);
  std::vector<HeightFeatures> rows;
  for (int i = 0; i < n; ++i) {
    const double lo = u(rng), hi = lo + 0.3 * u(rng);
    const std::array<double, kHeightPriorBase> b = {lo, hi, lo * lo, u(rng), 0.5 * u(rng), lo + 0.3 * u(rng),
                                                    hi + 0.3 * u(rng)};
    HeightFeatures f{};
    std::size_t k = 0;
    f[k++] = 1.0;
    for (const double v : b) f[k++] = v;
    // the products drawn independently: the fit must not rely on them being products
    for (; k < f.size(); ++k) f[k] = u(rng) * u(rng);
    rows.push_back(f);
  }
  return rows;
}

TEST(HeightPrior, FitRecoversAKnownLinearModel) {
  HeightFeatures w{};
  for (int i = 0; i < kHeightPriorFeatures; ++i) w[static_cast<std::size_t>(i)] = 0.3 * std::sin(1.0 + i);
  const std::vector<HeightFeatures> x = random_rows(500, 3);
  std::vector<double> y;
  for (const HeightFeatures& f : x) {
    double v = 0;
    for (int i = 0; i < kHeightPriorFeatures; ++i) v += w[static_cast<std::size_t>(i)] * f[static_cast<std::size_t>(i)];
    y.push_back(v);
  }
  const HeightPrior p = fit_height_prior(x, y, 0.0);
  for (int i = 0; i < kHeightPriorFeatures; ++i) EXPECT_NEAR(p.weight[static_cast<std::size_t>(i)], w[static_cast<std::size_t>(i)], 1e-8) << i;
  EXPECT_LT(p.residual_rms, 1e-10);
  EXPECT_EQ(p.rows, 500);
  // predictions inside the training range are the model's, scaled by the body height
  EXPECT_NEAR(p.predict(x[7], 1.8), 1.8 * y[7], 1e-9);

  // ridge shrinks the slopes, never the intercept: a constant target gives a constant prior
  const std::vector<double> flat(x.size(), 0.57);
  const HeightPrior c = fit_height_prior(x, flat, 1e-3);
  EXPECT_NEAR(c.weight[0], 0.57, 1e-9);
  for (int i = 1; i < kHeightPriorFeatures; ++i) EXPECT_NEAR(c.weight[static_cast<std::size_t>(i)], 0.0, 1e-9) << i;
  double slope_small = 0, slope_large = 0;
  const HeightPrior a = fit_height_prior(x, y, 1e-4), b = fit_height_prior(x, y, 1e-1);
  for (int i = 1; i < kHeightPriorFeatures; ++i) {
    slope_small += a.weight[static_cast<std::size_t>(i)] * a.weight[static_cast<std::size_t>(i)];
    slope_large += b.weight[static_cast<std::size_t>(i)] * b.weight[static_cast<std::size_t>(i)];
  }
  EXPECT_LT(slope_large, slope_small);
}

TEST(HeightPrior, ClampsFeaturesToTheTrainingRange) {
  const std::vector<HeightFeatures> x = random_rows(200, 4);
  std::vector<double> y;
  for (const HeightFeatures& f : x) y.push_back(0.3 + 0.5 * f[1] - 0.4 * f[3] + 0.2 * f[4]);
  const HeightPrior p = fit_height_prior(x, y, 0.0);
  // a hand far below anything seen: the quadratic term would extrapolate, the clamp holds it
  HeightFeatures out = x[0];
  out[1] = -3.0;
  out[3] = 9.0;
  HeightFeatures edge = x[0];
  edge[1] = p.feature_min[1];
  edge[3] = p.feature_max[3];
  EXPECT_DOUBLE_EQ(p.predict(out, 1.7), p.predict(edge, 1.7));
}

TEST(HeightPrior, FileRoundTripAndErrors) {
  const std::vector<HeightFeatures> x = random_rows(50, 5);
  std::vector<double> y;
  for (const HeightFeatures& f : x) y.push_back(0.2 + 0.6 * f[1]);
  HeightPrior p = fit_height_prior(x, y, 1e-4);
  p.description = "test prior";
  const fs::path dir = fs::path(FORCECAP_TEST_TMP) / "height_prior_test";
  fs::create_directories(dir);
  const fs::path file = dir / "com_height_prior.json";
  save_height_prior(p, file);
  const HeightPrior q = load_height_prior(file);
  EXPECT_EQ(height_prior_checksum(q), height_prior_checksum(p));
  EXPECT_EQ(q.description, "test prior");
  for (int i = 0; i < kHeightPriorFeatures; ++i) EXPECT_EQ(q.weight[static_cast<std::size_t>(i)], p.weight[static_cast<std::size_t>(i)]);

  // an edited number breaks the checksum, a cut file the JSON; both name the file
  std::ifstream in(file);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const fs::path edited = dir / "edited.json";
  {
    std::string t = text;
    const std::size_t at = t.find("\"ridge\": ");
    ASSERT_NE(at, std::string::npos);
    t.replace(at, 9, "\"ridge\": 7");
    std::ofstream(edited) << t;
  }
  const fs::path cut = dir / "cut.json";
  std::ofstream(cut) << text.substr(0, text.size() / 2);
  for (const fs::path& bad : {edited, cut, dir / "missing.json"}) {
    try {
      load_height_prior(bad);
      ADD_FAILURE() << bad;
    } catch (const ModelFileError& e) {
      EXPECT_NE(std::string(e.what()).find(bad.filename().string()), std::string::npos) << e.what();
    }
  }
  // an older file (version 1: six features, version 2: eight linear ones) says to retrain
  for (const char* old_version : {"1", "2"}) {
    std::string t = text;
    const std::size_t at = t.find("\"version\": 3");
    ASSERT_NE(at, std::string::npos);
    t.replace(at, 12, std::string("\"version\": ") + old_version);
    const fs::path old = dir / "old.json";
    std::ofstream(old) << t;
    try {
      load_height_prior(old);
      ADD_FAILURE() << "version " << old_version << " accepted";
    } catch (const ModelFileError& e) {
      EXPECT_NE(std::string(e.what()).find("retrain"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(fit_height_prior(random_rows(3, 1), {1, 2, 3}, 0), std::invalid_argument);
  EXPECT_THROW(fit_height_prior(x, std::vector<double>(x.size(), std::nan("")), 0), std::invalid_argument);
  EXPECT_THROW(fit_height_prior(x, y, -1), std::invalid_argument);
}

Session squat_session(const char* name, double depth, double rate, std::uint64_t seed) {
  Scenario s;
  s.name = name;
  s.calibration_s = 2.0;
  MotionSegment squat;
  squat.type = "squat";
  squat.duration = 8;
  squat.params["depth"] = depth;
  squat.params["rate"] = rate;
  s.motion.push_back(squat);
  MotionSegment stand;
  stand.type = "quiet_stand";
  stand.duration = 2;
  s.motion.push_back(stand);
  s.seed = seed;
  return simulate_scenario(s);
}

TEST(HeightPrior, TrainedOnOneSquatHelpsAnother) {
  const Session train = squat_session("height_prior_test_train", 0.25, 0.4, 41);
  const Session test = squat_session("height_prior_test_held_out", 0.18, 0.3, 42);
  TrainingOptions options;
  options.train_arm_nets = false;
  options.com.cascor.max_hidden = 2;
  options.com.cascor.pool_size = 2;
  options.com.cascor.candidate_epochs = 40;
  const TrainedSet trained = train_models(build_training_set({train}, options), options);
  ASSERT_TRUE(trained.height_prior.has_value());
  TrainedModels models;
  models.com_nets = trained.com_nets;
  models.pose_space = trained.pose_space;
  models.height_prior = trained.height_prior;

  auto vertical_rmse = [&](const char* method) {
    ReconstructOptions ro;
    ro.pipeline = parse_method(method);
    const ReconstructResult r = reconstruct_session(test, models, ro);
    double sq = 0;
    int n = 0;
    std::size_t j = 0;
    for (const PoseRecord& p : r.poses) {
      if (p.t < 2.5) continue;
      while (j + 1 < test.truth.size() && test.truth[j + 1].t <= p.t + 1e-9) ++j;
      const double d = p.com.z() - test.truth[j].com.z();
      sq += d * d;
      ++n;
    }
    return std::sqrt(sq / n);
  };
  const double with = vertical_rmse("physics_com+no_cleanup");
  const double without = vertical_rmse("physics_com+no_cleanup+no_height_prior");
  // the trivial answers over the same frames: the standing height of the calibration held (the
  // truth's first height), and the best constant (the truth's mean, not known to a reconstruction)
  double sum = 0, sq = 0, held_sq = 0;
  int n = 0;
  for (const TruthRecord& tr : test.truth) {
    if (tr.t < 2.5) continue;
    sum += tr.com.z();
    sq += tr.com.z() * tr.com.z();
    held_sq += std::pow(tr.com.z() - test.truth.front().com.z(), 2);
    ++n;
  }
  const double held = std::sqrt(held_sq / n), constant = std::sqrt(sq / n - std::pow(sum / n, 2));
  std::printf("held-out squat: vertical COM RMSE %.2f cm with the prior, %.2f cm without; the "
              "standing height held %.2f cm, the best constant %.2f cm\n", 100 * with,
              100 * without, 100 * held, 100 * constant);
  // measured 0.89 cm with the prior (1.35 with the linear eight features, 1.55 with the six of
  // session 3), 10.4 cm without; with body variation on (issue 11) the two squats are two
  // different bodies: 3.09 cm with the prior, 9.88 without, the best constant 5.98, the standing
  // height held 10.91
  // the prior must at least halve the error
  EXPECT_LT(with, 0.5 * without);
  // and beat both trivial answers with margin
  EXPECT_LT(with, 0.65 * constant);
  EXPECT_LT(with, 0.4 * held);
}

// The T-pose standing on feet at (0, +-0.1), as the pipeline's initial pose.
Eigen::VectorXd tpose(const BodyModel& body) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(body.nq());
  const int root = body.qpos_index("root");
  q(root + 2) = body.humanoid().standing_root_height;
  q(root + 3) = 1.0;
  q(body.qpos_index("lshoulder_x")) = M_PI / 2;
  q(body.qpos_index("rshoulder_x")) = -M_PI / 2;
  return q;
}

TEST(HeightTarget, KinematicBoundsHoldForAStandingBodyWithItsArmsOverhead) {
  const BodyModel body(make_humanoid(Subject{}));
  const Eigen::VectorXd q0 = tpose(body);
  BodyData data(body);
  set_state(body, data, q0);
  const double tpose_com = com(body, data).z();
  const double standing = tpose_com - 0.02;  // the pipeline's soft-knee stance offset
  // a prior that always says 0.9 H: far above any standing COM
  HeightPrior high;
  high.weight[0] = 0.9;
  high.feature_min.fill(-1e9);
  high.feature_max.fill(1e9);
  high.rows = kHeightPriorFeatures;
  const std::array<Eigen::Vector2d, 2> feet = {Eigen::Vector2d(0, 0.1), Eigen::Vector2d(0, -0.1)};
  HeightTargetOptions options;
  const HeightTargetModel model(body, q0, options, high, standing, body.humanoid().subject.height, feet);
  HeightTargetOptions off = options;
  off.bounds = false;
  const HeightTargetModel unbounded(body, q0, off, high, standing, body.humanoid().subject.height, feet);

  // the same body standing (2 cm lower, the stance offset) with both arms raised to 170 degrees,
  // elbows straight: its COM and its Move spheres by forward kinematics
  Eigen::VectorXd up = q0;
  up(body.qpos_index("root") + 2) -= 0.02;
  up(body.qpos_index("lshoulder_x")) = 170 * M_PI / 180;
  up(body.qpos_index("rshoulder_x")) = -170 * M_PI / 180;
  set_state(body, data, up);
  const double up_com = com(body, data).z();
  const Eigen::Vector3d lhand = site_position(body, data, body.site("lhand_move"));
  const Eigen::Vector3d rhand = site_position(body, data, body.site("rhand_move"));
  const double reach = (lhand - site_position(body, data, body.site("kin_lshoulder"))).norm();
  HeightTargetData scratch(body, q0);
  const HeightTarget t = model.step(body, scratch, &lhand, &rhand, up);
  // the prior's 0.9 H stops at the standing height with those arms plus the margin
  EXPECT_NEAR(unbounded.step(body, scratch, &lhand, &rhand, up).height_m, 0.9 * body.humanoid().subject.height, 1e-12);
  EXPECT_NEAR(t.upper_m, up_com + options.upper_margin_m, 1e-9);
  EXPECT_DOUBLE_EQ(t.height_m, t.upper_m);
  EXPECT_GT(up_com - standing, 0.02);  // raised arms lift the standing COM
  // the hands are within reach of an upright body only: the lower bound lies under the true COM by
  // the margin and what the 10 degrees off vertical cost the shoulder, reach (1 - cos 10 deg)
  const double slack = reach * (1 - std::cos(10 * M_PI / 180));
  EXPECT_LT(t.lower_m, up_com);
  EXPECT_NEAR(t.lower_m, up_com - options.lower_margin_m - slack, 1e-6);
  // without hands there is no lower bound; the standing height with the arms is the target
  const HeightTarget blind = model.step(body, scratch, nullptr, nullptr, up);
  EXPECT_TRUE(std::isinf(blind.lower_m));
  EXPECT_NEAR(blind.height_m, up_com, 1e-9);
  EXPECT_FALSE(std::isfinite(unbounded.step(body, scratch, nullptr, nullptr, up).upper_m));
}

}  // namespace
}  // namespace forcecap
