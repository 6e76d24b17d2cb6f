// The shipped real clips (mocap_dir()/bandai2, Bandai Namco Research Motion Dataset 2): every raw
// file imports with models/bvh/bandai2.map alone and passes the retargeting check, facing forward
// with the pelvis level at the reference pose. The folder missing is a failure that names
// FORCECAP_MOCAP_DIR, never a skip.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "recon/body/humanoid.h"
#include "recon/contract/data_paths.h"
#include "sim/bvh.h"
#include "sim/rig.h"
#include "sim/scenario.h"

namespace forcecap {
namespace {

const std::filesystem::path kSource = FORCECAP_SOURCE_DATA_DIR;

std::vector<std::filesystem::path> bandai2_clips() {
  std::filesystem::path dir;
  try {
    dir = require_mocap_dir() / "bandai2";
  } catch (const std::exception& e) {
    ADD_FAILURE() << e.what();
    return {};
  }
  std::vector<std::filesystem::path> clips;
  if (std::filesystem::is_directory(dir)) {
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
      if (entry.path().extension() == ".bvh") clips.push_back(entry.path());
    }
  }
  std::sort(clips.begin(), clips.end());
  EXPECT_EQ(clips.size(), 126u) << "expected the 126 Bandai Namco dataset-2 clips in " << dir
                                << " (set FORCECAP_MOCAP_DIR to the folder holding bandai2/)";
  return clips;
}

// An energetic clip through the rig: as scenarios/real/train plays it, with the reference taken
// from the 30 fps clip unsmoothed (the default), the simulated person falls (the trunk past 45
// degrees within 1.2 s of the clip's start); with the reference smoothed by a 40 ms Gaussian
// (smooth_s 0.04) it stands to the end with a Newton residual under the evaluation's 1 % of body
// weight (docs/rig.md, "Reference motions"). The fall is today's controller's: a controller that
// keeps this clip up unsmoothed fails the first expectation, and the clip is then to be replaced by
// one that still falls (docs/metrics.md, "Clips the rig cannot play").
TEST(BvhClips, AnActiveClipStandsOnTheRigWithItsReferenceSmoothed) {
  try {
    require_mocap_dir();
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  const std::filesystem::path file = kSource / "scenarios/real/train/real_raise-up-left-hand_active_001.yaml";
  const Scenario raw = load_scenario(file);
  Scenario smoothed = raw;
  ASSERT_EQ(smoothed.motion.back().type, "bvh");
  smoothed.motion.back().params["smooth_s"] = 0.04;
  const Session fell = simulate_scenario(raw);
  const Session stood = simulate_scenario(smoothed);
  std::printf("unsmoothed: %s; smoothed: Newton %.3f %% of body weight, %s\n", fell.meta.physics.failure.c_str(),
              stood.meta.physics.newton_residual_pct_bw, stood.meta.physics.failure.c_str());
  EXPECT_TRUE(fell.meta.physics.fell);
  EXPECT_EQ(fell.meta.physics.timestep_s, raw.timestep) << "a fall is not run again at a finer step";
  EXPECT_FALSE(stood.meta.physics.fell);
  EXPECT_FALSE(stood.meta.physics.foot_slid);
  EXPECT_LT(stood.meta.physics.newton_residual_pct_bw, 1.0);
  EXPECT_NEAR(stood.truth.back().t, smoothed.duration(), 0.02);
}

// A clip whose fast arm raise makes the feet's contacts chatter at the scenario's 2 ms step (the
// contacts' 5 ms time constant is 2.5 such steps): 0.36 to 0.47 s into the clip the vertical
// contact force on the body jumps between about 70 and 1640 N from step to step, and the momentum
// does not follow it (Newton residual 1.15 % of body weight). The rig runs it again at 1 ms, where the residual is 0.14 %; the session
// is then bit for bit the one the same scenario gives with a 1 ms step of its own, and says so.
TEST(BvhClips, AClipWhoseContactsChatterAtItsStepIsRunAgainAtHalfTheStep) {
  try {
    require_mocap_dir();
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  const Scenario scenario =
      load_scenario(kSource / "scenarios/real/heldout/real_raise-up-both-hands_youthful_002.yaml");
  ASSERT_EQ(scenario.timestep, 0.002);
  SimulateOptions once;
  once.max_step_halvings = 0;
  const Session coarse = simulate_scenario(scenario, once);
  std::vector<std::string> notes;
  SimulateOptions options;
  options.note = [&](const std::string& n) { notes.push_back(n); };
  const Session refined = simulate_scenario(scenario, options);
  Scenario fine = scenario;
  fine.timestep = 0.001;
  const Session direct = simulate_scenario(fine);
  const PhysicsChecks& c = coarse.meta.physics;
  const PhysicsChecks& r = refined.meta.physics;
  std::printf("2 ms: Newton %.3f %%; refined: %.3f %% at %g ms; %s\n", c.newton_residual_pct_bw,
              r.newton_residual_pct_bw, 1000 * r.timestep_s, refined.meta.notes.c_str());
  // at 2 ms it stands, but its truth is not sound
  EXPECT_FALSE(c.fell || c.foot_slid) << c.failure;
  EXPECT_EQ(c.timestep_s, 0.002);
  EXPECT_GE(c.newton_residual_pct_bw, kSoundNewtonResidualPctBw);
  // one halving makes it sound
  EXPECT_FALSE(r.fell || r.foot_slid) << r.failure;
  EXPECT_EQ(r.timestep_s, 0.001);
  EXPECT_LT(r.newton_residual_pct_bw, 0.5 * kSoundNewtonResidualPctBw);
  ASSERT_FALSE(notes.empty());
  EXPECT_NE(notes.back().find("simulating again at 1 ms"), std::string::npos) << notes.back();
  char coarse_text[64];
  std::snprintf(coarse_text, sizeof coarse_text, "%.3f %% of body weight at 2 ms", c.newton_residual_pct_bw);
  EXPECT_NE(refined.meta.notes.find("the rig ran at a 1 ms step"), std::string::npos) << refined.meta.notes;
  EXPECT_NE(refined.meta.notes.find(coarse_text), std::string::npos) << refined.meta.notes;
  // the same session as a scenario set to 1 ms gives, file for file, the note aside
  EXPECT_EQ(direct.meta.notes, "");
  const std::filesystem::path root = std::filesystem::path(FORCECAP_TEST_TMP) / "bvh_clips_step";
  std::filesystem::remove_all(root);
  Session unnoted = refined;
  unnoted.meta.notes = "";
  write_session(root / "refined", unnoted);
  write_session(root / "direct", direct);
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(root / "direct")) {
    const std::filesystem::path other = root / "refined" / entry.path().filename();
    ASSERT_TRUE(std::filesystem::exists(other)) << other;
    std::ifstream a(entry.path(), std::ios::binary), b(other, std::ios::binary);
    std::ostringstream ta, tb;
    ta << a.rdbuf();
    tb << b.rdbuf();
    EXPECT_TRUE(ta.str() == tb.str()) << entry.path().filename();
    ++files;
  }
  EXPECT_GE(files, 4);  // session.json, truth.csv, boards.csv, hands.csv
}

// An energetic wave whose simulated person falls 0.7 s into the clip, the feet's contacts
// chattering before it (Newton residual 3.05 % of body weight up to the fall): a fall is not run
// again (which step holds such a clip is chaotic: at 1 ms this one still falls, three others of the
// eleven that fall stand), but the failure says what the residual was.
TEST(BvhClips, AFallWhoseContactsChatteredIsNotRunAgainButSaysSo) {
  try {
    require_mocap_dir();
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  const Scenario scenario = load_scenario(kSource / "scenarios/real/train/real_wave-left-hand_active_003.yaml");
  const Session session = simulate_scenario(scenario);
  const PhysicsChecks& c = session.meta.physics;
  std::printf("%s\n", c.failure.c_str());
  ASSERT_TRUE(c.fell);
  EXPECT_EQ(c.timestep_s, scenario.timestep);
  EXPECT_GE(c.newton_residual_pct_bw, kSoundNewtonResidualPctBw);
  char said[128];
  std::snprintf(said, sizeof said, "; its Newton residual was %.3f %% of body weight at the scenario's 2 ms step",
                c.newton_residual_pct_bw);
  EXPECT_NE(c.failure.find(said), std::string::npos) << c.failure;
  EXPECT_EQ(c.failure.substr(0, 6), "fell: ") << c.failure;
  EXPECT_EQ(session.meta.notes, "");
}

TEST(BvhClips, EveryBandai2ClipImportsWithTheMapAloneAndPassesTheCheck) {
  const JointMap map = load_joint_map(kSource / "models/bvh/bandai2.map");
  const Humanoid humanoid = make_humanoid(Subject{1.70, 65.0, Sex::kMale});
  std::map<std::string, SegmentCheck> worst;  // per group over all clips, with joint limits
  std::map<std::string, SegmentCheck> free;   // and without
  double lowest_height = 10;
  double highest_height = 0;
  int clips = 0;
  for (const std::filesystem::path& file : bandai2_clips()) {
    SCOPED_TRACE(file.filename().string());
    RetargetInfo info;
    try {
      const BvhClip clip = load_bvh(file);
      const std::vector<Eigen::VectorXd> q = retarget_bvh(clip, map, humanoid, 0.01, &info);
      ASSERT_FALSE(q.empty());
      // the first sample faces +x with the pelvis not rolled: its left axis within 15 deg of
      // the world's y (it may pitch: some styles stand crouched)
      const Eigen::Quaterniond r(q[0][3], q[0][4], q[0][5], q[0][6]);
      EXPECT_GT((r * Eigen::Vector3d::UnitY()).y(), std::cos(15 * M_PI / 180)) << info.describe();
    } catch (const BvhError& e) {
      ADD_FAILURE() << e.what();
      continue;
    }
    EXPECT_EQ(info.forward_source, "hips");
    EXPECT_EQ(info.units, BvhUnits::kCentimetres);
    lowest_height = std::min(lowest_height, info.actor_height_m);
    highest_height = std::max(highest_height, info.actor_height_m);
    for (const SegmentCheck& s : info.segments) {
      if (s.worst_deg >= worst[s.group].worst_deg) {
        worst[s.group] = s;
        worst[s.group].bvh = file.filename().string();
      }
      if (s.free_deg >= free[s.group].free_deg) {
        free[s.group] = s;
        free[s.group].bvh = file.filename().string();
      }
    }
    ++clips;
  }
  std::printf("bandai2: %d clips, actor joint extent %.3f..%.3f m; worst segment angle per group "
              "with joint limits (threshold %.0f deg) and without (threshold %.0f deg):\n", clips,
              lowest_height, highest_height, kRetargetLimitDeg, kRetargetCheckDeg);
  for (const auto& [group, s] : worst) {
    const SegmentCheck& f = free[group];
    std::printf("  %-10s %6.2f deg at %6.2f s in %-45s %6.2f deg at %6.2f s in %s\n",
                group.c_str(), s.worst_deg, s.time_s, s.bvh.c_str(), f.free_deg, f.free_time_s,
                f.bvh.c_str());
  }
  // Segment directions against the clips' own forward kinematics, over every frame of every clip:
  // the segments below a joint of three hinges (pelvis, spine, neck, upper arms, thighs) follow
  // their bones within 2 degrees (measured 1.14, the thorax). A knee or an elbow is one hinge: a
  // real knee's shank leaves the thigh's hinge plane by a few degrees (and the foot's heading
  // splits the difference, docs/bvh.md), and the foot segment ends at the sole where the clip's
  // foot bone ends at the toe joint; those hold within 10 (measured 8.75, the right knee).
  ASSERT_EQ(worst.size(), 14u);
  for (const auto& [group, s] : worst) {
    const bool hinge_or_foot = group.find("knee") != std::string::npos ||
                               group.find("elbow") != std::string::npos ||
                               group.find("ankle") != std::string::npos;
    EXPECT_LT(s.worst_deg, hinge_or_foot ? 10.0 : 2.0) << group << " in " << s.bvh;
  }
}

TEST(BvhClips, TheirZeroPoseIsRefusedAsAReferencePose) {
  // every bone along its joint's own x: with all rotations zero the skeleton lies flat
  const std::vector<std::filesystem::path> clips = bandai2_clips();
  ASSERT_FALSE(clips.empty());
  std::ifstream in(kSource / "models/bvh/bandai2.map");
  std::ostringstream text;
  text << in.rdbuf();
  std::string map_text = text.str();
  map_text.replace(map_text.find("reference: frame 0"), 18, "reference: rest");
  const JointMap map = parse_joint_map(map_text, "rest.map");
  try {
    retarget_bvh(load_bvh(clips.front()), map, make_humanoid(Subject{1.70, 65.0, Sex::kMale}),
                 0.01);
    ADD_FAILURE() << "no error";
  } catch (const BvhError& e) {
    EXPECT_NE(std::string(e.what()).find("not a person's standing height"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("reference pose rest"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace forcecap
