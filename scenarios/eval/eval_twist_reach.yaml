# torso twists then reaching up and down, tall male
name: eval_twist_reach
seed: 6
subject: {height: 1.90, mass: 95, sex: male}
boards:
  left: {x: 0.0, y: 0.18, yaw: 90}
  right: {x: 0.0, y: -0.18, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 3.0
timestep: 0.002
motion:
  - {type: torso_twist, duration: 6, amplitude: 25, rate: 0.3}
  - {type: reach, duration: 5, height: high, side: right}
  - {type: reach, duration: 5, height: low, side: both}
