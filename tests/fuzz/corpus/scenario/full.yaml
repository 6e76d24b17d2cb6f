name: squat_slow
seed: 7
subject: {height: 1.62, mass: 55, sex: female}
boards:
  left: {x: 0.01, y: 0.18, yaw: 90}
  right: {x: -0.01, y: -0.18, yaw: -90}
camera: {position: [3, 0.5, 1.3], look_at: [0, 0, 0.9]}
calibration: 4.0
timestep: 0.0005
devices:
  boards: {noise_scale: 2.0, dropout_prob: 0.05, median_interval_s: 0.01, mean_interval_s: 0.02,
           max_gap_s: 0.5, sample_noise_n: 0.9, quantum_kg: 0.01, gain_error_sd: 0.004,
           offset_error_sd_n: 1.5}
  move: {enabled: false, noise_m: 0.003, latency_s: 0.02, rate_hz: 30}
  imu: {enabled: true, rate_hz: 200, accel_noise: 0.06, gyro_noise: 0.004, accel_bias_sd: 0.2,
        gyro_bias_sd: 0.02}
  kinect: {enabled: true, rate_hz: 15, noise_m: 0.03, latency_s: 0.1, crouch_failure: false,
           overlap_failure: true}
motion:
  - {type: squat, duration: 6, depth: 0.25, rate: 0.4}
  - {type: lean, duration: 4, direction: left, amplitude: 12}
  - {type: lean, duration: 4, direction: 45}
  - {type: bvh, duration: 3, file: clips/walk.bvh, map: maps/cmu.yaml}
  - type: quiet_stand
    duration: 2
thresholds: {com_rmse_cm_horizontal: 1.5, hand_err_cm: 3}
