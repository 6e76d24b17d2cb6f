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
# measured com_rmse_cm_horizontal 0.431, com_rmse_cm_vertical 11.445, mpjpe_cm 7.458, joint_angle_err_deg 10.122, footskate_cm_s 0.524; each threshold is the measured value plus 25 %
thresholds: {com_rmse_cm_horizontal: 0.539, com_rmse_cm_vertical: 14.3, mpjpe_cm: 9.32, joint_angle_err_deg: 12.7, footskate_cm_s: 0.655}
