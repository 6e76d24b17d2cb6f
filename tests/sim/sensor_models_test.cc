#include "sim/sensor_models.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>
#include <vector>

#include <gtest/gtest.h>

#include "recon/contract/board_geometry.h"

namespace forcecap {
namespace {

constexpr double kDt = 0.001;  // physics step of the feeds, s
constexpr double kQuantumN = 0.0980665;

using Loads = std::array<double, kNumCorners>;
using LoadFn = std::function<Loads(long long step)>;

// quiet standing on one board: 700 N with a few millimetres of COP sway, total constant
Loads quiet_standing(long long step) {
  const double t = step * kDt;
  const Eigen::Vector2d cop(0.004 * std::sin(2 * M_PI * 0.3 * t), 0.003 * std::sin(2 * M_PI * 0.17 * t + 1));
  return corner_loads_from_cop(700.0, cop);
}

std::vector<BoardSample> run_board(const BoardNoiseConfig& cfg, std::uint64_t seed, double duration,
                                   const LoadFn& load) {
  BoardSampler board(cfg, 0, seed);
  std::vector<BoardSample> out;
  const long long steps = std::llround(duration / kDt);
  for (long long k = 0; k <= steps; ++k) board.observe(k * kDt, load(k), &out);
  board.finish(&out);
  return out;
}

std::vector<double> intervals(const std::vector<BoardSample>& s) {
  std::vector<double> d;
  for (std::size_t i = 1; i < s.size(); ++i) d.push_back(s[i].t - s[i - 1].t);
  return d;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double mean(const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / v.size(); }

double sd(const std::vector<double>& v) {
  const double m = mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / (v.size() - 1));
}

TEST(BoardTiming, ModelSolvesForTheMeasuredMedianAndMean) {
  const BoardTimingModel m = solve_board_timing(BoardNoiseConfig{});
  EXPECT_NEAR(m.median(), 0.0099, 1e-9);
  EXPECT_NEAR(m.mean(), 0.0183, 1e-9);
  EXPECT_GT(m.gap_prob, 0.0);
  EXPECT_LT(m.gap_prob, 0.5);
}

TEST(BoardTiming, QuietStandingMatchesTheMeasuredRecording) {
  const auto s = run_board(BoardNoiseConfig{}, 7, 100.0, quiet_standing);
  const auto d = intervals(s);
  ASSERT_GT(d.size(), 4000u);
  const double med = median(d), avg = mean(d), longest = *std::max_element(d.begin(), d.end());
  std::printf("board intervals: n %zu median %.2f ms mean %.2f ms max %.3f s\n", d.size(), med * 1e3,
              avg * 1e3, longest);
  EXPECT_NEAR(med, 0.0099, 0.001);
  EXPECT_NEAR(avg, 0.0183, 0.002);
  EXPECT_GT(longest, 0.3);
  EXPECT_LE(longest, 0.73 + kDt);
}

TEST(BoardTiming, EqualMedianAndMeanGiveAPlainTick) {
  BoardNoiseConfig cfg;
  cfg.mean_interval_s = cfg.median_interval_s;
  const auto d = intervals(run_board(cfg, 7, 20.0, quiet_standing));
  ASSERT_GT(d.size(), 1500u);
  for (double x : d) {
    EXPECT_GE(x, cfg.median_interval_s - cfg.base_jitter_s - 1e-12);
    EXPECT_LE(x, cfg.median_interval_s + cfg.base_jitter_s + 1e-12);
  }
}

TEST(BoardSamples, ZeroQuantumLeavesLoadsUnquantized) {
  BoardNoiseConfig cfg;
  cfg.quantum_kg = 0;
  const auto s = run_board(cfg, 3, 5.0, quiet_standing);
  ASSERT_GT(s.size(), 100u);
  int off_grid = 0;
  for (const auto& r : s) {
    const double units = r.load[kTR] / kQuantumN;
    off_grid += std::abs(units - std::round(units)) > 1e-3;
  }
  EXPECT_GT(off_grid, static_cast<int>(s.size()) * 9 / 10);
}

TEST(BoardSamples, EveryCornerIsAWholeNumberOfTenGramUnits) {
  const auto s = run_board(BoardNoiseConfig{}, 3, 10.0, quiet_standing);
  ASSERT_FALSE(s.empty());
  for (const auto& r : s)
    for (double v : r.load) {
      const double units = v / kQuantumN;
      EXPECT_NEAR(units, std::round(units), 1e-6);
    }
}

TEST(BoardSamples, TotalNoiseMatchesTheMeasuredSampleToSampleNoise) {
  // the sway keeps the total constant, so successive differences of the total are noise only
  const auto s = run_board(BoardNoiseConfig{}, 11, 100.0, quiet_standing);
  std::vector<double> diff;
  for (std::size_t i = 1; i < s.size(); ++i) diff.push_back(total_load(s[i].load) - total_load(s[i - 1].load));
  const double noise = sd(diff) / std::sqrt(2.0);
  std::printf("total sample-to-sample noise %.3f N\n", noise);
  EXPECT_NEAR(noise, 0.8, 0.2);
}

TEST(BoardSamples, NegativeIdealLoadClampsAtZero) {
  // offsets off, so that the near-zero corner sits on zero and its noise crosses it
  BoardNoiseConfig cfg;
  cfg.offset_error_sd_n = 0;
  const auto s = run_board(cfg, 5, 5.0, [](long long) { return Loads{-20.0, 0.05, 300.0, 300.0}; });
  ASSERT_GT(s.size(), 100u);
  int zeros_br = 0;
  for (const auto& r : s) {
    EXPECT_EQ(r.load[kTR], 0.0);
    EXPECT_GE(r.load[kBR], 0.0);
    zeros_br += r.load[kBR] == 0.0;
  }
  // a corner near zero with noise is clamped on the negative half of its draws
  EXPECT_GT(zeros_br, static_cast<int>(s.size()) / 4);
}

TEST(BoardSamples, GainAndOffsetErrorsAreDrawnOncePerRun) {
  BoardNoiseConfig cfg;
  cfg.gain_error_sd = 0.02;
  cfg.offset_error_sd_n = 2.0;
  const Loads ideal{150.0, 200.0, 170.0, 180.0};
  const auto s = run_board(cfg, 21, 100.0, [&](long long) { return ideal; });
  BoardSampler reference(cfg, 0, 21);
  const std::size_t half = s.size() / 2;
  for (int c = 0; c < kNumCorners; ++c) {
    double first = 0, second = 0;
    for (std::size_t i = 0; i < half; ++i) first += s[i].load[c];
    for (std::size_t i = half; i < 2 * half; ++i) second += s[i].load[c];
    first /= half;
    second /= half;
    // the same error all run long, and the one the sampler states
    EXPECT_NEAR(first, second, 0.05);
    EXPECT_NEAR(0.5 * (first + second), reference.gain(c) * ideal[c] + reference.offset(c), 0.05);
  }
  BoardSampler other(cfg, 0, 22);
  EXPECT_NE(reference.gain(0), other.gain(0));
  EXPECT_NE(reference.offset(0), other.offset(0));
  EXPECT_NE(reference.gain(0), 1.0);
}

TEST(BoardSamples, ZeroNoiseScaleGivesTheQuantizedIdealLoad) {
  BoardNoiseConfig cfg;
  cfg.noise_scale = 0;
  const auto s = run_board(cfg, 4, 20.0, quiet_standing);
  ASSERT_GT(s.size(), 50u);
  for (const auto& r : s) {
    // the step at or before the report
    long long k = static_cast<long long>(std::floor(r.t / kDt));
    if ((k + 1) * kDt <= r.t) ++k;
    if (k * kDt > r.t) --k;
    const Loads ideal = quiet_standing(k);
    for (int c = 0; c < kNumCorners; ++c) EXPECT_EQ(r.load[c], std::llround(ideal[c] / kQuantumN) * kQuantumN);
  }
}

TEST(BoardSamples, UnchangedValuesSendNoReport) {
  BoardNoiseConfig cfg;
  cfg.noise_scale = 0;
  const auto still = run_board(cfg, 4, 10.0, [](long long) { return Loads{175, 175, 175, 175}; });
  EXPECT_EQ(still.size(), 1u);
  cfg.suppress_unchanged = false;
  const auto continuous = run_board(cfg, 4, 10.0, [](long long) { return Loads{175, 175, 175, 175}; });
  EXPECT_GT(continuous.size(), 400u);
}

TEST(BoardSamples, DropoutsRemoveTheirShareOfReports) {
  BoardNoiseConfig cfg;
  const auto all = run_board(cfg, 9, 100.0, quiet_standing);
  cfg.dropout_prob = 0.2;
  const auto some = run_board(cfg, 9, 100.0, quiet_standing);
  const double kept = static_cast<double>(some.size()) / all.size();
  std::printf("kept %.4f of reports at dropout 0.2\n", kept);
  EXPECT_NEAR(kept, 0.8, 0.02);
}

// a rig feed with every device moving
IdealSensorFrame moving_frame(long long k) {
  const double t = k * kDt;
  IdealSensorFrame f;
  f.t = t;
  f.corner_load[0] = corner_loads_from_cop(350 + 40 * std::sin(3 * t), {0.01 * std::sin(t), 0.0});
  f.corner_load[1] = corner_loads_from_cop(350 - 40 * std::sin(3 * t), {0.0, 0.01 * std::cos(t)});
  for (int h = 0; h < 2; ++h) {
    f.move_pos[h] = Eigen::Vector3d(0.3 * std::sin(t + h), 0.4 - 0.8 * h, 1.0 + 0.1 * std::cos(2 * t));
    f.imu_accel[h] = Eigen::Vector3d(std::sin(t), 0.0, 9.8);
    f.imu_gyro[h] = Eigen::Vector3d(0.0, 0.5 * std::cos(t), 0.0);
  }
  for (int j = 0; j < kNumSkeletonJoints; ++j) f.skeleton[j] = Eigen::Vector3d(0.0, 0.01 * j, 0.1 * j);
  return f;
}

Session run_rig(SensorConfig cfg, std::uint64_t seed, double duration) {
  SensorRig rig(cfg, CameraPose{}, seed);
  Session out;
  const long long steps = std::llround(duration / kDt);
  for (long long k = 0; k <= steps; ++k) rig.observe(moving_frame(k), &out);
  rig.finish(&out);
  return out;
}

SensorConfig all_devices() {
  SensorConfig cfg;
  cfg.imu.enabled = true;
  cfg.kinect.enabled = true;
  return cfg;
}

bool same_boards(const std::vector<BoardSample>& a, const std::vector<BoardSample>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].t != b[i].t || a[i].board != b[i].board || a[i].load != b[i].load) return false;
  return true;
}

