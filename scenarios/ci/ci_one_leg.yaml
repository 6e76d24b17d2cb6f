# short one-leg stand for CI
name: ci_one_leg
seed: 4
subject: {height: 1.75, mass: 70, sex: male}
boards:
  left: {x: 0.0, y: 0.17, yaw: 90}
  right: {x: 0.0, y: -0.17, yaw: -90}
camera: {position: [3, 0, 1.2], look_at: [0, 0, 1]}
calibration: 2.0
timestep: 0.002
motion:
  - {type: one_leg_stand, duration: 6, side: left, lift: 0.06}
# regression thresholds (tests/recon/pipeline_regression_test.cc, the default method forcecap since
# issue 12, paper_ik (then named paper) before; models/trained),
# scored after the calibration with body variation on (re-measured once, in the commit that turned
# both on, issue 11; the thresholds only go down from here: scenarios/ci/thresholds.ledger):
# measured com_rmse_cm_horizontal 3.003, com_rmse_cm_vertical 1.639, mpjpe_cm 6.975, joint_angle_err_deg 15.711, footskate_cm_s 0.145; each threshold the measured value plus 25 %
# (before, all frames scored, nominal body, models trained on scenarios/train alone: com_rmse_cm_horizontal 2.62, com_rmse_cm_vertical 1.28, mpjpe_cm 3.65, joint_angle_err_deg 8.37, footskate_cm_s 0.127)
# issue 12, the default method forcecap: measured com_rmse_cm_horizontal 2.809, com_rmse_cm_vertical 1.640, mpjpe_cm 4.815, joint_angle_err_deg 10.892, footskate_cm_s 0.155; each threshold the measured value plus 25 % (footskate at least 0.02), never above its earlier value
thresholds: {com_rmse_cm_horizontal: 3.51, com_rmse_cm_vertical: 2.05, mpjpe_cm: 6.02, joint_angle_err_deg: 13.6, footskate_cm_s: 0.181}
