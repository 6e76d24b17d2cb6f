// Internal to the BVH retargeting (sim/bvh_retarget.cc, sim/bvh_check.cc): the checks of the
// reference pose's size and of the retargeted motion, shared between the two files.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sim/bvh.h"

namespace forcecap::bvh_detail {

// Below this length (metres) a bone is a twist, share or zero End Site bone: it gives no
// direction, and the bone search descends past it.
constexpr double kMinBoneM = 0.01;

// The reference pose's size in metres and the units that gave it.
struct ReferenceSize {
  BvhUnits units = BvhUnits::kMetres;
  bool detected = false;
  double metres_per_unit = 1;
  double height_m = 0;          // extent of all joints and End Sites along up
  double hip_height_m = 0;      // the hip joints' midpoint above the lowest point
};

// Units and size of the reference pose `ref` (global poses, file units); `lhip`/`rhip` are BVH
// joint indices or -1. Throws BvhError when the size is not a standing person's (height outside
// 1.0..2.3 m or hip height outside 0.4..1.3 m), naming the units and the reference pose.
ReferenceSize reference_size(const BvhClip& clip, const JointMap& map,
                             const std::vector<Eigen::Isometry3d>& ref, int lhip, int rhip);

// Throws BvhError when the humanoid's leg is not 0.5..2 times the actor's (both in metres).
void check_body_ratio(const BvhClip& clip, const JointMap& map, double ratio);

// Throws BvhError when the toes point backward at the reference pose (left and right swapped,
// or a wrong `forward:`); `toe_forward` is the mean of forward . (toe - ankle) / |toe - ankle|.
void check_toes_forward(const JointMap& map, double toe_forward, const std::string& source);

// Throws BvhError naming every segment over threshold_deg, its worst angle and clip time.
void enforce_check(const BvhClip& clip, const JointMap& map,
                   const std::vector<SegmentCheck>& segments, double threshold_deg);

}  // namespace forcecap::bvh_detail
