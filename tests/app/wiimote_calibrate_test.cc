// forcecap wiimote-calibrate end to end: a synthetic raw recording of the six-orientation and
// known-rotation procedure in, the calibration JSON out, loaded back and compared with the truth.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>

#include "hw/wiimote_procedure.h"
#include "tests/hw/wiimote_test_util.h"

namespace forcecap {
namespace {

namespace fs = std::filesystem;

int run_calibrate(const std::string& args, const fs::path& log) {
  return std::system((std::string(FORCECAP_BINARY) + " " + args + " > " + log.string() + " 2>&1").c_str());
}

std::string read_calibrate(const fs::path& file) {
  std::ifstream in(file);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(WiimoteCalibrate, WritesTheCalibrationOfARecordedProcedure) {
  const fs::path dir = fs::path(FORCECAP_TEST_TMP) / "wiimote_calibrate";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::mt19937 rng(31);
  const wiimote_test::TrueDevice dev;
  const auto raw = wiimote_test::session(dev, {{0, 90}, {0, 90}, {0, 90}, {0, 90}, {1, 90}, {1, 180}, {2, 90}}, rng);
  std::ofstream(dir / "raw.csv") << format_raw_imu_csv(raw);
  const std::string cmd = "wiimote-calibrate " + (dir / "raw.csv").string() + " -o " + (dir / "cal.json").string() +
                          " --rotation 1:90 --rotation 5:90 --rotation 6:180 --rotation 7:90";
  ASSERT_EQ(run_calibrate(cmd, dir / "log"), 0) << read_calibrate(dir / "log");
  const std::string log = read_calibrate(dir / "log");
  EXPECT_NE(log.find("8 still periods"), std::string::npos) << log;
  EXPECT_NE(log.find("7 moves"), std::string::npos) << log;
  const WiimoteCalibration c = load_wiimote_calibration(dir / "cal.json");
  EXPECT_EQ(c.accel_fit, AccelFit::kPerAxis);
  EXPECT_LT((c.accel_offset - dev.accel_offset).cwiseAbs().maxCoeff(), 0.5);
  EXPECT_LT((c.accel_counts_per_g - dev.accel_scale).cwiseAbs().maxCoeff(), 0.5);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(c.gyro_rad_per_unit(k) / dev.gyro_scale(k), 1.0, 0.005) << k;
  // a move that does not exist is an error naming it
  EXPECT_EQ(run_calibrate("wiimote-calibrate " + (dir / "raw.csv").string() + " -o " + (dir / "c2.json").string() +
                    " --rotation 9:90",
                dir / "log2"),
            1 << 8);
  EXPECT_NE(read_calibrate(dir / "log2").find("move 9 does not exist"), std::string::npos) << read_calibrate(dir / "log2");
  EXPECT_FALSE(fs::exists(dir / "c2.json"));
  EXPECT_EQ(run_calibrate("wiimote-calibrate " + (dir / "raw.csv").string() + " -o x.json --rotation 90", dir / "log3"), 2 << 8);
}

}  // namespace
}  // namespace forcecap