TEST(SensorRig, SameSeedGivesIdenticalSamplesOtherSeedDiffers) {
  const Session a = run_rig(all_devices(), 5, 5.0);
  const Session b = run_rig(all_devices(), 5, 5.0);
  const Session c = run_rig(all_devices(), 6, 5.0);
  ASSERT_FALSE(a.boards.empty());
  ASSERT_FALSE(a.hands.empty());
  ASSERT_FALSE(a.imu.empty());
  ASSERT_FALSE(a.skeleton.empty());
  EXPECT_TRUE(same_boards(a.boards, b.boards));
  ASSERT_EQ(a.hands.size(), b.hands.size());
  for (std::size_t i = 0; i < a.hands.size(); ++i) EXPECT_EQ(a.hands[i].left, b.hands[i].left);
  ASSERT_EQ(a.imu.size(), b.imu.size());
  for (std::size_t i = 0; i < a.imu.size(); ++i) EXPECT_EQ(a.imu[i].accel, b.imu[i].accel);
  ASSERT_EQ(a.skeleton.size(), b.skeleton.size());
  for (std::size_t i = 0; i < a.skeleton.size(); ++i) EXPECT_EQ(a.skeleton[i].pos[0], b.skeleton[i].pos[0]);
  EXPECT_FALSE(same_boards(a.boards, c.boards));
  EXPECT_NE(a.hands[0].left, c.hands[0].left);
}

