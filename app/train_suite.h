// Training from scenario suites, shared by `forcecap train` and the cross-validation of
// `forcecap evaluate --tables`: the same simulation, the same training, the same files.
#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "recon/contract/session.h"

namespace forcecap::app {

// The default training suites: scenarios/train (simulated primitives) and scenarios/real/train
// (the real clips' training split) of the data directory.
std::vector<std::filesystem::path> default_training_suites();

// Each scenario file simulated as `forcecap train` does (the scenario as written, observed by the
// Wiimote IMUs too), or read from cache/<scenario>/ when that holds a session with IMU samples
// simulated from the same inputs: the scenario file's text and the clip and joint map its bvh
// segments name (their hash, inputs.txt, is kept beside the session; no cache when empty; new
// sessions are written there). The rig's code is not in the comparison: a cache is to be deleted
// after changing the rig. Runs on `jobs`
// threads; the sessions keep the order of the files. A session that fell or slid is left out
// with a note on stderr; a simulation that throws stops everything (std::runtime_error naming
// the file). A line per scenario on stderr, after `progress_label` when it is not empty.
std::vector<Session> training_sessions(const std::vector<std::filesystem::path>& files,
                                       const std::filesystem::path& cache, int jobs,
                                       const std::string& progress_label = "");

// Trains every learned part on the sessions (build_training_set, train_models with the default
// TrainingOptions) and writes them to out_dir, as `forcecap train` does; `log` gets the
// training's progress lines. Throws std::runtime_error when sessions is empty.
void train_and_write(const std::vector<Session>& sessions, const std::filesystem::path& out_dir,
                     const std::function<void(const std::string&)>& log);

// The two halves of a two-fold cross-validation over several suites, each suite halved on its
// own: its files are grouped by name without a trailing "_<digits>" (the takes of one clip's
// action and style are one group), the groups sorted by name and dealt alternately to the
// halves. So no group lies in both halves; with the real train split's 4 actions x 5 styles
// the alternation is a checkerboard, and both halves hold every action and every style.
std::array<std::vector<std::filesystem::path>, 2> cross_validation_halves(
    const std::vector<std::vector<std::filesystem::path>>& suites);

// A file's cross-validation group: its stem without a trailing "_<digits>".
std::string cross_validation_group(const std::filesystem::path& file);

}  // namespace forcecap::app
