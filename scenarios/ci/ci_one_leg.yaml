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
# regression thresholds (tests/recon/pipeline_regression_test.cc, paper method, models/trained):
# measured com_rmse_cm_horizontal 2.091, com_rmse_cm_vertical 1.022, mpjpe_cm 2.919, joint_angle_err_deg 6.689, footskate_cm_s 0.101; each threshold is the measured value plus 25 %
# (re-measured after session 4's horizontal COM ridge and the quadratic height prior with its shoulder terms)
# (re-measured once with body variation on, the commit that turned it on; before: com_rmse_cm_horizontal: 2.62, com_rmse_cm_vertical: 1.28, mpjpe_cm: 3.65, joint_angle_err_deg: 8.37, footskate_cm_s: 0.127)
# measured with variation on: com_rmse_cm_horizontal 2.163, com_rmse_cm_vertical 0.858, mpjpe_cm 3.849, joint_angle_err_deg 7.422, footskate_cm_s 0.110; each threshold the measured value plus 25 %
thresholds: {com_rmse_cm_horizontal: 2.71, com_rmse_cm_vertical: 1.08, mpjpe_cm: 4.82, joint_angle_err_deg: 9.28, footskate_cm_s: 0.138}