TEST(SensorRig, EnablingADeviceLeavesTheBoardStreamUnchanged) {
  SensorConfig boards_only;
  boards_only.move.enabled = false;
  const Session a = run_rig(boards_only, 8, 3.0);
  const Session b = run_rig(all_devices(), 8, 3.0);
  EXPECT_TRUE(a.hands.empty());
  EXPECT_TRUE(same_boards(a.boards, b.boards));
}

TEST(SensorRig, BoardReportsOfBothBoardsAreInTimeOrder) {
  const Session a = run_rig(SensorConfig{}, 2, 5.0);
  int per_board[kNumBoards] = {0, 0};
  for (std::size_t i = 0; i < a.boards.size(); ++i) {
    ++per_board[a.boards[i].board];
    if (i > 0) {
      EXPECT_LE(a.boards[i - 1].t, a.boards[i].t);
    }
  }
  EXPECT_GT(per_board[0], 100);
  EXPECT_GT(per_board[1], 100);
}

// hand path for the latency test: a sum of incommensurate sines
double hand_path(double t) { return 0.2 * std::sin(2 * M_PI * 0.7 * t) + 0.1 * std::sin(2 * M_PI * 1.9 * t + 0.4); }

TEST(MoveSamples, CrossCorrelationRecoversTheLatency) {
  MoveConfig cfg;
  cfg.latency_s = 0.035;
  MoveSampler move(cfg, 13);
  std::vector<HandSample> out;
  for (long long k = 0; k <= 20000; ++k) {
    const double t = k * kDt;
    move.observe(t, {Eigen::Vector3d(hand_path(t), 0.3, 1.0), Eigen::Vector3d(0.0, -0.3, 1.0)}, &out);
  }
  ASSERT_GT(out.size(), 1000u);
  // the lag of the peak of the normalized cross-correlation, searched in 0.5 ms steps
  double best_lag = 0, best_corr = -1;
  for (double lag = 0; lag <= 0.1; lag += 0.0005) {
    double xy = 0, xx = 0, yy = 0;
    for (const auto& s : out) {
      if (s.t <= 1.0) continue;
      const double x = hand_path(s.t - lag), y = s.left.x();
      xy += x * y;
      xx += x * x;
      yy += y * y;
    }
    const double corr = xy / std::sqrt(xx * yy);
    if (corr > best_corr) {
      best_corr = corr;
      best_lag = lag;
    }
  }
  std::printf("move latency: set %.4f s, measured %.4f s\n", cfg.latency_s, best_lag);
  EXPECT_NEAR(best_lag, cfg.latency_s, 0.001);
}

