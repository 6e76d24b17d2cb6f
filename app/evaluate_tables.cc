#include "app/evaluate_tables.h"

#include <chrono>
#include <cstdio>
#include <stdexcept>

#include "app/train_suite.h"
#include "recon/contract/data_paths.h"
#include "recon/reconstruct.h"
#include "sim/scenario.h"

namespace forcecap::app {

namespace {

namespace fs = std::filesystem;

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// every scenario parses and every clip is there, before hours of work begin
void check_all(const std::vector<fs::path>& files) {
  std::vector<Scenario> scenarios;
  for (const fs::path& f : files) scenarios.push_back(load_scenario(f));
  check_clips(scenarios);
}

// one table scored with the given models
std::vector<ScenarioEvaluation> score_table(const std::vector<fs::path>& files, const TrainedModels& models,
                                            const std::string& table, const std::string& label,
                                            const TablesSettings& settings) {
  RunSettings run = settings.run;
  run.models = &models;
  run.table = table;
  run.session_dir = settings.out / "sessions" / table;
  run.progress_label = label;
  return run_files(files, run);
}

}  // namespace

std::vector<ScenarioEvaluation> run_accuracy_tables(const TablesSettings& settings) {
  const auto start = std::chrono::steady_clock::now();
  const fs::path data = data_dir();
  const std::vector<fs::path> eval_files = list_suite(data / "scenarios" / "eval");
  const std::vector<fs::path> heldout_files = list_suite(data / "scenarios" / "real" / "heldout");
  std::vector<std::vector<fs::path>> train_suites;
  std::vector<fs::path> every = eval_files;
  every.insert(every.end(), heldout_files.begin(), heldout_files.end());
  for (const fs::path& dir : default_training_suites()) {
    train_suites.push_back(list_suite(dir));
    if (train_suites.back().empty()) throw std::runtime_error("no *.yaml scenarios in " + dir.string());
    every.insert(every.end(), train_suites.back().begin(), train_suites.back().end());
  }
  if (eval_files.empty()) throw std::runtime_error("no *.yaml scenarios in " + (data / "scenarios" / "eval").string());
  if (heldout_files.empty()) {
    throw std::runtime_error("no *.yaml scenarios in " + (data / "scenarios" / "real" / "heldout").string());
  }
  check_all(every);
  const auto halves = cross_validation_halves(train_suites);

  std::vector<ScenarioEvaluation> out;
  const TrainedModels shipped = load_trained_models(settings.models);
  std::fprintf(stderr, "tables 1/3: %s, %zu scenarios\n", table_title("eval").c_str(), eval_files.size());
  for (auto& e : score_table(eval_files, shipped, "eval", "eval", settings)) out.push_back(std::move(e));
  std::fprintf(stderr, "tables 2/3: %s, %zu scenarios (%.0f s so far)\n", table_title("real_heldout").c_str(),
               heldout_files.size(), seconds_since(start));
  for (auto& e : score_table(heldout_files, shipped, "real_heldout", "heldout", settings)) out.push_back(std::move(e));

  std::fprintf(stderr, "tables 3/3: %s: halves of %zu and %zu scenarios (%.0f s so far)\n",
               table_title("cv_train").c_str(), halves[0].size(), halves[1].size(), seconds_since(start));
  for (int fold = 0; fold < 2; ++fold) {
    const std::string label = "cv " + std::to_string(fold + 1) + "/2";
    const fs::path model_dir = settings.out / "cv" / ("fold_" + std::to_string(fold + 1)) / "models";
    std::fprintf(stderr, "%s: training on half %d (%zu scenarios) -> %s\n", label.c_str(), fold + 1,
                 halves[fold].size(), model_dir.string().c_str());
    {
      const std::vector<Session> sessions =
          training_sessions(halves[fold], settings.cache, settings.run.jobs, label + " train");
      const auto train_start = std::chrono::steady_clock::now();
      train_and_write(sessions, model_dir, [&](const std::string& line) {
        std::fprintf(stderr, "%s train [%6.0f s] %s\n", label.c_str(), seconds_since(train_start), line.c_str());
      });
    }
    const TrainedModels trained = load_trained_models(model_dir);
    std::fprintf(stderr, "%s: scoring half %d (%zu scenarios) (%.0f s so far)\n", label.c_str(), 2 - fold,
                 halves[1 - fold].size(), seconds_since(start));
    for (auto& e : score_table(halves[1 - fold], trained, "cv_train", label + " score", settings)) {
      out.push_back(std::move(e));
    }
  }
  std::fprintf(stderr, "tables: done in %.0f s\n", seconds_since(start));
  return out;
}

}  // namespace forcecap::app
