// The speed figures of the reconstruction in one run, on one thread: the whole Pipeline::step per
// frame for every method of `forcecap evaluate --compare` (app/evaluate_run.cc, compare_methods())
// and the few of kExtraMethods; the IK solvers alone (kSolvers) on the IK targets the default
// method's pipeline gave; one evaluation of the IK objective, without and with its Jacobian; and
// the rig's simulation speed. scripts/bench_ratios.py reads the JSON output and states every
// figure also as a multiple of one objective evaluation of the same run, so that figures from
// different machines compare (docs/benchmarks.md).
//
// The inputs: scenarios/train/train_freeform_b.yaml (20 s of varied motion after the T-pose, the
// body variation of the suites) simulated with every device on, as --compare does; the shipped
// models of models/trained; the session's own calibration. A method new to --compare appears here
// by itself; a new IK solver takes one entry of kSolvers.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <ctime>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <benchmark/benchmark.h>

#include "app/evaluate_run.h"
#include "recon/arms/kinect_alone.h"
#include "recon/contract/data_paths.h"
#include "recon/ik/ik.h"
#include "recon/ik/ik_objective.h"
#include "recon/pipeline.h"
#include "recon/reconstruct.h"
#include "sim/rig.h"
#include "sim/scenario.h"

namespace forcecap {
namespace {

// the scenario's own step only: the figures are for the step it names (no run at a finer one)
SimulateOptions at_its_step() {
  SimulateOptions o;
  o.max_step_halvings = 0;
  return o;
}

constexpr const char* kScenario = "train/train_freeform_b.yaml";
// The method whose pipeline gives the IK benchmarks their targets.
constexpr const char* kDefaultMethod = "forcecap";
// Pipeline methods timed besides those of --compare: the Gauss-Newton-only target of issue 12 and
// the default without its cleanup.
const char* const kExtraMethods[] = {"gauss_newton+no_cleanup", "forcecap+no_cleanup"};
// Objective evaluations per timed batch (the frame is set outside the timing).
constexpr int kCallsPerBatch = 16;

// The IK solvers timed alone, one entry each.
struct SolverEntry {
  const char* name;
  IkOptions::Solver solver;
  bool cleanup;
};
const SolverEntry kSolvers[] = {
    {"fibonacci", IkOptions::kFibonacci, false},
    {"fibonacci+cleanup", IkOptions::kFibonacci, true},
    {"gauss_newton", IkOptions::kGaussNewton, false},
    {"gauss_newton+cleanup", IkOptions::kGaussNewton, true},
    {"nlopt_full", IkOptions::kNloptFull, false},
    {"nlopt_full+cleanup", IkOptions::kNloptFull, true},
    {"joint_lm", IkOptions::kJointLm, false},
    {"joint_lm+cleanup", IkOptions::kJointLm, true},
};

Scenario bench_scenario() {
  Scenario s = load_scenario(data_dir() / "scenarios" / kScenario);
  // every device on, as `forcecap evaluate --compare` runs it
  s.sensors.move.enabled = true;
  s.sensors.imu.enabled = true;
  s.sensors.kinect.enabled = true;
  return s;
}

// the samples of `v` after index *next up to time t
template <typename T>
void take(const std::vector<T>& v, double t, std::size_t* next, const T** first, int* count) {
  const std::size_t begin = *next;
  while (*next < v.size() && v[*next].t <= t) ++*next;
  *first = *next > begin ? v.data() + begin : nullptr;
  *count = static_cast<int>(*next - begin);
}

// Everything the benchmarks read, built once: the session, its frames on the pipeline's clock, the
// shipped models, and the default method's IK targets and poses.
struct SpeedData {
  SpeedData() : scenario(bench_scenario()), session(simulate_scenario(scenario, at_its_step())) {
    if (session.meta.physics.fell) {
      throw std::runtime_error("benchmark session fell: " + session.meta.physics.failure);
    }
    models = load_trained_models(data_dir() / "models" / "trained");
    calibration = calibrate_session(session, ReconstructOptions{});
    const double dt = 1.0 / PipelineOptions{}.rate_hz;
    double t_first = session.truth.back().t;
    for (const BoardSample& b : session.boards) t_first = std::min(t_first, b.t);
    const long k0 = static_cast<long>(std::ceil(t_first / dt - 1e-9));
    const long k1 = static_cast<long>(std::floor(session.truth.back().t / dt + 1e-9));
    std::size_t nb = 0, nh = 0, ni = 0, ns = 0;
    for (long k = k0; k <= k1; ++k) {
      FrameInput in;
      in.t = static_cast<double>(k) * dt;
      take(session.boards, in.t, &nb, &in.boards, &in.board_count);
      take(session.hands, in.t, &nh, &in.hands, &in.hand_count);
      take(session.imu, in.t, &ni, &in.imu, &in.imu_count);
      take(session.skeleton, in.t, &ns, &in.skeleton, &in.skeleton_count);
      frames.push_back(in);
      skeleton_latest.push_back(ns == 0 ? -1 : static_cast<long>(ns) - 1);
    }
    default_model = model_for(kDefaultMethod);
    Pipeline pipeline(*default_model);
    for (const FrameInput& in : frames) {
      pipeline.step(in);
      ik_targets.push_back(pipeline.ik_targets());
      ik_poses.push_back(pipeline.pose().qpos);
    }
  }

