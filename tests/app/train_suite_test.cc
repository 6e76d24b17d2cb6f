// The cross-validation halves of `forcecap evaluate --tables`: disjoint, covering the training
// suites, no action-and-style group in both, every action and style in each. The training
// sessions' cache: reused for the same inputs only (the scenario's text, its clip and joint map).
#include "app/train_suite.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "recon/contract/data_paths.h"
#include "sim/scenario.h"
#include "tests/test_scratch.h"

namespace forcecap::app {
namespace {

namespace fs = std::filesystem;

// training_sessions on one scenario file with a cache, its stderr (which says "cached" or
// "simulated") into *log; expects one session back
std::vector<Session> train_one_logged(const fs::path& file, const fs::path& cache, std::string* log) {
  ::testing::internal::CaptureStderr();
  std::vector<Session> s = training_sessions({file}, cache, 1);
  *log = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(s.size(), 1u) << *log;
  return s;
}

// A cached session is reused while its scenario file is unchanged; an edit that keeps the name
// and seed (here the quiet stand's length) is simulated again, and the session is the edited
// scenario's: 2 s longer.
TEST(TrainingCache, ReusesASessionOnlyForTheSameScenarioText) {
  const fs::path dir = testing::test_scratch_dir("train_cache");
  const fs::path file = dir / "cache_stand.yaml", cache = dir / "cache";
  const auto write = [&](double stand_s) {
    std::ofstream(file) << "name: cache_stand\nseed: 3\nsubject: {height: 1.75, mass: 70, sex: male}\n"
                           "calibration: 1.0\nmotion:\n  - {type: quiet_stand, duration: "
                        << stand_s << "}\n";
  };
  const auto run = [&](std::string* log) {
    const std::vector<Session> s = train_one_logged(file, cache, log);
    return s.empty() ? 0.0 : s[0].truth.back().t - s[0].truth.front().t;
  };
  std::string log;
  write(2);
  const double first = run(&log);
  EXPECT_NE(log.find("simulated"), std::string::npos) << log;
  EXPECT_NEAR(run(&log), first, 1e-12);
  EXPECT_NE(log.find("cached"), std::string::npos) << log;
  write(4);
  const double edited = run(&log);
  EXPECT_NE(log.find("simulated"), std::string::npos) << log;
  EXPECT_NEAR(edited - first, 2.0, 0.02);
  // a session without its inputs' hash beside it (a write cut short) is simulated again
  ASSERT_TRUE(fs::remove(cache / "cache_stand" / "inputs.txt"));
  EXPECT_NEAR(run(&log), edited, 1e-12);
  EXPECT_NE(log.find("simulated"), std::string::npos) << log;
}

// The clip and the joint map a bvh segment names are cache inputs: the same scenario text with the
// clip or the map file changed under it is simulated again.
TEST(TrainingCache, AChangedClipIsSimulatedAgain) {
  const fs::path dir = testing::test_scratch_dir("train_cache");
  const fs::path root(FORCECAP_SOURCE_DATA_DIR);
  fs::copy_file(root / "scenarios/clips/arms_sway.bvh", dir / "clip.bvh");
  fs::copy_file(root / "models/bvh/cmu31.map", dir / "joints.map");
  const fs::path file = dir / "cache_clip.yaml", cache = dir / "cache";
  std::ofstream(file) << "name: cache_clip\nseed: 3\nsubject: {height: 1.75, mass: 70, sex: male}\n"
                         "calibration: 1.0\nmotion:\n  - {type: bvh, file: clip.bvh, map: joints.map, duration: 1}\n";
  std::string log;
  const auto run = [&]() { train_one_logged(file, cache, &log); };
  run();
  run();
  EXPECT_NE(log.find("cached"), std::string::npos) << log;
  std::ofstream(dir / "clip.bvh", std::ios::app) << "\n";  // the same motion, other bytes
  run();
  EXPECT_NE(log.find("simulated"), std::string::npos) << log;
  run();
  EXPECT_NE(log.find("cached"), std::string::npos) << log;
  std::ofstream(dir / "joints.map", std::ios::app) << "# the same map, other bytes\n";
  run();
  EXPECT_NE(log.find("simulated"), std::string::npos) << log;
}

TEST(CrossValidation, GroupsDropTheTakeOnly) {
  EXPECT_EQ(cross_validation_group("a/real_wave-left-hand_active_002.yaml"), "real_wave-left-hand_active");
  EXPECT_EQ(cross_validation_group("train_squat_m182.yaml"), "train_squat_m182");
  EXPECT_EQ(cross_validation_group("train_quiet_sway.yaml"), "train_quiet_sway");
  EXPECT_EQ(cross_validation_group("x_.yaml"), "x_");
}

TEST(CrossValidation, HalvesAreDisjointCoverTrainAndSplitGroups) {
  std::vector<std::vector<fs::path>> suites;
  std::set<fs::path> all;
  for (const fs::path& dir : default_training_suites()) {
    suites.push_back(list_suite(dir));
    ASSERT_FALSE(suites.back().empty()) << dir;
    all.insert(suites.back().begin(), suites.back().end());
  }
  const auto halves = cross_validation_halves(suites);
  const std::set<fs::path> a(halves[0].begin(), halves[0].end()), b(halves[1].begin(), halves[1].end());
  EXPECT_EQ(a.size(), halves[0].size()) << "no file twice";
  EXPECT_EQ(b.size(), halves[1].size());
  for (const fs::path& f : a) EXPECT_EQ(b.count(f), 0u) << f << " in both halves";
  std::set<fs::path> both = a;
  both.insert(b.begin(), b.end());
  EXPECT_EQ(both, all) << "the halves cover train";
  // no group (one clip's action and style, all takes) in both halves
  std::set<std::string> groups_a;
  for (const fs::path& f : a) groups_a.insert(cross_validation_group(f));
  for (const fs::path& f : b) EXPECT_EQ(groups_a.count(cross_validation_group(f)), 0u) << f;
  // each suite halved: sizes within one group (3 takes) of each other, sim and real alike
  for (const auto& suite : suites) {
    const std::set<fs::path> in(suite.begin(), suite.end());
    long na = 0, nb = 0;
    for (const fs::path& f : a) na += in.count(f);
    for (const fs::path& f : b) nb += in.count(f);
    EXPECT_LE(std::abs(na - nb), 3) << suite.front().parent_path();
    EXPECT_GT(na, 0);
    EXPECT_GT(nb, 0);
  }
  // the real half: every action and every style of train in each half
  for (const auto* half : {&a, &b}) {
    std::set<std::string> actions, styles;
    for (const fs::path& f : *half) {
      const std::string g = cross_validation_group(f);
      if (g.rfind("real_", 0) != 0) continue;
      const auto cut = g.find_last_of('_');
      actions.insert(g.substr(5, cut - 5));
      styles.insert(g.substr(cut + 1));
    }
    EXPECT_EQ(actions.size(), 4u);
    EXPECT_EQ(styles.size(), 5u);
  }
  // deterministic
  EXPECT_EQ(cross_validation_halves(suites), halves);
}

}  // namespace
}  // namespace forcecap::app
