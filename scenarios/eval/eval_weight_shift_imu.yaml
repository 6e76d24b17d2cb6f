# side-to-side weight shifts with the Wiimote IMUs on
name: eval_weight_shift_imu
seed: 4
subject: {height: 1.75, mass: 70, sex: male}
boards:
  left: {x: 0.0, y: 0.17, yaw: 90}
  right: {x: 0.0, y: -0.17, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 3.0
timestep: 0.002
devices:
  imu: {enabled: true}
motion:
  - {type: weight_shift, duration: 12, amplitude: 0.3, rate: 0.25}
  - {type: quiet_stand, duration: 2}
