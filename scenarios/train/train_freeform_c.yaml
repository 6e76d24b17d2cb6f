# seeded random sequence
name: train_freeform_c
seed: 202
subject: {height: 1.82, mass: 80, sex: male}
boards:
  left: {x: 0.0, y: 0.18, yaw: 90}
  right: {x: 0.0, y: -0.18, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 3.0
timestep: 0.002
motion:
  - {type: freeform, duration: 18}
