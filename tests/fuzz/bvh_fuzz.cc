// libFuzzer target: parse_bvh and parse_joint_map on arbitrary bytes. Only BvhError may escape
// the parsers; anything else (another exception, a crash, a sanitizer report, an allocation the
// fuzzer's -rss_limit_mb catches) is a bug. Seed corpus: tests/fuzz/corpus/bvh/.
#include <cstddef>
#include <cstdint>
#include <string>

#include "sim/bvh.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const forcecap::BvhClip clip = forcecap::parse_bvh(text, "fuzz.bvh");
    // a parsed clip must answer its own queries for every frame and joint
    for (int f = 0; f < clip.num_frames() && f < 4; ++f) {
      clip.global_poses(f);
    }
    clip.rest_height(1);
  } catch (const forcecap::BvhError&) {
  }
  try {
    forcecap::parse_joint_map(text, "fuzz.map");
  } catch (const forcecap::BvhError&) {
  }
  return 0;
}
