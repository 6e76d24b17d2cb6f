# short one-leg stand for CI
name: ci_one_leg
seed: 4
subject: {height: 1.75, mass: 70, sex: male}
boards:
  left: {x: 0.0, y: 0.17, yaw: 90}
  right: {x: 0.0, y: -0.17, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 2.0
timestep: 0.002
motion:
  - {type: one_leg_stand, duration: 6, side: left, lift: 0.06}
