# large torso twists
name: train_torso_twist
seed: 106
subject: {height: 1.82, mass: 80, sex: male}
boards:
  left: {x: 0.0, y: 0.17, yaw: 90}
  right: {x: 0.0, y: -0.17, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 3.0
timestep: 0.002
motion:
  - {type: torso_twist, duration: 10, amplitude: 30, rate: 0.4}
