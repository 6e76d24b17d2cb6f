# the left foot steps back off its board and returns
name: train_step_off_back
seed: 109
subject: {height: 1.68, mass: 62, sex: female}
boards:
  left: {x: 0.0, y: 0.17, yaw: 90}
  right: {x: 0.0, y: -0.17, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 3.0
timestep: 0.002
motion:
  - {type: step_off, duration: 10, side: left, direction: back}
