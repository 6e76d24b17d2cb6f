// forcecap report: merge the evaluation files of shards into one table and one HTML report.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "app/balance.h"
#include "app/cli.h"
#include "app/commands.h"
#include "app/evaluation.h"
#include "app/report.h"
#include "recon/contract/session.h"

namespace forcecap::app {

namespace {

namespace fs = std::filesystem;

void print_report_cmd_usage() {
  std::printf(
      "usage: forcecap report DIR|FILE.json... -o OUT_DIR\n"
      "       forcecap report SESSION_DIR -o OUT_DIR\n\n"
      "Merges evaluation files (DIR/evaluation.json, as each `forcecap evaluate --shard I/N` run\n"
      "writes) into one: prints the table of every scenario with mean rows (and a comparison of\n"
      "methods when there are several), writes OUT_DIR/evaluation.json and OUT_DIR/index.html.\n"
      "Scenarios whose session directory is still there get plots and stills (docs/report.md).\n"
      "Exits 1 when a file is unreadable or two shards hold the same scenario and method.\n\n"
      "Given one session directory (session.json, no evaluation.json): the balance report of a\n"
      "recording, no truth needed. Prints the posturography measures of the board COP for the whole\n"
      "session and each still period and writes OUT_DIR/index.html (with statokinesigrams),\n"
      "OUT_DIR/balance.json and OUT_DIR/statokinesigram.svg (docs/posturography.md).\n\n"
      "options:\n"
      "  -o, --out DIR    output directory (required)\n"
      "  --title TEXT     report title (default \"forcecap evaluation\", \"forcecap balance\")\n"
      "  --stills N       worst frames rendered per scenario (default 3, 0 for none)\n"
      "  --rate HZ        balance: COP resampling rate (default 25)\n"
      "  --min-still S    balance: shortest still period, s (default 5)\n"
      "  -h, --help       this text\n");
}

// loads truth and poses of the scenarios whose session directory exists
void attach_sessions(std::vector<ScenarioEvaluation>& evaluations) {
  for (auto& e : evaluations) {
    if (e.session.empty()) continue;
    if (!fs::is_directory(e.session)) {
      std::fprintf(stderr, "forcecap report: %s: session %s is gone: no plots\n", e.name.c_str(),
                   e.session.string().c_str());
      continue;
    }
    try {
      Session s = read_session(e.session);
      e.truth = std::move(s.truth);
      e.poses = std::move(s.poses);
      e.qpos_names = s.meta.qpos_names;
      e.boards = s.meta.boards;
      e.board_samples = std::move(s.boards);
      e.calibration_json = s.meta.calibration_json;
    } catch (const SessionError& err) {
      std::fprintf(stderr, "forcecap report: %s:%d: %s (no plots for %s)\n", err.file().c_str(), err.line(),
                   err.reason().c_str(), e.name.c_str());
    }
  }
}

// a recording's directory, not an evaluation shard
bool is_session_dir(const std::string& input) {
  return fs::is_directory(input) && fs::exists(fs::path(input) / "session.json") &&
         !fs::exists(fs::path(input) / "evaluation.json");
}

// the balance report of one session: posturography of its board COP
int run_balance_report(const std::string& input, const std::string& out, const std::string& title,
                       const CopResampleParams& resample, const StillParams& still) {
  Session session;
  try {
    session = read_session(input);
  } catch (const SessionError& err) {
    std::fprintf(stderr, "forcecap report: %s:%d: %s\n", err.file().c_str(), err.line(), err.reason().c_str());
    return 1;
  }
  const std::string name = fs::path(input).lexically_normal().filename().string();
  BalanceAnalysis a;
  try {
    a = analyze_balance(name.empty() ? input : name, session, resample, still);
  } catch (const CalibrationError& e) {
    // names session.json: its calibration does not parse
    std::fprintf(stderr, "forcecap report: %s\n", e.what());
    return 1;
  } catch (const std::invalid_argument& e) {
    // board timestamps that cannot be resampled
    std::fprintf(stderr, "forcecap report: %s: %s\n", (fs::path(input) / "boards.csv").string().c_str(), e.what());
    return 1;
  }
  for (const std::string& n : a.notes) std::fprintf(stderr, "forcecap report: %s: %s\n", input.c_str(), n.c_str());
  if (!a.whole) {
    std::fprintf(stderr, "forcecap report: %s: no COP to measure\n", input.c_str());
    return 1;
  }
  std::printf("%s", balance_table(a).c_str());
  const BalanceReportResult r = write_balance_report(out, a, title.empty() ? "forcecap balance" : title);
  std::fprintf(stderr, "forcecap report: %s: %zu still period(s), %d plots; %s, %s\n", r.index.string().c_str(),
               a.periods.size(), r.plots, r.json.string().c_str(), r.svg.string().c_str());
  return 0;
}

int run_report(const std::vector<std::string>& args) {
  std::vector<std::string> inputs;
  std::string out, title;
  ReportOptions options;
  CopResampleParams resample;
  StillParams still;
  if (const auto code = parse_cli(
          "report", args,
          {{{"-o", "--out"}, "a directory", store_to(&out)},
           {{"--title"}, "text", store_to(&title)},
           {{"--stills"}, "a number", store_number("--stills", &options.stills, +[](int v) { return v >= 0; }, ">= 0")},
           {{"--rate"}, "a number", store_number("--rate", &resample.rate_hz, +[](double v) { return v > 0 && v <= 1000; }, "in (0, 1000]")},
           {{"--min-still"}, "a number", store_number("--min-still", &still.min_duration_s, +[](double v) { return v > 0; }, "> 0")}},
          print_report_cmd_usage, &inputs)) {
    return *code;
  }
  if (inputs.empty()) return usage_error("report", "give at least one DIR or evaluation JSON file");
  if (out.empty()) return usage_error("report", "missing -o OUT_DIR");
  const auto sessions = std::count_if(inputs.begin(), inputs.end(), is_session_dir);
  if (sessions > 0) {
    if (inputs.size() > 1) {
      return usage_error("report", "a session directory is reported alone: give one SESSION_DIR, or evaluation files");
    }
    return run_balance_report(inputs[0], out, title, resample, still);
  }
  if (!title.empty()) options.title = title;

  std::vector<std::vector<ScenarioEvaluation>> shards;
  for (const std::string& input : inputs) {
    if (!fs::exists(input)) return usage_error("report", input + ": no such shard directory or evaluation file");
    const fs::path file = fs::is_directory(input) ? fs::path(input) / "evaluation.json" : fs::path(input);
    shards.push_back(read_evaluation_json(file));
    std::fprintf(stderr, "forcecap report: %s: %zu scenario(s)\n", file.string().c_str(), shards.back().size());
  }
  std::vector<ScenarioEvaluation> merged = merge_evaluations(shards);
  if (merged.empty()) return usage_error("report", "the evaluation files hold no scenario");
  attach_sessions(merged);

  std::printf("%s", metrics_table(merged).c_str());
  const bool tables = std::any_of(merged.begin(), merged.end(), [](const auto& e) { return !e.table.empty(); });
  if (tables) {
    // the three accuracy tables of `forcecap evaluate --tables`, kept apart
    std::printf("\n%s", tables_table(merged).c_str());
    options.extra_sections.emplace_back("The three accuracy tables", tables_html(merged));
  }
  const std::vector<CompareRow> rows = compare_rows(merged);
  if (rows.size() > 1 && !tables) {
    std::printf("\n%s", compare_table(rows).c_str());
    options.extra_sections.emplace_back("Methods compared", compare_table_html(rows));
  }
  fs::create_directories(out);
  write_evaluation_json(fs::path(out) / "evaluation.json", merged);
  const ReportResult result = write_report(out, merged, options);
  for (const std::string& w : result.warnings) std::fprintf(stderr, "forcecap report: %s\n", w.c_str());
  std::fprintf(stderr, "forcecap report: %s: %zu scenario(s), %d plots, %d stills\n",
               result.index.string().c_str(), merged.size(), result.plots, result.stills);
  return 0;
}

}  // namespace

static const bool registered_report_cmd =
    register_command({"report", "merge evaluation shards into one table and HTML report", &run_report});

}  // namespace forcecap::app
