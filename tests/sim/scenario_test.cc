#include "sim/scenario.h"

#include <cmath>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "sim/bvh.h"

namespace forcecap {
namespace {

const char* kFull = R"(name: squat_slow
seed: 7
subject: {height: 1.62, mass: 55, sex: female}
boards:
  left: {x: 0.01, y: 0.18, yaw: 90}
  right: {x: -0.01, y: -0.18, yaw: -90}
camera: {position: [3, 0.5, 1.3], look_at: [0, 0, 0.9]}
calibration: 4.0
timestep: 0.0005
devices:
  boards: {noise_scale: 2.0, dropout_prob: 0.05, median_interval_s: 0.01, mean_interval_s: 0.02,
           max_gap_s: 0.5, sample_noise_n: 0.9, quantum_kg: 0.01, gain_error_sd: 0.004,
           offset_error_sd_n: 1.5}
  move: {enabled: false, noise_m: 0.003, latency_s: 0.02, rate_hz: 30}
  imu: {enabled: true, rate_hz: 200, accel_noise: 0.06, gyro_noise: 0.004, accel_bias_sd: 0.2,
        gyro_bias_sd: 0.02}
  kinect: {enabled: true, rate_hz: 15, noise_m: 0.03, latency_s: 0.1, crouch_failure: false,
           overlap_failure: true}
motion:
  - {type: squat, duration: 6, depth: 0.25, rate: 0.4}
  - {type: lean, duration: 4, direction: left, amplitude: 12}
  - {type: lean, duration: 4, direction: 45}
  - {type: bvh, duration: 3, file: clips/walk.bvh, map: maps/cmu.yaml}
  - type: quiet_stand
    duration: 2
thresholds: {com_rmse_cm_horizontal: 1.5, hand_err_cm: 3}
)";

TEST(Scenario, FullExampleRoundTripsToTheStruct) {
  const Scenario s = parse_scenario(kFull, "dir/full.yaml");
  EXPECT_EQ(s.name, "squat_slow");
  EXPECT_EQ(s.file, std::filesystem::path("dir/full.yaml"));
  EXPECT_EQ(s.seed, 7u);
  EXPECT_DOUBLE_EQ(s.subject.height, 1.62);
  EXPECT_DOUBLE_EQ(s.subject.mass, 55);
  EXPECT_EQ(s.subject.sex, Sex::kFemale);
  EXPECT_DOUBLE_EQ(s.boards[0].x, 0.01);
  EXPECT_DOUBLE_EQ(s.boards[0].y, 0.18);
  EXPECT_NEAR(s.boards[0].yaw, M_PI / 2, 1e-12);
  EXPECT_NEAR(s.boards[1].yaw, -M_PI / 2, 1e-12);
  EXPECT_DOUBLE_EQ(s.boards[1].y, -0.18);
  EXPECT_TRUE(s.camera.position.isApprox(Eigen::Vector3d(3, 0.5, 1.3)));
  EXPECT_TRUE(s.camera.look_at.isApprox(Eigen::Vector3d(0, 0, 0.9)));
  EXPECT_DOUBLE_EQ(s.calibration_s, 4.0);
  EXPECT_DOUBLE_EQ(s.timestep, 0.0005);

  EXPECT_DOUBLE_EQ(s.sensors.boards.noise_scale, 2.0);
  EXPECT_DOUBLE_EQ(s.sensors.boards.dropout_prob, 0.05);
  EXPECT_DOUBLE_EQ(s.sensors.boards.median_interval_s, 0.01);
  EXPECT_DOUBLE_EQ(s.sensors.boards.mean_interval_s, 0.02);
  EXPECT_DOUBLE_EQ(s.sensors.boards.max_gap_s, 0.5);
  EXPECT_DOUBLE_EQ(s.sensors.boards.sample_noise_n, 0.9);
  EXPECT_DOUBLE_EQ(s.sensors.boards.gain_error_sd, 0.004);
  EXPECT_DOUBLE_EQ(s.sensors.boards.offset_error_sd_n, 1.5);
  EXPECT_FALSE(s.sensors.move.enabled);
  EXPECT_DOUBLE_EQ(s.sensors.move.noise_m, 0.003);
  EXPECT_DOUBLE_EQ(s.sensors.move.latency_s, 0.02);
  EXPECT_DOUBLE_EQ(s.sensors.move.rate_hz, 30);
  EXPECT_TRUE(s.sensors.imu.enabled);
  EXPECT_DOUBLE_EQ(s.sensors.imu.rate_hz, 200);
  EXPECT_DOUBLE_EQ(s.sensors.imu.accel_noise, 0.06);
  EXPECT_DOUBLE_EQ(s.sensors.imu.gyro_noise, 0.004);
  EXPECT_DOUBLE_EQ(s.sensors.imu.accel_bias_sd, 0.2);
  EXPECT_DOUBLE_EQ(s.sensors.imu.gyro_bias_sd, 0.02);
  EXPECT_TRUE(s.sensors.kinect.enabled);
  EXPECT_DOUBLE_EQ(s.sensors.kinect.rate_hz, 15);
  EXPECT_DOUBLE_EQ(s.sensors.kinect.noise_m, 0.03);
  EXPECT_DOUBLE_EQ(s.sensors.kinect.latency_s, 0.1);
  EXPECT_FALSE(s.sensors.kinect.crouch_failure);
  EXPECT_TRUE(s.sensors.kinect.overlap_failure);

  ASSERT_EQ(s.motion.size(), 5u);
  EXPECT_EQ(s.motion[0].type, "squat");
  EXPECT_DOUBLE_EQ(s.motion[0].duration, 6);
  EXPECT_DOUBLE_EQ(s.motion[0].params.at("depth"), 0.25);
  EXPECT_DOUBLE_EQ(s.motion[0].params.at("rate"), 0.4);
  EXPECT_EQ(s.motion[0].line, 20);
  EXPECT_EQ(s.motion[1].text.at("direction"), "left");
  EXPECT_DOUBLE_EQ(segment_param(s.motion[1], "amplitude"), 12);
  EXPECT_DOUBLE_EQ(segment_param(s.motion[1], "rate"), 0.25);  // the default
  EXPECT_DOUBLE_EQ(s.motion[2].params.at("direction"), 45);
  EXPECT_EQ(s.motion[2].text.count("direction"), 0u);
  EXPECT_EQ(segment_word(s.motion[3], "file"), "clips/walk.bvh");
  EXPECT_EQ(segment_word(s.motion[3], "map"), "maps/cmu.yaml");
  EXPECT_EQ(s.motion[4].type, "quiet_stand");
  EXPECT_EQ(s.motion[4].line, 24);
  EXPECT_DOUBLE_EQ(s.duration(), 4.0 + 6 + 4 + 4 + 3 + 2);
  EXPECT_DOUBLE_EQ(s.thresholds.at("com_rmse_cm_horizontal"), 1.5);
  EXPECT_DOUBLE_EQ(s.thresholds.at("hand_err_cm"), 3);
}

TEST(Scenario, MinimalScenarioTakesTheDefaults) {
  const Scenario s = parse_scenario(
      "name: m\nsubject: {height: 1.75, mass: 70, sex: male}\nmotion: [{type: quiet_stand, "
      "duration: 2}]\n",
      "m.yaml");
  const Scenario defaults;
  EXPECT_EQ(s.seed, defaults.seed);
  EXPECT_DOUBLE_EQ(s.calibration_s, defaults.calibration_s);
  EXPECT_DOUBLE_EQ(s.timestep, defaults.timestep);
  EXPECT_DOUBLE_EQ(s.boards[0].y, defaults.boards[0].y);
  EXPECT_TRUE(s.sensors.move.enabled);
  EXPECT_FALSE(s.sensors.imu.enabled);
  EXPECT_DOUBLE_EQ(segment_param(s.motion[0], "sway_cm"), 0.5);
  EXPECT_DOUBLE_EQ(s.duration(), defaults.calibration_s + 2);
}

struct Malformed {
  const char* what;
  std::string text;
  int line;
  const char* reason;  // a substring of the reason
};

const std::string kScenarioHead = "name: bad\nsubject: {height: 1.75, mass: 70, sex: male}\n";
const std::string kMotion = "motion: [{type: quiet_stand, duration: 2}]\n";

TEST(Scenario, MalformedInputNamesLineAndReason) {
  const std::vector<Malformed> cases = {
      {"yaml syntax", kScenarioHead + "motion: [{type: squat, duration: 2}\n", 4, "YAML syntax"},
      {"bad indentation", kScenarioHead + "  seed: 3\n" + kMotion, 3, "YAML syntax"},
      {"unknown top key", kScenarioHead + "seeed: 3\n" + kMotion, 3, "unknown key 'seeed'"},
      {"unknown subject key", "name: a\nsubject: {height: 1.75, mass: 70, sex: male, age: 3}\n" + kMotion,
       2, "unknown key 'age'"},
      {"unknown device key", kScenarioHead + "devices:\n  move: {enabled: true, noise: 0.1}\n" + kMotion, 4,
       "unknown key 'noise'"},
      {"unknown device", kScenarioHead + "devices:\n  lidar: {}\n" + kMotion, 4, "unknown key 'lidar'"},
      {"unknown segment param", kScenarioHead + "motion:\n  - {type: squat, duration: 4, dept: 0.2}\n", 4,
       "unknown key 'dept'"},
      {"param of another primitive", kScenarioHead + "motion:\n  - {type: squat, duration: 4, side: left}\n",
       4, "unknown key 'side'"},
      {"unknown motion type", kScenarioHead + "motion:\n  - {type: jump, duration: 4}\n", 4,
       "unknown motion type 'jump'"},
      {"duplicate key", kScenarioHead + "seed: 1\nseed: 2\n" + kMotion, 4, "duplicate key 'seed'"},
      {"wrong type number", "name: a\nsubject: {height: tall, mass: 70, sex: male}\n" + kMotion, 2,
       "subject.height"},
      {"wrong type map", kScenarioHead + "camera: [1, 2, 3]\n" + kMotion, 3, "camera: expected a mapping"},
      {"wrong type bool", kScenarioHead + "devices:\n  imu: {enabled: maybe}\n" + kMotion, 4,
       "expected true or false"},
      {"wrong type list", kScenarioHead + "motion: {type: squat}\n", 3, "non-empty list"},
      {"bad seed", kScenarioHead + "seed: -4\n" + kMotion, 3, "seed"},
      {"bad word", kScenarioHead + "motion:\n  - {type: lean, duration: 4, direction: up}\n", 4,
       "expected one of forward, back, left, right"},
      {"height out of range", "name: a\nsubject: {height: 2.5, mass: 70, sex: male}\n" + kMotion, 2,
       "outside [1.2, 2.2]"},
      {"mass out of range", "name: a\n\nsubject:\n  height: 1.7\n  mass: 20\n  sex: male\n" + kMotion,
       5, "subject.mass"},
      {"timestep too large", kScenarioHead + "timestep: 0.005\n" + kMotion, 3, "timestep"},
      {"negative noise", kScenarioHead + "devices:\n  move: {noise_m: -0.1}\n" + kMotion, 4, "noise_m"},
      {"zero duration", kScenarioHead + "motion:\n  - {type: squat, duration: 0}\n", 4, "duration"},
      {"duration below minimum", kScenarioHead + "motion:\n  - {type: one_leg_stand, duration: 2}\n", 4,
       "at least"},
      {"param out of range", kScenarioHead + "motion:\n  - {type: squat, duration: 4, depth: 0.9}\n", 4,
       "depth"},
      {"bvh smoothing out of range",
       kScenarioHead + "motion:\n  - {type: bvh, duration: 2, file: a.bvh, map: m.map, smooth_s: 0.5}\n", 4,
       "motion[0] (bvh).smooth_s: 0.5 is outside [0, 0.2]"},
      {"bvh smoothing not a number",
       kScenarioHead + "motion:\n  - {type: bvh, duration: 2, file: a.bvh, map: m.map, smooth_s: much}\n", 4,
       "motion[0] (bvh).smooth_s: expected a finite number, got 'much'"},
      {"a bvh start before the clip",
       kScenarioHead + "motion:\n  - {type: bvh, duration: 2, file: a.bvh, map: m.map, start_s: -0.1}\n", 4,
       "motion[0] (bvh).start_s: -0.1 is outside [0, 600]"},
      {"nan", kScenarioHead + "calibration: .nan\n" + kMotion, 3, "finite"},
      {"missing name", "subject: {height: 1.75, mass: 70, sex: male}\n" + kMotion, 1,
       "missing required key 'name'"},
      {"missing mass", "name: a\nsubject: {height: 1.75, sex: male}\n" + kMotion, 2,
       "missing required key 'mass'"},
      {"missing duration", kScenarioHead + "motion:\n  - {type: squat}\n", 4,
       "missing required key 'duration'"},
      {"missing bvh file", kScenarioHead + "motion:\n  - {type: bvh, duration: 2, map: m.yaml}\n", 4,
       "missing required key 'file'"},
      {"overlapping boards",
       kScenarioHead + "boards:\n  left: {x: 0, y: 0.15, yaw: 0}\n  right: {x: 0, y: -0.15, yaw: 0}\n" + kMotion,
       4, "overlap"},
      {"swapped boards",
       kScenarioHead + "boards:\n  left: {x: 0, y: -0.2, yaw: 90}\n  right: {x: 0, y: 0.2, yaw: 90}\n" + kMotion,
       4, "left board"},
      {"single board beside two",
       kScenarioHead + "boards:\n  single: {x: 0, y: 0}\n  left: {x: 0, y: 0.17, yaw: 90}\n" + kMotion, 5,
       "unknown key 'left'"},
      {"single board feet too far apart", kScenarioHead + "boards:\n  single: {x: 0, y: 0, feet: 0.4}\n" + kMotion, 4,
       "boards.single.feet"},
      {"single board without y", kScenarioHead + "boards:\n  single: {x: 0}\n" + kMotion, 4,
       "missing required key 'y'"},
      {"not a mapping", "- 1\n- 2\n", 1, "must be a mapping"},
      {"threshold not a number", kScenarioHead + kMotion + "thresholds: {mpjpe_cm: big}\n", 4, "mpjpe_cm"},
  };
  for (const Malformed& c : cases) {
    try {
      parse_scenario(c.text, "bad.yaml");
      ADD_FAILURE() << c.what << ": accepted";
    } catch (const ScenarioError& e) {
      EXPECT_EQ(e.file(), "bad.yaml") << c.what;
      EXPECT_EQ(e.line(), c.line) << c.what << ": " << e.what();
      EXPECT_NE(e.reason().find(c.reason), std::string::npos) << c.what << ": " << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.yaml:" + std::to_string(c.line)), std::string::npos);
    }
  }
}

// one board under both feet: that board first, the other parked out of reach, the feet on the
// board's left-right axis
TEST(Scenario, SingleBoardParses) {
  const Scenario s = parse_scenario(kScenarioHead + "boards:\n  single: {x: 0.02, y: -0.01, yaw: 0, feet: 0.24}\n" + kMotion,
                                    "single.yaml");
  EXPECT_TRUE(s.single_board);
  EXPECT_DOUBLE_EQ(s.single_board_foot_separation_m, 0.24);
  EXPECT_DOUBLE_EQ(s.boards[0].x, 0.02);
  EXPECT_DOUBLE_EQ(s.boards[0].y, -0.01);
  EXPECT_DOUBLE_EQ(s.boards[0].yaw, 0.0);
  EXPECT_NEAR(s.boards[1].y, -0.01 - kParkedBoardDistanceM, 1e-12);
  // yaw 0: the board's right is the world -y, so the left foot stands at +y
  const Eigen::Vector3d l = stance_foot(s, s.boards, 0), r = stance_foot(s, s.boards, 1);
  EXPECT_NEAR(l.x(), 0.02, 1e-12);
  EXPECT_NEAR(l.y(), -0.01 + 0.12, 1e-12);
  EXPECT_NEAR(r.y(), -0.01 - 0.12, 1e-12);
  EXPECT_NEAR(l.z(), kBoardSurfaceHeight, 1e-12);
  // two boards: the board centres, as before
  const Scenario two = parse_scenario(kScenarioHead + kMotion, "two.yaml");
  EXPECT_FALSE(two.single_board);
  EXPECT_NEAR(stance_foot(two, two.boards, 1).y(), two.boards[1].y, 1e-12);
  EXPECT_NEAR(stance_foot(two, two.boards, 0).x(), two.boards[0].x, 1e-12);
  // the default separation is the reconstruction's assumed stance (CalibrationParams)
  const Scenario d = parse_scenario(kScenarioHead + "boards:\n  single: {x: 0, y: 0}\n" + kMotion, "d.yaml");
  EXPECT_DOUBLE_EQ(d.single_board_foot_separation_m, 0.20);
}

TEST(Scenario, VariationIsOnByDefaultAndParses) {
  const std::string minimal = kScenarioHead + kMotion;
  const Scenario defaults = parse_scenario(minimal, "m.yaml");
  EXPECT_TRUE(defaults.variation.enabled);
  EXPECT_EQ(defaults.variation.enabled, Scenario{}.variation.enabled);
  EXPECT_DOUBLE_EQ(defaults.variation.segment_length, 0.05);
  EXPECT_DOUBLE_EQ(defaults.variation.mass, 0.15);
  EXPECT_DOUBLE_EQ(defaults.variation.board_position, 0.01);
  EXPECT_DOUBLE_EQ(defaults.variation.board_yaw_deg, 2.0);

  EXPECT_FALSE(parse_scenario(kScenarioHead + "variation: off\n" + kMotion, "m.yaml").variation.enabled);
  EXPECT_FALSE(parse_scenario(kScenarioHead + "variation: false\n" + kMotion, "m.yaml").variation.enabled);
  EXPECT_TRUE(parse_scenario(kScenarioHead + "variation: on\n" + kMotion, "m.yaml").variation.enabled);

  const Scenario sized = parse_scenario(
      kScenarioHead + "variation: {segment_length: 0.03, mass: 0.1, com: 0.02, foot_length: 0.04,\n"
              "            hand_offset: 0.01, board_position: 0.005, board_yaw: 1}\n" + kMotion,
      "m.yaml");
  const BodyVariationConfig& v = sized.variation;
  EXPECT_TRUE(v.enabled);
  EXPECT_DOUBLE_EQ(v.segment_length, 0.03);
  EXPECT_DOUBLE_EQ(v.mass, 0.1);
  EXPECT_DOUBLE_EQ(v.com, 0.02);
  EXPECT_DOUBLE_EQ(v.foot_length, 0.04);
  EXPECT_DOUBLE_EQ(v.hand_offset, 0.01);
  EXPECT_DOUBLE_EQ(v.board_position, 0.005);
  EXPECT_DOUBLE_EQ(v.board_yaw_deg, 1.0);
  // a size left out keeps its default
  const Scenario partial = parse_scenario(kScenarioHead + "variation: {mass: 0}\n" + kMotion, "m.yaml");
  EXPECT_DOUBLE_EQ(partial.variation.mass, 0.0);
  EXPECT_DOUBLE_EQ(partial.variation.segment_length, 0.05);
}

TEST(Scenario, BadVariationNamesLineAndReason) {
  const std::vector<Malformed> cases = {
      {"not a switch", kScenarioHead + "variation: maybe\n" + kMotion, 3, "variation: expected off, on"},
      {"empty", kScenarioHead + "variation:\n" + kMotion, 3, "got nothing"},
      {"unknown size", kScenarioHead + "variation:\n  height: 0.01\n" + kMotion, 4, "unknown key 'height'"},
      {"negative", kScenarioHead + "variation:\n  mass: -0.1\n" + kMotion, 4, "variation.mass"},
      {"too large", kScenarioHead + "variation: {segment_length: 0.5}\n" + kMotion, 3,
       "variation.segment_length (fraction): 0.5 is outside [0, 0.15]"},
      {"yaw too large", kScenarioHead + "\nvariation:\n  board_yaw: 10\n" + kMotion, 5, "variation.board_yaw (deg)"},
      {"not a number", kScenarioHead + "variation: {com: wide}\n" + kMotion, 3, "variation.com"},
  };
  for (const Malformed& c : cases) {
    try {
      parse_scenario(c.text, "bad.yaml");
      ADD_FAILURE() << c.what << ": accepted";
    } catch (const ScenarioError& e) {
      EXPECT_EQ(e.line(), c.line) << c.what << ": " << e.what();
      EXPECT_NE(e.reason().find(c.reason), std::string::npos) << c.what << ": " << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.yaml:" + std::to_string(c.line)), std::string::npos);
    }
  }
}

TEST(Scenario, SensorModelFieldsAndFrictionParse) {
  const Scenario s = parse_scenario(
      kScenarioHead + "friction: 0.6\n"
              "devices:\n"
              "  boards: {base_jitter_s: 0.001, gap_tail_exponent: 1.5, suppress_unchanged: false}\n"
              "  imu: {accel_counts_per_g: 200, gyro_slow_range_dps: 300, gyro_fast_range_dps: 1800}\n"
              "  kinect: {crouch_drop_fraction: 0.3, crouch_pull: 0.4, focal_px: 600,\n"
              "           torso_radius_m: 0.15, limb_radius_m: 0.06, overlap_merge_depth_m: 0.2}\n" +
          kMotion,
      "fields.yaml");
  EXPECT_DOUBLE_EQ(s.friction, 0.6);
  EXPECT_DOUBLE_EQ(s.sensors.boards.base_jitter_s, 0.001);
  EXPECT_DOUBLE_EQ(s.sensors.boards.gap_tail_exponent, 1.5);
  EXPECT_FALSE(s.sensors.boards.suppress_unchanged);
  EXPECT_DOUBLE_EQ(s.sensors.imu.accel_counts_per_g, 200);
  EXPECT_DOUBLE_EQ(s.sensors.imu.gyro_slow_range_dps, 300);
  EXPECT_DOUBLE_EQ(s.sensors.imu.gyro_fast_range_dps, 1800);
  EXPECT_DOUBLE_EQ(s.sensors.kinect.crouch_drop_fraction, 0.3);
  EXPECT_DOUBLE_EQ(s.sensors.kinect.crouch_pull, 0.4);
  EXPECT_DOUBLE_EQ(s.sensors.kinect.focal_px, 600);
  EXPECT_DOUBLE_EQ(s.sensors.kinect.torso_radius_m, 0.15);
  EXPECT_DOUBLE_EQ(s.sensors.kinect.limb_radius_m, 0.06);
  EXPECT_DOUBLE_EQ(s.sensors.kinect.overlap_merge_depth_m, 0.2);
  // the defaults are sensor_config.h's
  const Scenario d = parse_scenario(kScenarioHead + kMotion, "defaults.yaml");
  EXPECT_DOUBLE_EQ(d.friction, Scenario().friction);
  EXPECT_DOUBLE_EQ(d.sensors.boards.gap_tail_exponent, BoardNoiseConfig().gap_tail_exponent);
  EXPECT_TRUE(d.sensors.boards.suppress_unchanged);
  EXPECT_DOUBLE_EQ(d.sensors.imu.gyro_fast_range_dps, ImuConfig().gyro_fast_range_dps);
  EXPECT_DOUBLE_EQ(d.sensors.kinect.focal_px, KinectConfig().focal_px);
}

TEST(Scenario, SensorModelConstraintsAreErrors) {
  const std::vector<Malformed> cases = {
      {"jitter above half the median", kScenarioHead + "devices:\n  boards: {base_jitter_s: 0.006}\n" + kMotion, 4,
       "base_jitter_s must be below half"},
      {"tail exponent 1", kScenarioHead + "devices:\n  boards: {gap_tail_exponent: 1}\n" + kMotion, 4,
       "gap_tail_exponent must be > 1"},
      {"tail exponent out of range", kScenarioHead + "devices:\n  boards: {gap_tail_exponent: 0.5}\n" + kMotion, 4,
       "gap_tail_exponent"},
      {"gaps no longer than twice the median",
       kScenarioHead + "devices:\n  boards: {median_interval_s: 0.01, mean_interval_s: 0.015, max_gap_s: 0.02}\n" +
           kMotion,
       4, "max_gap_s must exceed twice median_interval_s"},
      {"mean beyond the gaps",
       kScenarioHead + "devices:\n  boards: {median_interval_s: 0.01, mean_interval_s: 0.2, max_gap_s: 0.25}\n" +
           kMotion,
       4, "no timing model fits"},
      {"suppress not a bool", kScenarioHead + "devices:\n  boards: {suppress_unchanged: often}\n" + kMotion, 4,
       "expected true or false"},
      {"zero accel counts", kScenarioHead + "devices:\n  imu: {accel_counts_per_g: 0}\n" + kMotion, 4,
       "accel_counts_per_g"},
      {"fast range below slow", kScenarioHead + "devices:\n  imu: {gyro_slow_range_dps: 500, gyro_fast_range_dps: 400}\n" +
           kMotion,
       4, "gyro_fast_range_dps must be at least"},
      {"crouch fraction 1", kScenarioHead + "devices:\n  kinect: {crouch_drop_fraction: 1}\n" + kMotion, 4,
       "crouch_drop_fraction must be strictly between"},
      {"crouch pull above 1", kScenarioHead + "devices:\n  kinect: {crouch_pull: 1.5}\n" + kMotion, 4, "crouch_pull"},
      {"zero focal length", kScenarioHead + "devices:\n  kinect: {focal_px: 0}\n" + kMotion, 4, "focal_px"},
      {"negative merge depth", kScenarioHead + "devices:\n  kinect: {overlap_merge_depth_m: -0.1}\n" + kMotion, 4,
       "overlap_merge_depth_m"},
      {"friction out of range", kScenarioHead + "friction: 0\n" + kMotion, 3, "friction"},
  };
  for (const Malformed& c : cases) {
    try {
      parse_scenario(c.text, "bad.yaml");
      ADD_FAILURE() << c.what << ": accepted";
    } catch (const ScenarioError& e) {
      EXPECT_EQ(e.line(), c.line) << c.what << ": " << e.what();
      EXPECT_NE(e.reason().find(c.reason), std::string::npos) << c.what << ": " << e.what();
    }
  }
}

TEST(Scenario, EmptyAndMissingFilesAreErrors) {
  EXPECT_THROW(parse_scenario("", "e.yaml"), ScenarioError);
  EXPECT_THROW(parse_scenario("# only a comment\n", "e.yaml"), ScenarioError);
  try {
    load_scenario("/nonexistent/none.yaml");
    ADD_FAILURE() << "a missing file was read";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.line(), 0);
    EXPECT_EQ(e.file(), "/nonexistent/none.yaml");
  }
  EXPECT_THROW(list_suite("/nonexistent/suite"), ScenarioError);
}

