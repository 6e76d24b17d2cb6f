// Settings of the simulated sensors. Defaults come from the real devices (docs/sensors.md gives the
// sources and the models that use them).
#pragma once

#include <cstdint>

namespace forcecap {

// Wii Balance Board: event-driven reports, 10 g quantization, per-corner gain/offset errors.
struct BoardNoiseConfig {
  double median_interval_s = 0.0099;  // measured: median 9.9 ms
  double mean_interval_s = 0.0183;    // measured: mean 18.3 ms (about 55 Hz)
  double max_gap_s = 0.73;            // measured: longest gap in 102 s of quiet standing
  double sample_noise_n = 0.8;        // measured: sample-to-sample noise of the total, N
  double quantum_kg = 0.01;           // kernel unit: 10 g
  double gain_error_sd = 0.005;       // per corner, fraction (Bartlett 2014: +-9.1 N across boards)
  double offset_error_sd_n = 1.0;     // per corner, N
  double dropout_prob = 0.0;          // probability that a report is lost
  double noise_scale = 1.0;           // multiplies every noise term (sweeps x0.5 .. x4)
  // timing model (docs/sensors.md): a near-10 ms tick with uniform jitter of +-base_jitter_s,
  // mixed with a Pareto tail of gaps from 2 x median to max_gap_s; the mixture weight is solved
  // so that the median and the mean come out as above
  double base_jitter_s = 0.0005;
  double gap_tail_exponent = 2.0;     // Pareto shape of the gaps, > 1
  bool suppress_unchanged = true;     // non-continuous mode: no report when no corner changed
};

// PlayStation Move sphere tracker.
struct MoveConfig {
  bool enabled = true;
  double rate_hz = 60;
  double noise_m = 0.002;      // millimetre-level position noise
  double latency_s = 0.016;
};

// Wiimote accelerometer and gyro, one per hand.
struct ImuConfig {
  bool enabled = false;
  double rate_hz = 100;
  double accel_noise = 0.05;      // m/s^2
  double gyro_noise = 0.005;      // rad/s
  double accel_bias_sd = 0.1;     // m/s^2, drawn once per run
  double gyro_bias_sd = 0.01;     // rad/s, drawn once per run
  // device resolution (docs/sensors.md: 10-bit accel minus 0x200, 14-bit MotionPlus gyro)
  double accel_counts_per_g = 100;   // after the zero / 1 g calibration
  double gyro_slow_range_dps = 440;  // 14-bit full scale in the MotionPlus slow mode, deg/s
  double gyro_fast_range_dps = 2000; // full scale in fast mode, used above the slow range
};

// Kinect-style skeleton tracker with the failures the paper names.
struct KinectConfig {
  bool enabled = false;
  double rate_hz = 30;
  double noise_m = 0.02;
  double latency_s = 0.05;
  bool crouch_failure = true;   // lower body lost or wrong while crouching
  bool overlap_failure = true;  // joints wrong when limbs overlap from the camera's view
  // crouch failure: hips below (1 - crouch_drop_fraction) x their standing height lose the
  // lower body (confidence 0, positions pulled toward the torso by crouch_pull)
  double crouch_drop_fraction = 0.2;
  double crouch_pull = 0.5;
  // overlap failure: pinhole camera; an arm joint within torso_radius_m / limb_radius_m (at the
  // occluder's depth) of the torso or the other arm in the image, and behind it or less than
  // overlap_merge_depth_m in front of it, is reported at the occluder's depth, confidence 0.5
  double focal_px = 525;
  double torso_radius_m = 0.12;
  double limb_radius_m = 0.05;
  double overlap_merge_depth_m = 0.1;
};

struct SensorConfig {
  BoardNoiseConfig boards;
  MoveConfig move;
  ImuConfig imu;
  KinectConfig kinect;
};

}  // namespace forcecap
