// The horizontal COM stage: the ZMP filter always runs and gives kPhysics its COM and velocity,
// the ridge takes the filter's state, the velocity of the other methods is the low-passed
// difference of the chosen COM, and a method without its estimator is refused.
#include "recon/estimators/com_horizontal.h"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

#include "recon/contract/board_geometry.h"
#include "tests/recon/alloc_counter.h"

namespace forcecap {
namespace {

constexpr double kDt = 0.01;
constexpr double kTau = 0.05;
const Eigen::Vector2d kFeetMid(0.02, -0.01);

// a ridge whose COM is the ZMP filter's: weight 1 on slot 1 (c - m) of both axes
ComRidge zmp_ridge() {
  ComRidge r;
  r.weight[0][1] = 1.0;
  r.weight[1][1] = 1.0;
  r.rows = 100;
  return r;
}

ComHorizontalModel model_of(HorizontalComMethod method, std::optional<ComRidge> ridge) {
  return ComHorizontalModel(method, kDt, ComHorizontalPhysicsParams{}, ComRidgeParams{}, std::nullopt,
                            std::move(ridge), 0.5, kTau, kFeetMid, 700.0);
}

// frame k of a slow sway of the COP in x
ComHorizontalInput cop_input_at(int k, const FrameLoads& loads) {
  ComHorizontalInput in;
  const double x = 0.02 * std::sin(2 * M_PI * 0.3 * k * kDt);
  in.loads = &loads;
  in.cop = {Eigen::Vector3d(x, 0.1, kBoardSurfaceHeight), Eigen::Vector3d(x, -0.1, kBoardSurfaceHeight)};
  in.fz = {350.0, 340.0};
  in.com_z = 1.0;
  in.first_frame = k == 0;
  return in;
}

TEST(ComHorizontal, PhysicsIsTheZmpFilterAndRidgeTakesItsState) {
  const FrameLoads loads{};
  const ComHorizontalModel physics = model_of(HorizontalComMethod::kPhysics, std::nullopt);
  const ComHorizontalModel ridge = model_of(HorizontalComMethod::kRidge, zmp_ridge());
  ComHorizontalPhysics alone(ComHorizontalPhysicsParams{}, Eigen::Vector2d::Zero());
  ComHorizontalData p, r;
  physics.reset(p, Eigen::Vector2d::Zero(), 1.0);
  ridge.reset(r, Eigen::Vector2d::Zero(), 1.0);
  Eigen::Vector2d prev = Eigen::Vector2d::Zero(), v = Eigen::Vector2d::Zero();
  const long before = testing::allocation_count();
  for (int k = 0; k < 300; ++k) {
    const ComHorizontalInput in = cop_input_at(k, loads);
    physics.step(p, in);
    ridge.step(r, in);
    ComHorizontalPhysicsInput pin;
    pin.cop = in.cop;
    pin.fz = in.fz;
    pin.com_z = in.com_z - kBoardSurfaceHeight;
    alone.step(pin);
    // the ZMP filter's own COM and velocity for kPhysics
    ASSERT_EQ(p.c, alone.state().c) << k;
    ASSERT_EQ(p.v, alone.state().v) << k;
    ASSERT_EQ(p.com_nets, p.com_physics) << k;
    // the ridge of slot 1 alone gives the filter's COM back; its velocity is the low-passed
    // difference, none on the first frame
    ASSERT_NEAR((r.c - alone.state().c).norm(), 0.0, 1e-15) << k;
    if (k > 0) v += kDt / (kTau + kDt) * ((r.c - prev) / kDt - v);
    ASSERT_NEAR((r.v - v).norm(), 0.0, 1e-12) << k;
    prev = r.c;
  }
  EXPECT_EQ(testing::allocation_count() - before, 0);
  EXPECT_GT(p.v.norm(), 1e-3);
}

TEST(ComHorizontal, RefusesAMissingEstimatorOrBadSettings) {
  EXPECT_THROW(model_of(HorizontalComMethod::kRidge, std::nullopt), std::invalid_argument);
  EXPECT_THROW(model_of(HorizontalComMethod::kNets, zmp_ridge()), std::invalid_argument);
  EXPECT_THROW(model_of(HorizontalComMethod::kFusion, zmp_ridge()), std::invalid_argument);
  EXPECT_THROW(ComHorizontalModel(HorizontalComMethod::kPhysics, kDt, {}, {}, std::nullopt, std::nullopt, 1.5,
                                  kTau, kFeetMid, 700.0),
               std::invalid_argument);
  EXPECT_THROW(ComHorizontalModel(HorizontalComMethod::kPhysics, kDt, {}, {}, std::nullopt, std::nullopt, 0.5,
                                  0.0, kFeetMid, 700.0),
               std::invalid_argument);
}

}  // namespace
}  // namespace forcecap
