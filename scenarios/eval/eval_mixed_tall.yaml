# squat, weight shift and arm swing in one take, tall male
name: eval_mixed_tall
seed: 9
subject: {height: 1.90, mass: 95, sex: male}
boards:
  left: {x: 0.0, y: 0.18, yaw: 90}
  right: {x: 0.0, y: -0.18, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 3.0
timestep: 0.002
motion:
  - {type: squat, duration: 5, depth: 0.15, rate: 0.4}
  - {type: weight_shift, duration: 5, amplitude: 0.25}
  - {type: arm_swing, duration: 4, amplitude: 30}
