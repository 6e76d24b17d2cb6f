// What `forcecap evaluate` runs: scenario files as well as folders, clips checked before any
// work, and the real suites split by action and by style.
#include "app/evaluate_run.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "recon/contract/data_paths.h"
#include "sim/scenario.h"
#include "tests/scoped_env.h"

namespace forcecap::app {
namespace {

namespace fs = std::filesystem;

fs::path run_scratch(const std::string& name) {
  const fs::path dir = fs::path(FORCECAP_TEST_TMP) / "app_evaluate_run" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void touch(const fs::path& file, const std::string& text = "name: x\n") {
  fs::create_directories(file.parent_path());
  std::ofstream(file) << text;
}

TEST(ScenarioFiles, FoldersAndFilesInArgumentOrder) {
  const fs::path dir = run_scratch("files");
  touch(dir / "suite" / "b.yaml");
  touch(dir / "suite" / "a.yaml");
  touch(dir / "suite" / "notes.txt");
  touch(dir / "extra" / "z.yaml");
  const auto files = scenario_files({dir / "extra" / "z.yaml", dir / "suite"});
  ASSERT_EQ(files.size(), 3u);
  EXPECT_EQ(files[0].filename(), "z.yaml");
  EXPECT_EQ(files[1].filename(), "a.yaml") << "a folder's scenarios sorted";
  EXPECT_EQ(files[2].filename(), "b.yaml");
  // a missing path, an empty folder and the same file twice are errors that name them
  try {
    scenario_files({dir / "nowhere.yaml"});
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("nowhere.yaml"), std::string::npos) << e.what();
  }
  fs::create_directories(dir / "empty");
  EXPECT_THROW(scenario_files({dir / "empty"}), std::invalid_argument);
  EXPECT_THROW(scenario_files({dir / "suite", dir / "suite" / "a.yaml"}), std::invalid_argument);
}

TEST(CheckClips, AMissingMocapFolderNamesTheSetting) {
  const fs::path dir = run_scratch("clips");
  touch(dir / "mocap" / "set" / "here.bvh", "HIERARCHY\n");
  const std::string text =
      "name: s\nsubject: {height: 1.7, mass: 70, sex: male}\nmotion:\n"
      "  - {type: bvh, file: mocap:set/CLIP, map: m.map, duration: 2}\n";
  auto scenario = [&](const std::string& clip) {
    std::string t = text;
    t.replace(t.find("CLIP"), 4, clip);
    return parse_scenario(t, dir / "s.yaml");
  };
  {
    ScopedEnv env("FORCECAP_MOCAP_DIR", (dir / "mocap").string());
    EXPECT_NO_THROW(check_clips({scenario("here.bvh")}));
    try {
      check_clips({scenario("gone.bvh")});
      FAIL() << "no error";
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("s.yaml:4"), std::string::npos) << what;
      EXPECT_NE(what.find("gone.bvh"), std::string::npos) << what;
      EXPECT_NE(what.find("FORCECAP_MOCAP_DIR"), std::string::npos) << what;
    }
  }
  {
    ScopedEnv env("FORCECAP_MOCAP_DIR", (dir / "no_such_folder").string());
    try {
      check_clips({scenario("here.bvh")});
      FAIL() << "no error";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("FORCECAP_MOCAP_DIR"), std::string::npos) << e.what();
    }
  }
}

TEST(RunTask, ASimulationThatFailsIsAFailedRowPerMethod) {
  const fs::path dir = run_scratch("run_task");
  touch(dir / "broken.yaml",
        "name: broken\nsubject: {height: 1.7, mass: 70, sex: male}\ncalibration: 2\nmotion:\n"
        "  - {type: bvh, file: no_such_clip.bvh, map: no_such.map, duration: 2}\n");
  const TrainedModels models;
  RunSettings settings;
  settings.methods = {"paper_ik", "gauss_newton"};
  settings.models = &models;
  settings.table = "eval";
  const auto results = run_tasks({{dir / "broken.yaml", Variant{}}}, settings);
  ASSERT_EQ(results.size(), 1u);
  ASSERT_EQ(results[0].size(), 2u) << "one row per method, none dropped";
  for (const ScenarioEvaluation& e : results[0]) {
    EXPECT_EQ(e.name, "broken");
    EXPECT_EQ(e.table, "eval");
    EXPECT_NE(e.failure.find("the simulation failed"), std::string::npos) << e.failure;
    EXPECT_NE(e.failure.find("no_such"), std::string::npos) << e.failure;
    EXPECT_TRUE(std::isnan(e.metrics.mpjpe_cm));
  }
  EXPECT_EQ(results[0][1].method, "gauss_newton");
  EXPECT_EQ(summarize(results[0]).failed, 2);
}

