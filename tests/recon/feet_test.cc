#include "recon/feet.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tests/recon/alloc_counter.h"

namespace forcecap {
namespace {

// two boards at yaw 0 (forward is +x), COPs under the feet at calibration
Calibration two_boards() {
  Calibration cal;
  cal.boards = {BoardPose{0.0, 0.16, 0.0}, BoardPose{0.0, -0.16, 0.0}};
  cal.board_used = {true, true};
  cal.cop_world = {Eigen::Vector3d(0.01, 0.15, kBoardSurfaceHeight),
                   Eigen::Vector3d(0.00, -0.15, kBoardSurfaceHeight)};
  cal.foot_world = cal.cop_world;
  cal.weight_n = 700;
  cal.mass_kg = 700 / 9.81;
  return cal;
}

FeetInput standing(const Calibration& cal) {
  FeetInput in;
  in.cop = cal.cop_world;
  in.fz = {350.0, 350.0};
  return in;
}

TEST(Feet, LiftDetectedAfterLiftMinNotForShorterDips) {
  const Calibration cal = two_boards();
  Feet feet({}, cal);
  FeetInput in = standing(cal);
  // a 10-frame (0.10 s) dip of the left board is not a lift: it must last longer than 0.10 s
  in.fz = {2.0, 698.0};
  for (int k = 0; k < 10; ++k) {
    feet.step(in);
    EXPECT_TRUE(feet.state().foot[0].contact) << k;
  }
  in = standing(cal);
  feet.step(in);
  EXPECT_EQ(feet.state().foot[0].phase, FootPhase::kStance);
  // an 11-frame dip is
  in.fz = {2.0, 698.0};
  for (int k = 0; k < 11; ++k) {
    feet.step(in);
    EXPECT_EQ(feet.state().foot[0].contact, k == 10 ? false : true) << k;
  }
  EXPECT_EQ(feet.state().foot[0].phase, FootPhase::kLifted);
  EXPECT_TRUE(feet.state().foot[1].contact);
}

TEST(Feet, StancePositionIgnoresCopMotion) {
  // weight shifts move the COP under a planted foot; the foot stays put
  const Calibration cal = two_boards();
  Feet feet({}, cal);
  FeetInput in = standing(cal);
  for (int k = 0; k < 200; ++k) {
    in.cop[0].x() = cal.cop_world[0].x() + 0.05 * std::sin(k * 0.05);
    in.fz = {350 + 300 * std::sin(k * 0.03), 350 - 300 * std::sin(k * 0.03)};
    feet.step(in);
    EXPECT_EQ(feet.state().foot[0].pos, cal.foot_world[0]);
  }
}

TEST(Feet, LiftedTargetsAreLiftHeightAbove) {
  const Calibration cal = two_boards();
  const FeetParams p;
  Feet feet(p, cal);
  const FootState before = feet.state().foot[1];
  FeetInput in = standing(cal);
  in.fz = {700.0, 0.0};
  for (int k = 0; k < 20; ++k) feet.step(in);
  const FootState& f = feet.state().foot[1];
  ASSERT_EQ(f.phase, FootPhase::kLifted);
  EXPECT_NEAR(f.pos.z() - before.pos.z(), 0.15, 1e-12);
  EXPECT_NEAR(f.heel.z() - before.heel.z(), 0.15, 1e-12);
  EXPECT_NEAR(f.toe.z() - before.toe.z(), 0.15, 1e-12);
  EXPECT_NEAR((f.pos - before.pos).head<2>().norm(), 0.0, 1e-12);
  // heel behind, toe ahead (forward is +x at yaw 0), foot_length apart
  EXPECT_NEAR(f.toe.x() - f.heel.x(), p.foot_length_m, 1e-12);
}

TEST(Feet, LandingAtANewPlaceBlendsToIt) {
  const Calibration cal = two_boards();
  const FeetParams p;
  Feet feet(p, cal);
  FeetInput in = standing(cal);
  in.fz = {0.0, 700.0};
  for (int k = 0; k < 20; ++k) feet.step(in);
  const Eigen::Vector3d lifted = feet.state().foot[0].pos;
  // the foot comes down 12 cm further forward on its board
  in.fz = {300.0, 400.0};
  in.cop[0] = cal.cop_world[0] + Eigen::Vector3d(0.12, 0.01, 0.0);
  const Eigen::Vector3d target = in.cop[0];  // two boards: no offset from the COP
  feet.step(in);
  EXPECT_TRUE(feet.state().foot[0].contact);
  EXPECT_EQ(feet.state().foot[0].phase, FootPhase::kLanding);
  const int blend = static_cast<int>(std::lround(p.land_blend_s / p.dt));
  for (int k = 1; k <= blend; ++k) {
    feet.step(in);
    const Eigen::Vector3d pos = feet.state().foot[0].pos;
    if (k == blend / 2) {
      // smoothstep at one half is one half
      EXPECT_NEAR((pos - 0.5 * (lifted + target)).norm(), 0.0, 1e-12);
    }
  }
  EXPECT_EQ(feet.state().foot[0].phase, FootPhase::kStance);
  EXPECT_NEAR((feet.state().foot[0].pos - target).norm(), 0.0, 1e-12);
  EXPECT_NEAR(feet.state().foot[0].pos.z(), kBoardSurfaceHeight, 1e-12);
}

TEST(Feet, LandingUsesTheCalibratedOffset) {
  Calibration cal = two_boards();
  cal.foot_world[0] = cal.cop_world[0] + Eigen::Vector3d(-0.03, 0.0, 0.0);
  Feet feet({}, cal);
  FeetInput in = standing(cal);
  in.fz = {0.0, 700.0};
  for (int k = 0; k < 20; ++k) feet.step(in);
  in.fz = {350.0, 350.0};
  in.cop[0] = Eigen::Vector3d(0.2, 0.18, kBoardSurfaceHeight);
  for (int k = 0; k < 40; ++k) feet.step(in);
  EXPECT_NEAR((feet.state().foot[0].pos - Eigen::Vector3d(0.17, 0.18, kBoardSurfaceHeight)).norm(),
              0.0, 1e-12);
}

TEST(Feet, SingleBoardKeepsBothFeetInContact) {
  Calibration cal;
  cal.boards = {BoardPose{0.0, 0.0, 0.0}, BoardPose{}};
  cal.board_used = {true, false};
  cal.single_board = true;
  cal.cop_world = {Eigen::Vector3d(0.0, 0.0, kBoardSurfaceHeight),
                   Eigen::Vector3d(0.0, 0.0, kBoardSurfaceHeight)};
  cal.foot_world = {Eigen::Vector3d(0.0, 0.1, kBoardSurfaceHeight),
                    Eigen::Vector3d(0.0, -0.1, kBoardSurfaceHeight)};
  Feet feet({}, cal);
  FeetInput in;
  in.cop = cal.cop_world;
  in.fz = {690.0, 0.0};  // the second board never carries anything
  for (int k = 0; k < 100; ++k) feet.step(in);
  for (int b = 0; b < 2; ++b) {
    EXPECT_TRUE(feet.state().foot[b].contact);
    EXPECT_EQ(feet.state().foot[b].pos, cal.foot_world[b]);
  }
}

TEST(Feet, NoAllocationPerFrame) {
  const Calibration cal = two_boards();
  Feet feet({}, cal);
  FeetInput in = standing(cal);
  const long before = testing::allocation_count();
  for (int k = 0; k < 10000; ++k) {
    // a step every second: 0.4 s off the left board, then back 5 cm further on
    const int phase = k % 100;
    in.fz = {phase < 40 ? 0.0 : 350.0, phase < 40 ? 700.0 : 350.0};
    in.cop[0].x() = 0.01 + 0.05 * ((k / 100) % 3);
    feet.step(in);
  }
  EXPECT_EQ(testing::allocation_count() - before, 0);
}

}  // namespace
}  // namespace forcecap
