// Evaluation results of the closed loop (one scenario, one method per entry): the JSON file of
// `forcecap evaluate --json FILE` (docs/metrics.md), its reader for merging shards, and printed tables.
#pragma once

#include <array>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "recon/body/humanoid.h"
#include "recon/contract/samples.h"
#include "recon/contract/session.h"
#include "sim/metrics.h"

namespace forcecap::app {

// Everything known about one evaluated scenario. truth, poses, qpos_names, subject and boards feed
// the report's plots and stills; they are not stored in the JSON (the session directory is).
struct ScenarioEvaluation {
  std::string name;
  std::string method;
  int frames = 0;
  PhysicsChecks physics;
  Metrics metrics;
  double us_per_frame_p50 = 0;
  double us_per_frame_p99 = 0;
  std::vector<TruthRecord> truth;
  std::vector<PoseRecord> poses;
  std::vector<std::string> qpos_names;
  Subject subject;
  // Regression thresholds by metric key ("mpjpe_cm", "com_rmse_cm.horizontal", ...).
  std::map<std::string, double> thresholds;
  // The session directory holding truth.csv and poses.csv (empty when none was written). In the
  // JSON file it is stored relative to the file's directory.
  std::filesystem::path session;
  // Board poses of the rig, for rendering; all zero when unknown (then no boards are drawn).
  std::array<BoardPose, kNumBoards> boards{};
};

// One metric column: its JSON key (dotted for nested objects), table header, and where it lives.
struct MetricColumn {
  const char* key;
  const char* threshold;  // the scenario threshold name, as metric_map names it
  const char* header;
  double Metrics::*field;
  bool absolute;  // the best value is the smallest magnitude (a signed slope), not the smallest
};

// The metric columns in the order of docs/metrics.md.
const std::vector<MetricColumn>& metric_columns();

// A value as the tables print it: about three significant figures, "-" for NaN.
std::string format_metric(double value);

// Means over scenarios: metrics, timing and physics residuals; frames and falls are totals.
struct EvaluationSummary {
  int scenarios = 0;
  int frames = 0;
  int fell = 0;
  double newton_residual_pct_bw = 0;
  double euler_residual_pct = 0;
  Metrics metrics;
  double us_per_frame_p50 = 0;
  double us_per_frame_p99 = 0;
};

// Plain means over the given scenarios (each scenario weighs the same). An empty list gives zeros.
EvaluationSummary summarize(const std::vector<ScenarioEvaluation>& evaluations);

// The evaluation file: {"scenarios": [...], "summary": {...}} with the keys of docs/metrics.md plus
// method, subject, thresholds, boards and session. The summary holds the means of summarize (its
// physics.fell is the number of scenarios that fell, its frames the total). With more than one
// method, "summary_by_method" holds one summary per method. Non-finite numbers are written as null.
nlohmann::json evaluation_json(const std::vector<ScenarioEvaluation>& evaluations);

// Parses an evaluation file's JSON (the scenarios; the summary is recomputed, never trusted).
// Throws std::runtime_error "<file>: <reason>" naming the missing or mistyped key.
std::vector<ScenarioEvaluation> evaluations_from_json(const nlohmann::json& json,
                                                      const std::string& file);

// Writes evaluation_json to path (session paths made relative to the file's directory).
// Throws std::runtime_error naming the file when it cannot be written.
void write_evaluation_json(const std::filesystem::path& path,
                           const std::vector<ScenarioEvaluation>& evaluations);

// Reads an evaluation file; relative session paths are resolved against the file's directory.
// Throws std::runtime_error "<file>:<line>: <reason>" for unreadable or malformed files.
std::vector<ScenarioEvaluation> read_evaluation_json(const std::filesystem::path& path);

// Concatenates shards into one list sorted by (name, method). Throws std::invalid_argument naming
// the scenario when the same (name, method) comes twice (a shard given twice, or overlapping).
std::vector<ScenarioEvaluation> merge_evaluations(
    const std::vector<std::vector<ScenarioEvaluation>>& shards);

// Fixed-width text table: one row per scenario, then a mean row (one per method when there are
// several methods). Columns: scenario, method, frames, Newton residual, fell, the metric columns,
// timing p50 and p99.
std::string metrics_table(const std::vector<ScenarioEvaluation>& evaluations);

// One row of a comparison between methods: summary metrics and timing. Unknown values (e.g. a
// peer's published figure that lacks a metric) are NaN and print as "-".
struct CompareRow {
  std::string method;
  Metrics metrics;
  double us_per_frame_p50 = 0;
  double us_per_frame_p99 = 0;
};

// One row per method (in order of first appearance), each the mean over that method's scenarios.
std::vector<CompareRow> compare_rows(const std::vector<ScenarioEvaluation>& evaluations);

// Fixed-width text table of methods; the best value of each column (the smallest, or the smallest
// magnitude for the drift slope) carries a '*', ties all marked.
std::string compare_table(const std::vector<CompareRow>& rows);

// For each column of compare_table (metric columns, then p50, p99): the indices of the best rows.
std::vector<std::vector<std::size_t>> best_rows(const std::vector<CompareRow>& rows);

}  // namespace forcecap::app
