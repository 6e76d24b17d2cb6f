// Simulated sensors: turn what the physics produces at each step into the sample streams the real
// devices give (Wii Balance Boards, Move spheres, Wiimote IMU, Kinect skeleton), with their timing,
// noise, quantization and failures. Models, numbers and sources: docs/sensors.md.
//
// Every sampler takes the physics steps in time order and appends its samples, dated by the
// simulation clock, to an output vector. Each has its own generator seeded from the run's seed,
// so that enabling one device never changes another's random stream.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <optional>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "recon/contract/samples.h"
#include "recon/contract/session.h"
#include "sim/sensor_config.h"

namespace forcecap {

// What the physics produces at one simulation step (filled by the rig each step, in time order).
struct IdealSensorFrame {
  double t = 0;
  std::array<std::array<double, kNumCorners>, kNumBoards> corner_load{};  // ideal N, TR BR TL BL
  std::array<Eigen::Vector3d, 2> move_pos{};   // world, sphere centres, 0 left 1 right
  std::array<Eigen::Vector3d, 2> imu_accel{};  // device frame, specific force m/s^2
  std::array<Eigen::Vector3d, 2> imu_gyro{};   // device frame, rad/s
  std::array<Eigen::Vector3d, kNumSkeletonJoints> skeleton{};  // world joint centres
};

// Derives an independent seed for one random stream from a run's seed (splitmix64 mixing).
std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream);

// The board's report-interval distribution (docs/sensors.md): with probability 1 - gap_prob a
// tick uniform in [tick_center_s - jitter_s, tick_center_s + jitter_s]; with probability gap_prob
// a truncated Pareto gap on [gap_min_s, gap_max_s] with shape gap_exponent.
struct BoardTimingModel {
  double tick_center_s = 0;
  double jitter_s = 0;
  double gap_prob = 0;
  double gap_min_s = 0;
  double gap_max_s = 0;
  double gap_exponent = 0;
  // Median and mean of the interval distribution, computed in closed form.
  double median() const;
  double mean() const;
};

// Solves the timing model whose median and mean are the configured ones. Throws
// std::invalid_argument naming the field when the numbers cannot be met.
BoardTimingModel solve_board_timing(const BoardNoiseConfig& cfg);

// One Wii Balance Board: event-driven reports with per-run gain and offset errors per corner,
// white sample noise, 10 g quantization (none when quantum_kg is 0), clamping at zero and
// dropouts.
class BoardSampler {
 public:
  // Throws std::invalid_argument for an inconsistent configuration.
  BoardSampler(const BoardNoiseConfig& cfg, int board, std::uint64_t seed);
  // Takes one physics step (t increasing) and appends the reports dated before t; each report
  // carries the load of the latest step at or before its time.
  void observe(double t, const std::array<double, kNumCorners>& ideal_load,
               std::vector<BoardSample>* out);
  // Appends the reports dated at or before the last step.
  void finish(std::vector<BoardSample>* out);
  // The per-run gain (1 + error) and offset (N) of a corner, noise_scale applied.
  double gain(int corner) const { return gain_[corner]; }
  double offset(int corner) const { return offset_[corner]; }
  const BoardTimingModel& timing() const { return timing_; }

 private:
  double draw_interval();
  void report(double t, const std::array<double, kNumCorners>& ideal_load,
              std::vector<BoardSample>* out);

  BoardNoiseConfig cfg_;
  int board_;
  BoardTimingModel timing_;
  double quantum_n_;
  double corner_noise_sd_;
  std::array<double, kNumCorners> gain_{};
  std::array<double, kNumCorners> offset_{};
  std::mt19937_64 timing_rng_, noise_rng_, dropout_rng_;
  bool started_ = false;
  double next_t_ = 0;
  double last_t_ = 0;
  std::array<double, kNumCorners> last_load_{};
  bool have_sent_ = false;
  std::array<double, kNumCorners> last_value_{};
};

// PlayStation Move tracker: both sphere centres at a fixed rate, gaussian noise per axis, and a
// latency (the sample arriving at t reports the position at t - latency, linearly interpolated
// between steps; before the first step the first position is reported).
class MoveSampler {
 public:
  MoveSampler(const MoveConfig& cfg, std::uint64_t seed);
  // Takes one physics step (t increasing) and appends the samples due at or before t.
  void observe(double t, const std::array<Eigen::Vector3d, 2>& pos, std::vector<HandSample>* out);

