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
# measured com_rmse_cm_horizontal 0.072, com_rmse_cm_vertical 0.344, mpjpe_cm 1.974, joint_angle_err_deg 3.888, footskate_cm_s 0.006; each threshold is the measured value plus 25 %
# (re-measured after session 4's horizontal COM ridge and the quadratic height prior with its shoulder terms)
# (re-measured once with body variation on, the commit that turned it on; before: com_rmse_cm_horizontal: 0.09, com_rmse_cm_vertical: 0.43, mpjpe_cm: 2.47, joint_angle_err_deg: 4.86, footskate_cm_s: 0.0075)
# measured with variation on: com_rmse_cm_horizontal 0.202, com_rmse_cm_vertical 0.226, mpjpe_cm 3.643, joint_angle_err_deg 10.178, footskate_cm_s 0.042; each threshold the measured value plus 25 %
thresholds: {com_rmse_cm_horizontal: 0.253, com_rmse_cm_vertical: 0.283, mpjpe_cm: 4.56, joint_angle_err_deg: 12.8, footskate_cm_s: 0.0525}
