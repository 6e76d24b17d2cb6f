// Scenarios: a subject on two boards performing a motion, with devices and their noise, seeded.
// File format and examples: docs/rig.md. Parsing errors name file, line and reason.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "recon/humanoid.h"
#include "recon/session.h"
#include "sim/sensor_config.h"

namespace forcecap {

class ScenarioError : public std::runtime_error {
 public:
  ScenarioError(std::string file, int line, std::string reason);
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string file_;
  int line_;
  std::string reason_;
};

// One motion primitive with its parameters (names and meanings: docs/rig.md).
struct MotionSegment {
  std::string type;                      // quiet_stand, squat, lean, weight_shift, arm_swing,
                                         // torso_twist, reach, one_leg_stand, step_off, freeform, bvh
  double duration = 0;                   // s
  std::map<std::string, double> params;  // e.g. depth, rate, amplitude, direction
  std::string text;                      // string parameters: bvh file, joint map, side
  int line = 0;                          // where it was declared, for errors
};

struct Scenario {
  std::string name;
  std::filesystem::path file;            // where it was read from (relative paths resolve here)
  Subject subject;
  std::array<BoardPose, kNumBoards> boards{{{0.0, 0.15, 0.0}, {0.0, -0.15, 0.0}}};
  CameraPose camera;
  double calibration_s = 3.0;            // T-pose on the boards before the motion
  std::vector<MotionSegment> motion;
  SensorConfig sensors;
  std::uint64_t seed = 1;
  double timestep = 0.001;               // MuJoCo timestep, s (at most 0.002)
  std::map<std::string, double> thresholds;  // regression thresholds (metric name -> max value)
  double duration() const;               // calibration + all motion segments
};

// Reads a scenario file. Throws ScenarioError.
Scenario load_scenario(const std::filesystem::path& file);
// Parses scenario text; `file` names it in errors and anchors relative paths.
Scenario parse_scenario(const std::string& text, const std::filesystem::path& file);
// Every *.yaml under dir, sorted by name.
std::vector<std::filesystem::path> list_suite(const std::filesystem::path& dir);

}  // namespace forcecap
