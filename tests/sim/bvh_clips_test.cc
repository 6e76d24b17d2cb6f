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
  EXPECT_FALSE(stood.meta.physics.fell);
  EXPECT_FALSE(stood.meta.physics.foot_slid);
  EXPECT_LT(stood.meta.physics.newton_residual_pct_bw, 1.0);
  EXPECT_NEAR(stood.truth.back().t, smoothed.duration(), 0.02);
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
