// forcecap train: simulate the training suite, train the pipeline's learned parts, write them.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <unistd.h>

#include "app/cli.h"
#include "app/commands.h"
#include "recon/learn/cascor.h"
#include "recon/contract/data_paths.h"
#include "recon/contract/session.h"
#include "recon/learn/training.h"
#include "sim/rig.h"
#include "sim/scenario.h"

namespace forcecap::app {

namespace {

namespace fs = std::filesystem;

void print_usage() {
  std::printf(
      "usage: forcecap train [--suite DIR] [-o DIR] [--cache DIR]\n\n"
      "Simulates every scenario of the suite on the rig, builds the training data exactly as the\n"
      "pipeline sees it (board loads resampled and tared at 100 Hz, truth COM and poses) and trains\n"
      "the horizontal COM nets, the PCA pose space (90 s of example poses) and the Wiimote arm\n"
      "nets. Every scenario is simulated with the Wiimote IMUs on, whatever its devices say (the\n"
      "IMU has its own random stream and no effect on the physics, so the board loads and the\n"
      "truth are those of the scenario as written): the arm nets learn, from the IMU streams of\n"
      "the whole suite, a bounded correction of the gyro-gravity baseline toward the true arm\n"
      "joint angles, its gain chosen on held-out train sessions; and the COM height prior from\n"
      "the Move hands (ridge regression, each session's held-out error in the manifest).\n"
      "Writes com_nets.json, com_ridge.json, pose_space.json, arm_nets.json, com_height_prior.json and\n"
      "manifest.json. The same suite gives the same bytes.\n\n"
      "options:\n"
      "  --suite DIR    training scenarios (default scenarios/train of the data directory)\n"
      "  -o, --out DIR  output directory (default models/trained of the data directory)\n"
      "  --cache DIR    keep simulated sessions in DIR/<scenario>/ and reuse those whose scenario\n"
      "                 name and seed match and that have IMU samples (delete it after changing\n"
      "                 the rig)\n"
      "  -h, --help     this text\n");
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// one scenario's session: from the cache when it holds this scenario and seed, else simulated;
// none when the simulation fell or a foot slid (its truth is not a motion to learn from)
std::optional<Session> usable(Session session, const Scenario& scenario) {
  const PhysicsChecks& c = session.meta.physics;
  if (!c.fell && !c.foot_slid) return session;
  std::fprintf(stderr, "forcecap train: %s: skipped, the simulation failed (%s)\n",
               scenario.file.c_str(), c.failure.c_str());
  return std::nullopt;
}

std::optional<Session> session_of(const Scenario& scenario, const fs::path& cache, int index, int count) {
  const fs::path dir = cache.empty() ? fs::path() : cache / scenario.name;
  if (!cache.empty() && fs::exists(dir / "session.json")) {
    Session cached = read_session(dir);
    if (cached.meta.scenario == scenario.name && cached.meta.seed == scenario.seed &&
        !cached.imu.empty()) {
      std::fprintf(stderr, "[%d/%d] %-28s cached\n", index, count, scenario.name.c_str());
      return usable(std::move(cached), scenario);
    }
  }
  const auto start = std::chrono::steady_clock::now();
  SimulateOptions options;
  // the running percentage on a terminal only: a pipe or a log gets one line per scenario
  const bool terminal = isatty(fileno(stderr)) != 0;
  if (terminal) {
    options.progress = [&](double done) {
      std::fprintf(stderr, "\r[%d/%d] %-28s %5.1f %%", index, count, scenario.name.c_str(), 100 * done);
      std::fflush(stderr);
    };
  }
  Session session = simulate_scenario(scenario, options);
  if (terminal) std::fprintf(stderr, "\r");
  std::fprintf(stderr, "[%d/%d] %-28s simulated in %.0f s\n", index, count,
               scenario.name.c_str(), seconds_since(start));
  if (!cache.empty()) write_session(dir, session);
  return usable(std::move(session), scenario);
}

int run_train(const std::vector<std::string>& args) {
  std::string suite, out, cache;
  std::vector<std::string> positional;
  if (const auto code = parse_cli("train", args,
                                  {{{"-o", "--out"}, "a directory", store_to(&out)},
                                   {{"--suite"}, "a directory", store_to(&suite)},
                                   {{"--cache"}, "a directory", store_to(&cache)}},
                                  print_usage, &positional)) {
    return *code;
  }
  if (!positional.empty()) return usage_error("train", "unknown argument '" + positional[0] + "' (see --help)");
  try {
    const fs::path suite_dir = suite.empty() ? data_dir() / "scenarios" / "train" : fs::path(suite);
    const fs::path out_dir = out.empty() ? model_path("trained") : fs::path(out);
    if (!fs::is_directory(suite_dir)) return usage_error("train", "not a directory: " + suite_dir.string());
    const std::vector<fs::path> files = list_suite(suite_dir);
    if (files.empty()) return usage_error("train", "no *.yaml scenarios in " + suite_dir.string());

    const auto start = std::chrono::steady_clock::now();
    std::vector<Session> sessions;
    for (std::size_t i = 0; i < files.size(); ++i) {
      // the scenario as written, observed by the Wiimote IMUs too (its own noise settings)
      Scenario scenario = load_scenario(files[i]);
      scenario.sensors.imu.enabled = true;
      std::optional<Session> s =
          session_of(scenario, cache, static_cast<int>(i + 1), static_cast<int>(files.size()));
      if (s) sessions.push_back(std::move(*s));
    }
    std::fprintf(stderr, "simulation: %.0f s, %zu of %zu scenarios usable\n", seconds_since(start),
                 sessions.size(), files.size());
    if (sessions.empty()) throw std::runtime_error("no usable training session");

    const TrainingOptions options;
    const auto train_start = std::chrono::steady_clock::now();
    const TrainingSet set = build_training_set(sessions, options);
    const TrainedSet trained = train_models(set, options, [&](const std::string& line) {
      std::fprintf(stderr, "[%6.0f s] %s\n", seconds_since(train_start), line.c_str());
    });
    write_trained_models(trained, out_dir);
    std::printf("trained on %zu scenarios in %.0f s (training %.0f s) -> %s\n", sessions.size(),
                seconds_since(start), seconds_since(train_start), out_dir.c_str());
    return 0;
  } catch (const ScenarioError& e) {
    std::fprintf(stderr, "forcecap train: %s:%d: %s\n", e.file().c_str(), e.line(), e.reason().c_str());
  } catch (const SessionError& e) {
    std::fprintf(stderr, "forcecap train: %s:%d: %s\n", e.file().c_str(), e.line(), e.reason().c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "forcecap train: %s\n", e.what());
  }
  return 1;
}

}  // namespace

static const bool registered = register_command(
    {"train", "simulate the training suite and train the nets and the pose space", &run_train});

}  // namespace forcecap::app
