#include "recon/arms/kinect.h"

#include <gtest/gtest.h>

#include "tests/recon/arms/arms_test_helpers.h"

namespace forcecap {
namespace {

TEST_F(Arms, KinectConfidentJointsPassThroughOthersGetWeightZero) {
  const ArmModel model(body, ArmOptions{});
  ArmTracker arms(model);
  arms.reset(model, q0);
  SkeletonSample sk;
  sk.t = 0.5;
  for (int j = 0; j < kNumSkeletonJoints; ++j) {
    sk.pos[j] = Eigen::Vector3d(0.01 * j, -0.02 * j, 0.1 * j);
    // the upper body confident, the lower body lost (a crouch hides it)
    sk.confidence[j] = j < static_cast<int>(SkeletonJoint::kLHip) ? 0.7 + 0.02 * j : 0.3;
  }
  sk.confidence[static_cast<int>(SkeletonJoint::kRElbow)] = 0.69;
  ArmFrameInput in;
  in.t = 0.55;
  in.skeleton = &sk;
  const ArmTargets& a = arms.step(model, in);
  for (int j = 0; j < kNumSkeletonJoints; ++j) {
    if (sk.confidence[j] >= 0.7) {
      EXPECT_EQ(a.skeleton[j], sk.pos[j]) << j;
      EXPECT_EQ(a.skeleton_weight[j], sk.confidence[j]) << j;
    } else {
      EXPECT_EQ(a.skeleton_weight[j], 0.0) << j;
    }
  }
  EXPECT_EQ(a.skeleton_weight[static_cast<int>(SkeletonJoint::kRElbow)], 0.0);
  // without Move the confident Kinect hands are the hand targets, and they reach the IK targets
  const int lh = static_cast<int>(SkeletonJoint::kLHand);
  EXPECT_EQ(a.hand[0], sk.pos[lh]);
  EXPECT_EQ(a.hand_weight[0], sk.confidence[lh]);
  IkTargets ik;
  ik.sites[kLeftHeel] = {1, 2, 3};
  apply_arm_targets(a, &ik);
  EXPECT_EQ(ik.sites[kLeftHand], sk.pos[lh]);
  EXPECT_EQ(ik.site_weight[kRightHand], sk.confidence[static_cast<int>(SkeletonJoint::kRHand)]);
  EXPECT_EQ(ik.sites[kLeftHeel], Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(ik.site_weight[kLeftHeel], 1.0);
  // a stale skeleton: every weight 0, flagged, the hands lost
  in.t = 0.5 + 0.21;
  arms.step(model, in);
  for (int j = 0; j < kNumSkeletonJoints; ++j) EXPECT_EQ(a.skeleton_weight[j], 0.0);
  EXPECT_TRUE(a.flags & kArmSkeletonLost);
  EXPECT_EQ(a.hand_weight[0], 0.0);
}

}  // namespace
}  // namespace forcecap
