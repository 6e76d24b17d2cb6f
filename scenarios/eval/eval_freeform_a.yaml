# seeded random sequence of primitives
name: eval_freeform_a
seed: 11
subject: {height: 1.60, mass: 55, sex: female}
boards:
  left: {x: 0.0, y: 0.17, yaw: 90}
  right: {x: 0.0, y: -0.17, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 3.0
timestep: 0.002
motion:
  - {type: freeform, duration: 15}