 private:
  struct Step {
    double t;
    std::array<Eigen::Vector3d, 2> pos;
  };
  MoveConfig cfg_;
  std::mt19937_64 rng_;
  std::deque<Step> history_;
  bool started_ = false;
  double t0_ = 0;
  long long tick_ = 0;
};

// Wiimote accelerometer and MotionPlus gyro of both hands: per-run biases, white noise, device
// quantization (accel counts of 1/accel_counts_per_g g, 10-bit range; gyro 14-bit in the slow
// range, switching to the fast range above it). One sample per hand per tick.
class ImuSampler {
 public:
  ImuSampler(const ImuConfig& cfg, std::uint64_t seed);
  // Takes one physics step (t increasing) and appends the ticks dated before t, each from the
  // latest step at or before it.
  void observe(double t, const std::array<Eigen::Vector3d, 2>& accel,
               const std::array<Eigen::Vector3d, 2>& gyro, std::vector<ImuSample>* out);
  // Appends the ticks dated at or before the last step.
  void finish(std::vector<ImuSample>* out);
  const Eigen::Vector3d& accel_bias(int hand) const { return accel_bias_[hand]; }
  const Eigen::Vector3d& gyro_bias(int hand) const { return gyro_bias_[hand]; }
  // Quantization steps: accel in m/s^2; gyro in rad/s in the slow and the fast range.
  double accel_quantum() const;
  double gyro_quantum(bool fast) const;

 private:
  void emit(double t, std::vector<ImuSample>* out);

  ImuConfig cfg_;
  std::mt19937_64 rng_;
  std::array<Eigen::Vector3d, 2> accel_bias_, gyro_bias_;
  bool started_ = false;
  double t0_ = 0, last_t_ = 0;
  long long tick_ = 0;
  std::array<Eigen::Vector3d, 2> last_accel_, last_gyro_;
};

// Kinect-style skeleton: 15 joints at a fixed rate with noise and latency, confidence 1, and the
// two failures the paper names (crouching loses the lower body; overlapping limbs put arm joints
// at the occluder's depth). Thresholds: KinectConfig, docs/sensors.md.
class KinectSampler {
 public:
  KinectSampler(const KinectConfig& cfg, const CameraPose& camera, std::uint64_t seed);
  // Takes one physics step (t increasing) and appends the samples due at or before t.
  void observe(double t, const std::array<Eigen::Vector3d, kNumSkeletonJoints>& joints,
               std::vector<SkeletonSample>* out);
  // Standing hip height (mean of both hips over the first 0.1 s of steps), m.
  double standing_hip_height() const { return stand_sum_ / stand_count_; }

 private:
  using Joints = std::array<Eigen::Vector3d, kNumSkeletonJoints>;
  struct Step {
    double t;
    Joints joints;
  };
  // Image point (u, v in pixels) and depth along the optical axis of a world point.
  Eigen::Vector3d project(const Eigen::Vector3d& p) const;
  void apply_crouch(const Joints& ideal, SkeletonSample* s) const;
  void apply_overlap(const Joints& ideal, SkeletonSample* s) const;

  KinectConfig cfg_;
  Eigen::Vector3d cam_pos_, cam_forward_, cam_right_, cam_down_;
  std::mt19937_64 rng_;
  std::deque<Step> history_;
  bool started_ = false;
  double t0_ = 0;
  long long tick_ = 0;
  double stand_sum_ = 0;
  int stand_count_ = 0;
};

// All simulated devices of one run. The boards are always present; Move, IMU and Kinect follow
// their `enabled` flags.
class SensorRig {
 public:
  SensorRig(const SensorConfig& cfg, const CameraPose& camera, std::uint64_t seed);
  // Takes one physics step (in time order) and appends the due samples to out->boards, hands,
  // imu and skeleton. Board reports of both boards stay in time order.
  void observe(const IdealSensorFrame& f, Session* out);
  // Appends the samples still due at the last step.
  void finish(Session* out);

 private:
  void append_boards(Session* out);

  std::array<BoardSampler, kNumBoards> boards_;
  std::optional<MoveSampler> move_;
  std::optional<ImuSampler> imu_;
  std::optional<KinectSampler> kinect_;
  std::vector<BoardSample> board_scratch_;
};

}  // namespace forcecap
