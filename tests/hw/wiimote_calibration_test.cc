#include "hw/wiimote_calibration.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

namespace forcecap {
namespace {

constexpr double kPiCalibration = 3.14159265358979323846;

// a still Wiimote's raw accelerometer mean: gravity direction `up` in device axes (unit), the
// true offset and scale, and the noise left on a mean of a still period
Eigen::Vector3d raw_still(const Eigen::Vector3d& up, const Eigen::Vector3d& offset,
                          const Eigen::Vector3d& scale, double noise, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, noise);
  return offset + up.normalized().cwiseProduct(scale) + Eigen::Vector3d(n(rng), n(rng), n(rng));
}

TEST(WiimoteCalibration, SixOrientationFitRecoversOffsetAndScalePerAxis) {
  std::mt19937 rng(5);
  const Eigen::Vector3d offset(12, -7, 25), scale(96, 104, 101);
  std::vector<Eigen::Vector3d> means;
  for (int k = 0; k < 3; ++k) {
    for (double sign : {1.0, -1.0}) means.push_back(raw_still(sign * Eigen::Vector3d::Unit(k), offset, scale, 0.3, rng));
  }
  // and three tilted ones
  for (const Eigen::Vector3d& up : {Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(-1, 0.5, 1), Eigen::Vector3d(0.3, -1, -0.7)}) {
    means.push_back(raw_still(up, offset, scale, 0.3, rng));
  }
  const WiimoteCalibration cal = fit_accel_calibration(means);
  EXPECT_EQ(cal.accel_fit, AccelFit::kPerAxis);
  // the up/down pair of an axis gives its offset and scale with an SD of 0.3 / sqrt(2) = 0.21
  // counts from the means' noise: within 4 SD
  EXPECT_LT((cal.accel_offset - offset).cwiseAbs().maxCoeff(), 0.85);       // counts
  EXPECT_LT((cal.accel_counts_per_g - scale).cwiseAbs().maxCoeff(), 0.85);  // counts per g
  EXPECT_LT(cal.accel_rms_residual_g, 0.01);
  // the calibrated reading of a fresh orientation is 1 g, which the nominal one misses by 4 %
  const Eigen::Vector3d fresh = raw_still(Eigen::Vector3d(0.2, 0.9, -0.4), offset, scale, 0.0, rng);
  EXPECT_NEAR(calibrated_accel(cal, fresh).norm(), kGravityMps2, 0.01 * kGravityMps2);
  EXPECT_GT(std::abs(calibrated_accel(WiimoteCalibration{}, fresh).norm() - kGravityMps2), 0.04 * kGravityMps2);
}

TEST(WiimoteCalibration, NoiseFreeSixOrientationFitIsExact) {
  std::mt19937 rng(9);
  const Eigen::Vector3d offset(-20, 31, 4), scale(92, 108, 99);
  std::vector<Eigen::Vector3d> means;
  for (int k = 0; k < 3; ++k) {
    for (double sign : {1.0, -1.0}) means.push_back(raw_still(sign * Eigen::Vector3d::Unit(k), offset, scale, 0.0, rng));
  }
  const WiimoteCalibration cal = fit_accel_calibration(means);
  EXPECT_LT((cal.accel_offset - offset).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((cal.accel_counts_per_g - scale).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(WiimoteCalibration, FewerOrientationsFitFewerParameters) {
  std::mt19937 rng(6);
  const Eigen::Vector3d offset(-9, 4, 15);
  // four orientations, one common true scale 103: offset and that scale
  const Eigen::Vector3d common = Eigen::Vector3d::Constant(103);
  std::vector<Eigen::Vector3d> four;
  for (const Eigen::Vector3d& up : {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, -1, 0),
                                    Eigen::Vector3d(-1, 1, -1)}) {
    four.push_back(raw_still(up, offset, common, 0.2, rng));
  }
  const WiimoteCalibration c4 = fit_accel_calibration(four);
  EXPECT_EQ(c4.accel_fit, AccelFit::kCommonScale);
  EXPECT_LT((c4.accel_offset - offset).cwiseAbs().maxCoeff(), 1.0);
  EXPECT_NEAR(c4.accel_counts_per_g.x(), 103, 1.0);
  EXPECT_EQ(c4.accel_counts_per_g.x(), c4.accel_counts_per_g.z());
  // three orientations at the nominal scale: offset only
  std::vector<Eigen::Vector3d> three(four.begin(), four.begin() + 3);
  for (auto& m : three) m = offset + (m - offset) / 103.0 * kNominalAccelCountsPerG;
  const WiimoteCalibration c3 = fit_accel_calibration(three);
  EXPECT_EQ(c3.accel_fit, AccelFit::kOffsetOnly);
  EXPECT_LT((c3.accel_offset - offset).cwiseAbs().maxCoeff(), 1.0);
  EXPECT_EQ(c3.accel_counts_per_g, Eigen::Vector3d::Constant(kNominalAccelCountsPerG));
}

TEST(WiimoteCalibration, AlikeOrTooFewOrientationsAreRefused) {
  std::mt19937 rng(7);
  std::vector<Eigen::Vector3d> alike;
  for (int i = 0; i < 6; ++i) alike.push_back(raw_still(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d::Zero(),
                                                        Eigen::Vector3d::Constant(100), 0.2, rng));
  EXPECT_THROW(fit_accel_calibration(alike), std::invalid_argument);
  EXPECT_THROW(fit_accel_calibration({alike[0], alike[1]}), std::invalid_argument);
}

TEST(WiimoteCalibration, FlatStillPeriodGivesTheHorizontalOffsetsOnly) {
  const Eigen::Vector3d offset(6, -3, 8);
  const WiimoteCalibration cal = accel_calibration_from_flat(offset + Eigen::Vector3d(0, 0, 100));
  EXPECT_EQ(cal.accel_fit, AccelFit::kFlat);
  EXPECT_NEAR(cal.accel_offset.x(), 6, 1e-12);
  EXPECT_NEAR(cal.accel_offset.y(), -3, 1e-12);
  // only offset + scale along z is seen: exact here because the true scale is the nominal one
  EXPECT_NEAR(cal.accel_offset.z() + cal.accel_counts_per_g.z(), 108, 1e-12);
  EXPECT_NEAR(calibrated_accel(cal, offset + Eigen::Vector3d(0, 0, 100)).z(), kGravityMps2, 1e-9);
}

// a recording at 100 Hz: still 2 s, a 90 deg rotation about `axis` over 1.5 s (raised cosine rate
// profile), still 2 s; gyro in units of `true_scale` rad/s, plus bias and noise
std::vector<RawImuReading> rotation_recording(int axis, double true_scale, const Eigen::Vector3d& bias,
                                              std::mt19937& rng, double angle = kPiCalibration / 2) {
  std::normal_distribution<double> accel_noise(0.0, 1.0), gyro_noise(0.0, 20.0);
  std::vector<RawImuReading> out;
  const double t_rot = 1.5;
  for (int i = 0; i < 550; ++i) {
    RawImuReading r;
    r.t = 0.01 * i;
    double rate = 0;  // rad/s
    const double tr = r.t - 2.0;
    if (tr > 0 && tr < t_rot) rate = angle / t_rot * (1 - std::cos(2 * kPiCalibration * tr / t_rot));
    r.gyro = bias + Eigen::Vector3d(gyro_noise(rng), gyro_noise(rng), gyro_noise(rng));
    r.gyro(axis) += rate / true_scale;
    r.accel = Eigen::Vector3d(accel_noise(rng), accel_noise(rng), 100 + accel_noise(rng));
    if (rate > 0) r.accel += Eigen::Vector3d(15, -10, 5) * std::sin(2 * kPiCalibration * tr / t_rot);
    out.push_back(r);
  }
  return out;
}

TEST(WiimoteCalibration, StillPeriodsBiasAndScaleFromAKnownRotation) {
  std::mt19937 rng(8);
  const Eigen::Vector3d bias(120, -340, 55);
  const double true_scale = 1.12 * kDefaultGyroRadPerUnit;
  const auto rec = rotation_recording(1, true_scale, bias, rng);
  const std::vector<ImuStillPeriod> still = find_still_periods(rec);
  ASSERT_EQ(still.size(), 2u);
  // the still periods are the ends, not the rotation (2.0 .. 3.5 s)
  EXPECT_LE(rec[still[0].end - 1].t, 2.05);
  EXPECT_GE(rec[still[0].end - 1].t, 1.5);
  EXPECT_GE(rec[still[1].begin].t, 3.4);
  EXPECT_LE(rec[still[1].begin].t, 4.0);
  const Eigen::Vector3d b = gyro_bias_from_still(rec, still);
  EXPECT_LT((b - bias).cwiseAbs().maxCoeff(), 5.0);  // units; the noise is 20 units a sample
  const double scale = gyro_scale_from_rotation(rec, still[0].end - 1, still[1].begin + 1, 1, kPiCalibration / 2, b);
  EXPECT_NEAR(scale / true_scale, 1.0, 0.005);
  // the documented scale is 12 % off here: the measurement beats it
  EXPECT_GT(std::abs(kDefaultGyroRadPerUnit / true_scale - 1), 0.1);
  // about the wrong axis, or over a still stretch: refused
  EXPECT_THROW(gyro_scale_from_rotation(rec, still[0].end - 1, still[1].begin + 1, 0, kPiCalibration / 2, b),
               std::invalid_argument);
  EXPECT_THROW(gyro_scale_from_rotation(rec, still[0].begin, still[0].end, 1, kPiCalibration / 2, b), std::invalid_argument);
}

TEST(WiimoteCalibration, FileRoundTripAndErrorsNameTheFile) {
  WiimoteCalibration cal;
  cal.accel_offset = Eigen::Vector3d(1.5, -2.25, 3);
  cal.accel_counts_per_g = Eigen::Vector3d(99, 101, 102.5);
  cal.accel_fit = AccelFit::kPerAxis;
  cal.accel_rms_residual_g = 0.003;
  cal.gyro_bias = Eigen::Vector3d(10, 20, -30);
  cal.gyro_rad_per_unit = Eigen::Vector3d(1e-4, 1.1e-4, 0.9e-4);
  cal.gyro_scale_source[1] = GyroScaleSource::kRotation;
  const auto dir = std::filesystem::path(FORCECAP_TEST_TMP) / "wiimote_calibration_test";
  std::filesystem::create_directories(dir);
  const auto file = dir / "left.json";
  save_wiimote_calibration(cal, file);
  const WiimoteCalibration back = load_wiimote_calibration(file);
  EXPECT_EQ(back.accel_offset, cal.accel_offset);
  EXPECT_EQ(back.accel_counts_per_g, cal.accel_counts_per_g);
  EXPECT_EQ(back.accel_fit, cal.accel_fit);
  EXPECT_EQ(back.gyro_bias, cal.gyro_bias);
  EXPECT_EQ(back.gyro_rad_per_unit, cal.gyro_rad_per_unit);
  EXPECT_EQ(back.gyro_scale_source, cal.gyro_scale_source);
  std::string text = format_wiimote_calibration(cal);
  text.replace(text.find("102.5"), 5, "-1");
  try {
    parse_wiimote_calibration(text, "cal.json");
    FAIL();
  } catch (const FileError& e) {
    EXPECT_EQ(e.file(), "cal.json");
    EXPECT_NE(e.reason().find("accel_counts_per_g"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_wiimote_calibration(dir / "missing.json"), FileError);
  EXPECT_THROW(parse_wiimote_calibration("{\"format\": \"x\"}", "a.json"), FileError);
  EXPECT_THROW(parse_wiimote_calibration("nope", "a.json"), FileError);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace forcecap
