// IK speed per solver on a realistic sequence: the pose space is fitted to the reference motions of
// four training scenarios, the sequence is the reference motion of eval_freeform_a with targets read
// from the body (COM, momenta, hands, heels and toes), and each iteration solves the next frame
// warm-started from the previous solution. Reports frames/s (items_per_second), kinematics calls
// are the cost. Counter mpjpe_mm: mean skeleton joint error against the reference.
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "recon/body/humanoid.h"
#include "recon/ik/ik.h"
#include "recon/body/kinematics.h"
#include "recon/ik/pose_space.h"
#include "sim/reference.h"
#include "sim/scenario.h"

namespace forcecap {
namespace {

std::filesystem::path scenario_file(const std::string& name) {
  return std::filesystem::path(FORCECAP_SOURCE_DATA_DIR) / "scenarios" / name;
}

struct Fixture {
  Fixture() : humanoid(make_humanoid(Subject{})), model(humanoid) {
    // pose space from the training references, hinge columns only
    std::vector<Eigen::VectorXd> examples;
    for (const char* name : {"train/train_freeform_b.yaml", "train/train_reach_mixed.yaml",
                             "train/train_squat_m182.yaml", "train/train_torso_twist.yaml"}) {
      const ReferenceMotion ref = make_reference(load_scenario(scenario_file(name)), humanoid);
      for (std::size_t f = 0; f < ref.qpos.size(); f += 2) examples.push_back(ref.qpos[f]);
    }
    const int n = static_cast<int>(humanoid.joints.size());
    Eigen::MatrixXd poses(static_cast<Eigen::Index>(examples.size()), n);
    for (std::size_t r = 0; r < examples.size(); ++r) {
      poses.row(static_cast<Eigen::Index>(r)) = examples[r].tail(n).transpose();
    }
    std::vector<std::string> names;
    for (const HumanoidJoint& j : humanoid.joints) names.push_back(j.name);
    PoseSpaceOptions options;
    options.variance_fraction = 0.99;
    space = fit_pose_space(poses, names, options);
    // the sequence and its targets
    const ReferenceMotion ref =
        make_reference(load_scenario(scenario_file("eval/eval_freeform_a.yaml")), humanoid);
    truth = ref.qpos;
    BodyData data(model);
    Eigen::VectorXd v(model.nv());
    for (std::size_t f = 1; f < truth.size(); ++f) {
      qpos_difference(model, truth[f], truth[f - 1], v);
      set_state(model, data, truth[f], v / ref.dt);
      IkTargets t;
      t.dt = ref.dt;
      t.com = com(model, data);
      t.linear_momentum = linear_momentum(model, data);
      t.angular_momentum = angular_momentum(model, data);
      for (int s = 0; s < kIkSiteCount; ++s) {
        t.sites[s] = site_position(model, data, model.site(kIkSiteNames[s]));
      }
      t.foot_loaded = ref.support[f];
      targets.push_back(t);
    }
    for (int s = 0; s < model.model()->nsite; ++s) {
      if (std::string(mj_id2name(model.model(), mjOBJ_SITE, s)).rfind("kin_", 0) == 0) {
        skeleton.push_back(s);
      }
    }
  }

  double mpjpe(BodyData& a, BodyData& b, const Eigen::VectorXd& q, const Eigen::VectorXd& ref) {
    set_state(model, a, q);
    set_state(model, b, ref);
    double sum = 0;
    for (const int s : skeleton) {
      sum += (site_position(model, a, s) - site_position(model, b, s)).norm();
    }
    return sum / static_cast<double>(skeleton.size());
  }

  Humanoid humanoid;
  BodyModel model;
  PoseSpace space;
  std::vector<Eigen::VectorXd> truth;
  std::vector<IkTargets> targets;
  std::vector<int> skeleton;
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

void run(benchmark::State& state, IkOptions::Solver solver, bool cleanup) {
  Fixture& fx = fixture();
  IkOptions options;
  options.solver = solver;
  options.footskate_cleanup = cleanup;
  const IkModel ik_model(fx.model, fx.space, options);
  IkSolver ik(ik_model);
  BodyData a(fx.model);
  BodyData b(fx.model);
  ik.reset(ik_model, fx.truth[0]);
  std::size_t frame = 0;
  double error_sum = 0;
  long error_count = 0;
  for (auto _ : state) {
    if (frame == fx.targets.size()) {
      frame = 0;
      ik.reset(ik_model, fx.truth[0]);
    }
    benchmark::DoNotOptimize(ik.solve(ik_model, fx.targets[frame]).data());
    ++frame;
    // accuracy on a sparse sample of frames, outside the timing
    if (frame % 16 == 0) {
      state.PauseTiming();
      error_sum += fx.mpjpe(a, b, ik.pose(), fx.truth[frame]);
      ++error_count;
      state.ResumeTiming();
    }
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["components"] = fx.space.n_kept();
  if (error_count > 0) state.counters["mpjpe_mm"] = 1e3 * error_sum / static_cast<double>(error_count);
}

void BM_IkFibonacci(benchmark::State& s) { run(s, IkOptions::kFibonacci, false); }
void BM_IkFibonacciCleanup(benchmark::State& s) { run(s, IkOptions::kFibonacci, true); }
void BM_IkGaussNewton(benchmark::State& s) { run(s, IkOptions::kGaussNewton, false); }
void BM_IkGaussNewtonCleanup(benchmark::State& s) { run(s, IkOptions::kGaussNewton, true); }
void BM_IkNloptFull(benchmark::State& s) { run(s, IkOptions::kNloptFull, false); }

BENCHMARK(BM_IkFibonacci)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IkFibonacciCleanup)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IkGaussNewton)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IkGaussNewtonCleanup)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IkNloptFull)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace forcecap
