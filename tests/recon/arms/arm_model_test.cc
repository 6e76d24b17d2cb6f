#include "recon/arms/arm_model.h"

#include <gtest/gtest.h>

#include "tests/recon/arms/arms_test_helpers.h"

namespace forcecap {
namespace {

TEST_F(Arms, BadOptionsAreRejected) {
  ArmOptions opt;
  opt.wiimote = WiimoteMethod::kNet;
  EXPECT_THROW((void)ArmModel(body, opt), std::invalid_argument);
  WiimoteArmNets nets;
  nets.frame_dt = 0.02;
  EXPECT_THROW((void)ArmModel(body, opt, &nets), std::invalid_argument);
  opt.wiimote = WiimoteMethod::kNone;
  opt.stale_s = -1;
  EXPECT_THROW((void)ArmModel(body, opt), std::invalid_argument);
}

}  // namespace
}  // namespace forcecap
