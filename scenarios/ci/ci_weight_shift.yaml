# short weight shift for CI
name: ci_weight_shift
seed: 2
subject: {height: 1.60, mass: 55, sex: female}
boards:
  left: {x: 0.0, y: 0.17, yaw: 90}
  right: {x: 0.0, y: -0.17, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 2.0
timestep: 0.002
motion:
  - {type: weight_shift, duration: 5, amplitude: 0.3, rate: 0.4}
# regression thresholds (tests/recon/pipeline_regression_test.cc, the default method forcecap since
# issue 12, paper_ik (then named paper) before; models/trained),
# scored after the calibration with body variation on (re-measured once, in the commit that turned
# both on, issue 11; the thresholds only go down from here: scenarios/ci/thresholds.ledger):
# measured com_rmse_cm_horizontal 2.343, com_rmse_cm_vertical 3.432, mpjpe_cm 4.207, joint_angle_err_deg 9.451, footskate_cm_s 0.903; each threshold the measured value plus 25 %
# (before, all frames scored, nominal body, models trained on scenarios/train alone: com_rmse_cm_horizontal 2.17, com_rmse_cm_vertical 0.468, mpjpe_cm 5.48, joint_angle_err_deg 11.1, footskate_cm_s 0.797)
# issue 12, the default method forcecap: measured com_rmse_cm_horizontal 2.194, com_rmse_cm_vertical 3.427, mpjpe_cm 3.365, joint_angle_err_deg 6.973, footskate_cm_s 0.402; each threshold the measured value plus 25 % (footskate at least 0.02), never above its earlier value
thresholds: {com_rmse_cm_horizontal: 2.74, com_rmse_cm_vertical: 4.28, mpjpe_cm: 4.21, joint_angle_err_deg: 8.72, footskate_cm_s: 0.503}
