// Running scenarios for `forcecap evaluate`: simulate each on the rig, reconstruct it with one or
// more methods, score it; in parallel, with a progress line per scenario. A scenario that cannot
// be scored comes back as a failed entry with its reason, never dropped.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "app/evaluation.h"
#include "recon/contract/session.h"
#include "recon/reconstruct.h"
#include "sim/scenario.h"

namespace forcecap::app {

// The camera-only baseline of the paper's Fig. 7 (no boards), a method word of its own.
inline constexpr const char* kKinectAlone = "kinect_alone";

// The methods of `forcecap evaluate --compare`, in table order.
const std::vector<std::string>& compare_methods();

// One way of running a scenario: a scenario modification before simulating and a session
// modification before reconstructing (both may be empty); label prefixes the method names.
struct Variant {
  std::string label;
  std::function<void(Scenario&)> modify_scenario;
  std::function<void(Session&, const Scenario& nominal)> modify_session;
  double value = 0;  // the swept quantity, for plots
};

// One unit of work: a scenario under a variant, reconstructed by every method of the run.
struct Task {
  std::filesystem::path file;
  Variant variant;
};

// What every task of a run shares.
struct RunSettings {
  std::vector<std::string> methods = {"forcecap"};
  bool all_devices = false;       // Move, IMU and Kinect on whatever the scenario says (--compare)
  bool score_all_frames = false;  // else only the frames after the calibration T-pose
  const TrainedModels* models = nullptr;
  std::filesystem::path session_dir;  // where the first method's sessions go (empty: nowhere)
  std::string table;                  // the accuracy table the evaluations belong to, if any
  int jobs = 1;
  std::string progress_label;  // printed before each progress line (e.g. "eval 2/3")
};

// One evaluation per method, in order; each either scored or failed with its reason (the
// simulation threw, the rig fell or slid, the Newton residual reached kSoundNewtonResidualPctBw,
// the reconstruction or the scoring threw).
std::vector<ScenarioEvaluation> run_task(const Task& task, const RunSettings& settings);

// The tasks on settings.jobs threads: run_task's evaluations of each task, in task order; a line
// per finished task on stderr ("[n/N] name done (12 s)" or "... FAILED: reason").
std::vector<std::vector<ScenarioEvaluation>> run_tasks(const std::vector<Task>& tasks,
                                                       const RunSettings& settings);

// run_tasks over the files (no variant), flattened.
std::vector<ScenarioEvaluation> run_files(const std::vector<std::filesystem::path>& files,
                                          const RunSettings& settings);

// The scenario files of the arguments, in order: a directory gives its *.yaml (sorted), a file
// itself. Throws std::invalid_argument naming the argument that is neither, a directory without
// scenarios, or two scenarios of the same name.
std::vector<std::filesystem::path> scenario_files(const std::vector<std::filesystem::path>& inputs);

// Checks that every motion-capture clip the scenarios name (bvh segments whose file is
// "mocap:...") is there. Throws std::runtime_error naming the scenario file, the clip and
// FORCECAP_MOCAP_DIR (require_mocap_dir's message) when the folder or a clip is missing.
void check_clips(const std::vector<Scenario>& scenarios);

// Throws std::runtime_error naming the scenario file and line when a scenario plays a clip that
// the held-out real suites (scenarios/real/heldout and scenarios/real/partial under data_dir())
// play: training on them would leak the evaluation (forcecap train refuses them).
void check_not_held_out(const std::vector<Scenario>& scenarios);

}  // namespace forcecap::app
