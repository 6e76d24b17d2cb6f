# faster, larger weight shifts
name: train_weight_shift_fast
seed: 104
subject: {height: 1.90, mass: 95, sex: male}
boards:
  left: {x: 0.0, y: 0.19, yaw: 90}
  right: {x: 0.0, y: -0.19, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 3.0
timestep: 0.002
motion:
  - {type: weight_shift, duration: 10, amplitude: 0.3, rate: 0.4}
