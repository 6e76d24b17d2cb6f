# squats, heavier male
name: train_squat_m182
seed: 102
subject: {height: 1.82, mass: 80, sex: male}
boards:
  left: {x: 0.02, y: 0.17, yaw: 90}
  right: {x: 0.02, y: -0.17, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 3.0
timestep: 0.002
motion:
  - {type: squat, duration: 8, depth: 0.25, rate: 0.35}
  - {type: quiet_stand, duration: 2}
