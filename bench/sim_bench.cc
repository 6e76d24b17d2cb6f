// Speed of the simulated rig, one thread: the default subject squatting on two boards with every
// device on (at 1 and 2 ms steps), and scenarios/train/train_freeform_b.yaml (20 s of varied motion
// on a varied body, every device on, as the figure of issue 12 was measured). Counters:
// realtime_factor (simulated seconds per wall second) and realtime_factor_cpu (per second of this
// thread's CPU time, which is what one free core would give). Each run is whole: humanoid,
// reference motion, scene, physics, controller, sensors and truth.
#include <chrono>
#include <ctime>
#include <filesystem>

#include <benchmark/benchmark.h>

#include "sim/rig.h"
#include "sim/scenario.h"

namespace forcecap {
namespace {

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

Scenario squat_scenario(double timestep) {
  Scenario s;
  s.name = "bench_squat";
  s.file = "bench_squat.yaml";
  s.boards = {{{0.0, 0.17, M_PI / 2}, {0.0, -0.17, -M_PI / 2}}};
  s.calibration_s = 1.0;
  s.timestep = timestep;
  s.seed = 5;
  s.sensors.move.enabled = true;
  s.sensors.imu.enabled = true;
  s.sensors.kinect.enabled = true;
  MotionSegment seg;
  seg.type = "squat";
  seg.duration = 3.0;
  seg.params = {{"depth", 0.1}, {"rate", 0.5}};
  s.motion = {seg};
  return s;
}

Scenario freeform_scenario() {
  Scenario s = load_scenario(std::filesystem::path(FORCECAP_SOURCE_DATA_DIR) / "scenarios" / "train" /
                             "train_freeform_b.yaml");
  s.sensors.move.enabled = true;
  s.sensors.imu.enabled = true;
  s.sensors.kinect.enabled = true;
  return s;
}

// one whole run of the scenario per iteration
void time_runs(benchmark::State& state, const Scenario& scenario) {
  double simulated = 0, wall = 0, cpu = 0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    const double cpu_start = thread_cpu_seconds();
    // the scenario's own step only: a run at a finer one would time another step than the label's
    SimulateOptions options;
    options.max_step_halvings = 0;
    Session session = simulate_scenario(scenario, options);
    benchmark::DoNotOptimize(session);
    cpu += thread_cpu_seconds() - cpu_start;
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    simulated += scenario.duration();
    if (session.meta.physics.fell) state.SkipWithError(session.meta.physics.failure.c_str());
  }
  state.counters["realtime_factor"] = simulated / wall;
  state.counters["realtime_factor_cpu"] = simulated / cpu;
  state.counters["simulated_s"] = scenario.duration();
}

void BM_SimulateSquat(benchmark::State& state) {
  time_runs(state, squat_scenario(static_cast<double>(state.range(0)) * 1e-3));
}
BENCHMARK(BM_SimulateSquat)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(2);

void BM_SimulateFreeform(benchmark::State& state) { time_runs(state, freeform_scenario()); }
BENCHMARK(BM_SimulateFreeform)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
}  // namespace forcecap
