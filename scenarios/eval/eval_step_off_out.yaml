# the right foot steps off its board to the floor beside it and back
name: eval_step_off_out
seed: 8
subject: {height: 1.75, mass: 70, sex: male}
boards:
  left: {x: 0.0, y: 0.17, yaw: 90}
  right: {x: 0.0, y: -0.17, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 3.0
timestep: 0.002
motion:
  - {type: step_off, duration: 10, side: right, direction: out}
  - {type: quiet_stand, duration: 2}
