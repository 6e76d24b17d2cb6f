#include "recon/momenta/feet.h"

#include <cmath>

#include <gtest/gtest.h>

#include "recon/contract/board_geometry.h"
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
  FeetParams p;
  p.lift_height_m = 0.12;
  Feet feet(p, cal);
  const FootState before = feet.state().foot[1];
  FeetInput in = standing(cal);
  in.fz = {700.0, 0.0};
  for (int k = 0; k < 20; ++k) feet.step(in);
  const FootState& f = feet.state().foot[1];
  ASSERT_EQ(f.phase, FootPhase::kLifted);
  EXPECT_NEAR(f.pos.z() - before.pos.z(), 0.12, 1e-12);
  EXPECT_NEAR(f.heel.z() - before.heel.z(), 0.12, 1e-12);
  EXPECT_NEAR(f.toe.z() - before.toe.z(), 0.12, 1e-12);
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

// the paper's linear landing interpolation (feet.smoothstep_landing off, paper_published): a
// quarter of the way through the blend the foot has covered a quarter of the way, where the
// smoothstep covers 3/16 - 2/64 = 5/32 of it
TEST(Feet, LinearLandingCoversTheBlendInProportionToTime) {
  const Calibration cal = two_boards();
  for (const bool smooth : {false, true}) {
    FeetParams p;
    p.smoothstep_landing = smooth;
    Feet feet(p, cal);
    FeetInput in = standing(cal);
    in.fz = {0.0, 700.0};
    for (int k = 0; k < 20; ++k) feet.step(in);
    const Eigen::Vector3d lifted = feet.state().foot[0].pos;
    in.fz = {300.0, 400.0};
    in.cop[0] = cal.cop_world[0] + Eigen::Vector3d(0.12, 0.01, 0.0);
    const Eigen::Vector3d target = in.cop[0];
    feet.step(in);
    const int blend = static_cast<int>(std::lround(p.land_blend_s / p.dt));
    ASSERT_EQ(blend % 4, 0);
    for (int k = 1; k <= blend / 4; ++k) feet.step(in);
    const double share = smooth ? 5.0 / 32.0 : 0.25;
    EXPECT_NEAR((feet.state().foot[0].pos - (lifted + share * (target - lifted))).norm(), 0.0, 1e-12)
        << (smooth ? "smoothstep" : "linear");
  }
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

// the heading a board at yaw psi gives: psi itself wrapped into (-45, 45] degrees, since the four
// board axes are 90 degrees apart and the one nearest the front is taken
double expected_heading_deg(double yaw_deg) {
  double h = std::fmod(yaw_deg, 90.0);
  if (h > 45.0) h -= 90.0;
  if (h <= -45.0) h += 90.0;
  return h;
}

TEST(Feet, ForwardIsTheBoardAxisNearestTheFront) {
  for (const double yaw_deg : {0.0, 20.0, -30.0, 90.0, -90.0, 100.0, -70.0, 180.0, 135.5}) {
    const BoardPose pose{0.1, 0.2, yaw_deg * M_PI / 180};
    const Eigen::Vector3d f = foot_forward_on_board(pose);
    EXPECT_NEAR(f.norm(), 1.0, 1e-12) << yaw_deg;
    EXPECT_NEAR(f.z(), 0.0, 1e-12) << yaw_deg;
    EXPECT_NEAR(std::atan2(f.y(), f.x()) * 180 / M_PI, expected_heading_deg(yaw_deg), 1e-9)
        << yaw_deg;
    // it is one of the board's axes: along board x or y, nothing across
    const Eigen::Vector3d in_board = board_rotation(pose).transpose() * f;
    EXPECT_NEAR(std::abs(in_board.x()) * std::abs(in_board.y()), 0.0, 1e-12) << yaw_deg;
  }
}

TEST(Feet, DefaultRigFeetPointForward) {
  // the default rig: boards turned across at yaw +90 (left) and -90 (right)
  Calibration cal = two_boards();
  cal.boards = {BoardPose{0.0, 0.17, M_PI / 2}, BoardPose{0.0, -0.17, -M_PI / 2}};
  const FeetParams p;
  Feet feet(p, cal);
  for (int b = 0; b < 2; ++b) {
    const FootState& f = feet.state().foot[b];
    EXPECT_NEAR((f.toe - f.heel - Eigen::Vector3d(p.foot_length_m, 0, 0)).norm(), 0.0, 1e-12) << b;
    EXPECT_NEAR((0.5 * (f.toe + f.heel) - f.pos).norm(), 0.0, 1e-12) << b;
  }
  // a left board turned 15 degrees further turns the left foot 15 degrees to the left
  cal.boards[0].yaw = M_PI / 2 + 15 * M_PI / 180;
  Feet turned(p, cal);
  const FootState& f = turned.state().foot[0];
  const Eigen::Vector3d d = (f.toe - f.heel) / p.foot_length_m;
  EXPECT_NEAR(std::atan2(d.y(), d.x()) * 180 / M_PI, 15.0, 1e-9);
  EXPECT_NEAR((turned.forward(0) - d).norm(), 0.0, 1e-12);
}

TEST(Feet, LoadBetweenThresholdsNeitherLandsNorLifts) {
  // hysteresis: after a lift, a load that wanders between the lift and land thresholds (a toe
  // brushing the plate) keeps the foot lifted; on a planted foot, the same load is not a lift
  const Calibration cal = two_boards();
  const FeetParams p;
  Feet feet(p, cal);
  FeetInput in = standing(cal);
  in.fz = {700.0, 0.0};
  for (int k = 0; k < 20; ++k) feet.step(in);
  ASSERT_EQ(feet.state().foot[1].phase, FootPhase::kLifted);
  const double mid = 0.5 * (p.lift_threshold_n + p.land_threshold_n);
  const double swing = 0.45 * (p.land_threshold_n - p.lift_threshold_n);
  for (int k = 0; k < 300; ++k) {
    in.fz = {700.0 - mid, mid + swing * std::sin(0.7 * k)};
    feet.step(in);
    ASSERT_EQ(feet.state().foot[1].phase, FootPhase::kLifted) << k;
  }
  // land, finish the blend, then the same wandering load keeps the foot planted
  in.fz = {350.0, 350.0};
  for (int k = 0; k < 40; ++k) feet.step(in);
  ASSERT_EQ(feet.state().foot[1].phase, FootPhase::kStance);
  for (int k = 0; k < 300; ++k) {
    in.fz = {700.0 - mid, mid + swing * std::sin(0.7 * k)};
    feet.step(in);
    ASSERT_TRUE(feet.state().foot[1].contact) << k;
  }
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
