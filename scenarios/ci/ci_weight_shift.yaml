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
# measured com_rmse_cm_horizontal 2.580, com_rmse_cm_vertical 0.579, mpjpe_cm 4.251, joint_angle_err_deg 7.849, footskate_cm_s 0.656; each threshold is the measured value plus 25 %
# (re-measured after the session-3 vertical COM changes (arms' standing height, height prior, zero-velocity gate) and the IK's pose prior and angular momentum weight)
thresholds: {com_rmse_cm_horizontal: 3.23, com_rmse_cm_vertical: 0.724, mpjpe_cm: 5.32, joint_angle_err_deg: 9.82, footskate_cm_s: 0.821}
