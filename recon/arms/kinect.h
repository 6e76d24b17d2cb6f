// The Kinect source of the arm stage (paper section 5): the 15 skeleton joints are targets where
// confident (weight = confidence, at least kinect_min_confidence), weight 0 where the camera lost
// the body, so that the force-derived pose is kept there. Stateless. Details: docs/arms.md.
#pragma once

#include "recon/arms/arm_model.h"
#include "recon/contract/samples.h"

namespace forcecap {

// Writes skeleton and skeleton_weight into out from the latest skeleton sample (null: none); a
// missing sample or one older than stale_s at t gives every weight 0 and kArmSkeletonLost.
// Allocates nothing.
void kinect_step(const ArmModel& model, const SkeletonSample* skeleton, double t, ArmTargets& out);

}  // namespace forcecap