TEST(Scenario, EveryScenarioFileLoads) {
  const std::filesystem::path root = std::filesystem::path(FORCECAP_SOURCE_DATA_DIR) / "scenarios";
  std::set<std::string> names, types;
  std::set<double> heights;
  int imu = 0, kinect = 0;
  const std::map<std::string, std::size_t> minimum = {{"ci", 3}, {"eval", 10}, {"train", 10}};
  for (const auto& [suite, count] : minimum) {
    const auto files = list_suite(root / suite);
    EXPECT_GE(files.size(), count) << suite;
    for (const auto& file : files) {
      const Scenario s = load_scenario(file);
      EXPECT_TRUE(names.insert(s.name).second) << "duplicate scenario name " << s.name;
      EXPECT_EQ(s.name, file.stem().string()) << file;
      for (const MotionSegment& m : s.motion) types.insert(m.type);
      heights.insert(s.subject.height);
      imu += s.sensors.imu.enabled;
      kinect += s.sensors.kinect.enabled;
      const double motion_s = s.duration() - s.calibration_s;
      if (suite == "ci") {
        EXPECT_GE(motion_s, 4.0) << file;
        EXPECT_LE(motion_s, 6.0) << file;
      } else if (suite == "eval") {
        EXPECT_GE(motion_s, 10.0) << file;
        EXPECT_LE(motion_s, 20.0) << file;
        EXPECT_TRUE(s.sensors.move.enabled) << file;
      }
    }
  }
  // no training scenario repeats an evaluation one (same subject, seed and motion)
  const auto signature = [](const Scenario& s) {
    std::string out = std::to_string(s.subject.height) + "/" + std::to_string(s.subject.mass) + "/" +
                      std::to_string(s.seed);
    for (const MotionSegment& m : s.motion) {
      out += "|" + m.type + ":" + std::to_string(m.duration);
      for (const auto& [k, v] : m.params) out += "," + k + "=" + std::to_string(v);
      for (const auto& [k, v] : m.text) out += "," + k + "=" + v;
    }
    return out;
  };
  std::set<std::string> eval_signatures;
  for (const auto& file : list_suite(root / "eval")) eval_signatures.insert(signature(load_scenario(file)));
  for (const auto& file : list_suite(root / "train"))
    EXPECT_FALSE(eval_signatures.count(signature(load_scenario(file)))) << file << " repeats an eval scenario";
  // every primitive is exercised somewhere, by at least three body sizes
  for (const PrimitiveSpec& spec : motion_primitives())
    EXPECT_TRUE(types.count(spec.type)) << spec.type << " is never used";
  EXPECT_GE(heights.size(), 3u);
  EXPECT_GE(imu, 2);
  EXPECT_GE(kinect, 2);
}


