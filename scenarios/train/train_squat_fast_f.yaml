# quick shallow squats
name: train_squat_fast_f
seed: 101
subject: {height: 1.68, mass: 62, sex: female}
boards:
  left: {x: 0.0, y: 0.16, yaw: 90}
  right: {x: 0.0, y: -0.16, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 3.0
timestep: 0.002
motion:
  - {type: squat, duration: 10, depth: 0.15, rate: 0.6}
