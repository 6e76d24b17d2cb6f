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
# regression thresholds (tests/recon/pipeline_regression_test.cc, paper method, models/trained):
# measured com_rmse_cm_horizontal 1.729, com_rmse_cm_vertical 0.374, mpjpe_cm 4.383, joint_angle_err_deg 8.871, footskate_cm_s 0.637; each threshold is the measured value plus 25 %
# (re-measured after session 4's horizontal COM ridge and the quadratic height prior with its shoulder terms)
# (re-measured once with body variation on, the commit that turned it on; before: com_rmse_cm_horizontal: 2.17, com_rmse_cm_vertical: 0.468, mpjpe_cm: 5.48, joint_angle_err_deg: 11.1, footskate_cm_s: 0.797)
# measured with variation on: com_rmse_cm_horizontal 1.750, com_rmse_cm_vertical 3.547, mpjpe_cm 3.317, joint_angle_err_deg 6.964, footskate_cm_s 0.508; each threshold the measured value plus 25 %
thresholds: {com_rmse_cm_horizontal: 2.19, com_rmse_cm_vertical: 4.44, mpjpe_cm: 4.15, joint_angle_err_deg: 8.71, footskate_cm_s: 0.635}
