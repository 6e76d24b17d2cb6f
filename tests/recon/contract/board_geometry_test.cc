#include "recon/contract/board_geometry.h"

#include <cmath>

#include <gtest/gtest.h>

namespace forcecap {
namespace {

TEST(BoardGeometry, CornerLoadsReproduceForceAndCop) {
  for (double x : {-0.2, -0.05, 0.0, 0.1, 0.21}) {
    for (double y : {-0.11, 0.0, 0.07}) {
      const auto load = corner_loads_from_cop(700.0, {x, y});
      EXPECT_NEAR(total_load(load), 700.0, 1e-9);
      Eigen::Vector2d cop;
      ASSERT_TRUE(board_cop(load, &cop));
      EXPECT_NEAR(cop.x(), x, 1e-12);
      EXPECT_NEAR(cop.y(), y, 1e-12);
    }
  }
}

TEST(BoardGeometry, MomentBalanceAboutTheCentre) {
  // sum of corner load times corner position equals total force times the COP (statics, a second route)
  const Eigen::Vector2d cop(0.083, -0.041);
  const auto load = corner_loads_from_cop(512.0, cop);
  Eigen::Vector2d moment = Eigen::Vector2d::Zero();
  for (int c = 0; c < kNumCorners; ++c) moment += load[c] * corner_position(c);
  EXPECT_NEAR(moment.x(), 512.0 * cop.x(), 1e-9);
  EXPECT_NEAR(moment.y(), 512.0 * cop.y(), 1e-9);
}

TEST(BoardGeometry, NoCopWithoutLoad) {
  Eigen::Vector2d cop(7, 7);
  EXPECT_FALSE(board_cop({0.1, 0.1, 0.1, 0.1}, &cop));
  EXPECT_FALSE(board_cop({NAN, 1, 1, 1}, &cop));
  EXPECT_EQ(cop.x(), 7);
}

TEST(BoardGeometry, BoardTopFacesTheSubjectsFront) {
  const BoardPose pose{0.0, 0.15, 0.0};
  // the top-right corner is forward (+x) and to the subject's right (-y) of the centre
  const Eigen::Vector3d tr = board_to_world(pose, {corner_position(kTR).x(), corner_position(kTR).y(), 0});
  EXPECT_NEAR(tr.x(), kBoardSensorSpanY / 2, 1e-12);
  EXPECT_NEAR(tr.y(), 0.15 - kBoardSensorSpanX / 2, 1e-12);
  const BoardPose turned{0.3, -0.2, 0.4};
  const Eigen::Vector3d p(0.05, -0.02, 0.0);
  EXPECT_TRUE(world_to_board(turned, board_to_world(turned, p)).isApprox(p, 1e-12));
}

}  // namespace
}  // namespace forcecap
