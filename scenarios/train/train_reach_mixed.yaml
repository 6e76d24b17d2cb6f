# reaching low with the left hand then high with both
name: train_reach_mixed
seed: 107
subject: {height: 1.60, mass: 55, sex: female}
boards:
  left: {x: 0.0, y: 0.16, yaw: 90}
  right: {x: 0.0, y: -0.16, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 3.0
timestep: 0.002
motion:
  - {type: reach, duration: 6, height: low, side: left}
  - {type: reach, duration: 6, height: high, side: both, rate: 0.2}
