# deep squats with the skeleton tracker
name: train_squat_kinect
seed: 111
subject: {height: 1.75, mass: 70, sex: male}
boards:
  left: {x: 0.0, y: 0.17, yaw: 90}
  right: {x: 0.0, y: -0.17, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 3.0
timestep: 0.002
devices:
  kinect: {enabled: true}
motion:
  - {type: squat, duration: 10, depth: 0.28, rate: 0.3}
