// The IK recovers a pose from its own COM, momenta and end effectors: a pose space fitted to a
// family of generated poses (squat, lean, arm raises, sway, twist), an unseen pose of that family
// one fast frame after a known previous pose, its targets read from the body, each solver started
// from the previous pose. Also: the footskate cleanup (its two solvers against each other and
// against finite differences of the leg cost), the w_L = 0 ablation, a tracked sequence and the
// allocation-free per-frame solve.
#include "recon/ik/ik.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "recon/ik/footskate_cleanup.h"
#include "recon/body/humanoid.h"
#include "recon/body/kinematics.h"
#include "recon/ik/pose_space.h"
#include "tests/recon/alloc_counter.h"
#include "tests/recon/ik/ik_test_helpers.h"

namespace forcecap {
namespace {

using Eigen::VectorXd;
constexpr int kParams = 6;
using Params = std::array<double, kParams>;
constexpr double kIkFrameDt = 1.0 / 60.0;
// on random leg problems the damped least-squares cleanup's cost is at most nlopt SLSQP's times
// (1 + kCleanupCostTolerance) on at least kCleanupAgreeFraction of them. Measured on 200: the rest
// are local minima of this non-convex problem where one solver or the other stops (nlopt also
// fails outright on some, at 12 cm of foot error); see CleanupSolversReachTheSameCost's output.
constexpr double kCleanupCostTolerance = 1e-4;
// measured 165 of 200; 154 of 200 once the ankle got its weight-bearing range (issue 11: more of
// the random leg problems reach far into the range, 68 with a hinge on its limit)
constexpr double kCleanupAgreeFraction = 0.7;
// largest slope of the leg cost along a free hinge at the cleanup's optimum, per unit of cost
// (or per cost unit when the cost is below one), by central differences. Measured 0.62 (gcc
// release) and 1.29 (clang -O1 sanitizer build): the damped solver creeps along the poorly curved
// rotation about the heel-toe line and stops at max_iterations (a 1 mrad move there changes the
// cost by about 1e-3 of itself).
constexpr double kStationarySlope = 2.0;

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

// The recovery tests ask whether a solver reaches the optimum of Eq. 6 on an unseen pose whose own
// targets it is given; the default pull toward the PCA mean (IkWeights::mean, a pose prior chosen
// on scenarios/train) moves that optimum off the pose by design, so they use the weak pull the
// objective had before it (0.01 per rad), under which the optimum is the pose to within 0.1 mm,
// and the angular momentum weight their tolerances were measured with (0.5; the default 0.1 was
// chosen for the drifting Eq. 3 target of the pipeline, and nlopt's 200 evaluations then end
// farther from the optimum).
constexpr double kExactMeanWeight = 0.01;
constexpr double kExactAngularMomentumWeight = 0.5;

class IkTest : public ::testing::Test {
 protected:
  IkTest() : model(make_humanoid(Subject{})), rng(7), space(family_space(model, rng)) {}

