#include "recon/arms/arms.h"

#include <vector>

#include <gtest/gtest.h>

#include "tests/recon/alloc_counter.h"
#include "tests/recon/arms/arms_test_helpers.h"

namespace forcecap {
namespace {

TEST_F(Arms, StepAllocatesNothing) {
  // a small net trained on a short motion: only the step's allocations matter here
  const WiimoteArmNets nets = small_nets(5, 3.0, 20);
  // IMU samples of the training motions (the same seeds)
  const std::vector<ArmSequence> train = {sequence(0, 5, 3.0), sequence(1, 6, 3.0)};
  SkeletonSample sk;
  sk.confidence.fill(0.9);
  HandSample hs;
  for (const WiimoteMethod method : {WiimoteMethod::kNet, WiimoteMethod::kGyroGravity}) {
    ArmOptions opt;
    opt.wiimote = method;
    opt.move_latency_s = 0.03;
    const ArmModel model(body, opt, &nets);
    ArmTracker arms(model);
    arms.reset(model, q0);
    std::vector<ImuSample> imu = {train[0].imu[10], train[1].imu[10], train[0].imu[11]};
    ArmFrameInput in;
    in.hands = &hs;
    in.skeleton = &sk;
    in.imu = imu.data();
    in.imu_count = static_cast<int>(imu.size());
    in.body_pose = &q0;
    const long before = testing::allocation_count();
    for (int k = 0; k < 50; ++k) {
      hs.t = sk.t = in.t = k * kFrameDt;
      arms.step(model, in);
    }
    EXPECT_EQ(testing::allocation_count() - before, 0);
  }
}

TEST_F(Arms, BadResetPoseIsRejected) {
  const ArmModel model(body, ArmOptions{});
  ArmTracker arms(model);
  EXPECT_THROW(arms.reset(model, Eigen::VectorXd::Zero(3)), std::invalid_argument);
}

}  // namespace
}  // namespace forcecap
