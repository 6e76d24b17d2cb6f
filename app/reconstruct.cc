// forcecap reconstruct: run the pipeline over a recorded session and write poses.csv.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "app/cli.h"
#include "app/commands.h"
#include "recon/learn/cascor.h"
#include "recon/contract/data_paths.h"
#include "recon/reconstruct.h"
#include "recon/contract/session.h"

namespace forcecap::app {

namespace {

namespace fs = std::filesystem;

void print_reconstruct_usage() {
  std::printf(
      "usage: forcecap reconstruct SESSION_DIR [-o DIR] [--method M] [--models DIR]\n\n"
      "Calibrates over the session's calibration period (a rig session's T-pose window when it has\n"
      "none), runs the reconstruction pipeline at 100 Hz over every\n"
      "frame and writes poses.csv into the session (or into DIR). Prints the frame count, flagged\n"
      "frames and the per-frame step time (p50 / p99).\n\n"
      "options:\n"
      "  -o, --out DIR     write poses.csv into DIR instead of the session\n"
      "  --method M        stage variants (default forcecap; forcecap+kinect, forcecap+wiimote or\n"
      "                    forcecap+no_hands for a session without Move hand samples, by the\n"
      "                    streams it has); words, joined by '+':\n%s"
      "  --models DIR      trained models (default models/trained of the data directory)\n"
      "  -h, --help        this text\n",
      method_help());
}

int run_reconstruct(const std::vector<std::string>& args) {
  std::string session_dir, out, method, models;
  std::vector<std::string> positional;
  if (const auto code = parse_cli("reconstruct", args,
                                  {{{"-o", "--out"}, "a directory", store_to(&out)},
                                   {{"--method"}, "a method string", store_to(&method)},
                                   {{"--models"}, "a directory", store_to(&models)}},
                                  print_reconstruct_usage, &positional)) {
    return *code;
  }
  if (positional.size() > 1) return usage_error("reconstruct", "one session at a time");
  if (!positional.empty()) session_dir = positional[0];
  if (session_dir.empty()) return usage_error("reconstruct", "missing SESSION_DIR");
  if (!fs::is_directory(session_dir)) return usage_error("reconstruct", "not a directory: " + session_dir);

  ReconstructOptions options;
  try {
    if (!method.empty()) options.pipeline = parse_method(method);
  } catch (const std::invalid_argument& e) {
    return usage_error("reconstruct", e.what());
  }
  try {
    const fs::path model_dir = models.empty() ? model_path("trained") : fs::path(models);
    const TrainedModels trained = load_trained_models(model_dir);
    const Session session = read_session(session_dir);
    for (const SessionWarning& w : session.warnings)
      std::fprintf(stderr, "%s:%d: warning: %s\n", w.file.c_str(), w.line, w.reason.c_str());
    for (const std::string& w : session.meta.warnings)
      std::fprintf(stderr, "%s: warning: %s\n", session_dir.c_str(), w.c_str());
    if (method.empty()) {
      method = default_method(session);
      if (method != "forcecap") {
        std::fprintf(stderr, "%s: no Move hand samples in the session: method %s\n", session_dir.c_str(),
                     method.c_str());
      }
      options.pipeline = parse_method(method);
    }
    // progress on a terminal only: a pipe or a log gets the summary line alone
    const bool terminal = isatty(fileno(stderr)) != 0;
    if (terminal) {
      options.progress = [](double done) {
        std::fprintf(stderr, "\rreconstruct %5.1f %%", 100 * done);
        std::fflush(stderr);
      };
    }
    const ReconstructResult result = reconstruct_session(session, trained, options);
    if (terminal) std::fprintf(stderr, "\n");
    for (const std::string& w : result.warnings)
      std::fprintf(stderr, "%s: warning: %s\n", session_dir.c_str(), w.c_str());

    const fs::path dir = out.empty() ? fs::path(session_dir) : fs::path(out);
    fs::create_directories(dir);
    const fs::path file = dir / "poses.csv";
    // formatted first, then replaced through a temporary file: a failure leaves the old poses.csv
    replace_file(file, format_poses_csv(result.poses, session.meta.qpos_names, file.string()));
    long flagged = 0;
    for (const PoseRecord& p : result.poses) flagged += p.flags != kPoseOk ? 1 : 0;
    std::printf("%s: %zu frames (%ld flagged), method %s, step p50 %.0f us, p99 %.0f us -> %s\n",
                session_dir.c_str(), result.poses.size(), flagged, method.c_str(),
                percentile(result.step_us, 50), percentile(result.step_us, 99), file.c_str());
    return 0;
  } catch (const SessionError& e) {
    std::fprintf(stderr, "forcecap reconstruct: %s:%d: %s\n", e.file().c_str(), e.line(),
                 e.reason().c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "forcecap reconstruct: %s\n", e.what());
  }
  return 1;
}

}  // namespace

static const bool registered_reconstruct = register_command(
    {"reconstruct", "run the reconstruction pipeline over a session and write poses.csv",
     &run_reconstruct});

}  // namespace forcecap::app
