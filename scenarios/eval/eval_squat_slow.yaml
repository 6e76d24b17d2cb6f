# slow squats, average male
name: eval_squat_slow
seed: 1
subject: {height: 1.75, mass: 70, sex: male}
boards:
  left: {x: 0.0, y: 0.17, yaw: 90}
  right: {x: 0.0, y: -0.17, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 3.0
timestep: 0.002
motion:
  - {type: squat, duration: 10, depth: 0.2, rate: 0.3}
  - {type: quiet_stand, duration: 2}
