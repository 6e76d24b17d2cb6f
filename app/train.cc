// forcecap train: simulate the training suites, train the pipeline's learned parts, write them
// (the simulation and training themselves are app/train_suite.h's, shared with the
// cross-validation of `forcecap evaluate --tables`).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "app/cli.h"
#include "app/commands.h"
#include "app/evaluate_run.h"
#include "app/train_suite.h"
#include "recon/contract/data_paths.h"
#include "recon/contract/session.h"
#include "sim/scenario.h"

namespace forcecap::app {

namespace {

namespace fs = std::filesystem;

void print_train_usage() {
  std::printf(
      "usage: forcecap train [--suite DIR]... [-o DIR] [--cache DIR] [--jobs N]\n\n"
      "Simulates every scenario of the suites on the rig, builds the training data exactly as the\n"
      "pipeline sees it (board loads resampled and tared at 100 Hz, truth COM and poses) and trains\n"
      "the horizontal COM nets, the PCA pose space (90 s of example poses) and the Wiimote arm\n"
      "nets. Every scenario is simulated with the Wiimote IMUs on, whatever its devices say (the\n"
      "IMU has its own random stream and no effect on the physics, so the board loads and the\n"
      "truth are those of the scenario as written): the arm nets learn, from the IMU streams of\n"
      "the whole suite, a bounded correction of the gyro-gravity baseline toward the true arm\n"
      "joint angles, its gain chosen on held-out train sessions; and the COM height prior from\n"
      "the Move hands (ridge regression, each session's held-out error in the manifest).\n"
      "Writes com_nets.json, com_ridge.json, pose_space.json, arm_nets.json, com_height_prior.json and\n"
      "manifest.json. The same suite gives the same bytes, on any machine whose maths library\n"
      "takes the same code paths (docs/learning.md, \"Byte for byte, and on which machines\").\n\n"
      "options:\n"
      "  --suite DIR    training scenarios; may be given several times (default scenarios/train and\n"
      "                 scenarios/real/train of the data directory; the real split needs the\n"
      "                 motion-capture clips, FORCECAP_MOCAP_DIR, docs/mocap.md: without them\n"
      "                 the default is an error, --suite scenarios/train trains on the rest)\n"
      "  -o, --out DIR  output directory (default models/trained of the data directory)\n"
      "  --cache DIR    keep simulated sessions in DIR/<scenario>/ and reuse those whose scenario\n"
      "                 file, clip and joint map have not changed since (a hash is kept beside\n"
      "                 the session) and that have IMU samples (delete it after changing the\n"
      "                 rig's code)\n"
      "  --jobs N       scenarios simulated in parallel (default: the number of cores)\n"
      "  -h, --help     this text\n");
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The scenario files of the suites; with the default suites, clips that are not there are an
// error that says how to train on the simulated suite alone (the default never drops data).
std::vector<fs::path> training_files(const std::vector<fs::path>& suites, bool defaults) {
  std::vector<fs::path> files;
  std::vector<Scenario> scenarios;
  for (const fs::path& dir : suites) {
    if (!fs::is_directory(dir)) throw std::invalid_argument("not a directory: " + dir.string());
    const std::vector<fs::path> found = list_suite(dir);
    if (found.empty()) throw std::invalid_argument("no *.yaml scenarios in " + dir.string());
    for (const fs::path& f : found) {
      files.push_back(f);
      scenarios.push_back(load_scenario(f));
      for (const std::string& note : scenarios.back().notes) std::fprintf(stderr, "note: %s\n", note.c_str());
    }
  }
  check_not_held_out(scenarios);
  try {
    check_clips(scenarios);
  } catch (const std::runtime_error& e) {
    if (!defaults) throw;
    throw std::runtime_error(std::string(e.what()) + "\n  the default suites include the real clips; to train on "
                             "the simulated suite alone, give --suite " +
                             (data_dir() / "scenarios" / "train").string());
  }
  return files;
}

int run_train(const std::vector<std::string>& args) {
  std::string out, cache;
  std::vector<fs::path> suites;
  int jobs = 0;
  std::vector<std::string> positional;
  if (const auto code = parse_cli(
          "train", args,
          {{{"-o", "--out"}, "a directory", store_to(&out)},
           {{"--suite"}, "a directory",
            [&](const std::string& v) {
              suites.emplace_back(v);
              return std::string();
            }},
           {{"--cache"}, "a directory", store_to(&cache)},
           {{"--jobs"}, "a number",
            store_number("--jobs", &jobs, +[](int v) { return v >= 0; }, ">= 0 (0: one per core)")}},
          print_train_usage, &positional)) {
    return *code;
  }
  if (!positional.empty()) return usage_error("train", "unknown argument '" + positional[0] + "' (see --help)");
  if (jobs <= 0) jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  try {
    const bool defaults = suites.empty();
    if (defaults) suites = default_training_suites();
    const fs::path out_dir = out.empty() ? model_path("trained") : fs::path(out);
    std::vector<fs::path> files;
    try {
      files = training_files(suites, defaults);
    } catch (const std::invalid_argument& e) {
      return usage_error("train", e.what());
    }

    const auto start = std::chrono::steady_clock::now();
    const std::vector<Session> sessions = training_sessions(files, cache, jobs);
    std::fprintf(stderr, "simulation: %.0f s, %zu of %zu scenarios usable\n", seconds_since(start),
                 sessions.size(), files.size());
    const auto train_start = std::chrono::steady_clock::now();
    train_and_write(sessions, out_dir, [&](const std::string& line) {
      std::fprintf(stderr, "[%6.0f s] %s\n", seconds_since(train_start), line.c_str());
    });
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

static const bool registered_train = register_command(
    {"train", "simulate the training suite and train the nets and the pose space", &run_train});

}  // namespace forcecap::app
