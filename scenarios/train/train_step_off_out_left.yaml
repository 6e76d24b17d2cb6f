# the left foot steps out to the floor and back
name: train_step_off_out_left
seed: 112
subject: {height: 1.82, mass: 80, sex: male}
boards:
  left: {x: 0.0, y: 0.17, yaw: 90}
  right: {x: 0.0, y: -0.17, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 3.0
timestep: 0.002
motion:
  - {type: quiet_stand, duration: 2}
  - {type: step_off, duration: 9, side: left, direction: out}
