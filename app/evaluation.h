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
  // The raw board stream and the calibration the reconstruction used (calibration_to_json; empty
  // or "{}" when unknown), for the report's posturography of the board COP. Not in the JSON.
  std::vector<BoardSample> board_samples;
  std::string calibration_json;
  // Why this scenario has no scores (the simulation threw, the rig fell or slid, its Newton
  // residual reached kSoundNewtonResidualPctBw (sim/rig.h), the reconstruction threw); empty when it was scored.
  // A failed scenario's metrics are NaN; it is counted in the mean rows, never averaged.
  std::string failure;
  // What the rig said of a run it failed (SimulateOptions::note, as forcecap simulate prints it):
  // the reference motion's notes (each clip's retargeting, an opening mid-motion with the start
  // that settles it) and each run again at a finer step, so that a FAILED row can be looked into
  // without simulating again. Printed under the FAILED line; not in the JSON.
  std::vector<std::string> rig_notes;
  // The frames scored are those at or after this time, s (the end of the calibration T-pose by
  // default; minus infinity when every frame is scored).
  double scored_from_s = 0;
  // The accuracy table this scenario belongs to (`forcecap evaluate --tables`: eval,
  // real_heldout, cv_train); empty otherwise.
  std::string table;
};

// A failed entry: name, method and reason, every metric NaN.
ScenarioEvaluation failed_evaluation(const std::string& name, const std::string& method,
                                     const std::string& reason);

// Scores the poses at or after from_s (s, the truth's clock) against the truth: score_poses over
// that part alone, so that the calibration T-pose neither flatters nor pads the scores. Throws
// std::invalid_argument as score_poses does (also when no pose lies at or after from_s).
Metrics score_from(const BodyModel& body, const std::vector<TruthRecord>& truth,
                   const std::vector<PoseRecord>& poses, double from_s);
// The same with the truth's joints on the simulated person's own body and the poses' on the model
// body (docs/rig.md, "Body variation").
Metrics score_from(const BodyModel& truth_body, const BodyModel& pose_body,
                   const std::vector<TruthRecord>& truth, const std::vector<PoseRecord>& poses,
                   double from_s);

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

// Means over the scored scenarios: metrics, timing and physics residuals; frames and falls are
// totals. scenarios counts every scenario, failed those among them that have no scores.
struct EvaluationSummary {
  int scenarios = 0;
  int failed = 0;
  int frames = 0;
  int fell = 0;
  double newton_residual_pct_bw = 0;
  double euler_residual_pct = 0;
  Metrics metrics;
  double us_per_frame_p50 = 0;
  double us_per_frame_p99 = 0;
};

// Plain means over the scored scenarios (each weighs the same); failed ones are counted in
// `failed` and left out of every mean. An empty list gives zeros; a list of failures NaN means.
EvaluationSummary summarize(const std::vector<ScenarioEvaluation>& evaluations);

// The methods of the evaluations in order of first appearance.
std::vector<std::string> methods_in_order(const std::vector<ScenarioEvaluation>& evaluations);
// The scores (no truth, no poses) of one method's evaluations, or of one table's.
std::vector<ScenarioEvaluation> of_method(const std::vector<ScenarioEvaluation>& evaluations,
                                          const std::string& method);
std::vector<ScenarioEvaluation> of_table(const std::vector<ScenarioEvaluation>& evaluations,
                                         const std::string& table);

// "mean (12)" when none failed, else "mean (9 of 12; 3 failed)": the label of a mean row.
std::string mean_label(const EvaluationSummary& summary);

// The evaluation file: {"scenarios": [...], "summary": {...}} with the keys of docs/metrics.md plus
// method, subject, thresholds, boards, session, failure (null when scored), scored_from_s and table
// (when set). The summary holds the means of summarize (its physics.fell is the number of
// scenarios that fell, its frames the total, failed the number without scores). With more than
// one method, "summary_by_method" holds one summary per method. When some scenario has a table,
// "tables" holds per table {"scenarios": count, "summary_by_method": {...}}, in the order of
// table_names(). Non-finite numbers are written as null.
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
// timing p50 and p99, status (ok, or FAILED and the reason).
std::string metrics_table(const std::vector<ScenarioEvaluation>& evaluations);

// One row of a comparison between methods: summary metrics and timing. Unknown values (e.g. a
// peer's published figure that lacks a metric) are NaN and print as "-".
struct CompareRow {
  std::string method;
  int scenarios = 0;  // every scenario of the method
  int failed = 0;     // those without scores (left out of the means)
  Metrics metrics;
  double us_per_frame_p50 = 0;
  double us_per_frame_p99 = 0;
};

// One row per method (in order of first appearance), each the mean over that method's scenarios.
std::vector<CompareRow> compare_rows(const std::vector<ScenarioEvaluation>& evaluations);

// Fixed-width text table of methods with each one's failed count; the best value of each column
// (the smallest, or the smallest magnitude for the drift slope) carries a '*', ties all marked.
std::string compare_table(const std::vector<CompareRow>& rows);

// For each column of compare_table (metric columns, then p50, p99): the indices of the best rows.
// Only rows with the fewest failures compete: a mean over fewer survivors is not comparable.
std::vector<std::vector<std::size_t>> best_rows(const std::vector<CompareRow>& rows);

// The tables of `forcecap evaluate --tables`, in order: eval (scenarios/eval, shipped models),
// real_heldout (scenarios/real/heldout, shipped models), cv_train (two-fold cross-validation on
// scenarios/train + scenarios/real/train).
const std::vector<std::string>& table_names();
// The heading of a table name ("scenarios/eval, shipped models", ...).
std::string table_title(const std::string& table);

// The three tables in one: a row per (table, method), with scenario and failed counts and the
// metric columns; the tables are the row groups, so their numbers stand side by side.
std::string tables_table(const std::vector<ScenarioEvaluation>& evaluations);

}  // namespace forcecap::app