TEST(MoveSamples, NoiseSdAndRate) {
  MoveConfig cfg;
  MoveSampler move(cfg, 17);
  std::vector<HandSample> out;
  for (long long k = 0; k <= 100000; ++k)
    move.observe(k * kDt, {Eigen::Vector3d(0.1, 0.3, 1.0), Eigen::Vector3d(0.1, -0.3, 1.0)}, &out);
  EXPECT_NEAR(static_cast<double>(out.size()), 100.0 * cfg.rate_hz, 2);
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<double> v;
    for (const auto& s : out) v.push_back(s.right[axis]);
    EXPECT_NEAR(sd(v), cfg.noise_m, 0.05 * cfg.noise_m);
  }
}

TEST(ImuSamples, BiasIsConstantWithinARunAndNoiseIsWhite) {
  ImuConfig cfg;
  cfg.enabled = true;
  ImuSampler imu(cfg, 19);
  std::vector<ImuSample> out;
  const Eigen::Vector3d accel(0.3, -0.2, 9.80665), gyro(0.1, 0.0, -0.05);
  for (long long k = 0; k <= 200000; ++k) imu.observe(k * kDt, {accel, accel}, {gyro, gyro}, &out);
  imu.finish(&out);
  ASSERT_NEAR(static_cast<double>(out.size()), 2 * 20001.0, 4);
  for (int h = 0; h < 2; ++h) {
    for (int axis = 0; axis < 3; ++axis) {
      std::vector<double> a1, a2, g;
      for (std::size_t i = 0; i < out.size(); ++i) {
        if (out[i].hand != h) continue;
        (i < out.size() / 2 ? a1 : a2).push_back(out[i].accel[axis]);
        g.push_back(out[i].gyro[axis]);
        const double counts = out[i].accel[axis] / imu.accel_quantum();
        ASSERT_NEAR(counts, std::round(counts), 1e-6);
      }
      // the mean offset is the stated bias in both halves
      EXPECT_NEAR(mean(a1) - accel[axis], imu.accel_bias(h)[axis], 0.005);
      EXPECT_NEAR(mean(a2) - accel[axis], imu.accel_bias(h)[axis], 0.005);
      EXPECT_NEAR(mean(g) - gyro[axis], imu.gyro_bias(h)[axis], 0.0005);
      // white noise plus uniform quantization error
      const double qa = imu.accel_quantum(), qg = imu.gyro_quantum(false);
      EXPECT_NEAR(sd(a1), std::sqrt(cfg.accel_noise * cfg.accel_noise + qa * qa / 12), 0.004);
      EXPECT_NEAR(sd(g), std::sqrt(cfg.gyro_noise * cfg.gyro_noise + qg * qg / 12), 0.0004);
      // successive samples are uncorrelated
      double lag1 = 0, var = 0;
      const double m = mean(a1);
      for (std::size_t i = 1; i < a1.size(); ++i) lag1 += (a1[i] - m) * (a1[i - 1] - m);
      for (double x : a1) var += (x - m) * (x - m);
      EXPECT_LT(std::abs(lag1 / var), 0.05);
    }
  }
  EXPECT_NE(imu.accel_bias(0), imu.accel_bias(1));
  ImuSampler other(cfg, 20);
  EXPECT_NE(imu.accel_bias(0), other.accel_bias(0));
}

