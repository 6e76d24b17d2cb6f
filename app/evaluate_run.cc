#include "app/evaluate_run.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

#include "recon/arms/kinect_alone.h"
#include "recon/contract/data_paths.h"
#include "sim/metrics.h"
#include "sim/rig.h"

namespace forcecap::app {

namespace {

namespace fs = std::filesystem;

// the method label of a variant's run: the variant alone for the default method, else
// variant+method
std::string label_of(const Variant& v, const std::string& method) {
  if (v.label.empty()) return method;
  return method == "forcecap" ? v.label : v.label + "+" + method;
}

ScenarioEvaluation score_one(const Scenario& scenario, const Session& session,
                             const ReconstructResult& result, const BodyModel& truth_body,
                             const BodyModel& body, const std::string& method,
                             const RunSettings& settings) {
  ScenarioEvaluation ev;
  ev.name = scenario.name;
  ev.method = method;
  ev.table = settings.table;
  ev.physics = session.meta.physics;
  ev.truth = session.truth;
  ev.poses = result.poses;
  ev.qpos_names = session.meta.qpos_names;
  ev.subject = session.meta.subject;
  ev.thresholds = scenario.thresholds;
  ev.boards = session.meta.boards;
  ev.board_samples = session.boards;
  ev.calibration_json = calibration_to_json(result.calibration);
  // the rig's clock starts with the calibration T-pose; the motion begins at calibration_s
  ev.scored_from_s =
      settings.score_all_frames ? -std::numeric_limits<double>::infinity() : scenario.calibration_s;
  ev.metrics = score_from(truth_body, body, session.truth, result.poses, ev.scored_from_s);
  ev.frames = ev.metrics.frames;
  ev.us_per_frame_p50 = percentile(result.step_us, 50);
  ev.us_per_frame_p99 = percentile(result.step_us, 99);
  return ev;
}


std::vector<ScenarioEvaluation> all_failed(const std::string& name, const Task& task,
                                           const RunSettings& settings, const std::string& reason,
                                           const PhysicsChecks* physics) {
  std::vector<ScenarioEvaluation> out;
  for (const auto& method : settings.methods) {
    out.push_back(failed_evaluation(name, label_of(task.variant, method), reason));
    out.back().table = settings.table;
    if (physics != nullptr) out.back().physics = *physics;
  }
  return out;
}

}  // namespace

const std::vector<std::string>& compare_methods() {
  static const std::vector<std::string> methods = {
      "forcecap", "paper_ik", "paper_published", "forcecap+nets_com", "forcecap+no_angmom", "forcecap+no_cleanup",
      "forcecap+physics_com", "forcecap+fusion_com", "gauss_newton", "nlopt_full",
      "forcecap+wiimote", "forcecap+kinect", "kinect_alone"};
  return methods;
}

std::vector<ScenarioEvaluation> run_task(const Task& task, const RunSettings& settings) {
  const Scenario nominal = load_scenario(task.file);
  Scenario scenario = nominal;
  if (task.variant.modify_scenario) task.variant.modify_scenario(scenario);
  if (settings.all_devices) {
    scenario.sensors.move.enabled = true;
    scenario.sensors.imu.enabled = true;
    scenario.sensors.kinect.enabled = true;
  }
  Session session;
  std::vector<std::string> notes;  // the reference's, and the rig's before a finer step
  SimulateOptions options;
  options.note = [&notes](const std::string& note) { notes.push_back(note); };
  try {
    session = simulate_scenario(scenario, options);
  } catch (const std::exception& e) {
    return all_failed(scenario.name, task, settings, std::string("the simulation failed: ") + e.what(), nullptr);
  }
  if (const std::string why = rig_failure(session.meta.physics); !why.empty()) {
    std::vector<ScenarioEvaluation> out = all_failed(scenario.name, task, settings, why, &session.meta.physics);
    for (ScenarioEvaluation& ev : out) {
      ev.rig_notes = notes;
      ev.subject = session.meta.subject;
    }
    return out;
  }
  if (task.variant.modify_session) task.variant.modify_session(session, nominal);
  const Humanoid humanoid = make_humanoid(session.meta.subject);
  const BodyModel body(humanoid);
  // the truth's joints are the simulated person's own (docs/rig.md, "Body variation")
  const Humanoid truth_humanoid = simulated_humanoid(scenario);
  const BodyModel truth_body(truth_humanoid);
  std::vector<ScenarioEvaluation> out;
  for (const auto& method : settings.methods) {
    const std::string label = label_of(task.variant, method);
    try {
      // "kinect_alone" is the camera-only baseline of the paper's Fig. 7: no boards at all
      ReconstructResult result;
      if (method == kKinectAlone) {
        result = reconstruct_kinect_alone(session, humanoid);
      } else {
        ReconstructOptions options;
        options.pipeline = parse_method(method);
        result = reconstruct_session(session, *settings.models, options);
      }
      out.push_back(score_one(scenario, session, result, truth_body, body, label, settings));
      if (method == settings.methods.front() && !settings.session_dir.empty()) {
        // the session with the first method's poses, for inspection and for merged reports
        Session written = session;
        written.poses = result.poses;
        const fs::path dir = settings.session_dir / (task.variant.label.empty()
                                                         ? scenario.name
                                                         : task.variant.label + "_" + scenario.name);
        write_session(dir, written);
        out.back().session = dir;
      }
    } catch (const std::exception& e) {
      out.push_back(failed_evaluation(scenario.name, label, std::string("the reconstruction failed: ") + e.what()));
      out.back().table = settings.table;
      out.back().physics = session.meta.physics;
    }
  }
  return out;
}

std::vector<std::vector<ScenarioEvaluation>> run_tasks(const std::vector<Task>& tasks,
                                                       const RunSettings& settings) {
  std::vector<std::vector<ScenarioEvaluation>> results(tasks.size());
  std::atomic<std::size_t> next{0};
  std::atomic<int> done{0};
  std::mutex print;
  const auto start = std::chrono::steady_clock::now();
  auto worker = [&]() {
    for (std::size_t i = next++; i < tasks.size(); i = next++) {
      const std::string name = tasks[i].variant.label.empty()
                                   ? tasks[i].file.stem().string()
                                   : tasks[i].variant.label + " " + tasks[i].file.stem().string();
      try {
        results[i] = run_task(tasks[i], settings);
      } catch (const std::exception& e) {
        // a scenario that no longer parses (it did when the run was planned), or an I/O error
        results[i] = all_failed(tasks[i].file.stem().string(), tasks[i], settings, e.what(), nullptr);
      }
      std::string status = "done";
      const std::vector<std::string>* notes = nullptr;
      for (const auto& ev : results[i]) {
        if (!ev.failure.empty()) {
          status = (results[i].size() > 1 ? "FAILED (" + ev.method + "): " : "FAILED: ") + ev.failure;
          notes = &ev.rig_notes;
          break;
        }
      }
      const int n = ++done;
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::lock_guard<std::mutex> lock(print);
      std::fprintf(stderr, "%s[%d/%zu] %-40s %s  (%.0f s)\n",
                   settings.progress_label.empty() ? "" : (settings.progress_label + " ").c_str(), n,
                   tasks.size(), name.c_str(), status.c_str(), wall);
      if (notes != nullptr)
        for (const std::string& note : *notes) std::fprintf(stderr, "    note: %s\n", note.c_str());
    }
  };
  std::vector<std::thread> threads;
  const int jobs = std::max(1, std::min<int>(settings.jobs, static_cast<int>(tasks.size())));
  for (int j = 0; j < jobs; ++j) threads.emplace_back(worker);
  for (auto& t : threads) t.join();
  return results;
}

std::vector<ScenarioEvaluation> run_files(const std::vector<fs::path>& files, const RunSettings& settings) {
  std::vector<Task> tasks;
  for (const fs::path& f : files) tasks.push_back({f, Variant{}});
  std::vector<ScenarioEvaluation> out;
  for (auto& r : run_tasks(tasks, settings)) {
    for (auto& ev : r) out.push_back(std::move(ev));
  }
  return out;
}

std::vector<fs::path> scenario_files(const std::vector<fs::path>& inputs) {
  std::vector<fs::path> files;
  std::set<fs::path> seen;
  for (const fs::path& input : inputs) {
    std::vector<fs::path> found;
    if (fs::is_directory(input)) {
      found = list_suite(input);
      if (found.empty()) throw std::invalid_argument("no *.yaml scenarios in " + input.string());
    } else if (fs::is_regular_file(input)) {
      found = {input};
    } else {
      throw std::invalid_argument(input.string() + ": no such scenario file or suite folder");
    }
    for (const fs::path& f : found) {
      if (!seen.insert(fs::weakly_canonical(f)).second) {
        throw std::invalid_argument(f.string() + ": given twice");
      }
      files.push_back(f);
    }
  }
  return files;
}

void check_clips(const std::vector<Scenario>& scenarios) {
  for (const Scenario& s : scenarios) {
    for (const MotionSegment& seg : s.motion) {
      if (seg.type != "bvh") continue;
      const std::string word = segment_word(seg, "file");
      if (word.rfind("mocap:", 0) != 0) continue;
      fs::path clip;
      try {
        clip = resolve_clip_path(s.file.parent_path(), word);
      } catch (const std::exception& e) {
        throw std::runtime_error(s.file.string() + ":" + std::to_string(seg.line) + ": clip " + word +
                                 ": " + e.what());
      }
      if (!fs::is_regular_file(clip)) {
        throw std::runtime_error(s.file.string() + ":" + std::to_string(seg.line) + ": clip " + word +
                                 ": no file " + clip.string() + " (the mocap folder is " +
                                 mocap_dir().string() + ", set by FORCECAP_MOCAP_DIR; docs/mocap.md)");
      }
    }
  }
}

void check_not_held_out(const std::vector<Scenario>& scenarios) {
  std::map<std::string, fs::path> held;  // clip word -> the held-out scenario playing it
  for (const char* split : {"heldout", "partial"}) {
    const fs::path dir = data_dir() / "scenarios" / "real" / split;
    if (!fs::is_directory(dir)) continue;
    for (const fs::path& f : list_suite(dir)) {
      for (const MotionSegment& seg : load_scenario(f).motion) {
        if (seg.type == "bvh") held.emplace(segment_word(seg, "file"), f);
      }
    }
  }
  for (const Scenario& s : scenarios) {
    for (const MotionSegment& seg : s.motion) {
      if (seg.type != "bvh") continue;
      const auto it = held.find(segment_word(seg, "file"));
      if (it == held.end()) continue;
      throw std::runtime_error(s.file.string() + ":" + std::to_string(seg.line) + ": clip " + it->first +
                               " is held out for evaluation (" + it->second.string() +
                               "); training on it would leak the evaluation");
    }
  }
}

}  // namespace forcecap::app
