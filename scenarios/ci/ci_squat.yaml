# short squat for CI
name: ci_squat
seed: 1
subject: {height: 1.75, mass: 70, sex: male}
boards:
  left: {x: 0.0, y: 0.17, yaw: 90}
  right: {x: 0.0, y: -0.17, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 2.0
timestep: 0.002
motion:
  - {type: squat, duration: 4, depth: 0.15, rate: 0.5}
# regression thresholds (tests/recon/pipeline_regression_test.cc, the default method forcecap since
# issue 12, paper_ik (then named paper) before; models/trained),
# scored after the calibration with body variation on (re-measured once, in the commit that turned
# both on, issue 11; the thresholds only go down from here: scenarios/ci/thresholds.ledger):
# measured com_rmse_cm_horizontal 0.773, com_rmse_cm_vertical 2.554, mpjpe_cm 6.985, joint_angle_err_deg 15.186, footskate_cm_s 0.078; each threshold the measured value plus 25 %
# (before, all frames scored, nominal body, models trained on scenarios/train alone: com_rmse_cm_horizontal 0.524, com_rmse_cm_vertical 3.06, mpjpe_cm 5.79, joint_angle_err_deg 9.44, footskate_cm_s 0.0713)
# issue 12, the default method forcecap: measured com_rmse_cm_horizontal 0.763, com_rmse_cm_vertical 2.378, mpjpe_cm 3.497, joint_angle_err_deg 5.189, footskate_cm_s 0.000; each threshold the measured value plus 25 % (footskate at least 0.02), never above its earlier value
thresholds: {com_rmse_cm_horizontal: 0.954, com_rmse_cm_vertical: 2.97, mpjpe_cm: 4.37, joint_angle_err_deg: 6.49, footskate_cm_s: 0.02}
