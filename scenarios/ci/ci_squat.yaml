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
# regression thresholds (tests/recon/pipeline_regression_test.cc, paper method, models/trained):
# measured com_rmse_cm_horizontal 0.419, com_rmse_cm_vertical 2.446, mpjpe_cm 4.629, joint_angle_err_deg 7.547, footskate_cm_s 0.057; each threshold is the measured value plus 25 %
# (the vertical COM leaks cost this held squat 11.4 -> 14.8 cm while the eval suite's mean fell 48.6 -> 6.6 cm)
# (re-measured after session 4's horizontal COM ridge and the quadratic height prior with its shoulder terms)
thresholds: {com_rmse_cm_horizontal: 0.524, com_rmse_cm_vertical: 3.06, mpjpe_cm: 5.79, joint_angle_err_deg: 9.44, footskate_cm_s: 0.0713}
