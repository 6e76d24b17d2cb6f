#include "recon/arms/move.h"

#include <cmath>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "tests/recon/arms/arms_test_helpers.h"

namespace forcecap {
namespace {

TEST_F(Arms, MoveTargetsEqualInputsAndStaleOrInvalidHandsGetWeightZero) {
  ArmOptions opt;
  const ArmModel model(body, opt);
  ArmTracker arms(model);
  arms.reset(model, q0);
  HandSample hs;
  hs.t = 1.0;
  hs.left = {0.3, 0.25, 1.1};
  hs.right = {0.2, -0.3, 0.9};
  ArmFrameInput in;
  in.t = 1.01;
  in.hands = &hs;
  const ArmTargets& a = arms.step(model, in);
  EXPECT_EQ(a.move_hand[0], hs.left);
  EXPECT_EQ(a.move_hand[1], hs.right);
  EXPECT_EQ(a.move_weight[0], 1.0);
  EXPECT_EQ(a.hand[0], hs.left);
  EXPECT_EQ(a.hand_weight[1], 1.0);
  EXPECT_EQ(a.flags, kArmSkeletonLost);
  // the right hand invalid: weight 0 and flagged; the left hand, not resent, still fresh
  hs.t = 1.05;
  hs.right_valid = false;
  in.t = 1.15;
  arms.step(model, in);
  EXPECT_EQ(a.move_weight[0], 1.0);
  EXPECT_EQ(a.move_weight[1], 0.0);
  EXPECT_EQ(a.hand_weight[1], 0.0);
  EXPECT_TRUE(a.flags & kArmRightHandLost);
  EXPECT_FALSE(a.flags & kArmLeftHandLost);
  // no sample for more than 0.2 s: the left hand goes stale
  in.hands = nullptr;
  in.t = 1.05 + 0.2 - 1e-6;
  arms.step(model, in);
  EXPECT_EQ(a.move_weight[0], 1.0);
  in.t = 1.05 + 0.2 + 1e-6;
  arms.step(model, in);
  EXPECT_EQ(a.move_weight[0], 0.0);
  EXPECT_TRUE(a.flags & kArmLeftHandLost);
  // NaN positions are invalid
  hs.t = 2.0;
  hs.right_valid = true;
  hs.left.x() = std::nan("");
  in.hands = &hs;
  in.t = 2.0;
  arms.step(model, in);
  EXPECT_EQ(a.move_weight[0], 0.0);
  EXPECT_EQ(a.move_weight[1], 1.0);
}

TEST_F(Arms, MoveCameraFrameAndLatencyCompensation) {
  ArmOptions opt;
  opt.hands_in_camera_frame = true;
  opt.camera.rotation = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  opt.camera.translation = {0.5, -1.0, 0.8};
  opt.camera.scale = 1.1;
  opt.move_latency_s = 0.05;
  const ArmModel model(body, opt);
  ArmTracker arms(model);
  arms.reset(model, q0);
  // a hand moving at constant velocity in the camera frame: the extrapolated target is the world
  // position of the camera point one latency ahead
  const Eigen::Vector3d p0(0.1, 0.2, 2.0), v(0.4, -0.2, 0.1);
  HandSample hs;
  ArmFrameInput in;
  in.hands = &hs;
  for (int k = 0; k < 5; ++k) {
    hs.t = 0.03 * k;
    hs.left = p0 + v * hs.t;
    hs.right = p0;
    in.t = hs.t + 0.01;
    arms.step(model, in);
  }
  const ArmTargets& a = arms.targets();
  const Eigen::Vector3d expected = opt.camera.apply(p0 + v * (hs.t + opt.move_latency_s));
  EXPECT_LT((a.move_hand[0] - expected).norm(), 1e-12);
  EXPECT_LT((a.move_hand[1] - opt.camera.apply(p0)).norm(), 1e-12);
}

}  // namespace
}  // namespace forcecap
