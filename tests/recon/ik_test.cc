// The IK recovers a pose from its own COM, momenta and end effectors: a pose space fitted to a
// family of generated poses (squat, lean, arm raises, sway, twist), an unseen pose of that family
// one fast frame after a known previous pose, its targets read from the body, each solver started
// from the previous pose. Also: the footskate cleanup, the w_L = 0 ablation, a tracked sequence and
// the allocation-free per-frame solve.
#include "recon/ik.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "recon/footskate_cleanup.h"
#include "recon/humanoid.h"
#include "recon/kinematics.h"
#include "recon/pose_space.h"
#include "tests/recon/alloc_counter.h"

namespace forcecap {
namespace {

using Eigen::VectorXd;
constexpr int kParams = 6;
using Params = std::array<double, kParams>;
constexpr double kDt = 1.0 / 60.0;

// the pose family: squat depth, trunk lean, left and right arm raise, lateral sway, trunk twist
VectorXd family_pose(const BodyModel& model, const Params& p, const Eigen::Vector3d& root,
                     double yaw) {
  VectorXd q = VectorXd::Zero(model.nq());
  q.head<3>() = root;
  q.segment<4>(3) << std::cos(yaw / 2), 0, 0, std::sin(yaw / 2);
  auto set = [&](const char* joint, double value) { q(model.qpos_index(joint)) += value; };
  const double s = p[0], l = p[1], a = p[2], b = p[3], t = p[4], w = p[5];
  for (const char* side : {"l", "r"}) {
    const std::string x = side;
    set((x + "hip_y").c_str(), -s - 0.3 * l);
    set((x + "knee").c_str(), 2 * s);
    set((x + "ankle_y").c_str(), -s);
  }
  set("lumbar_y", 0.5 * l);
  set("thoracic_y", 0.5 * l);
  set("lshoulder_y", -a);
  set("lelbow", -0.4 * a);
  set("rshoulder_y", -b);
  set("relbow", -0.4 * b);
  set("lhip_x", t);
  set("rhip_x", -t);
  set("lankle_x", -t);
  set("rankle_x", t);
  set("lumbar_x", 0.5 * t);
  set("lumbar_z", 0.4 * w);
  set("thoracic_z", 0.4 * w);
  set("neck_z", -0.5 * w);
  set("lshoulder_x", 0.2 * w);
  set("rshoulder_x", -0.2 * w);
  return q;
}

Params random_params(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  return {0.5 * u(rng), -0.2 + 0.7 * u(rng), 2 * u(rng), 2 * u(rng), -0.15 + 0.3 * u(rng),
          -0.4 + 0.8 * u(rng)};
}

std::vector<std::string> hinge_names(const Humanoid& h) {
  std::vector<std::string> names;
  for (const HumanoidJoint& j : h.joints) names.push_back(j.name);
  return names;
}

PoseSpace family_space(const BodyModel& model, std::mt19937_64& rng) {
  const int n = static_cast<int>(model.humanoid().joints.size());
  Eigen::MatrixXd poses(300, n);
  for (Eigen::Index r = 0; r < poses.rows(); ++r) {
    poses.row(r) = family_pose(model, random_params(rng), Eigen::Vector3d::Zero(), 0).tail(n);
  }
  PoseSpaceOptions o;
  o.variance_fraction = 0.99999;
  return fit_pose_space(poses, hinge_names(model.humanoid()), o);
}

IkTargets targets_of(const BodyModel& model, const VectorXd& q, const VectorXd& q_prev) {
  BodyData data(model);
  VectorXd v(model.nv());
  qpos_difference(model, q, q_prev, v);
  set_state(model, data, q, v / kDt);
  IkTargets t;
  t.dt = kDt;
  t.com = com(model, data);
  t.linear_momentum = linear_momentum(model, data);
  t.angular_momentum = angular_momentum(model, data);
  for (int s = 0; s < kIkSiteCount; ++s) {
    t.sites[s] = site_position(model, data, model.site(kIkSiteNames[s]));
  }
  return t;
}

// mean distance of the 15 skeleton joints (kin_ sites), m
double mpjpe(const BodyModel& model, const VectorXd& a, const VectorXd& b) {
  BodyData da(model);
  BodyData db(model);
  set_state(model, da, a);
  set_state(model, db, b);
  const mjModel* m = model.model();
  double sum = 0;
  int count = 0;
  for (int s = 0; s < m->nsite; ++s) {
    if (std::string(mj_id2name(m, mjOBJ_SITE, s)).rfind("kin_", 0) != 0) continue;
    sum += (site_position(model, da, s) - site_position(model, db, s)).norm();
    ++count;
  }
  return sum / count;
}

// a truth pose and its previous frame, about 0.1 rad per parameter apart (a fast movement)
struct Pair {
  VectorXd truth;
  VectorXd previous;
};

Pair random_pair(const BodyModel& model, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  const Params p = random_params(rng);
  Params prev = p;
  for (double& x : prev) x += 0.1 * u(rng);
  const double z = model.humanoid().standing_root_height;
  const Eigen::Vector3d root(0.05 * u(rng), 0.05 * u(rng), z - 0.1 * p[0]);
  const Eigen::Vector3d step(0.01 * u(rng), 0.01 * u(rng), 0.01 * u(rng));
  const double yaw = 0.3 * u(rng);
  return {family_pose(model, p, root, yaw), family_pose(model, prev, root - step, yaw - 0.03)};
}

class IkTest : public ::testing::Test {
 protected:
  IkTest() : model(make_humanoid(Subject{})), rng(7), space(family_space(model, rng)) {}

