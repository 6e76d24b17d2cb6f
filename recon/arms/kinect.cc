#include "recon/arms/kinect.h"

#include <cmath>

namespace forcecap {

void kinect_step(const ArmModel& model, const SkeletonSample* skeleton, double t, ArmTargets& out) {
  const ArmOptions& opt = model.options();
  const SkeletonSample* s = skeleton;
  const bool fresh = s != nullptr && std::isfinite(s->t) && t - s->t <= opt.stale_s;
  if (!fresh) out.flags |= kArmSkeletonLost;
  for (int j = 0; j < kNumSkeletonJoints; ++j) {
    out.skeleton_weight[j] = 0;
    if (!fresh) continue;
    const double c = s->confidence[j];
    if (std::isfinite(c) && c >= opt.kinect_min_confidence && s->pos[j].allFinite()) {
      out.skeleton[j] = s->pos[j];
      out.skeleton_weight[j] = c;
    }
  }
}

}  // namespace forcecap
