// forcecap evaluate: the closed loop on the rig. Simulates suites and scenario files,
// reconstructs every session, scores it against the truth, prints a table, writes the JSON and
// the HTML report. Also runs the side-by-side comparison of methods, the robustness sweeps and the
// three accuracy tables (app/evaluate_tables.h). The running itself is app/evaluate_run.h's.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "app/cli.h"
#include "app/commands.h"
#include "app/evaluate_run.h"
#include "app/evaluate_tables.h"
#include "app/evaluation.h"
#include "app/plot_svg.h"
#include "app/report.h"
#include "recon/contract/data_paths.h"
#include "recon/reconstruct.h"
#include "recon/contract/session.h"
#include "sim/scenario.h"

namespace forcecap::app {

namespace {

namespace fs = std::filesystem;

void print_evaluate_usage() {
  std::printf(
      "usage: forcecap evaluate [SUITE_DIR|SCENARIO.yaml]... [options]\n\n"
      "Simulates every scenario of the suites and files on the rig, reconstructs each session,\n"
      "scores it against the truth (docs/metrics.md) over the frames after the calibration T-pose,\n"
      "prints a table and writes a JSON file and an HTML report. A scenario that cannot be scored\n"
      "(the simulation fails, the rig falls or slides, its Newton residual reaches 1 %% of body\n"
      "weight at the finest step the rig tries, the reconstruction fails) is a FAILED row with its\n"
      "reason (a rig failure with the rig's notes under it); the mean rows count the failed ones\n"
      "and average the others; the exit code is then 1.\n"
      "With no argument: the default suite scenarios/eval, method \"forcecap\".\n\n"
      "options:\n"
      "  --suite DIR        a suite (as a positional argument; default scenarios/eval)\n"
      "  --all-frames       score every frame, the calibration T-pose too\n"
      "  --tables           the three accuracy tables: scenarios/eval and scenarios/real/heldout with\n"
      "                     the models (--models), and two-fold cross-validation on scenarios/train +\n"
      "                     scenarios/real/train, each half trained as `forcecap train` trains and\n"
      "                     scored on the other (long: every fold simulates and trains; needs the\n"
      "                     motion-capture clips, FORCECAP_MOCAP_DIR, docs/mocap.md)\n"
      "  --cache DIR        with --tables: keep the training sessions there and reuse those whose\n"
      "                     scenario, clip and joint map have not changed (delete it after\n"
      "                     changing the rig's code)\n"
      "  --method M         reconstruction method (default forcecap; see below)\n"
      "  --compare          run every method side by side on the same sessions (all devices on),\n"
      "                     with the camera-only baseline kinect_alone (no boards; Fig. 7)\n"
      "  --sweep NAME       robustness sweep: noise (board noise x0.5..x4), subjects (sizes not in\n"
      "                     training), board_offset (a board 2 cm off its calibrated place), or all\n"
      "  --json FILE        write the scores (default OUT/evaluation.json)\n"
      "  --report DIR       write the HTML report there (default OUT/report)\n"
      "  --no-report        skip the HTML report\n"
      "  --shard I/N        run the I-th of N shares of the scenarios (1 <= I <= N); merge the\n"
      "                     shards' OUT/evaluation.json files with `forcecap report`\n"
      "  --models DIR       trained nets and pose basis (default models/trained)\n"
      "  --jobs N           scenarios run in parallel (default: the number of cores)\n"
      "  -o, --out DIR      output folder for sessions, JSON and report (default out/evaluate)\n"
      "  -h, --help         this text\n\n"
      "methods:\n%s",
      method_help());
}

struct Sweep {
  std::string name;
  std::string x_label;
  std::vector<Variant> variants;
};

Sweep noise_sweep() {
  Sweep s{"noise", "board noise scale", {}};
  for (double scale : {0.5, 1.0, 2.0, 4.0}) {
    char label[32];
    std::snprintf(label, sizeof label, "noise_x%g", scale);
    s.variants.push_back({label, [scale](Scenario& sc) { sc.sensors.boards.noise_scale *= scale; },
                          nullptr, scale});
  }
  return s;
}

Sweep subjects_sweep() {
  // sizes outside the training suite's subjects (scenarios/train uses 1.60-1.90 m)
  struct Size { double height, mass; Sex sex; const char* label; };
  const Size sizes[] = {{1.50, 45, Sex::kFemale, "subject_1.50m_45kg_f"},
                        {1.68, 82, Sex::kMale, "subject_1.68m_82kg_m"},
                        {1.98, 105, Sex::kMale, "subject_1.98m_105kg_m"}};
  Sweep s{"subjects", "subject height, m", {}};
  for (const Size& z : sizes) {
    s.variants.push_back({z.label, [z](Scenario& sc) { sc.subject = Subject{z.height, z.mass, z.sex}; },
                          nullptr, z.height});
  }
  return s;
}

Sweep board_offset_sweep() {
  Sweep s{"board_offset", "left board offset, cm", {}};
  for (double cm : {0.0, 1.0, 2.0}) {
    char label[32];
    std::snprintf(label, sizeof label, "board_offset_%gcm", cm);
    // the rig's board is moved; the session still says it is where it was calibrated
    s.variants.push_back({label, [cm](Scenario& sc) { sc.boards[0].x += cm / 100; },
                          [](Session& session, const Scenario& nominal) { session.meta.boards = nominal.boards; },
                          cm});
  }
  return s;
}

struct Settings {
  std::vector<fs::path> inputs;  // suite folders and scenario files
  std::string method = "forcecap";
  bool compare = false;
  bool all_frames = false;
  bool tables = false;
  fs::path cache;
  std::string sweep;
  fs::path out = "out/evaluate";
  fs::path json;
  fs::path report;
  bool write_html = true;
  int shard = 1, shards = 1;
  fs::path models;
  int jobs = 0;
};

bool parse_shard(const std::string& text, int* shard, int* shards) {
  const auto slash = text.find('/');
  if (slash == std::string::npos) return false;
  try {
    *shard = std::stoi(text.substr(0, slash));
    *shards = std::stoi(text.substr(slash + 1));
  } catch (const std::exception&) {
    return false;
  }
  return *shards >= 1 && *shard >= 1 && *shard <= *shards;
}

// html table and svg plot of a sweep: summary metrics per variant
std::string sweep_section(const Sweep& sweep, const std::vector<ScenarioEvaluation>& evaluations) {
  std::vector<CompareRow> rows = compare_rows(evaluations);
  std::map<std::string, const CompareRow*> by_label;
  for (const auto& r : rows) by_label[r.method] = &r;
  std::vector<PlotSeries> series = {{"COM horizontal RMSE, cm", {}, {}, "#1f77b4", false},
                                    {"COM vertical RMSE, cm", {}, {}, "#ff7f0e", false},
                                    {"MPJPE, cm", {}, {}, "#2ca02c", false},
                                    {"footskate, cm/s", {}, {}, "#d62728", true}};
  for (const auto& v : sweep.variants) {
    const auto it = by_label.find(v.label);
    if (it == by_label.end()) continue;
    const Metrics& m = it->second->metrics;
    const double ys[] = {m.com_rmse_cm_horizontal, m.com_rmse_cm_vertical, m.mpjpe_cm, m.footskate_cm_s};
    for (int k = 0; k < 4; ++k) {
      series[k].x.push_back(v.value);
      series[k].y.push_back(ys[k]);
    }
  }
  PlotOptions plot;
  plot.title = "sweep: " + sweep.name;
  plot.x_label = sweep.x_label;
  plot.y_label = "error";
  return compare_table_html(rows) + plot_svg(series, plot);
}

// the options, positional suites and files, and defaults; a return code when the command line is
// wrong
std::optional<int> parse_settings(const std::vector<std::string>& args, Settings* out) {
  Settings& s = *out;
  std::vector<std::string> positional;
  if (const auto code = parse_cli(
          "evaluate", args,
          {{{"--suite"}, "a directory",
            [&](const std::string& v) {
              s.inputs.emplace_back(v);
              return std::string();
            }},
           {{"--method"}, "a method string", store_to(&s.method)},
           {{"--compare"}, "", set_flag(&s.compare)},
           {{"--all-frames"}, "", set_flag(&s.all_frames)},
           {{"--tables"}, "", set_flag(&s.tables)},
           {{"--cache"}, "a directory", store_to(&s.cache)},
           {{"--sweep"}, "a sweep name", store_to(&s.sweep)},
           {{"--json"}, "a file", store_to(&s.json)},
           {{"--report"}, "a directory", store_to(&s.report)},
           {{"--no-report"}, "", set_flag(&s.write_html, false)},
           {{"--shard"}, "I/N",
            [&](const std::string& v) {
              return parse_shard(v, &s.shard, &s.shards)
                         ? std::string()
                         : std::string("--shard wants I/N with 1 <= I <= N, e.g. --shard 2/4");
            }},
           {{"--models"}, "a directory", store_to(&s.models)},
           {{"--jobs"}, "a number",
            store_number("--jobs", &s.jobs, +[](int v) { return v >= 0; }, ">= 0 (0: one per core)")},
           {{"-o", "--out"}, "a directory", store_to(&s.out)}},
          print_evaluate_usage, &positional)) {
    return *code;
  }
  for (const std::string& p : positional) s.inputs.emplace_back(p);
  if (s.tables) {
    if (!s.inputs.empty()) return usage_error("evaluate", "--tables runs its own suites; give no suite or file");
    if (!s.sweep.empty() || s.shards > 1) return usage_error("evaluate", "--tables takes neither --sweep nor --shard");
  } else if (!s.cache.empty()) {
    return usage_error("evaluate", "--cache is for the training sessions of --tables");
  }
  if (s.inputs.empty() && !s.tables) s.inputs.push_back(data_dir() / "scenarios" / "eval");
  if (s.models.empty()) s.models = model_path("trained");
  if (s.json.empty()) s.json = s.out / "evaluation.json";
  if (s.report.empty()) s.report = s.out / "report";
  if (s.jobs <= 0) s.jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return std::nullopt;
}

// the sweeps a --sweep name asks for (empty for none or an unknown name)
std::vector<Sweep> chosen_sweeps(const std::string& name) {
  std::vector<Sweep> sweeps;
  if (name == "noise" || name == "all") sweeps.push_back(noise_sweep());
  if (name == "subjects" || name == "all") sweeps.push_back(subjects_sweep());
  if (name == "board_offset" || name == "all") sweeps.push_back(board_offset_sweep());
  return sweeps;
}

// the base run, then each sweep variant, each over the scenarios of this shard; task_sweep holds
// each task's sweep, -1 for the base run
void plan_tasks(const std::vector<fs::path>& files, const std::vector<Sweep>& sweeps, const Settings& s,
                std::vector<Task>* tasks, std::vector<int>* task_sweep) {
  for (size_t k = 0; k < files.size(); ++k) {
    if (static_cast<int>(k % s.shards) != s.shard - 1) continue;
    tasks->push_back({files[k], Variant{}});
    task_sweep->push_back(-1);
    for (size_t w = 0; w < sweeps.size(); ++w) {
      for (const auto& v : sweeps[w].variants) {
        tasks->push_back({files[k], v});
        task_sweep->push_back(static_cast<int>(w));
      }
    }
  }
}

// What a run produced: the first method's evaluations, every method's, each sweep's, and the
// three accuracy tables' (--tables).
struct Results {
  std::vector<ScenarioEvaluation> base, compared, tables;
  std::vector<std::vector<ScenarioEvaluation>> swept;
};

// The tables on stdout, evaluation.json and the HTML report.
void write_results(const Settings& s, const std::vector<Sweep>& sweeps, const Results& r) {
  std::printf("%s", metrics_table(r.base).c_str());
  ReportOptions report;
  if (s.tables) {
    std::printf("\nthe three accuracy tables (docs/metrics.md):\n%s", tables_table(r.tables).c_str());
    report.extra_sections.push_back({"The three accuracy tables", tables_html(r.tables)});
  } else if (s.compare) {
    const auto rows = compare_rows(r.compared);
    std::printf("\nmethods side by side (best marked *):\n%s", compare_table(rows).c_str());
    report.extra_sections.push_back({"Methods side by side", compare_table_html(rows)});
    // the paper's Fig. 7: the camera alone against the camera with the boards, per scenario
    std::vector<ScenarioEvaluation> camera;
    for (const auto& ev : r.compared) {
      if (ev.method == "kinect" || ev.method == kKinectAlone) camera.push_back(ev);
    }
    std::printf("\nKinect with boards (kinect) vs Kinect alone (kinect_alone), per scenario:\n%s",
                metrics_table(camera).c_str());
    report.extra_sections.push_back({"Kinect alone vs Kinect with boards (Fig. 7)", metrics_table_html(camera)});
  }
  for (size_t w = 0; w < sweeps.size(); ++w) {
    std::printf("\nsweep %s:\n%s", sweeps[w].name.c_str(), compare_table(compare_rows(r.swept[w])).c_str());
    report.extra_sections.push_back({"Sweep: " + sweeps[w].name, sweep_section(sweeps[w], r.swept[w])});
  }
  std::vector<ScenarioEvaluation> all = s.tables ? r.tables : s.compare ? r.compared : r.base;
  for (const auto& sw : r.swept) all.insert(all.end(), sw.begin(), sw.end());
  write_evaluation_json(s.json, all);
  std::printf("\nscores: %s\n", s.json.string().c_str());
  if (s.write_html) {
    const ReportResult written = write_report(s.report, r.base, report);
    for (const auto& w : written.warnings) std::fprintf(stderr, "report: %s\n", w.c_str());
    std::printf("report: %s\n", written.index.string().c_str());
  }
}

// the files of the arguments, parsed, with unique names and their clips there; a return code
// when they are not
std::optional<int> checked_files(const Settings& s, std::vector<fs::path>* files) {
  try {
    *files = scenario_files(s.inputs);
  } catch (const std::invalid_argument& e) {
    return usage_error("evaluate", e.what());
  }
  // every scenario must parse, and every clip be there, before anything runs
  std::vector<Scenario> scenarios;
  std::map<std::string, fs::path> names;
  for (const auto& f : *files) {
    scenarios.push_back(load_scenario(f));
    for (const std::string& note : scenarios.back().notes) std::fprintf(stderr, "note: %s\n", note.c_str());
    const auto [it, fresh] = names.emplace(scenarios.back().name, f);
    if (!fresh) {
      return usage_error("evaluate", f.string() + ": scenario name " + it->first + " is also the name in " +
                                         it->second.string());
    }
  }
  check_clips(scenarios);
  return std::nullopt;
}

int failures_in(const Results& r) {
  int n = 0;
  for (const auto* list : {&r.compared, &r.tables}) {
    for (const auto& ev : *list) n += ev.failure.empty() ? 0 : 1;
  }
  for (const auto& sw : r.swept) {
    for (const auto& ev : sw) n += ev.failure.empty() ? 0 : 1;
  }
  return n;
}

int run_evaluate(const std::vector<std::string>& args) {
  Settings s;
  if (const auto code = parse_settings(args, &s)) return *code;
  if (s.method != kKinectAlone) parse_method(s.method);  // reject a bad method before any work
  const std::vector<Sweep> sweeps = chosen_sweeps(s.sweep);
  if (!s.sweep.empty() && sweeps.empty()) {
    return usage_error("evaluate", "unknown sweep '" + s.sweep + "' (noise, subjects, board_offset, all)");
  }
  RunSettings run;
  if (s.compare) {
    run.methods = compare_methods();
    if (std::find(run.methods.begin(), run.methods.end(), s.method) == run.methods.end()) {
      run.methods.insert(run.methods.begin(), s.method);
    }
  } else {
    run.methods = {s.method};
  }
  run.all_devices = s.compare;
  run.score_all_frames = s.all_frames;
  run.jobs = s.jobs;
  Results r;
  fs::create_directories(s.out);
  if (s.tables) {
    TablesSettings tables{run, s.models, s.out, s.cache};
    r.tables = run_accuracy_tables(tables);
    for (const auto& ev : r.tables) {
      if (ev.method == run.methods.front()) r.base.push_back(ev);
    }
    r.compared = r.tables;
  } else {
    std::vector<fs::path> files;
    if (const auto code = checked_files(s, &files)) return *code;
    const TrainedModels models = load_trained_models(s.models);
    std::vector<Task> tasks;
    std::vector<int> task_sweep;
    plan_tasks(files, sweeps, s, &tasks, &task_sweep);
    if (tasks.empty()) return usage_error("evaluate", "shard " + std::to_string(s.shard) + "/" +
                                                          std::to_string(s.shards) + " holds no scenario");
    std::fprintf(stderr, "evaluate: %zu scenario runs from %zu argument(s), %zu method(s), %d job(s)\n",
                 tasks.size(), s.inputs.size(), run.methods.size(), s.jobs);
    run.models = &models;
    run.session_dir = s.out / "sessions";
    const std::vector<std::vector<ScenarioEvaluation>> results = run_tasks(tasks, run);
    r.swept.resize(sweeps.size());
    for (size_t i = 0; i < results.size(); ++i) {
      for (const auto& ev : results[i]) {
        if (task_sweep[i] >= 0) {
          r.swept[task_sweep[i]].push_back(ev);
          continue;
        }
        if (ev.method == run.methods.front()) r.base.push_back(ev);
        r.compared.push_back(ev);
      }
    }
  }
  write_results(s, sweeps, r);
  if (const int failures = failures_in(r); failures > 0) {
    std::fprintf(stderr, "evaluate: %d scenario run(s) failed (FAILED rows above)\n", failures);
    return 1;
  }
  return 0;
}

}  // namespace

static const bool registered_evaluate = register_command(
    {"evaluate", "simulate, reconstruct and score a suite; table, JSON and HTML report", &run_evaluate});

}  // namespace forcecap::app