  // the worst MPJPE of a solver over several pairs, and the worst of the previous pose
  double worst_error(const IkOptions& options, int pairs, double* worst_start = nullptr) {
    const IkModel ik_model(model, space, options);
    IkSolver ik(ik_model);
    std::mt19937_64 pair_rng(99);
    double worst = 0;
    double start = 0;
    for (int i = 0; i < pairs; ++i) {
      const Pair pair = random_pair(model, pair_rng);
      ik.reset(ik_model, pair.previous);
      const VectorXd& q = ik.solve(ik_model, targets_of(model, pair.truth, pair.previous, kIkFrameDt));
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
    // m, worst MPJPE over the pairs (measured: 0.03 mm, 6.9 mm, 16.3 mm, 3.8 mm: the joint space
    // leaves the hinges the family ties together free but for the weak prior)
    double tolerance;
  };
  for (const Case& c : {Case{IkOptions::kGaussNewton, "gauss-newton", 1e-4},
                        Case{IkOptions::kNloptFull, "nlopt full", 0.01},
                        Case{IkOptions::kFibonacci, "fibonacci", 0.025},
                        Case{IkOptions::kJointLm, "joint lm", 5e-3}}) {
    IkOptions options;
    options.solver = c.solver;
    // the Gaussian prior as weak as the mean pull (its default moves the optimum off the pose)
    options.joint_lm.prior_weight = kExactMeanWeight;
    options.joint_lm.iterations = 8;
    options.weights.mean = kExactMeanWeight;
    options.weights.angular_momentum = kExactAngularMomentumWeight;
    double start = 0;
    const double worst = worst_error(options, 8, &start);
    std::printf("%-13s worst MPJPE %.2f mm (previous pose %.1f mm)\n", c.name, 1e3 * worst,
                1e3 * start);
    EXPECT_LT(worst, c.tolerance) << c.name;
    EXPECT_LT(worst, 0.5 * start) << c.name;
  }
}

TEST_F(IkTest, FootskateCleanupPinsTheFeet) {
  for (const FootskateOptions::Solver solver :
       {FootskateOptions::kDampedLeastSquares, FootskateOptions::kNlopt}) {
    IkOptions options;
    options.solver = IkOptions::kFibonacci;
    options.footskate_cleanup = true;
    options.footskate.solver = solver;
    const IkModel ik_model(model, space, options);
    IkSolver ik(ik_model);
    const FootskateModel cleanup_model(model, options.footskate);
    FootskateCleanup cleanup(model, cleanup_model);
    std::mt19937_64 pair_rng(5);
    for (int i = 0; i < 5; ++i) {
      const Pair pair = random_pair(model, pair_rng);
      IkTargets t = targets_of(model, pair.truth, pair.previous, kIkFrameDt);
      // the feet are pinned 1.5 cm away from where the pose has them
      for (const int s : {kLeftHeel, kLeftToe, kRightHeel, kRightToe}) t.sites[s].x() += 0.015;
      ik.reset(ik_model, pair.previous);
      const VectorXd q = ik.solve(ik_model, t);
      BodyData data(model);
      set_state(model, data, q);
      double worst = 0;
      for (const int s : {kLeftHeel, kLeftToe, kRightHeel, kRightToe}) {
        worst = std::max(worst, (site_position(model, data, model.site(kIkSiteNames[s])) - t.sites[s]).norm());
      }
      // the same cleanup alone reports the same error
      VectorXd again = q;
      cleanup.apply(cleanup_model, t, again);
      std::printf("%s: feet after cleanup: worst %.3f mm (reported %.3f mm)\n",
                  solver == FootskateOptions::kNlopt ? "nlopt" : "damped", 1e3 * worst,
                  1e3 * cleanup.max_error());
      EXPECT_LT(worst, 1e-3);
      EXPECT_LT(cleanup.max_error(), 1e-3);
    }
  }
}

// the six hinges of one leg, hip to ankle, as the cleanup moves them
constexpr std::array<const char*, 6> kLegJoints = {"hip_x", "hip_y", "hip_z", "knee", "ankle_x", "ankle_y"};

struct LegLimits {
  std::array<int, 6> qpos{};
  std::array<double, 6> lower{};
  std::array<double, 6> upper{};
};

LegLimits leg_limits(const BodyModel& model, int side) {
  const mjModel* m = model.model();
  LegLimits l;
  for (int j = 0; j < 6; ++j) {
    const std::string name = std::string(side == 0 ? "l" : "r") + kLegJoints[j];
    const int id = mj_name2id(m, mjOBJ_JOINT, name.c_str());
    l.qpos[j] = m->jnt_qposadr[id];
    l.lower[j] = m->jnt_range[2 * id];
    l.upper[j] = m->jnt_range[2 * id + 1];
  }
  return l;
}

// the cleanup's cost read from the body: 0.5 (w_f^2 (|heel - target|^2 + |toe - target|^2) +
// w_s^2 |theta - theta_main|^2) over both legs, theta_main the main solution inside the limits;
// also the worst heel/toe distance
double leg_cost(const BodyModel& model, const FootskateOptions& o, const IkTargets& t,
                const VectorXd& main, const VectorXd& q, double* worst_site = nullptr) {
  BodyData data(model);
  set_state(model, data, q);
  double cost = 0;
  double worst = 0;
  for (int side = 0; side < 2; ++side) {
    const LegLimits l = leg_limits(model, side);
    for (int j = 0; j < 6; ++j) {
      const double d = q(l.qpos[j]) - std::clamp(main(l.qpos[j]), l.lower[j], l.upper[j]);
      cost += 0.5 * o.stay_weight * o.stay_weight * d * d;
    }
    for (const int s : side == 0 ? std::array<int, 2>{kLeftHeel, kLeftToe}
                                 : std::array<int, 2>{kRightHeel, kRightToe}) {
      const double e = (site_position(model, data, model.site(kIkSiteNames[s])) - t.sites[s]).norm();
      cost += 0.5 * o.foot_weight * o.foot_weight * e * e;
      worst = std::max(worst, e);
    }
  }
  if (worst_site != nullptr) *worst_site = worst;
  return cost;
}

// foot targets read from a family pose, moved by a common shift of up to 2 cm and separate heel and
// toe offsets of up to 3 mm (which no leg pose meets exactly); the main solution is that pose with
// its leg hinges up to 0.05 rad off. In one problem in three the target pose has its knee and
// ankle_x 0.15 rad beyond their limits, so that the limits bind.
struct LegProblem {
  VectorXd main;
  IkTargets targets;
};

LegProblem random_leg_problem(const BodyModel& model, std::mt19937_64& rng, int index) {
  std::uniform_real_distribution<double> u(-1, 1);
  Pair pair = random_pair(model, rng);
  const bool beyond = index % 3 == 2;
  for (int side = 0; side < 2 && beyond; ++side) {
    const LegLimits l = leg_limits(model, side);
    pair.truth(l.qpos[3]) = l.lower[3] - 0.15;
    pair.truth(l.qpos[4]) = l.upper[4] + 0.15;
  }
  LegProblem p{pair.truth, targets_of(model, pair.truth, pair.previous, kIkFrameDt)};
  for (int side = 0; side < 2; ++side) {
    const LegLimits l = leg_limits(model, side);
    for (int j = 0; j < 6; ++j) p.main(l.qpos[j]) += 0.05 * u(rng);
    const Eigen::Vector3d shift(0.02 * u(rng), 0.02 * u(rng), 0.02 * u(rng));
    for (const int s : side == 0 ? std::array<int, 2>{kLeftHeel, kLeftToe}
                                 : std::array<int, 2>{kRightHeel, kRightToe}) {
      p.targets.sites[s] += shift + Eigen::Vector3d(0.003 * u(rng), 0.003 * u(rng), 0.003 * u(rng));
    }
  }
  return p;
}

// a second route to the cleanup's optimum: nlopt's SLSQP and the damped least squares on the same
// random leg problems reach the same cost, inside the limits
TEST_F(IkTest, CleanupSolversReachTheSameCost) {
  FootskateOptions damped_options;
  FootskateOptions nlopt_options;
  nlopt_options.solver = FootskateOptions::kNlopt;
  const FootskateModel damped_model(model, damped_options);
  const FootskateModel nlopt_model(model, nlopt_options);
  FootskateCleanup damped(model, damped_model);
  FootskateCleanup nlopt(model, nlopt_model);
  std::mt19937_64 problem_rng(2024);
  const int problems = 200;
  double worst_excess = 0;  // damped cost above nlopt's, relative
  double best_gain = 0;     // damped cost below nlopt's, relative
  double worst_damped_site = 0, worst_nlopt_site = 0, sum_damped_site = 0, sum_nlopt_site = 0;
  int bound_hits = 0;
  int agree = 0;  // problems where the damped cost is at most nlopt's plus the tolerance
  double sum_damped_cost = 0, sum_nlopt_cost = 0;
  long damped_evaluations = 0, nlopt_evaluations = 0;
  int most_damped_evaluations = 0;
  for (int i = 0; i < problems; ++i) {
    const LegProblem p = random_leg_problem(model, problem_rng, i);
    VectorXd qd = p.main;
    VectorXd qn = p.main;
    damped.apply(damped_model, p.targets, qd);
    nlopt.apply(nlopt_model, p.targets, qn);
    damped_evaluations += damped.evaluations();
    nlopt_evaluations += nlopt.evaluations();
    most_damped_evaluations = std::max(most_damped_evaluations, damped.evaluations());
    double site_d = 0, site_n = 0;
    const double cd = leg_cost(model, damped_options, p.targets, p.main, qd, &site_d);
    const double cn = leg_cost(model, nlopt_options, p.targets, p.main, qn, &site_n);
    worst_excess = std::max(worst_excess, (cd - cn) / cn);
    agree += cd <= cn * (1 + kCleanupCostTolerance) ? 1 : 0;
    sum_damped_cost += cd;
    sum_nlopt_cost += cn;
    best_gain = std::max(best_gain, (cn - cd) / cn);
    worst_damped_site = std::max(worst_damped_site, site_d);
    worst_nlopt_site = std::max(worst_nlopt_site, site_n);
    sum_damped_site += site_d;
    sum_nlopt_site += site_n;
    // the reported error is the one on the body
    EXPECT_NEAR(damped.max_error(), site_d, 1e-9) << i;
    // inside the limits; count the hinges that end on one
    bool hit = false;
    for (int side = 0; side < 2; ++side) {
      const LegLimits l = leg_limits(model, side);
      for (int j = 0; j < 6; ++j) {
        const double x = qd(l.qpos[j]);
        EXPECT_GE(x, l.lower[j]) << i << " " << kLegJoints[j];
        EXPECT_LE(x, l.upper[j]) << i << " " << kLegJoints[j];
        hit = hit || x <= l.lower[j] + 1e-9 || x >= l.upper[j] - 1e-9;
      }
    }
    bound_hits += hit ? 1 : 0;
    // the rest of the body is untouched
    for (int k = 0; k < model.nq(); ++k) {
      bool leg = false;
      for (int side = 0; side < 2; ++side) {
        for (const int a : leg_limits(model, side).qpos) leg = leg || a == k;
      }
      if (!leg) {
        EXPECT_EQ(qd(k), p.main(k)) << i;
      }
    }
  }
  std::printf("%d leg problems (%d with a hinge on its limit): damped cost at most nlopt's (+%.0e) "
              "on %d, mean cost damped %.3f nlopt %.3f; damped cost above nlopt's by at most "
              "%.2e relative, below by up to %.2e; heel/toe error damped mean %.3f mm worst %.3f mm, "
              "nlopt mean %.3f mm worst %.3f mm; evaluations per apply damped %.1f (most %d), "
              "nlopt %.1f\n",
              problems, bound_hits, kCleanupCostTolerance, agree, sum_damped_cost / problems,
              sum_nlopt_cost / problems, worst_excess, best_gain, 1e3 * sum_damped_site / problems,
              1e3 * worst_damped_site, 1e3 * sum_nlopt_site / problems, 1e3 * worst_nlopt_site,
              static_cast<double>(damped_evaluations) / problems, most_damped_evaluations,
              static_cast<double>(nlopt_evaluations) / problems);
  EXPECT_GE(agree, kCleanupAgreeFraction * problems);
  EXPECT_LT(sum_damped_cost, sum_nlopt_cost);
  EXPECT_GT(bound_hits, problems / 10);
}

// the damped solution is a constrained minimum of the cost computed by central differences on the
// body: zero slope along each free hinge, a slope into the box at a hinge on its limit
TEST_F(IkTest, CleanupSolutionIsStationaryByFiniteDifferences) {
  const FootskateOptions options;
  const FootskateModel cleanup_model(model, options);
  FootskateCleanup cleanup(model, cleanup_model);
  std::mt19937_64 problem_rng(77);
  const double h = 1e-6;
  double worst_free = 0;
  int on_limit = 0;
  for (int i = 0; i < 24; ++i) {
    const LegProblem p = random_leg_problem(model, problem_rng, i);
    VectorXd q = p.main;
    cleanup.apply(cleanup_model, p.targets, q);
    const double scale = leg_cost(model, options, p.targets, p.main, q);
    for (int side = 0; side < 2; ++side) {
      const LegLimits l = leg_limits(model, side);
      for (int j = 0; j < 6; ++j) {
        VectorXd plus = q, minus = q;
        plus(l.qpos[j]) += h;
        minus(l.qpos[j]) -= h;
        const double slope = (leg_cost(model, options, p.targets, p.main, plus) -
                              leg_cost(model, options, p.targets, p.main, minus)) / (2 * h);
        const double x = q(l.qpos[j]);
        if (x <= l.lower[j] + 1e-9) {
          ++on_limit;
          EXPECT_GT(slope, -kStationarySlope * std::max(1.0, scale)) << i << " " << kLegJoints[j];
        } else if (x >= l.upper[j] - 1e-9) {
          ++on_limit;
          EXPECT_LT(slope, kStationarySlope * std::max(1.0, scale)) << i << " " << kLegJoints[j];
        } else {
          worst_free = std::max(worst_free, std::abs(slope) / std::max(1.0, scale));
        }
      }
    }
  }
  std::printf("cleanup optimum: worst free slope %.2e (cost units / rad, relative), %d hinges on a "
              "limit\n", worst_free, on_limit);
  EXPECT_LT(worst_free, kStationarySlope);
  EXPECT_GT(on_limit, 0);
}

TEST_F(IkTest, WithoutAngularMomentumTheOtherTermsHold) {
  IkOptions options;
  options.solver = IkOptions::kGaussNewton;
  options.weights.angular_momentum = 0;
  options.weights.mean = kExactMeanWeight;
  const IkModel ik_model(model, space, options);
  IkSolver ik(ik_model);
  std::mt19937_64 pair_rng(11);
  for (int i = 0; i < 5; ++i) {
    const Pair pair = random_pair(model, pair_rng);
    const IkTargets t = targets_of(model, pair.truth, pair.previous, kIkFrameDt);
    ik.reset(ik_model, pair.previous);
    const VectorXd& q = ik.solve(ik_model, t);
    const IkTargets got = targets_of(model, q, pair.previous, kIkFrameDt);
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
  for (const IkOptions::Solver solver :
       {IkOptions::kGaussNewton, IkOptions::kFibonacci, IkOptions::kJointLm}) {
    IkOptions options;
    options.weights.mean = kExactMeanWeight;
    options.weights.angular_momentum = kExactAngularMomentumWeight;
    options.joint_lm.prior_weight = kExactMeanWeight;
    options.solver = solver;
    const IkModel ik_model(model, space, options);
    IkSolver ik(ik_model);
    const double z = model.humanoid().standing_root_height;
    auto truth_at = [&](int frame) {
      const double t = frame * kIkFrameDt;
      const Params p = {0.25 + 0.2 * std::sin(3 * t), 0.1 + 0.2 * std::sin(2 * t + 1),
                        1.0 + 0.8 * std::sin(4 * t), 1.0 + 0.8 * std::cos(3.5 * t),
                        0.1 * std::sin(2.5 * t), 0.3 * std::sin(1.5 * t)};
      return family_pose(model, p, Eigen::Vector3d(0.02 * std::sin(t), 0, z - 0.1 * p[0]),
                         0.2 * std::sin(t));
    };
    ik.reset(ik_model, truth_at(0));
    double sum = 0, held = 0;
    double worst = 0;
    const int frames = 120;
    for (int f = 1; f <= frames; ++f) {
      const VectorXd truth = truth_at(f);
      const double e = mpjpe(model, ik.solve(ik_model, targets_of(model, truth, truth_at(f - 1), kIkFrameDt)), truth);
      sum += e;
      worst = std::max(worst, e);
      held += mpjpe(model, truth_at(0), truth);  // the trivial answer: the first pose held
    }
    const char* name = solver == IkOptions::kGaussNewton ? "gauss-newton"
                       : solver == IkOptions::kFibonacci ? "fibonacci"
                                                         : "joint lm";
    std::printf("%s sequence: mean MPJPE %.3f mm, worst %.3f mm; the first pose held %.3f mm\n", name,
                1e3 * sum / frames, 1e3 * worst, 1e3 * held / frames);
    // measured 0.000, 5.6 and 0.97 mm
    const double bound = solver == IkOptions::kGaussNewton ? 1e-4 : solver == IkOptions::kFibonacci ? 0.015 : 2e-3;
    EXPECT_LT(sum / frames, bound) << name;
    EXPECT_LT(sum, 0.3 * held);
  }
}

// heap allocations (all, and by operator new) of `solves` warm solves of a random pair whose feet
// are 1 cm off, read before any assertion (whose failure message allocates)
std::pair<long, long> solve_allocations(const BodyModel& model, const PoseSpace& space,
                                        const IkOptions& options, int solves) {
  const IkModel ik_model(model, space, options);
  IkSolver ik(ik_model);
  std::mt19937_64 pair_rng(3);
  const Pair pair = random_pair(model, pair_rng);
  IkTargets t = targets_of(model, pair.truth, pair.previous, kIkFrameDt);
  for (const int s : {kLeftHeel, kLeftToe, kRightHeel, kRightToe}) t.sites[s].x() += 0.01;
  ik.reset(ik_model, pair.previous);
  ik.solve(ik_model, t);
  const long before = testing::allocation_count();
  const long new_before = testing::new_count();
  for (int i = 0; i < solves; ++i) ik.solve(ik_model, t);
  return {testing::allocation_count() - before, testing::new_count() - new_before};
}

// the PCA-space solvers and the joint-space LM, alone and with the default cleanup, allocate nothing per frame, neither
// by operator new nor on the C heap; the nlopt cleanup does allocate (inside nlopt_optimize), which
// shows that the counter sees C allocations
TEST_F(IkTest, PerFrameSolveAllocatesNothing) {
  for (const bool cleanup : {false, true}) {
    for (const IkOptions::Solver solver :
         {IkOptions::kGaussNewton, IkOptions::kFibonacci, IkOptions::kJointLm}) {
      IkOptions options;
      options.solver = solver;
      options.footskate_cleanup = cleanup;
      const auto [heap, news] = solve_allocations(model, space, options, 2);
      EXPECT_EQ(heap, 0) << solver << " cleanup " << cleanup;
      EXPECT_EQ(news, 0) << solver << " cleanup " << cleanup;
    }
  }
  IkOptions options;
  options.footskate_cleanup = true;
  options.footskate.solver = FootskateOptions::kNlopt;
  const auto [heap, news] = solve_allocations(model, space, options, 1);
  std::printf("nlopt cleanup: %ld heap allocations per frame (%ld by operator new)\n", heap, news);
  EXPECT_GT(heap, 0);
}

// What a frame leaves off the pose space (the cleanup's leg changes, the initial T-pose) cannot be
// undone by steps along the components: Gauss-Newton starts each frame from the previous pose
// projected onto the space, and without that projection the off-space part stays exactly as it was.
TEST_F(IkTest, GaussNewtonStartsFromThePreviousPoseProjectedOntoTheSpace) {
  std::mt19937_64 pair_rng(21);
  const Pair pair = random_pair(model, pair_rng);
  const IkTargets t = targets_of(model, pair.truth, pair.previous, kIkFrameDt);
  VectorXd start = pair.previous;
  start(model.qpos_index("lelbow")) += 0.3;  // off the space: the family ties the elbow to the shoulder
  start(model.qpos_index("rknee")) += 0.2;
  const int n = space.n_dof();
  const int first = model.qpos_index(space.joint_names[0]);
  auto off_space = [&](const VectorXd& q) {
    const VectorXd d = q.segment(first, n) - space.mean;
    return (d - space.components * (space.components.transpose() * d)).norm();
  };
  double off[2] = {0, 0};
  double err[2] = {0, 0};
  for (const bool project : {false, true}) {
    IkOptions options;
    options.solver = IkOptions::kGaussNewton;
    options.gauss_newton.project_warm_start = project;
    options.weights.mean = kExactMeanWeight;
    const IkModel ik_model(model, space, options);
    IkSolver ik(ik_model);
    ik.reset(ik_model, start);
    const VectorXd q = ik.solve(ik_model, t);
    off[project] = off_space(q);
    err[project] = mpjpe(model, q, pair.truth);
  }
  std::printf("off the space after one frame: %.4f rad kept without the projection, %.2e with; "
              "MPJPE %.2f against %.2f mm\n", off[0], off[1], 1e3 * err[0], 1e3 * err[1]);
  EXPECT_NEAR(off[0], off_space(start), 1e-9);
  EXPECT_GT(off[0], 0.3);
  EXPECT_LT(off[1], 1e-9);
  EXPECT_LT(err[1], 0.5 * err[0]);
}

TEST_F(IkTest, RejectsBadInput) {
  IkOptions options;
  options.fibonacci.evaluations = 1;
  EXPECT_THROW(IkModel(model, space, options), std::invalid_argument);
  const IkModel ik_model(model, space, IkOptions{});
  IkSolver ik(ik_model);
  EXPECT_THROW(ik.reset(ik_model, VectorXd::Zero(3)), std::invalid_argument);
  IkOptions joint;
  joint.solver = IkOptions::kJointLm;
  joint.joint_lm.prior_weight = -1;
  EXPECT_THROW(IkModel(model, space, joint), std::invalid_argument);
  joint.joint_lm = JointLmOptions{};
  joint.joint_lm.iterations = 0;
  EXPECT_THROW(IkModel(model, space, joint), std::invalid_argument);
  FootskateOptions cleanup;
  cleanup.max_iterations = 0;
  EXPECT_THROW(FootskateModel(model, cleanup), std::invalid_argument);
  cleanup = FootskateOptions{};
  cleanup.initial_damping = 0;
  EXPECT_THROW(FootskateModel(model, cleanup), std::invalid_argument);
}

}  // namespace
}  // namespace forcecap