  std::unique_ptr<PipelineModel> model_for(const std::string& method) const {
    const PipelineOptions options = parse_method(method);
    return std::make_unique<PipelineModel>(
        session.meta.subject, calibration, models.com_nets, models.pose_space,
        method_needs_arm_nets(options) ? models.arm_nets : std::nullopt, options,
        models.height_prior, models.com_ridge);
  }

  Scenario scenario;
  Session session;
  TrainedModels models;
  Calibration calibration;
  std::vector<FrameInput> frames;
  std::vector<long> skeleton_latest;  // per frame: the latest skeleton sample, -1 before the first
  std::unique_ptr<PipelineModel> default_model;
  std::vector<IkTargets> ik_targets;  // per frame, as the default method's pipeline set them
  std::vector<Eigen::VectorXd> ik_poses;  // per frame, its solution
};

const SpeedData& data() {
  static const SpeedData d;
  return d;
}

// items_per_second = frames (or calls) per CPU second, and us_per_frame its inverse
void report(benchmark::State& state, double items_per_iteration, const char* name) {
  const double items = static_cast<double>(state.iterations()) * items_per_iteration;
  state.SetItemsProcessed(static_cast<std::int64_t>(items));
  state.counters[name] =
      benchmark::Counter(items * 1e-6, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// one evaluation of the objective at the default method's solution of a frame, whose targets and
// previous pose are set outside the timing; the frame rotates over the session
void run_objective(benchmark::State& state, bool jacobian) {
  const SpeedData& d = data();
  const PipelineModel& m = *d.default_model;
  IkObjective objective(m.body(), m.pose_space(), m.ik().options().weights);
  std::size_t k = 0;
  double cost = 0;
  for (auto _ : state) {
    state.PauseTiming();
    k = k + 1 < d.frames.size() ? k + 1 : 1;
    objective.set_frame(d.ik_targets[k], d.ik_poses[k - 1]);
    state.ResumeTiming();
    for (int i = 0; i < kCallsPerBatch; ++i) {
      cost = jacobian ? objective.evaluate_with_jacobian(d.ik_poses[k])
                      : objective.evaluate(d.ik_poses[k]);
      benchmark::DoNotOptimize(cost);
    }
  }
  report(state, kCallsPerBatch, "us_per_call");
  state.counters["residuals"] = objective.residual_size();
}

void BM_IkObjectiveEvaluate(benchmark::State& state) { run_objective(state, false); }
void BM_IkObjectiveJacobian(benchmark::State& state) { run_objective(state, true); }

// the whole pipeline over every frame of the session, the T-pose included, from reset()
void BM_Pipeline(benchmark::State& state, const std::string& method) {
  const SpeedData& d = data();
  const std::unique_ptr<PipelineModel> model = d.model_for(method);
  Pipeline pipeline(*model);
  for (auto _ : state) {
    state.PauseTiming();
    pipeline.reset();
    state.ResumeTiming();
    for (const FrameInput& in : d.frames) benchmark::DoNotOptimize(pipeline.step(in).qpos.data());
  }
  report(state, static_cast<double>(d.frames.size()), "us_per_frame");
}

// the camera-only baseline (no boards, no Pipeline): one KinectAlone step per frame from the first
// skeleton sample on
void BM_KinectAlone(benchmark::State& state) {
  const SpeedData& d = data();
  const SkeletonFitModel model(d.default_model->body());
  KinectAlone stream(model, PipelineOptions{}.rate_hz);
  double frames = 0;
  for (const long s : d.skeleton_latest) frames += s >= 0;
  for (auto _ : state) {
    state.PauseTiming();
    stream.reset(model);
    state.ResumeTiming();
    for (std::size_t k = 0; k < d.frames.size(); ++k) {
      if (d.skeleton_latest[k] < 0) continue;
      const SkeletonSample& sample = d.session.skeleton[static_cast<std::size_t>(d.skeleton_latest[k])];
      benchmark::DoNotOptimize(stream.step(model, d.frames[k].t, sample).qpos.data());
    }
  }
  report(state, frames, "us_per_frame");
}

// one IK solver alone on the default method's targets, warm-started from frame to frame
void BM_Ik(benchmark::State& state, SolverEntry entry) {
  const SpeedData& d = data();
  const PipelineModel& m = *d.default_model;
  IkOptions options = m.ik().options();
  options.solver = entry.solver;
  options.footskate_cleanup = entry.cleanup;
  const IkModel model(m.body(), m.pose_space(), options);
  IkSolver ik(model);
  for (auto _ : state) {
    state.PauseTiming();
    ik.reset(model, d.ik_poses.front());
    state.ResumeTiming();
    for (std::size_t k = 1; k < d.frames.size(); ++k) {
      benchmark::DoNotOptimize(ik.solve(model, d.ik_targets[k]).data());
    }
  }
  report(state, static_cast<double>(d.frames.size() - 1), "us_per_frame");
}

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// the rig: the benchmark scenario simulated whole (humanoid, reference, physics, controller,
// every sensor, truth) per iteration; realtime_factor = simulated seconds per wall second,
// realtime_factor_cpu per second of this thread's CPU time
void BM_Rig(benchmark::State& state) {
  const SpeedData& d = data();
  double simulated = 0, wall = 0, cpu = 0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    const double cpu_start = thread_cpu_seconds();
    Session session = simulate_scenario(d.scenario, at_its_step());
    benchmark::DoNotOptimize(session);
    cpu += thread_cpu_seconds() - cpu_start;
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    simulated += d.scenario.duration();
    if (session.meta.physics.fell) state.SkipWithError(session.meta.physics.failure.c_str());
  }
  state.counters["realtime_factor"] = simulated / wall;
  state.counters["realtime_factor_cpu"] = simulated / cpu;
  state.counters["simulated_s"] = d.scenario.duration();
}

// registration in run order: the objective first, then the pipelines, the solvers and the rig
void register_all() {
  benchmark::RegisterBenchmark("BM_IkObjectiveEvaluate", BM_IkObjectiveEvaluate);
  benchmark::RegisterBenchmark("BM_IkObjectiveJacobian", BM_IkObjectiveJacobian);
  std::vector<std::string> methods = app::compare_methods();
  methods.insert(methods.end(), std::begin(kExtraMethods), std::end(kExtraMethods));
  for (const std::string& method : methods) {
    if (method == app::kKinectAlone) {
      benchmark::RegisterBenchmark("BM_Pipeline/kinect_alone", BM_KinectAlone)
          ->Unit(benchmark::kMillisecond);
    } else {
      benchmark::RegisterBenchmark(("BM_Pipeline/" + method).c_str(), BM_Pipeline, method)
          ->Unit(benchmark::kMillisecond);
    }
  }
  for (const SolverEntry& entry : kSolvers) {
    benchmark::RegisterBenchmark((std::string("BM_Ik/") + entry.name).c_str(), BM_Ik, entry)
        ->Unit(benchmark::kMillisecond);
  }
  benchmark::RegisterBenchmark("BM_Rig", BM_Rig)->Unit(benchmark::kMillisecond)->Iterations(1);
}

}  // namespace
}  // namespace forcecap

int main(int argc, char** argv) {
  forcecap::register_all();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
