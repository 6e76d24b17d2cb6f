#include "hw/board_units.h"

#include <gtest/gtest.h>

namespace forcecap {
namespace {

// The real board's calibration (WiiBrew test vector, docs/sensors.md).
BoardCalibrationBlock wiibrew_block() {
  const std::array<std::uint8_t, 24> bytes = {
      0x07, 0xC3, 0x3C, 0xF8, 0x04, 0x8C, 0x29, 0x6B,   // 0 kg
      0x0E, 0xD2, 0x43, 0x84, 0x0B, 0x3A, 0x30, 0x69,   // 17 kg
      0x15, 0xE9, 0x4A, 0x10, 0x11, 0xEF, 0x37, 0x6E};  // 34 kg
  return parse_calibration_block(bytes);
}

TEST(BoardUnits, ParsesBigEndianBlockInCornerOrder) {
  const auto cal = wiibrew_block();
  EXPECT_EQ(cal.counts[0][kTR], 0x07C3);
  EXPECT_EQ(cal.counts[0][kBL], 0x296B);
  EXPECT_EQ(cal.counts[1][kBR], 0x4384);
  EXPECT_EQ(cal.counts[2][kTL], 0x11EF);
}

TEST(BoardUnits, CalibrationPointsMapToTheirMasses) {
  const auto cal = wiibrew_block();
  for (int c = 0; c < kNumCorners; ++c) {
    EXPECT_EQ(raw_to_kernel_units(cal, c, cal.counts[0][c]), 0);
    EXPECT_EQ(raw_to_kernel_units(cal, c, cal.counts[1][c]), 1700);
    EXPECT_EQ(raw_to_kernel_units(cal, c, cal.counts[2][c]), 3400);
  }
}

TEST(BoardUnits, ExtrapolatesAbove34KgAndClampsBelowZero) {
  const auto cal = wiibrew_block();
  const int span = cal.counts[2][kTR] - cal.counts[1][kTR];  // counts per 17 kg above 17 kg
  const auto raw51 = static_cast<std::uint16_t>(cal.counts[2][kTR] + span);
  EXPECT_EQ(raw_to_kernel_units(cal, kTR, raw51), 5100);
  EXPECT_EQ(raw_to_kernel_units(cal, kTR, static_cast<std::uint16_t>(cal.counts[0][kTR] - 50)), 0);
  // about 100 counts per kg, as docs/sensors.md says
  EXPECT_NEAR(span / 17.0, 100.0, 10.0);
}

TEST(BoardUnits, TenGramUnitsToNewtons) {
  EXPECT_NEAR(kernel_units_to_newtons(1700), 17.0 * 9.80665, 1e-9);
  EXPECT_DOUBLE_EQ(kernel_units_to_newtons(0), 0.0);
}

}  // namespace
}  // namespace forcecap
