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
# regression thresholds (tests/recon/pipeline_regression_test.cc, the default method forcecap since
# issue 12, paper_ik (then named paper) before; models/trained),
# scored after the calibration with body variation on (re-measured once, in the commit that turned
# both on, issue 11; the thresholds only go down from here: scenarios/ci/thresholds.ledger):
# measured com_rmse_cm_horizontal 0.233, com_rmse_cm_vertical 1.013, mpjpe_cm 7.866, joint_angle_err_deg 17.120, footskate_cm_s 0.082; each threshold the measured value plus 25 %
# (before, all frames scored, nominal body, models trained on scenarios/train alone: com_rmse_cm_horizontal 0.09, com_rmse_cm_vertical 0.43, mpjpe_cm 2.47, joint_angle_err_deg 4.86, footskate_cm_s 0.0075)
# issue 12, the default method forcecap: measured com_rmse_cm_horizontal 0.233, com_rmse_cm_vertical 1.143, mpjpe_cm 2.188, joint_angle_err_deg 5.293, footskate_cm_s 0.000; each threshold the measured value plus 25 % (footskate at least 0.02), never above its earlier value
thresholds: {com_rmse_cm_horizontal: 0.291, com_rmse_cm_vertical: 1.27, mpjpe_cm: 2.74, joint_angle_err_deg: 6.62, footskate_cm_s: 0.02}