TEST(ImuSamples, GyroSwitchesToTheFastRangeAndSaturates) {
  ImuConfig cfg;
  cfg.gyro_noise = 0;
  cfg.gyro_bias_sd = 0;
  ImuSampler imu(cfg, 1);
  std::vector<ImuSample> out;
  const double fast = 10.0, beyond = 50.0;  // rad/s: above the slow range, above the fast range
  for (long long k = 0; k <= 100; ++k)
    imu.observe(k * kDt, {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()},
                {Eigen::Vector3d(fast, beyond, 0.001), Eigen::Vector3d::Zero()}, &out);
  ASSERT_FALSE(out.empty());
  const double qf = imu.gyro_quantum(true);
  EXPECT_NEAR(out[0].gyro.x(), std::round(fast / qf) * qf, 1e-12);
  EXPECT_NEAR(out[0].gyro.y(), cfg.gyro_fast_range_dps * M_PI / 180, qf);
  EXPECT_NEAR(out[0].gyro.z(), 0.001, imu.gyro_quantum(false) / 2);
}

// a standing skeleton facing +x (toward the default camera), arms out to the sides
std::array<Eigen::Vector3d, kNumSkeletonJoints> t_pose() {
  std::array<Eigen::Vector3d, kNumSkeletonJoints> j;
  using J = SkeletonJoint;
  auto set = [&](J k, double x, double y, double z) { j[static_cast<int>(k)] = Eigen::Vector3d(x, y, z); };
  set(J::kHead, 0, 0, 1.65);
  set(J::kNeck, 0, 0, 1.5);
  set(J::kTorso, 0, 0, 1.2);
  set(J::kLShoulder, 0, 0.18, 1.45);
  set(J::kRShoulder, 0, -0.18, 1.45);
  set(J::kLElbow, 0, 0.45, 1.45);
  set(J::kRElbow, 0, -0.45, 1.45);
  set(J::kLHand, 0, 0.72, 1.45);
  set(J::kRHand, 0, -0.72, 1.45);
  set(J::kLHip, 0, 0.1, 0.92);
  set(J::kRHip, 0, -0.1, 0.92);
  set(J::kLKnee, 0, 0.1, 0.5);
  set(J::kRKnee, 0, -0.1, 0.5);
  set(J::kLFoot, 0, 0.1, 0.08);
  set(J::kRFoot, 0, -0.1, 0.08);
  return j;
}

