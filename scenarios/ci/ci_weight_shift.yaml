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
# regression thresholds (tests/recon/pipeline_regression_test.cc, paper method, models/trained),
# scored after the calibration with body variation on (re-measured once, in the commit that turned
# both on, issue 11; the thresholds only go down from here: scenarios/ci/thresholds.ledger):
# measured com_rmse_cm_horizontal 2.343, com_rmse_cm_vertical 3.432, mpjpe_cm 4.207, joint_angle_err_deg 9.451, footskate_cm_s 0.903; each threshold the measured value plus 25 %
# (before, all frames scored, nominal body, models trained on scenarios/train alone: com_rmse_cm_horizontal 2.17, com_rmse_cm_vertical 0.468, mpjpe_cm 5.48, joint_angle_err_deg 11.1, footskate_cm_s 0.797)
thresholds: {com_rmse_cm_horizontal: 2.93, com_rmse_cm_vertical: 4.29, mpjpe_cm: 5.26, joint_angle_err_deg: 11.8, footskate_cm_s: 1.13}
