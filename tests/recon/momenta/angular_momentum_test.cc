#include "recon/momenta/angular_momentum.h"

#include <cmath>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "tests/recon/alloc_counter.h"

namespace forcecap {
namespace {

constexpr double kMass = 70.0;

AngularMomentumInput still_board_input() {
  AngularMomentumInput in;
  in.com = {0.0, 0.0, 1.0};
  in.cop = {Eigen::Vector3d(0.0, 0.1, 0.053), Eigen::Vector3d(0.0, -0.1, 0.053)};
  in.fz = {343.35, 343.35};
  return in;
}

TEST(AngularMomentum, ConstantOffAxisForceGivesTheHandTorque) {
  // COM at (0, 0, 1); COPs 5 cm ahead of it; 400 N and 300 N; c''_x = 0.2 m/s^2, so 14 N forward
  // shared 8 N / 6 N. By hand, r x F per board:
  //   left  r = (0.05, 0.1, -0.947), F = (8, 0, 400): (40, -0.947*8 - 0.05*400, -0.8)
  //   right r = (0.05, -0.1, -0.947), F = (6, 0, 300): (-30, -0.947*6 - 0.05*300, 0.6)
  //   sum (10, -48.258, -0.2) N m
  AngularMomentumInput in;
  in.com = {0.0, 0.0, 1.0};
  in.cop = {Eigen::Vector3d(0.05, 0.1, 0.053), Eigen::Vector3d(0.05, -0.1, 0.053)};
  in.fz = {400.0, 300.0};
  in.com_acc = {0.2, 0.0, 0.0};
  AngularMomentum am({}, kMass);
  for (int k = 0; k < 100; ++k) am.step(in);
  const Eigen::Vector3d expected(10.0, -48.258, -0.2);
  EXPECT_TRUE(am.state().torque.isApprox(expected, 1e-12));
  EXPECT_NEAR((am.state().l - expected * 1.0).norm(), 0.0, 1e-9);  // 1 s of constant torque
  EXPECT_NEAR(am.state().force[0].x(), 8.0, 1e-12);
  EXPECT_NEAR(am.state().force[1].x(), 6.0, 1e-12);
  EXPECT_FALSE(am.state().decaying);
}

// acc_from_com (paper_published): the horizontal force comes from the second difference of the
// COM it is given. A COM on a parabola with c''_x = 0.2 m/s^2 gives, from the third frame on, the
// same torque as the input's com_acc of the hand-computed case above; the first two frames have
// no difference yet and take no horizontal force.
TEST(AngularMomentum, AccelerationFromTheComsSecondDifference) {
  AngularMomentumParams params;
  params.acc_from_com = true;
  AngularMomentum am(params, kMass);
  AngularMomentumInput in;
  in.cop = {Eigen::Vector3d(0.05, 0.1, 0.053), Eigen::Vector3d(0.05, -0.1, 0.053)};
  in.fz = {400.0, 300.0};
  in.com_acc = {5.0, 5.0, 0.0};  // ignored
  for (int k = 0; k < 6; ++k) {
    const double t = k * params.dt;
    // x = 0.1 t^2: its second difference is 0.2 m/s^2 exactly; 8 N and 6 N by load share
    in.com = {0.1 * t * t, 0.0, 1.0};
    am.step(in);
    if (k < 2) {
      EXPECT_EQ(am.state().force[0].x(), 0.0) << k;
      continue;
    }
    EXPECT_NEAR(am.state().force[0].x(), 8.0, 1e-9) << k;
    EXPECT_NEAR(am.state().force[1].x(), 6.0, 1e-9) << k;
    const Eigen::Vector3d r0 = in.cop[0] - in.com, r1 = in.cop[1] - in.com;
    const Eigen::Vector3d expected =
        r0.cross(Eigen::Vector3d(8.0, 0.0, 400.0)) + r1.cross(Eigen::Vector3d(6.0, 0.0, 300.0));
    EXPECT_NEAR((am.state().torque - expected).norm(), 0.0, 1e-9) << k;
  }
}

TEST(AngularMomentum, DecayBringsLToZeroAtRest) {
  AngularMomentum am({}, kMass);
  AngularMomentumParams off_params;
  off_params.decay = false;
  AngularMomentum off(off_params, kMass);
  // a push: the COPs 3 cm behind the COM for 0.3 s, then quiet standing with the COP under it
  AngularMomentumInput push = still_board_input();
  push.cop[0].x() = push.cop[1].x() = -0.03;
  for (int k = 0; k < 30; ++k) {
    am.step(push);
    off.step(push);
  }
  const double l0 = am.state().l.norm();
  EXPECT_NEAR(l0, 0.3 * 0.03 * 2 * 343.35, 1e-9);  // |L| = t * x_offset * total load
  const AngularMomentumInput rest = still_board_input();
  int frames_to_1pct = -1;
  for (int k = 0; k < 100; ++k) {
    am.step(rest);
    off.step(rest);
    if (frames_to_1pct < 0 && am.state().l.norm() < 0.01 * l0) frames_to_1pct = k + 1;
  }
  // hold 0.05 s (6 frames to exceed it), then tau = 0.03 s: ln(100) * 3 = 14 frames more
  std::printf("L under 1%% after %d frames at rest\n", frames_to_1pct);
  EXPECT_GT(frames_to_1pct, 6);
  EXPECT_LE(frames_to_1pct, 6 + 15);
  EXPECT_LT(am.state().l.norm(), 1e-6);
  EXPECT_NEAR(off.state().l.norm(), l0, 1e-9);  // without decay it stays
}

TEST(AngularMomentum, MatchesTheIntegralOfTheExactTorque) {
  // a sway with moving COPs and shifting loads; the exact torque uses the full force
  // F_b = (share_b m c''_xy, fz_b), the same model the stage assumes, integrated finely
  const double w = 2 * M_PI * 0.7, h = 0.01;
  auto com = [&](double t) {
    return Eigen::Vector3d(0.04 * std::sin(w * t), 0.03 * std::sin(0.5 * w * t),
                           0.95 + 0.02 * std::cos(w * t));
  };
  auto acc = [&](double t) {
    return Eigen::Vector3d(-0.04 * w * w * std::sin(w * t),
                           -0.03 * 0.25 * w * w * std::sin(0.5 * w * t),
                           -0.02 * w * w * std::cos(w * t));
  };
  auto input = [&](double t) {
    AngularMomentumInput in;
    in.com = com(t);
    in.com_acc = acc(t);
    in.cop = {Eigen::Vector3d(0.03 * std::sin(w * t + 0.3), 0.11, 0.053),
              Eigen::Vector3d(0.02 * std::cos(w * t), -0.1 + 0.01 * std::sin(w * t), 0.053)};
    const double fz = kMass * (9.81 + acc(t).z());
    const double s = 0.5 + 0.3 * std::sin(0.5 * w * t);
    in.fz = {s * fz, (1 - s) * fz};
    return in;
  };
  auto torque = [&](double t) {
    const AngularMomentumInput in = input(t);
    Eigen::Vector3d tau = Eigen::Vector3d::Zero();
    const double total = in.fz[0] + in.fz[1];
    for (int b = 0; b < 2; ++b) {
      const Eigen::Vector3d f(in.fz[b] / total * kMass * in.com_acc.x(),
                              in.fz[b] / total * kMass * in.com_acc.y(), in.fz[b]);
      tau += (in.cop[b] - in.com).cross(f);
    }
    return tau;
  };
  AngularMomentumParams p;
  p.decay = false;
  AngularMomentum am(p, kMass);
  Eigen::Vector3d exact = Eigen::Vector3d::Zero();
  double worst = 0, scale = 0;
  for (int k = 0; k < 500; ++k) {
    // the stage is fed the frame's midpoint values: the midpoint rule
    am.step(input(k * h + h / 2));
    // Simpson over the frame with 20 panels
    const int n = 20;
    Eigen::Vector3d sum = torque(k * h) + torque((k + 1) * h);
    for (int i = 1; i < n; ++i) sum += (i % 2 ? 4.0 : 2.0) * torque(k * h + i * h / n);
    exact += sum * (h / n) / 3;
    worst = std::max(worst, (am.state().l - exact).norm());
    scale = std::max(scale, exact.norm());
  }
  std::printf("5 s sway: max |L - exact| %.2e kg m^2/s, max |L| %.2f\n", worst, scale);
  EXPECT_LT(worst, 1e-3 * scale);
}

TEST(AngularMomentum, UnloadedBoardTakesNoForce) {
  AngularMomentumInput in = still_board_input();
  in.fz = {686.7, 0.5};
  in.cop[1] = Eigen::Vector3d(9, 9, 9);  // garbage COP of an empty board is ignored
  in.com_acc = {0.5, 0, 0};
  AngularMomentum am({}, kMass);
  am.step(in);
  EXPECT_EQ(am.state().force[1].norm(), 0.0);
  EXPECT_NEAR(am.state().force[0].x(), kMass * 0.5, 1e-12);
}

TEST(AngularMomentum, NoAllocationPerFrame) {
  AngularMomentum am({}, kMass);
  AngularMomentumInput in = still_board_input();
  const long before = testing::allocation_count();
  for (int k = 0; k < 10000; ++k) {
    in.com.x() = 0.01 * std::sin(k * 0.01);
    am.step(in);
  }
  EXPECT_EQ(testing::allocation_count() - before, 0);
}

}  // namespace
}  // namespace forcecap