// A real clip the rig cannot play: its FAILED row keeps what the rig said of it, the reference's
// notes (the retargeting, and that the clip opens mid-motion with the start that settles it), for
// the progress line to print under the row; the failure names the fall and the chattering contacts.
TEST(RunTask, ARigFailureKeepsTheRigsNotes) {
  try {
    require_mocap_dir();
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  const TrainedModels models = load_trained_models(data_dir() / "models" / "trained");
  RunSettings settings;
  settings.methods = {"forcecap", "gauss_newton"};
  settings.models = &models;
  const fs::path file = data_dir() / "scenarios/real/train/real_wave-left-hand_active_003.yaml";
  testing::internal::CaptureStderr();
  const auto results = run_tasks({{file, Variant{}}}, settings);
  const std::string progress = testing::internal::GetCapturedStderr();
  // the row, then its note, indented under it
  const std::size_t row = progress.find("FAILED (forcecap): the rig failed: fell: ");
  ASSERT_NE(row, std::string::npos) << progress;
  EXPECT_NE(progress.find("\n    note: " + file.string() + ":14: bvh clip ", row), std::string::npos) << progress;
  ASSERT_EQ(results.size(), 1u);
  ASSERT_EQ(results[0].size(), 2u);
  for (const ScenarioEvaluation& e : results[0]) {
    EXPECT_EQ(e.failure.substr(0, 22), "the rig failed: fell: ") << e.failure;
    EXPECT_NE(e.failure.find("; its Newton residual was "), std::string::npos) << e.failure;
    ASSERT_EQ(e.rig_notes.size(), 1u);  // the clip's one note, the opening in it
    const std::string& note = e.rig_notes[0];
    EXPECT_NE(note.find("real_wave-left-hand_active_003.yaml:14: bvh clip "), std::string::npos) << note;
    EXPECT_NE(note.find("; it opens mid-motion"), std::string::npos) << note;
    EXPECT_NE(note.find("start_s: 0.230 plays it from where it settles"), std::string::npos) << note;
  }
  // a scored scenario carries none
  const auto sound = run_tasks({{data_dir() / "scenarios/ci/ci_squat.yaml", Variant{}}}, settings);
  ASSERT_EQ(sound.size(), 1u);
  for (const ScenarioEvaluation& e : sound[0]) {
    EXPECT_EQ(e.failure, "");
    EXPECT_TRUE(e.rig_notes.empty());
  }
}

// the action and style of a real scenario's clip, from its bvh segment
std::pair<std::string, std::string> action_style(const Scenario& s) {
  static const std::regex clip(R"(^mocap:bandai2/dataset-2_([a-z-]+)_([a-z]+)_(\d+)\.bvh$)");
  for (const MotionSegment& seg : s.motion) {
    if (seg.type != "bvh") continue;
    std::smatch m;
    const std::string word = segment_word(seg, "file");
    if (std::regex_match(word, m, clip)) return {m[1], m[2]};
    ADD_FAILURE() << s.file << ": clip " << word;
  }
  ADD_FAILURE() << s.file << ": no bvh segment";
  return {};
}

TEST(RealSuites, SplitByActionAndStyle) {
  const std::set<std::string> held_actions = {"raise-up-both-hands", "wave-both-hands"};
  const std::set<std::string> held_styles = {"elderly", "youthful"};
  std::set<std::string> clips, actions, styles;
  std::map<std::string, int> counts;
  for (const std::string split : {"train", "heldout", "partial"}) {
    for (const fs::path& f : list_suite(data_dir() / "scenarios" / "real" / split)) {
      const Scenario s = load_scenario(f);
      const auto [action, style] = action_style(s);
      const bool a = held_actions.count(action) > 0, st = held_styles.count(style) > 0;
      // train: neither held out; heldout: both; partial: exactly one
      const bool want_action = split == "heldout" || (split == "partial" && a);
      const bool want_style = split == "heldout" || (split == "partial" && !a);
      EXPECT_EQ(a, want_action) << f << ": action " << action << " in " << split;
      EXPECT_EQ(st, want_style) << f << ": style " << style << " in " << split;
      EXPECT_TRUE(clips.insert(segment_word(s.motion.back(), "file")).second) << f << ": a clip twice";
      EXPECT_GE(s.subject.height, 1.55) << f;
      EXPECT_LE(s.subject.height, 1.95) << f;
      EXPECT_DOUBLE_EQ(s.calibration_s, 3.0) << f;
      actions.insert(action);
      styles.insert(style);
      ++counts[split];
    }
  }
  EXPECT_EQ(counts["train"], 60);   // 4 one-hand actions x 5 styles x 3 takes
  EXPECT_EQ(counts["heldout"], 12); // 2 two-hand actions x 2 styles x 3 takes
  EXPECT_EQ(counts["partial"], 54);
  EXPECT_EQ(clips.size(), 126u);
  EXPECT_EQ(actions.size(), 6u);
  EXPECT_EQ(styles.size(), 7u);
}

// training refuses every clip of the held-out suites, naming the file and line, and accepts the
// training suites
TEST(RealSuites, TrainingRefusesTheHeldOutClips) {
  for (const char* split : {"heldout", "partial"}) {
    const std::vector<fs::path> files = list_suite(data_dir() / "scenarios" / "real" / split);
    ASSERT_FALSE(files.empty());
    const Scenario s = load_scenario(files.front());
    try {
      check_not_held_out({s});
      ADD_FAILURE() << split << ": accepted";
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(files.front().string() + ":"), std::string::npos) << what;
      EXPECT_NE(what.find("held out for evaluation"), std::string::npos) << what;
    }
  }
  std::vector<Scenario> train;
  for (const char* dir : {"scenarios/train", "scenarios/real/train"}) {
    for (const fs::path& f : list_suite(data_dir() / dir)) train.push_back(load_scenario(f));
  }
  EXPECT_NO_THROW(check_not_held_out(train));
}

}  // namespace
}  // namespace forcecap::app
