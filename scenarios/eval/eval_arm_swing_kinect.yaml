# arm swings seen by the IMUs and by a skeleton tracker that confuses overlapping limbs
name: eval_arm_swing_kinect
seed: 5
subject: {height: 1.60, mass: 55, sex: female}
boards:
  left: {x: 0.0, y: 0.17, yaw: 90}
  right: {x: 0.0, y: -0.17, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 3.0
timestep: 0.002
devices:
  imu: {enabled: true}
  kinect: {enabled: true, crouch_failure: true, overlap_failure: true}
motion:
  - {type: arm_swing, duration: 6, amplitude: 35, rate: 0.8, phase: alternate}
  - {type: arm_swing, duration: 6, amplitude: 40, rate: 0.6, phase: both}
