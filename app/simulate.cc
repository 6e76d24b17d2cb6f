// forcecap simulate: run scenarios on the simulated rig and write sessions.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>

#include "app/cli.h"
#include "app/commands.h"
#include "recon/contract/session.h"
#include "sim/rig.h"
#include "sim/scenario.h"

namespace forcecap::app {

namespace {

namespace fs = std::filesystem;

constexpr double kProgressIntervalS = 0.25;  // at most four progress updates a second

void print_simulate_usage() {
  std::printf(
      "usage: forcecap simulate SCENARIO.yaml -o DIR\n"
      "       forcecap simulate --suite SUITE_DIR -o DIR\n\n"
      "Runs scenarios on the simulated rig (MuJoCo humanoid on two balance boards, or on one) and\n"
      "writes one session per scenario: DIR itself for one scenario, DIR/<name>/ for each scenario\n"
      "of a suite.\n"
      "Prints per scenario: truth frames, Newton and Euler residuals (percent), fall / foot slide.\n"
      "A run that stood but whose Newton residual reached 1 %% of body weight (the contacts\n"
      "chattering at the scenario's timestep) is run again at half the step, up to twice; the\n"
      "session records the step (session.json physics.timestep_s) and a note says why.\n"
      "Exits 1 when a scenario file is bad or a run fell or slid.\n\n"
      "options:\n"
      "  -o, --out DIR        output directory (required)\n"
      "  --suite DIR          run every *.yaml of DIR, sorted by name\n"
      "  --truth-rate HZ      truth.csv rows per second (default 100)\n"
      "  -h, --help           this text\n");
}

// one scenario: simulate, write (into out, or out/<name> for a suite), report; true when sound
bool run_one(const fs::path& file, const fs::path& out, bool in_suite, int index, int count,
             double truth_rate) {
  Scenario scenario;
  try {
    scenario = load_scenario(file);
    for (const std::string& note : scenario.notes) std::fprintf(stderr, "note: %s\n", note.c_str());
  } catch (const ScenarioError& e) {
    std::fprintf(stderr, "%s:%d: %s\n", e.file().c_str(), e.line(), e.reason().c_str());
    return false;
  }
  const auto start = std::chrono::steady_clock::now();
  const double duration = scenario.duration();
  // a terminal gets one line rewritten at most four times a second; a pipe or a log gets one line
  // per scenario when it is done
  const bool terminal = isatty(fileno(stderr)) != 0;
  double last_shown = -1;
  const auto seconds_since_start = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  const auto show = [&](double done, double wall, const char* end) {
    const double factor = wall > 0 ? done * duration / wall : 0;
    std::fprintf(stderr, "%s[%d/%d] %-28s %5.1f %%  %6.1fx real time%s", terminal ? "\r" : "",
                 index, count, scenario.name.c_str(), 100 * done, factor, end);
    std::fflush(stderr);
  };
  SimulateOptions options;
  options.truth_rate_hz = truth_rate;
  options.progress = [&](double done) {
    if (!terminal || done >= 1.0) return;
    const double wall = seconds_since_start();
    if (last_shown >= 0 && wall - last_shown < kProgressIntervalS) return;
    last_shown = wall;
    show(done, wall, "");
  };
  options.note = [&](const std::string& note) {
    if (terminal) std::fprintf(stderr, "\r\033[K");
    std::fprintf(stderr, "note: %s\n", note.c_str());
  };
  Session session;
  try {
    session = simulate_scenario(scenario, options);
  } catch (const ScenarioError& e) {
    if (terminal && last_shown >= 0) std::fprintf(stderr, "\n");
    std::fprintf(stderr, "%s:%d: %s\n", e.file().c_str(), e.line(), e.reason().c_str());
    return false;
  }
  // the last figure: the whole run (or as far as it got before a fall), ended with a newline
  const bool stopped = session.meta.physics.fell && !session.truth.empty();
  show(stopped ? std::min(1.0, session.truth.back().t / duration) : 1.0, seconds_since_start(), "\n");
  write_session(in_suite ? out / scenario.name : out, session);
  const PhysicsChecks& c = session.meta.physics;
  const bool sound = !c.fell && !c.foot_slid;
  // the step, when the rig ran finer than the scenario's (its Newton residual was too large there)
  const std::string step = c.timestep_s != scenario.timestep ? step_words(c) : std::string();
  std::printf("%s: frames %zu, newton %.4f %%%s, euler %.4f %%, fell %s, slid %s%s%s\n",
              scenario.name.c_str(), session.truth.size(), c.newton_residual_pct_bw, step.c_str(),
              c.euler_residual_pct, c.fell ? "YES" : "no", c.foot_slid ? "YES" : "no",
              sound ? "" : "  FAILED: ", c.failure.c_str());
  std::fflush(stdout);
  if (!sound) {
    std::fprintf(stderr, "forcecap simulate: %s FAILED: %s\n", scenario.name.c_str(), c.failure.c_str());
  }
  return sound;
}

int run_simulate(const std::vector<std::string>& args) {
  std::string scenario_file, suite, out;
  double truth_rate = 100;
  std::vector<std::string> positional;
  if (const auto code = parse_cli(
          "simulate", args,
          {{{"-o", "--out"}, "a directory", store_to(&out)},
           {{"--suite"}, "a directory", store_to(&suite)},
           {{"--truth-rate"}, "a number",
            store_number("--truth-rate", &truth_rate, +[](double v) { return v > 0; }, "> 0")}},
          print_simulate_usage, &positional)) {
    return *code;
  }
  if (positional.size() > 1) return usage_error("simulate", "one scenario file at a time (or --suite DIR)");
  if (!positional.empty()) scenario_file = positional[0];
  if (out.empty()) return usage_error("simulate", "missing -o DIR");
  if (scenario_file.empty() == suite.empty()) {
    return usage_error("simulate", "give either SCENARIO.yaml or --suite DIR");
  }

  if (!scenario_file.empty()) return run_one(scenario_file, out, false, 1, 1, truth_rate) ? 0 : 1;

  if (!fs::is_directory(suite)) return usage_error("simulate", "not a directory: " + suite);
  const std::vector<fs::path> files = list_suite(suite);
  if (files.empty()) return usage_error("simulate", "no *.yaml scenarios in " + suite);
  int failed = 0;
  for (std::size_t i = 0; i < files.size(); ++i) {
    if (!run_one(files[i], out, true, static_cast<int>(i + 1), static_cast<int>(files.size()),
                 truth_rate)) {
      ++failed;
    }
  }
  if (failed > 0) {
    std::fprintf(stderr, "forcecap simulate: %d of %zu scenarios failed\n", failed, files.size());
    return 1;
  }
  return 0;
}

}  // namespace

static const bool registered_simulate =
    register_command({"simulate", "run scenarios on the simulated rig and write sessions", &run_simulate});

}  // namespace forcecap::app