// feeds one pose for `duration` and returns the samples taken after the latency has passed
std::vector<SkeletonSample> hold(KinectSampler* k, double* t, double duration,
                                 const std::array<Eigen::Vector3d, kNumSkeletonJoints>& pose) {
  std::vector<SkeletonSample> out;
  const double start = *t;
  for (; *t < start + duration; *t += kDt) k->observe(*t, pose, &out);
  std::vector<SkeletonSample> settled;
  for (const auto& s : out)
    if (s.t > start + 0.1) settled.push_back(s);
  return settled;
}

KinectConfig exact_kinect() {
  KinectConfig cfg;
  cfg.enabled = true;
  cfg.noise_m = 0;
  return cfg;
}

constexpr int idx(SkeletonJoint j) { return static_cast<int>(j); }

TEST(KinectSamples, CrouchLosesTheLowerBodyOnlyWhenCrouched) {
  KinectSampler kinect(exact_kinect(), CameraPose{}, 3);
  double t = 0;
  const auto standing = hold(&kinect, &t, 1.0, t_pose());
  ASSERT_FALSE(standing.empty());
  EXPECT_NEAR(kinect.standing_hip_height(), 0.92, 1e-12);
  for (const auto& s : standing)
    for (double c : s.confidence) EXPECT_EQ(c, 1.0);
  // a shallow knee bend (hips 10 cm lower) is still tracked
  auto shallow = t_pose();
  for (int j = 0; j < idx(SkeletonJoint::kLKnee); ++j) shallow[j].z() -= 0.1;
  for (const auto& s : hold(&kinect, &t, 0.5, shallow))
    for (double c : s.confidence) EXPECT_EQ(c, 1.0);
  // a deep crouch: hips 35 cm lower
  auto crouch = t_pose();
  for (int j = 0; j < idx(SkeletonJoint::kLKnee); ++j) crouch[j].z() -= 0.35;
  const auto crouched = hold(&kinect, &t, 0.5, crouch);
  ASSERT_FALSE(crouched.empty());
  const Eigen::Vector3d torso = crouch[idx(SkeletonJoint::kTorso)];
  for (const auto& s : crouched) {
    for (int j = 0; j < kNumSkeletonJoints; ++j) {
      const bool lower = j >= idx(SkeletonJoint::kLHip);
      EXPECT_EQ(s.confidence[j], lower ? 0.0 : 1.0);
      if (lower) {
        EXPECT_LT((s.pos[j] - torso).norm(), (crouch[j] - torso).norm() - 1e-3);
      } else {
        EXPECT_LT((s.pos[j] - crouch[j]).norm(), 1e-12);
      }
    }
  }
  // standing up again restores tracking
  for (const auto& s : hold(&kinect, &t, 0.5, t_pose()))
    for (double c : s.confidence) EXPECT_EQ(c, 1.0);
}

