// The sample contract (recon/contract/samples.h): the corner order, the board's sensor rectangle
// and the skeleton's joint names, as docs/sensors.md ("The real devices") and
// docs/session_format.md state them.
#include "recon/contract/samples.h"

#include <string>

#include <gtest/gtest.h>

namespace forcecap {
namespace {

TEST(Samples, CornerOrderIsTheKernels) {
  EXPECT_EQ(kTR, 0);
  EXPECT_EQ(kBR, 1);
  EXPECT_EQ(kTL, 2);
  EXPECT_EQ(kBL, 3);
  EXPECT_EQ(kNumCorners, 4);
  EXPECT_EQ(kNumBoards, 2);
}

TEST(Samples, BoardSensorRectangle) {
  EXPECT_DOUBLE_EQ(kBoardSensorSpanX, 0.433);
  EXPECT_DOUBLE_EQ(kBoardSensorSpanY, 0.238);
}

TEST(Samples, SkeletonJointsAreTheFifteenOpenNiJointsInOrder) {
  const auto& names = skeleton_joint_names();
  ASSERT_EQ(names.size(), 15u);
  EXPECT_EQ(std::string(names.front()), "head");
  EXPECT_EQ(std::string(names[static_cast<std::size_t>(SkeletonJoint::kTorso)]), "torso");
  EXPECT_EQ(std::string(names.back()), "rfoot");
  // the same array every call: callers keep pointers into it
  EXPECT_EQ(&skeleton_joint_names(), &names);
}

}  // namespace
}  // namespace forcecap