// ---- bvh segments and their clip's length

// a bvh segment on the shipped clip arms_sway.bvh (121 frames at 1/30 s: 4 s), with `extra` keys
Scenario bvh_scenario(const std::string& extra) {
  const std::filesystem::path root(FORCECAP_SOURCE_DATA_DIR);
  const std::string text = "name: b\nsubject: {height: 1.75, mass: 70, sex: male}\ncalibration: 2\nmotion:\n"
                           "  - {type: quiet_stand, duration: 1}\n"
                           "  - {type: bvh, file: " + (root / "scenarios/clips/arms_sway.bvh").string() +
                           ", map: " + (root / "models/bvh/cmu31.map").string() + extra + "}\n";
  return parse_scenario(text, "b.yaml");
}

double arms_sway_length() {
  const BvhClip clip = load_bvh(std::filesystem::path(FORCECAP_SOURCE_DATA_DIR) / "scenarios/clips/arms_sway.bvh");
  return clip.frame_time * (clip.num_frames() - 1);
}

TEST(Scenario, BvhSegmentWithoutDurationPlaysTheWholeClip) {
  const Scenario s = bvh_scenario("");
  ASSERT_EQ(s.motion.size(), 2u);
  EXPECT_NEAR(arms_sway_length(), 4.0, 1e-5);
  EXPECT_DOUBLE_EQ(s.motion[1].duration, arms_sway_length());
  EXPECT_DOUBLE_EQ(s.duration(), 2 + 1 + arms_sway_length());
  EXPECT_TRUE(s.notes.empty());
  // the clip's own length given as the duration says nothing either
  EXPECT_TRUE(bvh_scenario(", duration: 4").notes.empty());
}