TEST(KinectSamples, HandBehindOrAgainstTheTorsoIsPutAtTheTorsoDepth) {
  const CameraPose camera;  // at (3, 0, 1.2) looking at (0, 0, 1)
  KinectSampler kinect(exact_kinect(), camera, 4);
  double t = 0;
  for (const auto& s : hold(&kinect, &t, 0.5, t_pose()))
    for (double c : s.confidence) EXPECT_EQ(c, 1.0);
  const int hand = idx(SkeletonJoint::kLHand), elbow = idx(SkeletonJoint::kLElbow);
  // the left hand sweeps behind the back from the left side to the right side
  int hidden = 0, clear = 0;
  for (double y = 0.7; y >= -0.7; y -= 0.05) {
    auto pose = t_pose();
    pose[hand] = Eigen::Vector3d(-0.25, y, 1.25);
    pose[elbow] = Eigen::Vector3d(-0.1, 0.3, 1.35);
    const auto s = hold(&kinect, &t, 0.2, pose);
    ASSERT_FALSE(s.empty());
    // the torso line is x = 0 at these heights; the camera ray through the hand meets it there
    const Eigen::Vector3d d = pose[hand] - camera.position;
    const Eigen::Vector3d at_torso = camera.position + d * (camera.position.x() / -d.x());
    if (std::abs(y) < 0.08) {
      EXPECT_EQ(s.back().confidence[hand], 0.5) << "y " << y;
      EXPECT_LT((s.back().pos[hand] - at_torso).norm(), 0.03) << "y " << y;
      ++hidden;
    }
    if (std::abs(y) > 0.25) {
      EXPECT_EQ(s.back().confidence[hand], 1.0) << "y " << y;
      EXPECT_EQ(s.back().pos[hand], pose[hand]);
      ++clear;
    }
  }
  EXPECT_GT(hidden, 1);
  EXPECT_GT(clear, 10);
  // a hand pressed against the chest merges with it; one held well in front does not
  auto touch = t_pose();
  touch[hand] = Eigen::Vector3d(0.05, 0.0, 1.25);
  EXPECT_EQ(hold(&kinect, &t, 0.2, touch).back().confidence[hand], 0.5);
  auto reach = t_pose();
  reach[hand] = Eigen::Vector3d(0.45, 0.0, 1.25);
  EXPECT_EQ(hold(&kinect, &t, 0.2, reach).back().confidence[hand], 1.0);
}

TEST(KinectSamples, FailuresCanBeSwitchedOff) {
  KinectConfig cfg = exact_kinect();
  cfg.crouch_failure = false;
  cfg.overlap_failure = false;
  KinectSampler kinect(cfg, CameraPose{}, 4);
  double t = 0;
  hold(&kinect, &t, 0.5, t_pose());
  auto pose = t_pose();
  for (int j = 0; j < idx(SkeletonJoint::kLKnee); ++j) pose[j].z() -= 0.35;
  pose[idx(SkeletonJoint::kLHand)] = Eigen::Vector3d(-0.25, 0.0, 0.9);
  for (const auto& s : hold(&kinect, &t, 0.5, pose))
    for (double c : s.confidence) EXPECT_EQ(c, 1.0);
}

TEST(SensorConfigChecks, InconsistentTimingIsRejected) {
  BoardNoiseConfig cfg;
  cfg.mean_interval_s = 0.009;
  EXPECT_THROW(BoardSampler(cfg, 0, 1), std::invalid_argument);
  cfg = BoardNoiseConfig{};
  cfg.max_gap_s = 0.015;
  EXPECT_THROW(BoardSampler(cfg, 0, 1), std::invalid_argument);
  cfg = BoardNoiseConfig{};
  cfg.dropout_prob = 1.0;
  EXPECT_THROW(BoardSampler(cfg, 0, 1), std::invalid_argument);
}

}  // namespace
}  // namespace forcecap
