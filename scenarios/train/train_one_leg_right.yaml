# standing on the right leg, tall male
name: train_one_leg_right
seed: 108
subject: {height: 1.90, mass: 95, sex: male}
boards:
  left: {x: 0.0, y: 0.18, yaw: 90}
  right: {x: 0.0, y: -0.18, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 3.0
timestep: 0.002
motion:
  - {type: one_leg_stand, duration: 8, side: right, lift: 0.1}
  - {type: quiet_stand, duration: 2}