TEST(Scenario, BvhDurationThatCutsOrOutlastsTheClipSaysSo) {
  const Scenario cut = bvh_scenario(", duration: 2.5");
  EXPECT_DOUBLE_EQ(cut.motion[1].duration, 2.5);
  ASSERT_EQ(cut.notes.size(), 1u);
  EXPECT_EQ(cut.notes[0].rfind("b.yaml:6: ", 0), 0u) << cut.notes[0];
  EXPECT_NE(cut.notes[0].find("arms_sway.bvh"), std::string::npos) << cut.notes[0];
  EXPECT_NE(cut.notes[0].find("the duration 2.5 s cuts the 4 s clip"), std::string::npos) << cut.notes[0];

  const Scenario held = bvh_scenario(", duration: 7");
  EXPECT_DOUBLE_EQ(held.motion[1].duration, 7);
  ASSERT_EQ(held.notes.size(), 1u);
  EXPECT_NE(held.notes[0].find("longer than the 4 s clip (its last frame is held for 3 s)"), std::string::npos)
      << held.notes[0];
}

// start_s plays the clip from that clip time: the segment then lasts the rest of the clip, the
// notes compare a duration with that rest, and a start that leaves no clip names the line.
TEST(Scenario, BvhStartPlaysTheRestOfTheClip) {
  const Scenario s = bvh_scenario(", start_s: 1.5");
  // the clip's frame time is written rounded (0.0333333 s), so frame 45 is 1.5 s to 1e-5
  EXPECT_NEAR(s.motion[1].duration, arms_sway_length() - 1.5, 1e-5);
  EXPECT_TRUE(s.notes.empty());
  EXPECT_TRUE(bvh_scenario(", start_s: 1.5, duration: 2.5").notes.empty());
  const Scenario cut = bvh_scenario(", start_s: 1.5, duration: 2");
  ASSERT_EQ(cut.notes.size(), 1u);
  EXPECT_NE(cut.notes[0].find("the duration 2 s cuts the 2.5 s clip from 1.5 s"), std::string::npos) << cut.notes[0];
  // the start is the clip frame's (1.51 s is nearest frame 45, 1.5 s), not the time as written
  const Scenario near = bvh_scenario(", start_s: 1.51, duration: 2");
  ASSERT_EQ(near.notes.size(), 1u);
  EXPECT_NE(near.notes[0].find("cuts the 2.5 s clip from 1.5 s"), std::string::npos) << near.notes[0];
  try {
    bvh_scenario(", start_s: 4");
    ADD_FAILURE() << "a start at the clip's last frame was accepted";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.line(), 6);
    EXPECT_NE(std::string(e.what()).find("start_s: the start 4 s leaves fewer than two frames"), std::string::npos)
        << e.what();
  }
}

TEST(Scenario, BvhSegmentWithoutDurationNeedsItsClip) {
  try {
    parse_scenario(std::string(kScenarioHead) + "motion:\n  - {type: bvh, file: no_such.bvh, map: m.map}\n", "bad.yaml");
    ADD_FAILURE() << "a bvh segment with neither a duration nor a readable clip was accepted";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.line(), 4) << e.what();
    EXPECT_NE(e.reason().find("no duration is given and the clip cannot be read"), std::string::npos) << e.what();
    EXPECT_NE(e.reason().find("no_such.bvh"), std::string::npos) << e.what();
  }
  // with a duration the parse leaves the missing clip to make_reference, which names it
  EXPECT_NO_THROW(parse_scenario(std::string(kScenarioHead) + "motion:\n  - {type: bvh, duration: 2, file: no_such.bvh, "
                                 "map: m.map}\n", "bad.yaml"));
}

}  // namespace
}  // namespace forcecap
