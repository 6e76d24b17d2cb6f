// Scenario files: YAML text to a validated Scenario (format: docs/rig.md, "Scenario format").
#include "sim/scenario.h"

#include <utility>

namespace forcecap {

ScenarioError::ScenarioError(std::string file, int line, std::string reason)
    : std::runtime_error(file + ":" + std::to_string(line) + ": " + reason),
      file_(std::move(file)),
      line_(line),
      reason_(std::move(reason)) {}

double Scenario::duration() const {
  double total = calibration_s;
  for (const MotionSegment& segment : motion) total += segment.duration;
  return total;
}

}  // namespace forcecap
