# standing on the left leg, the right foot lifted 8 cm
name: eval_one_leg_left
seed: 7
subject: {height: 1.75, mass: 70, sex: male}
boards:
  left: {x: 0.0, y: 0.17, yaw: 90}
  right: {x: 0.0, y: -0.17, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 3.0
timestep: 0.002
motion:
  - {type: quiet_stand, duration: 2}
  - {type: one_leg_stand, duration: 8, side: left, lift: 0.08}
  - {type: quiet_stand, duration: 2}
