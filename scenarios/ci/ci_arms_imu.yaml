# arms and twist with IMUs for CI
name: ci_arms_imu
seed: 3
subject: {height: 1.90, mass: 95, sex: male}
boards:
  left: {x: 0.0, y: 0.18, yaw: 90}
  right: {x: 0.0, y: -0.18, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 2.0
timestep: 0.002
devices:
  imu: {enabled: true}
motion:
  - {type: arm_swing, duration: 3}
  - {type: torso_twist, duration: 2}
