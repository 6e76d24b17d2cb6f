#include "recon/contract/samples.h"

namespace forcecap {

const std::array<const char*, kNumSkeletonJoints>& skeleton_joint_names() {
  static const std::array<const char*, kNumSkeletonJoints> names = {
      "head", "neck", "torso", "lshoulder", "rshoulder", "lelbow", "relbow", "lhand",
      "rhand", "lhip", "rhip", "lknee", "rknee", "lfoot", "rfoot"};
  return names;
}

}  // namespace forcecap
