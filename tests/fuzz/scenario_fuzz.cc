// Fuzzes parse_scenario: on any bytes it returns a scenario or throws ScenarioError, nothing else.
#include <cstddef>
#include <cstdint>
#include <string>

#include "sim/scenario.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const forcecap::Scenario scenario = forcecap::parse_scenario(text, "fuzz.yaml");
    // a parsed scenario satisfies the documented ranges
    if (!(scenario.timestep > 0 && scenario.timestep <= 0.002) || scenario.motion.empty() ||
        !(scenario.duration() > scenario.calibration_s)) {
      __builtin_trap();
    }
  } catch (const forcecap::ScenarioError&) {
    // malformed input is reported, which is the expected outcome
  }
  return 0;
}
