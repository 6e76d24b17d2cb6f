# deep squats of a tall heavy subject with the skeleton tracker failing while crouched
name: eval_squat_deep_kinect
seed: 2
subject: {height: 1.90, mass: 95, sex: male}
boards:
  left: {x: 0.0, y: 0.18, yaw: 90}
  right: {x: 0.0, y: -0.18, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 3.0
timestep: 0.002
devices:
  kinect: {enabled: true, crouch_failure: true, overlap_failure: false}
motion:
  - {type: squat, duration: 10, depth: 0.3, rate: 0.4}
  - {type: quiet_stand, duration: 2}
