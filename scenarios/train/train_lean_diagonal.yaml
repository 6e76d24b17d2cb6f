# leans along diagonals given as angles
name: train_lean_diagonal
seed: 103
subject: {height: 1.75, mass: 70, sex: male}
boards:
  left: {x: 0.0, y: 0.17, yaw: 90}
  right: {x: 0.0, y: -0.17, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 3.0
timestep: 0.002
motion:
  - {type: lean, duration: 5, direction: 45, amplitude: 10}
  - {type: lean, duration: 5, direction: -135, amplitude: 8}
  - {type: lean, duration: 5, direction: 90, amplitude: 12, rate: 0.3}
