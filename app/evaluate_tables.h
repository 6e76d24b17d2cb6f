// The three accuracy tables of `forcecap evaluate --tables`: scenarios/eval and
// scenarios/real/heldout with the shipped models, and two-fold cross-validation on the training
// suites (scenarios/train + scenarios/real/train), each fold trained as `forcecap train` trains.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "app/evaluate_run.h"
#include "app/evaluation.h"

namespace forcecap::app {

struct TablesSettings {
  RunSettings run;                      // methods, devices, frames scored, jobs (models unused)
  std::filesystem::path models;         // the shipped models, for eval and real_heldout
  std::filesystem::path out;            // sessions/<table>/, cv/fold_<k>/models/
  std::filesystem::path cache;          // training sessions kept and reused (none when empty)
};

// Runs the three tables and returns every evaluation, each with its table set (table_names()).
// Every scenario of the three must parse and every clip they name must be there before anything
// runs (std::runtime_error naming the file and FORCECAP_MOCAP_DIR otherwise). Progress on stderr.
std::vector<ScenarioEvaluation> run_accuracy_tables(const TablesSettings& settings);

}  // namespace forcecap::app
