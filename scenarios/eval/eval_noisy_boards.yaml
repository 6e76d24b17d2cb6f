# board noise doubled and 2 % of reports lost
name: eval_noisy_boards
seed: 10
subject: {height: 1.75, mass: 70, sex: male}
boards:
  left: {x: 0.0, y: 0.17, yaw: 90}
  right: {x: 0.0, y: -0.17, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 3.0
timestep: 0.002
devices:
  boards: {noise_scale: 2.0, dropout_prob: 0.02}
motion:
  - {type: quiet_stand, duration: 3, sway_cm: 0.8}
  - {type: lean, duration: 5, direction: forward}
  - {type: squat, duration: 5, depth: 0.2, rate: 0.4}
