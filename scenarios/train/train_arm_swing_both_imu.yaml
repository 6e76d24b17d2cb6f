# both arms swing together with the IMUs on
name: train_arm_swing_both_imu
seed: 105
subject: {height: 1.68, mass: 62, sex: female}
boards:
  left: {x: 0.0, y: 0.17, yaw: 90}
  right: {x: 0.0, y: -0.17, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 3.0
timestep: 0.002
devices:
  imu: {enabled: true, accel_noise: 0.08}
motion:
  - {type: arm_swing, duration: 8, amplitude: 45, rate: 1.0, phase: both}
