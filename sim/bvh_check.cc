// Checks around the BVH retargeting: the reference pose must have a person's size, the toes must
// point forward, and every mapped humanoid segment must follow its bone (method: docs/bvh.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "sim/bvh.h"
#include "sim/bvh_rig.h"

namespace forcecap {

namespace {

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// the units, reference and where to change them, for the end of a size error
std::string size_hint(const JointMap& map, const bvh_detail::ReferenceSize& size) {
  const std::string units = std::string(units_name(size.units)) +
                            (size.detected ? " (detected; set 'units:' in " + map.file + ")"
                                           : " (from 'units:' in " + map.file + ")");
  const std::string ref = map.reference.describe() +
                          (map.reference.line > 0 ? "" : " (the default; set 'reference:')");
  return "; units " + units + ", reference pose " + ref +
         ": the units or the reference pose are likely wrong (a reference pose must be the "
         "actor standing)";
}

}  // namespace

std::string RetargetInfo::describe() const {
  std::ostringstream s;
  s << "forward (" << fixed(forward.x(), 2) << ", " << fixed(forward.y(), 2) << ", "
    << fixed(forward.z(), 2) << ") in file axes from " << forward_source << "; reference "
    << reference << "; units " << units_name(units) << (units_detected ? " (detected)" : "")
    << "; actor " << fixed(actor_height_m, 2) << " m tall (joints), hips at "
    << fixed(actor_hip_height_m, 2) << " m; root scale " << scale << " m per unit, humanoid leg "
    << fixed(body_ratio, 3) << " x the actor's";
  if (!segments.empty()) {
    s << "; worst segment angles:";
    for (size_t i = 0; i < segments.size() && i < 3; ++i) {
      s << " " << segments[i].group << " " << fixed(segments[i].worst_deg, 1) << " deg at "
        << fixed(segments[i].time_s, 2) << " s (" << fixed(segments[i].free_deg, 1)
        << " without limits)" << (i + 1 < segments.size() && i < 2 ? "," : "");
    }
  }
  return s.str();
}

namespace bvh_detail {

ReferenceSize reference_size(const BvhClip& clip, const JointMap& map,
                             const std::vector<Eigen::Isometry3d>& ref, int root, int lhip,
                             int rhip) {
  const int up = map.up_axis;
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  std::vector<char> body(ref.size(), 0);  // the root joint and its descendants
  for (size_t j = static_cast<size_t>(std::max(root, 0)); j < ref.size(); ++j) {
    const int p = clip.joints[j].parent;
    body[j] = static_cast<int>(j) == root || (p >= 0 && body[static_cast<size_t>(p)]);
    if (!body[j]) continue;
    lo = std::min(lo, ref[j].translation()[up]);
    hi = std::max(hi, ref[j].translation()[up]);
  }
  const double height = hi >= lo ? hi - lo : 0.0;
  ReferenceSize size;
  if (map.units) {
    size.units = *map.units;
  } else {
    try {
      size.units = detect_units(height, clip.file);
    } catch (const BvhError&) {
      throw BvhError(clip.file, 0,
                     "the skeleton is " + std::to_string(height) + " file units tall at the "
                     "reference pose " + map.reference.describe() + ", which is no person's "
                     "height in m, cm, mm or in: give 'units:' in " + map.file + ", or a "
                     "'reference:' pose in which the actor stands");
    }
    size.detected = true;
  }
  size.metres_per_unit = metres_per_unit(size.units);
  size.height_m = height * size.metres_per_unit;
  if (!(size.height_m >= 1.0 && size.height_m <= 2.3)) {
    throw BvhError(clip.file, 0,
                   "the skeleton is " + fixed(size.height_m, 4) + " m tall at the reference "
                   "pose, not a person's standing height (1.0 to 2.3 m)" + size_hint(map, size));
  }
  if (lhip >= 0 && rhip >= 0) {
    const double hip = 0.5 * (ref[static_cast<size_t>(lhip)].translation()[up] +
                              ref[static_cast<size_t>(rhip)].translation()[up]);
    size.hip_height_m = (hip - lo) * size.metres_per_unit;
    if (!(size.hip_height_m >= 0.4 && size.hip_height_m <= 1.3)) {
      throw BvhError(clip.file, 0,
                     "the hips are " + fixed(size.hip_height_m, 4) + " m above the lowest joint "
                     "at the reference pose, not a standing person's (0.4 to 1.3 m)" +
                         size_hint(map, size));
    }
  }
  return size;
}

void check_body_ratio(const BvhClip& clip, const JointMap& map, double ratio) {
  if (ratio >= 0.5 && ratio <= 2.0) return;
  throw BvhError(clip.file, 0,
                 "the humanoid's leg is " + fixed(ratio, 4) + " times the actor's (plausible "
                 "0.5 to 2): the units ('units:' in " + map.file + ") or the mapped hip, knee "
                 "and ankle joints are likely wrong");
}

void check_toes_forward(const JointMap& map, double toe_forward, const std::string& source) {
  if (!(toe_forward < -0.2)) return;
  const JointMapEntry* hip = map.find("lhip");
  if (source == "hips") {
    throw BvhError(map.file, hip != nullptr ? hip->line : 0,
                   "at the reference pose " + map.reference.describe() + " the toes point "
                   "backward from the forward direction found from the hips: left and right "
                   "(lhip/rhip) are likely swapped in the map");
  }
  throw BvhError(map.file, map.forward_line,
                 "at the reference pose " + map.reference.describe() + " the toes point "
                 "backward from the forward direction " + source + ": 'forward:' is likely "
                 "wrong");
}

void enforce_check(const BvhClip& clip, const JointMap& map,
                   const std::vector<SegmentCheck>& segments, double threshold_deg) {
  // the method's own misses first (map, reference pose), then what the joint limits hold back
  for (const bool limited : {false, true}) {
    const double limit = limited ? threshold_deg * (kRetargetLimitDeg / kRetargetCheckDeg)
                                 : threshold_deg;
    std::string bad;
    int line = 0;
    for (const SegmentCheck& s : segments) {
      const double deg = limited ? s.worst_deg : s.free_deg;
      if (!(deg > limit)) continue;
      if (!bad.empty()) bad += ", ";
      bad += s.group + " (" + s.bvh + ") " + fixed(deg, 1) + " deg at t = " +
             fixed(limited ? s.time_s : s.free_time_s, 3) + " s";
      const JointMapEntry* e = map.find(s.group);
      if (line == 0 && e != nullptr) line = e->line;
    }
    if (bad.empty()) continue;
    const std::string head = "retargeting check failed for " + clip.file +
                             ": humanoid segments more than " + fixed(limit, 1) +
                             " deg from their BVH bones";
    if (!limited) {
      throw BvhError(map.file, line,
                     head + " even without joint limits: " + bad + ". The joint map or the "
                     "reference pose (" + map.reference.describe() + ") is the likely cause");
    }
    throw BvhError(map.file, line,
                   head + " with the joint limits: " + bad + ". The motion leaves the "
                   "humanoid's joint ranges there (the map and reference pose pass without "
                   "limits)");
  }
}

}  // namespace bvh_detail
}  // namespace forcecap
