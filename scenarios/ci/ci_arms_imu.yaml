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
# regression thresholds (tests/recon/pipeline_regression_test.cc, paper method, models/trained):
# measured com_rmse_cm_horizontal 0.104, com_rmse_cm_vertical 0.961, mpjpe_cm 2.165, joint_angle_err_deg 4.784, footskate_cm_s 0.006; each threshold is the measured value plus 25 %
# (re-measured after session 4 made the horizontal COM ridge the default: horizontal 3.28 -> 2.06 cm on this stance, the others lower too)
thresholds: {com_rmse_cm_horizontal: 0.13, com_rmse_cm_vertical: 1.21, mpjpe_cm: 2.71, joint_angle_err_deg: 5.98, footskate_cm_s: 0.0075}
