# a short BVH clip (arms raised and waving, spine twisting) retargeted onto the subject
name: train_bvh_arms
seed: 113
subject: {height: 1.68, mass: 62, sex: female}
boards:
  left: {x: 0.0, y: 0.17, yaw: 90}
  right: {x: 0.0, y: -0.17, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 3.0
timestep: 0.002
motion:
  - {type: quiet_stand, duration: 2}
  - {type: bvh, duration: 4, file: ../clips/arms_sway.bvh, map: ../../models/bvh/cmu31.map}
  - {type: arm_swing, duration: 4, amplitude: 25}