  // the worst MPJPE of a solver over several pairs, and the worst of the previous pose
  double worst_error(const IkOptions& options, int pairs, double* worst_start = nullptr) {
    IkSolver ik(model, space, options);
    std::mt19937_64 pair_rng(99);
    double worst = 0;
    double start = 0;
    for (int i = 0; i < pairs; ++i) {
      const Pair pair = random_pair(model, pair_rng);
      ik.reset(pair.previous);
      const VectorXd& q = ik.solve(targets_of(model, pair.truth, pair.previous));
      worst = std::max(worst, mpjpe(model, q, pair.truth));
      start = std::max(start, mpjpe(model, pair.previous, pair.truth));
    }
    if (worst_start != nullptr) *worst_start = start;
    return worst;
  }

  BodyModel model;
  std::mt19937_64 rng;
  PoseSpace space;
};

TEST_F(IkTest, SpaceHoldsTheFamily) {
  std::printf("pose space: %d components of %d hinges\n", space.n_kept(), space.n_dof());
  EXPECT_EQ(space.n_kept(), kParams);
}

TEST_F(IkTest, EverySolverRecoversAnUnseenPose) {
  struct Case {
    IkOptions::Solver solver;
    const char* name;
    double tolerance;  // m, worst MPJPE over the pairs (measured: 0.01 mm, 5.3 mm, 12.6 mm)
  };
  for (const Case& c : {Case{IkOptions::kGaussNewton, "gauss-newton", 1e-4},
                        Case{IkOptions::kNloptFull, "nlopt full", 0.01},
                        Case{IkOptions::kFibonacci, "fibonacci", 0.025}}) {
    IkOptions options;
    options.solver = c.solver;
    double start = 0;
    const double worst = worst_error(options, 8, &start);
    std::printf("%-13s worst MPJPE %.2f mm (previous pose %.1f mm)\n", c.name, 1e3 * worst,
                1e3 * start);
    EXPECT_LT(worst, c.tolerance) << c.name;
    EXPECT_LT(worst, 0.5 * start) << c.name;
  }
}

TEST_F(IkTest, FootskateCleanupPinsTheFeet) {
  IkOptions options;
  options.solver = IkOptions::kFibonacci;
  options.footskate_cleanup = true;
  IkSolver ik(model, space, options);
  FootskateCleanup cleanup(model, options.footskate);
  std::mt19937_64 pair_rng(5);
  for (int i = 0; i < 5; ++i) {
    const Pair pair = random_pair(model, pair_rng);
    IkTargets t = targets_of(model, pair.truth, pair.previous);
    // the feet are pinned 1.5 cm away from where the pose has them
    for (const int s : {kLeftHeel, kLeftToe, kRightHeel, kRightToe}) t.sites[s].x() += 0.015;
    ik.reset(pair.previous);
    const VectorXd q = ik.solve(t);
    BodyData data(model);
    set_state(model, data, q);
    double worst = 0;
    for (const int s : {kLeftHeel, kLeftToe, kRightHeel, kRightToe}) {
      worst = std::max(worst, (site_position(model, data, model.site(kIkSiteNames[s])) - t.sites[s]).norm());
    }
    // the same cleanup alone reports the same error
    VectorXd again = q;
    cleanup.apply(t, again);
    std::printf("feet after cleanup: worst %.3f mm (reported %.3f mm)\n", 1e3 * worst,
                1e3 * cleanup.max_error());
    EXPECT_LT(worst, 1e-3);
    EXPECT_LT(cleanup.max_error(), 1e-3);
  }
}

TEST_F(IkTest, WithoutAngularMomentumTheOtherTermsHold) {
  IkOptions options;
  options.solver = IkOptions::kGaussNewton;
  options.weights.angular_momentum = 0;
  IkSolver ik(model, space, options);
  std::mt19937_64 pair_rng(11);
  for (int i = 0; i < 5; ++i) {
    const Pair pair = random_pair(model, pair_rng);
    const IkTargets t = targets_of(model, pair.truth, pair.previous);
    ik.reset(pair.previous);
    const VectorXd& q = ik.solve(t);
    const IkTargets got = targets_of(model, q, pair.previous);
    double sites = 0;
    for (int s = 0; s < kIkSiteCount; ++s) sites = std::max(sites, (got.sites[s] - t.sites[s]).norm());
    const double c = (got.com - t.com).norm();
    const double p = (got.linear_momentum - t.linear_momentum).norm();
    std::printf("w_L = 0: COM %.3f mm, sites %.3f mm, P %.4f kg m/s, L %.3f kg m^2/s (|L| %.3f)\n",
                1e3 * c, 1e3 * sites, p, (got.angular_momentum - t.angular_momentum).norm(),
                t.angular_momentum.norm());
    EXPECT_LT(c, 1e-3);
    EXPECT_LT(sites, 2e-3);
    EXPECT_LT(p, 0.1);
  }
}

TEST_F(IkTest, TracksASequence) {
  // 2 s of smooth motion through the family; each frame from the solver's own previous solution
  for (const IkOptions::Solver solver : {IkOptions::kGaussNewton, IkOptions::kFibonacci}) {
    IkOptions options;
    options.solver = solver;
    IkSolver ik(model, space, options);
    const double z = model.humanoid().standing_root_height;
    auto truth_at = [&](int frame) {
      const double t = frame * kDt;
      const Params p = {0.25 + 0.2 * std::sin(3 * t), 0.1 + 0.2 * std::sin(2 * t + 1),
                        1.0 + 0.8 * std::sin(4 * t), 1.0 + 0.8 * std::cos(3.5 * t),
                        0.1 * std::sin(2.5 * t), 0.3 * std::sin(1.5 * t)};
      return family_pose(model, p, Eigen::Vector3d(0.02 * std::sin(t), 0, z - 0.1 * p[0]),
                         0.2 * std::sin(t));
    };
    ik.reset(truth_at(0));
    double sum = 0;
    double worst = 0;
    const int frames = 120;
    for (int f = 1; f <= frames; ++f) {
      const VectorXd truth = truth_at(f);
      const double e = mpjpe(model, ik.solve(targets_of(model, truth, truth_at(f - 1))), truth);
      sum += e;
      worst = std::max(worst, e);
    }
    std::printf("%s sequence: mean MPJPE %.3f mm, worst %.3f mm\n",
                solver == IkOptions::kGaussNewton ? "gauss-newton" : "fibonacci", 1e3 * sum / frames,
                1e3 * worst);
    EXPECT_LT(sum / frames, solver == IkOptions::kGaussNewton ? 1e-4 : 0.015);
  }
}

TEST_F(IkTest, PerFrameSolveAllocatesNothing) {
  for (const IkOptions::Solver solver : {IkOptions::kGaussNewton, IkOptions::kFibonacci}) {
    IkOptions options;
    options.solver = solver;
    IkSolver ik(model, space, options);
    std::mt19937_64 pair_rng(3);
    const Pair pair = random_pair(model, pair_rng);
    const IkTargets t = targets_of(model, pair.truth, pair.previous);
    ik.reset(pair.previous);
    ik.solve(t);
    const long before = testing::allocation_count();
    ik.solve(t);
    ik.solve(t);
    EXPECT_EQ(testing::allocation_count() - before, 0);
  }
}

TEST_F(IkTest, RejectsBadInput) {
  IkOptions options;
  options.fibonacci.evaluations = 1;
  EXPECT_THROW(IkSolver(model, space, options), std::invalid_argument);
  IkSolver ik(model, space, IkOptions{});
  EXPECT_THROW(ik.reset(VectorXd::Zero(3)), std::invalid_argument);
}

}  // namespace
}  // namespace forcecap
