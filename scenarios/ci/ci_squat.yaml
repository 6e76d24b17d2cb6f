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
# measured com_rmse_cm_horizontal 1.640, com_rmse_cm_vertical 11.445, mpjpe_cm 11.753, joint_angle_err_deg 25.450, footskate_cm_s 0.742; each threshold is the measured value plus 25 %
thresholds: {com_rmse_cm_horizontal: 2.05, com_rmse_cm_vertical: 14.3, mpjpe_cm: 14.7, joint_angle_err_deg: 31.8, footskate_cm_s: 0.928}
