// forcecap evaluate: the closed loop on the rig. Simulates a suite, reconstructs every session,
// scores it against the truth, prints a table, writes the JSON and the HTML report. Also runs the
// side-by-side comparison of methods and the robustness sweeps.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "app/cli.h"
#include "app/commands.h"
#include "app/evaluation.h"
#include "app/plot_svg.h"
#include "app/report.h"
#include "recon/contract/data_paths.h"
#include "recon/arms/kinect_alone.h"
#include "recon/reconstruct.h"
#include "recon/contract/session.h"
#include "sim/metrics.h"
#include "sim/rig.h"
#include "sim/scenario.h"

namespace forcecap::app {

namespace {

namespace fs = std::filesystem;

constexpr const char* kKinectAlone = "kinect_alone";

void print_usage() {
  std::printf(
      "usage: forcecap evaluate [SUITE_DIR] [options]\n\n"
      "Simulates every scenario of a suite on the rig, reconstructs each session, scores it\n"
      "against the truth (docs/metrics.md), prints a table and writes a JSON file and an HTML report.\n"
      "With no argument: the default suite scenarios/eval, method \"paper\".\n\n"
      "options:\n"
      "  --suite DIR        the suite (default scenarios/eval)\n"
      "  --method M         reconstruction method (default paper; see below)\n"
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

// one way of running the suite: a scenario modification before simulating, and a session
// modification before reconstructing
struct Variant {
  std::string label;
  std::function<void(Scenario&)> modify_scenario;
  std::function<void(Session&, const Scenario& nominal)> modify_session;
  double value = 0;  // the swept quantity, for plots
};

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

const std::vector<std::string>& compare_methods() {
  static const std::vector<std::string> methods = {
      "paper", "nets_com", "nets_com+no_height_prior", "no_angmom", "no_cleanup", "physics_com",
      "fusion_com", "gauss_newton", "nlopt_full",
      "wiimote", "kinect", "kinect_alone"};
  return methods;
}

struct Settings {
  fs::path suite;
  std::string method = "paper";
  bool compare = false;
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

// one unit of work: a scenario under a variant, reconstructed by one or more methods
struct Task {
  fs::path file;
  Variant variant;
};

struct TaskResult {
  std::vector<ScenarioEvaluation> evaluations;  // one per method
  std::string error;                            // why the task failed, when it did
};

ScenarioEvaluation score_one(const Scenario& scenario, const Session& session,
                             const ReconstructResult& result, const BodyModel& truth_body,
                             const BodyModel& body, const std::string& method) {
  ScenarioEvaluation ev;
  ev.name = scenario.name;
  ev.method = method;
  ev.physics = session.meta.physics;
  ev.truth = session.truth;
  ev.poses = result.poses;
  ev.qpos_names = session.meta.qpos_names;
  ev.subject = session.meta.subject;
  ev.thresholds = scenario.thresholds;
  ev.boards = session.meta.boards;
  ev.metrics = score_poses(truth_body, body, session.truth, result.poses);
  ev.frames = ev.metrics.frames;
  ev.us_per_frame_p50 = percentile(result.step_us, 50);
  ev.us_per_frame_p99 = percentile(result.step_us, 99);
  return ev;
}

TaskResult run_task(const Task& task, const std::vector<std::string>& methods, bool all_devices,
                    const TrainedModels& models, const fs::path& session_dir) {
  TaskResult out;
  const Scenario nominal = load_scenario(task.file);
  Scenario scenario = nominal;
  if (task.variant.modify_scenario) task.variant.modify_scenario(scenario);
  if (all_devices) {
    scenario.sensors.move.enabled = true;
    scenario.sensors.imu.enabled = true;
    scenario.sensors.kinect.enabled = true;
  }
  Session session = simulate_scenario(scenario, SimulateOptions{});
  if (session.meta.physics.fell || session.meta.physics.foot_slid) {
    out.error = "the rig failed: " + session.meta.physics.failure;
    return out;
  }
  if (task.variant.modify_session) task.variant.modify_session(session, nominal);
  const Humanoid humanoid = make_humanoid(session.meta.subject);
  const BodyModel body(humanoid);
  // the truth's joints are the simulated person's own (docs/rig.md, "Body variation")
  const Humanoid truth_humanoid = simulated_humanoid(scenario);
  const BodyModel truth_body(truth_humanoid);
  for (const auto& method : methods) {
    // "kinect_alone" is the camera-only baseline of the paper's Fig. 7: no boards at all
    ReconstructResult result;
    if (method == kKinectAlone) {
      result = reconstruct_kinect_alone(session, humanoid);
    } else {
      ReconstructOptions options;
      options.pipeline = parse_method(method);
      result = reconstruct_session(session, models, options);
    }
    std::string label = method;
    if (!task.variant.label.empty()) label = method == "paper" ? task.variant.label : task.variant.label + "+" + method;
    out.evaluations.push_back(score_one(scenario, session, result, truth_body, body, label));
    if (method == methods.front() && !session_dir.empty()) {
      // the session with the first method's poses, for inspection and for merged reports
      Session written = session;
      written.poses = result.poses;
      const fs::path dir = session_dir / (task.variant.label.empty() ? scenario.name
                                                                     : task.variant.label + "_" + scenario.name);
      write_session(dir, written);
      out.evaluations.back().session = dir;
    }
  }
  return out;
}

// runs the tasks on `jobs` threads; progress on stderr, a line per finished task
std::vector<TaskResult> run_tasks(const std::vector<Task>& tasks, const std::vector<std::string>& methods,
                                  bool all_devices, const TrainedModels& models,
                                  const fs::path& session_dir, int jobs) {
  std::vector<TaskResult> results(tasks.size());
  std::atomic<size_t> next{0};
  std::atomic<int> done{0};
  std::mutex print;
  const auto start = std::chrono::steady_clock::now();
  auto worker = [&]() {
    for (size_t i = next++; i < tasks.size(); i = next++) {
      try {
        results[i] = run_task(tasks[i], methods, all_devices, models, session_dir);
      } catch (const std::exception& e) {
        results[i].error = e.what();
      }
      const int n = ++done;
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::lock_guard<std::mutex> lock(print);
      std::fprintf(stderr, "[%d/%zu] %-40s %s  (%.0f s)\n", n, tasks.size(),
                   (tasks[i].variant.label.empty() ? tasks[i].file.stem().string()
                                                   : tasks[i].variant.label + " " + tasks[i].file.stem().string()).c_str(),
                   results[i].error.empty() ? "done" : ("FAILED: " + results[i].error).c_str(), wall);
    }
  };
  std::vector<std::thread> threads;
  for (int j = 0; j < std::max(1, jobs); ++j) threads.emplace_back(worker);
  for (auto& t : threads) t.join();
  return results;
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

// the options, positional suite and defaults; a return code when the command line is wrong
std::optional<int> parse_settings(const std::vector<std::string>& args, Settings* out) {
  Settings& s = *out;
  std::vector<std::string> positional;
  if (const auto code = parse_cli(
          "evaluate", args,
          {{{"--suite"}, "a directory", store_to(&s.suite)},
           {{"--method"}, "a method string", store_to(&s.method)},
           {{"--compare"}, "", set_flag(&s.compare)},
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
          print_usage, &positional)) {
    return *code;
  }
  if (positional.size() > 1) return usage_error("evaluate", "one suite only, got '" + positional[1] + "' too");
  if (!positional.empty()) {
    if (!s.suite.empty()) return usage_error("evaluate", "one suite only, got '" + positional[0] + "' too");
    s.suite = positional[0];
  }
  if (s.suite.empty()) s.suite = data_dir() / "scenarios" / "eval";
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

// The tables on stdout, evaluation.json and the HTML report.
void write_results(const Settings& s, const std::vector<Sweep>& sweeps,
                   const std::vector<ScenarioEvaluation>& base,
                   const std::vector<ScenarioEvaluation>& compared,
                   const std::vector<std::vector<ScenarioEvaluation>>& swept) {
  std::printf("%s", metrics_table(base).c_str());
  ReportOptions report;
  if (s.compare) {
    const auto rows = compare_rows(compared);
    std::printf("\nmethods side by side (best marked *):\n%s", compare_table(rows).c_str());
    report.extra_sections.push_back({"Methods side by side", compare_table_html(rows)});
    // the paper's Fig. 7: the camera alone against the camera with the boards, per scenario
    std::vector<ScenarioEvaluation> camera;
    for (const auto& ev : compared) {
      if (ev.method == "kinect" || ev.method == kKinectAlone) camera.push_back(ev);
    }
    std::printf("\nKinect with boards (kinect) vs Kinect alone (kinect_alone), per scenario:\n%s",
                metrics_table(camera).c_str());
    report.extra_sections.push_back({"Kinect alone vs Kinect with boards (Fig. 7)", metrics_table_html(camera)});
  }
  for (size_t w = 0; w < sweeps.size(); ++w) {
    std::printf("\nsweep %s:\n%s", sweeps[w].name.c_str(), compare_table(compare_rows(swept[w])).c_str());
    report.extra_sections.push_back({"Sweep: " + sweeps[w].name, sweep_section(sweeps[w], swept[w])});
  }
  std::vector<ScenarioEvaluation> all = s.compare ? compared : base;
  for (const auto& sw : swept) all.insert(all.end(), sw.begin(), sw.end());
  write_evaluation_json(s.json, all);
  std::printf("\nscores: %s\n", s.json.string().c_str());
  if (s.write_html) {
    const ReportResult written = write_report(s.report, base, report);
    for (const auto& w : written.warnings) std::fprintf(stderr, "report: %s\n", w.c_str());
    std::printf("report: %s\n", written.index.string().c_str());
  }
}

int run_evaluate(const std::vector<std::string>& args) {
  Settings s;
  if (const auto code = parse_settings(args, &s)) return *code;
  if (s.method != kKinectAlone) parse_method(s.method);  // reject a bad method before any work

  std::vector<fs::path> files = list_suite(s.suite);
  if (files.empty()) return usage_error("evaluate", "no *.yaml scenarios in " + s.suite.string());
  // every scenario must parse before anything runs
  for (const auto& f : files) load_scenario(f);
  const TrainedModels models = load_trained_models(s.models);

  const std::vector<Sweep> sweeps = chosen_sweeps(s.sweep);
  if (!s.sweep.empty() && sweeps.empty()) {
    return usage_error("evaluate", "unknown sweep '" + s.sweep + "' (noise, subjects, board_offset, all)");
  }
  std::vector<Task> tasks;
  std::vector<int> task_sweep;
  plan_tasks(files, sweeps, s, &tasks, &task_sweep);
  if (tasks.empty()) return usage_error("evaluate", "shard " + std::to_string(s.shard) + "/" +
                                                        std::to_string(s.shards) + " holds no scenario");
  std::vector<std::string> methods = {s.method};
  if (s.compare) {
    methods = compare_methods();
    if (s.method != "paper") methods.insert(methods.begin(), s.method);
  }
  std::fprintf(stderr, "evaluate: %zu scenario runs from %s, %zu method(s), %d job(s)\n", tasks.size(),
               s.suite.string().c_str(), methods.size(), s.jobs);
  fs::create_directories(s.out);
  const std::vector<TaskResult> results =
      run_tasks(tasks, methods, s.compare, models, s.out / "sessions", s.jobs);

  std::vector<ScenarioEvaluation> base, compared;
  std::vector<std::vector<ScenarioEvaluation>> swept(sweeps.size());
  int failures = 0;
  for (size_t i = 0; i < results.size(); ++i) {
    if (!results[i].error.empty()) {
      ++failures;
      continue;
    }
    for (const auto& ev : results[i].evaluations) {
      if (task_sweep[i] >= 0) {
        swept[task_sweep[i]].push_back(ev);
      } else if (ev.method == methods.front()) {
        base.push_back(ev);
        compared.push_back(ev);
      } else {
        compared.push_back(ev);
      }
    }
  }
  if (base.empty()) {
    std::fprintf(stderr, "evaluate: every scenario failed\n");
    return 1;
  }
  write_results(s, sweeps, base, compared, swept);
  if (failures > 0) {
    std::fprintf(stderr, "evaluate: %d scenario run(s) failed (see above)\n", failures);
    return 1;
  }
  return 0;
}

}  // namespace

static const bool registered = register_command(
    {"evaluate", "simulate, reconstruct and score a suite; table, JSON and HTML report", &run_evaluate});

}  // namespace forcecap::app
