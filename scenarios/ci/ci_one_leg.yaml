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
# measured com_rmse_cm_horizontal 3.398, com_rmse_cm_vertical 7.919, mpjpe_cm 11.739, joint_angle_err_deg 16.523, footskate_cm_s 0.956; each threshold is the measured value plus 25 %
thresholds: {com_rmse_cm_horizontal: 4.25, com_rmse_cm_vertical: 9.9, mpjpe_cm: 14.7, joint_angle_err_deg: 20.7, footskate_cm_s: 1.2}
