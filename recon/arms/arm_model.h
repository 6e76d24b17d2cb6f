// The arm stage's shared types and its const Model (paper section 5): joint order, flags, the
// per-frame targets, the options, the trained Wiimote nets and ArmModel (options, nets and the
// arm joint and site indices, fixed at construction). The per-source steps (recon/arms/move.h,
// wiimote.h, kinect.h) and the tracker that runs them (recon/arms/arms.h) take an ArmModel.
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "recon/body/kinematics.h"
#include "recon/contract/samples.h"
#include "recon/learn/cascor.h"
#include "recon/momenta/calibration.h"

namespace forcecap {

// Joints of one arm in net order: shoulder_x, shoulder_y, shoulder_z, elbow.
inline constexpr int kArmJoints = 4;
// Net input size: 4 joint angles, 3 accelerometer and 3 gyro components.
inline constexpr int kArmNetInputs = kArmJoints + 6;
using ArmAngles = Eigen::Matrix<double, kArmJoints, 1>;

// Hinge names of one arm (hand 0 left, 1 right), in net order.
const std::array<const char*, kArmJoints>& arm_joint_names(int hand);

// Flags of one frame of arm targets.
enum ArmFlag : std::uint32_t {
  kArmOk = 0,
  kArmLeftHandLost = 1u << 0,    // left Move hand missing, invalid or stale: weight 0
  kArmRightHandLost = 1u << 1,
  kArmLeftImuMissing = 1u << 2,  // no left IMU sample this frame: the last average was held
  kArmRightImuMissing = 1u << 3,
  kArmSkeletonLost = 1u << 4,    // no skeleton, or older than the stale limit: every weight 0
};

// Everything the arm stage hands to the IK for one frame, world frame, SI units. Each source's
// targets come with their own weights (0 = unused); `hand` is the fused hand target the IK
// objective consumes (apply_arm_targets).
struct ArmTargets {
  double t = 0;
  // fused hand targets: Move when valid, else the Kinect hand when confident, else the Wiimote
  // forward kinematics; weight 0 when no source has the hand
  std::array<Eigen::Vector3d, 2> hand{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  std::array<double, 2> hand_weight{};
  // Move hands after calibration and optional latency compensation
  std::array<Eigen::Vector3d, 2> move_hand{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  std::array<double, 2> move_weight{};
  // Wiimote arm joint angles (net order) and the hand positions they give on the current pose
  std::array<ArmAngles, 2> arm_angles{ArmAngles::Zero(), ArmAngles::Zero()};
  std::array<double, 2> arm_angle_weight{};
  std::array<Eigen::Vector3d, 2> wiimote_hand{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  // forearm direction (IMU x axis) of the gyro-gravity baseline, world (the nets correct the
  // baseline, so both methods report it)
  std::array<Eigen::Vector3d, 2> pointing{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  // Kinect joints in recon/contract/samples.h order with weight = confidence where confident, else 0
  std::array<Eigen::Vector3d, kNumSkeletonJoints> skeleton{};
  std::array<double, kNumSkeletonJoints> skeleton_weight{};
  std::uint32_t flags = kArmOk;
};

// The trained Wiimote nets, one per arm (0 left, 1 right), and the frame step they were trained
// at. Each net corrects the gyro-gravity baseline (WiimoteMethod::kGyroGravity) of the same frame:
// from X = [baseline angles, accel, gyro] it predicts the truth minus the baseline, and the stage
// adds gain x that, each component clamped to +-max_correction_rad, to the baseline's angles. The
// correction is not fed back into the baseline, so the nets cannot make the baseline drift, and a
// gain of 0 is the baseline itself.
struct WiimoteArmNets {
  std::array<CascorNet, 2> net;
  double frame_dt = 0.01;  // s
  // share of the net's correction applied, chosen on validation sessions (train_wiimote_arm_nets)
  double gain = 1.0;
  // bound on each component of the applied correction, rad
  double max_correction_rad = 0.3;
};

// How the Wiimote IMU becomes arm angles.
enum class WiimoteMethod { kNone, kNet, kGyroGravity };

// Options of the arm stage.
struct ArmOptions {
  // the pipeline's frame step, s: the baseline integrates the gyro over it, and trained nets
  // must have been trained at it
  double frame_dt = 0.01;
  // a Move or Kinect sample older than this at the frame time is stale, s
  double stale_s = 0.2;
  // Move latency compensation: extrapolate each hand by this many seconds along its velocity
  // (from its last two distinct samples); 0 disables it (the default)
  double move_latency_s = 0;
  // hand samples are in the camera frame and are mapped by `camera`
  bool hands_in_camera_frame = false;
  CameraToWorld camera;
  // Kinect joints with a confidence below this get weight 0
  double kinect_min_confidence = 0.7;
  WiimoteMethod wiimote = WiimoteMethod::kNone;
  // weight of the Wiimote joint angles and of the hand targets their kinematics give
  double wiimote_weight = 1.0;
  // gravity, m/s^2 (the accelerometer reads +g upward at rest)
  double g = 9.81;
  // baseline: fraction of the tilt error removed per frame when the accelerometer reads gravity
  double tilt_gain = 0.02;
  // baseline: the tilt is corrected only when | |accel| - g | is below this, m/s^2
  double tilt_accel_tolerance = 1.0;
  // baseline: Gauss-Newton steps and damping of the pointing IK
  int pointing_iterations = 3;
  double pointing_damping = 0.05;
};

// The constant part of the arm stage: body, options, nets and the indices of the arm joints and
// sites. The body and the nets must outlive it.
class ArmModel {
 public:
  // Throws std::invalid_argument on a negative or non-finite option, a kNet method without nets,
  // nets that do not map kArmNetInputs to kArmJoints or were trained at another frame step (more
  // than 1 % off), or a body without the arm joints and sites.
  ArmModel(const BodyModel& body, const ArmOptions& options, const WiimoteArmNets* nets = nullptr);

  const BodyModel& body() const { return body_; }
  const ArmOptions& options() const { return options_; }
  const WiimoteArmNets* nets() const { return nets_; }
  // Move sphere site and IMU site of a hand.
  int move_site(int hand) const { return move_site_[hand]; }
  int imu_site(int hand) const { return imu_site_[hand]; }
  // qpos and DOF addresses of a hand's arm joints, net order.
  const std::array<int, kArmJoints>& qpos_index(int hand) const { return qpos_[hand]; }
  const std::array<int, kArmJoints>& dof_index(int hand) const { return dof_[hand]; }
  // Joint limits of a hand's arm joints, rad.
  const ArmAngles& lower(int hand) const { return lower_[hand]; }
  const ArmAngles& upper(int hand) const { return upper_[hand]; }
  // Scratch size of the larger net (0 without nets).
  std::size_t scratch_size() const { return scratch_size_; }

 private:
  const BodyModel& body_;
  ArmOptions options_;
  const WiimoteArmNets* nets_;
  std::array<int, 2> move_site_{};
  std::array<int, 2> imu_site_{};
  std::array<std::array<int, kArmJoints>, 2> qpos_{};
  std::array<std::array<int, kArmJoints>, 2> dof_{};
  std::array<ArmAngles, 2> lower_{};
  std::array<ArmAngles, 2> upper_{};
  std::size_t scratch_size_ = 0;
};

// Inputs of one frame. Pointers may be null (that source is absent this frame).
struct ArmFrameInput {
  double t = 0;                           // frame time, s
  const HandSample* hands = nullptr;      // the latest Move sample (it may be older than t)
  const ImuSample* imu = nullptr;         // IMU samples of this frame, both hands mixed
  int imu_count = 0;
  const SkeletonSample* skeleton = nullptr;  // the latest skeleton sample
  // the current force-derived pose (size nq) whose trunk carries the Wiimote arm kinematics; null
  // keeps the last one given (or the reset pose)
  const Eigen::VectorXd* body_pose = nullptr;
};

}  // namespace forcecap
