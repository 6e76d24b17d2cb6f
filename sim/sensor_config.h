// Settings of the simulated sensors. Defaults come from FACTS.md (docs/rig.md gives the sources).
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
};

// Kinect-style skeleton tracker with the failures the paper names.
struct KinectConfig {
  bool enabled = false;
  double rate_hz = 30;
  double noise_m = 0.02;
  double latency_s = 0.05;
  bool crouch_failure = true;   // lower body lost or wrong while crouching
  bool overlap_failure = true;  // joints wrong when limbs overlap from the camera's view
};

struct SensorConfig {
  BoardNoiseConfig boards;
  MoveConfig move;
  ImuConfig imu;
  KinectConfig kinect;
};

}  // namespace forcecap
