# trunk leans in the four directions, small female
name: eval_lean_cross
seed: 3
subject: {height: 1.60, mass: 55, sex: female}
boards:
  left: {x: 0.0, y: 0.17, yaw: 90}
  right: {x: 0.0, y: -0.17, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 3.0
timestep: 0.002
motion:
  - {type: lean, duration: 4, direction: forward, amplitude: 12}
  - {type: lean, duration: 4, direction: back, amplitude: 8}
  - {type: lean, duration: 4, direction: left, amplitude: 10}
  - {type: lean, duration: 4, direction: right, amplitude: 10}
