// Per-frame arm targets for the IK (paper section 5), from three hand or arm sources:
//   Move     hand sphere positions (world, or camera frame mapped by the three-pose calibration)
//            become hand targets of weight 1; an invalid or stale hand gets weight 0 and a flag.
//   Wiimote  a cascade-correlation net per arm, X = {q_a(t), accel(t), gyro(t)} -> q_a(t+1), run
//            in closed loop at the pipeline rate, gives the 4 arm joint angles (shoulder x, y, z,
//            elbow) and, by forward kinematics on the current body pose, hand targets. A
//            physics-free baseline (gyro-integrated orientation with an accelerometer tilt
//            correction, then a small pointing IK) replaces the net for comparison.
//   Kinect   the 15 skeleton joints are targets where confident (weight = confidence), weight 0
//            where the camera lost the body, so that the force-derived pose is kept there.
// Details, defaults and measurements: docs/arms.md.
//
//   ArmModel model(body, options, &nets);   // const: body, options, trained nets, indices
//   ArmTracker arms(model);                 // state, sized once
//   arms.reset(q0);
//   for each frame: const ArmTargets& a = arms.step(input); apply_arm_targets(a, &ik_targets);
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

#include <Eigen/Core>

#include "recon/calibration.h"
#include "recon/cascor.h"
#include "recon/ik_objective.h"
#include "recon/kinematics.h"
#include "recon/samples.h"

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
  // forearm direction (IMU x axis) of the physics-free baseline, world; zero for the net
  std::array<Eigen::Vector3d, 2> pointing{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  // Kinect joints in recon/samples.h order with weight = confidence where confident, else 0
  std::array<Eigen::Vector3d, kNumSkeletonJoints> skeleton{};
  std::array<double, kNumSkeletonJoints> skeleton_weight{};
  std::uint32_t flags = kArmOk;
};

// Rotational kinematics of the arms on the canonical trunk (root at the origin, every joint but
// the arm's at zero), the skip connection of the Wiimote nets: the arm angle increment that turns
// the IMU (hand) frame by the measured gyro over one frame, relative to the chest,
//   dq = (Jr^T Jr + D)^-1 Jr^T (R gyro dt),   D = diag(kDamping x 3, kElbowDamping),
// with R the IMU frame and Jr the rotational Jacobian of the IMU site over the 4 arm joints, both
// at q. It depends on the joint axes only, not on the segment lengths, so every subject gives the
// same increment. The trunk's own rotation is not in it (the per-arm nets cannot see the trunk).
class ArmKinematics {
 public:
  // Throws std::invalid_argument for a body without the arm joints or the IMU sites.
  explicit ArmKinematics(const BodyModel& body);
  // The increment of one hand's angles (net order) for a gyro (device frame, rad/s) held over dt
  // seconds. Allocates nothing.
  ArmAngles increment(int hand, const ArmAngles& q, const Eigen::Vector3d& gyro, double dt);

  // Tikhonov damping of the shoulder angles in the 3 x 4 least-squares step (the arm has one more
  // angle than the orientation has degrees of freedom).
  static constexpr double kDamping = 1e-3;
  // Damping of the elbow (chosen on the training sequences: the step's residual there is 0.20 of
  // the true increments' norm at 0.1, 0.58 at 1e-3): a hand turning about an axis the elbow
  // shares with the shoulder is credited to the shoulder, and the elbow is left to the net.
  static constexpr double kElbowDamping = 0.1;

 private:
  const BodyModel& body_;
  BodyData data_;
  Eigen::VectorXd pose_;
  Jacobian3 jacp_;
  Jacobian3 jacr_;
  std::array<int, 2> imu_site_{};
  std::array<std::array<int, kArmJoints>, 2> qpos_{};
  std::array<std::array<int, kArmJoints>, 2> dof_{};
};

// The trained Wiimote nets, one per arm (0 left, 1 right), and the frame step they were trained
// at (the closed loop must run at the same rate). Each net predicts the residual of the frame's
// increment over the kinematic gyro step of ArmKinematics.
struct WiimoteArmNets {
  std::array<CascorNet, 2> net;
  double frame_dt = 0.01;  // s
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

// The streaming arm stage: the model by reference and a state sized at construction.
class ArmTracker {
 public:
  explicit ArmTracker(const ArmModel& model);

  // Starts from a pose (size nq): the arm angles and the baseline's hand orientations are the
  // pose's, the Move history is cleared. Throws std::invalid_argument on a wrong size.
  void reset(const Eigen::VectorXd& qpos);
  // Takes one frame's inputs, returns its targets. Allocates nothing.
  const ArmTargets& step(const ArmFrameInput& input);
  // The targets of the last step.
  const ArmTargets& targets() const { return out_; }

 private:
  void step_move(const ArmFrameInput& input);
  void step_wiimote(const ArmFrameInput& input);
  void step_net(int hand);
  void step_gyro_gravity(int hand);
  void step_skeleton(const ArmFrameInput& input);
  void fuse();

  const ArmModel& model_;
  BodyData data_;
  ArmKinematics kinematics_;
  Eigen::VectorXd body_pose_;
  Eigen::VectorXd work_;
  Jacobian3 jacp_;
  Jacobian3 jacr_;
  std::vector<double> scratch_;
  std::array<ArmAngles, 2> angles_{};
  std::array<Eigen::Matrix3d, 2> orientation_{};  // baseline: IMU frame to world
  std::array<Eigen::Vector3d, 2> accel_{};        // frame averages (held when missing)
  std::array<Eigen::Vector3d, 2> gyro_{};
  std::array<bool, 2> have_imu_{};
  // Move history per hand: latest and previous distinct samples
  std::array<double, 2> move_t_{};
  std::array<double, 2> move_prev_t_{};
  std::array<Eigen::Vector3d, 2> move_pos_{};
  std::array<Eigen::Vector3d, 2> move_prev_pos_{};
  std::array<int, 2> move_count_{};
  std::array<bool, 2> move_invalid_{};  // the last report said invalid: lost until a valid one
  ArmTargets out_;
};

// Writes the fused hand targets and weights into the IK targets (kLeftHand, kRightHand); the other
// entries are left as they are. IkTargets carries no elbow, shoulder or joint-angle terms: the
// Kinect elbows and shoulders stay in ArmTargets, and the Wiimote angles reach the IK through
// their forward-kinematics hands.
void apply_arm_targets(const ArmTargets& arms, IkTargets* ik);

// One training recording of one arm on a fixed frame clock: true arm angles at frames
// t_k = t0 + k dt and the raw IMU samples of that hand.
struct ArmSequence {
  int hand = 0;
  double t0 = 0;
  double dt = 0.01;
  std::vector<ArmAngles> q;
  std::vector<ImuSample> imu;
};

// Frame averages of a sequence's IMU samples of its hand: frame k averages the samples with
// t in (t_k - dt, t_k]; a frame without samples holds the previous average (zero before the first).
void average_imu_per_frame(const ArmSequence& seq, std::vector<Eigen::Vector3d>* accel,
                           std::vector<Eigen::Vector3d>* gyro);

// Appends the rows of one sequence with the angle history `history` (the truth for teacher forcing,
// or fed-back predictions; n entries): rows k = 0 .. n - 2 with X = [history(k), accel, gyro] and
// target q(k + 1) - history(k) - kin(history(k), gyro), where accel and gyro are the averages of
// frame k + 1, i.e. over (t_k, t_k+1], and kin is the kinematic gyro step of `kinematics`: the IMU
// "at t" of the paper's X is what the device measures from t to the next frame, which the
// streaming stage has at t + h, so its output q(t + 1) is the current frame's angles, with
// neither lag nor lead. Each net predicts the residual over history(k) + kin (the stage adds both
// back): the paper's map q_a(t+1) with a kinematic skip connection, so that the net learns what
// the gyro step cannot know (the elbow / shoulder split, the drift the accelerometer reveals, the
// motion statistics). Throws std::invalid_argument on a bad sequence.
void append_arm_rows(const ArmSequence& seq, const std::vector<ArmAngles>& history,
                     ArmKinematics& kinematics, std::vector<double>* inputs,
                     std::vector<double>* targets);

// Teacher-forced training matrices of every sequence of one hand: rows x kArmNetInputs and
// rows x kArmJoints, with the kinematics of the reference body (make_humanoid(Subject{}); the
// increment does not depend on the subject). Throws std::invalid_argument on a bad sequence or no
// rows.
void build_arm_training(const std::vector<ArmSequence>& sequences, int hand,
                        Eigen::MatrixXd* inputs, Eigen::MatrixXd* targets);

// Training schedule of the Wiimote nets.
struct ArmTrainOptions {
  CascorOptions cascor;     // the seed of pass p is cascor.seed + p
  // extra passes adding rows of the net's own closed-loop rollouts (teacher forcing alone never
  // shows the net a drifted angle history to correct)
  int feedback_passes = 1;
  // a rollout is re-anchored to the truth when any angle strays farther than this, rad
  double max_drift_rad = 0.3;
};

// Closed-loop run of one net over a sequence from its first true angles: history(k + 1) =
// history(k) + kin(history(k), gyro(k + 1)) + net(history(k), accel(k + 1), gyro(k + 1)),
// re-anchored to the truth when it strays farther than max_drift_rad (infinity never
// re-anchors), kin from the reference body. Returns n angle vectors.
std::vector<ArmAngles> rollout_arm_net(const CascorNet& net, const ArmSequence& seq,
                                       double max_drift_rad);

// Trains the net of one hand: a teacher-forced pass, then feedback passes. Throws
// std::invalid_argument on bad sequences or options.
CascorNet train_arm_net(const std::vector<ArmSequence>& sequences, int hand,
                        const ArmTrainOptions& options, CascorReport* report = nullptr);

// Writes both nets as one JSON file: {"format": "forcecap.wiimote_arm_nets", "version": 2,
// "frame_dt": s, "left": <network>, "right": <network>} (networks as in recon/cascor.h).
void save_wiimote_arm_nets(const WiimoteArmNets& nets, const std::filesystem::path& file);
// Reads such a file; throws ModelFileError naming the file on I/O failure, malformed content, a
// bad checksum, nets of the wrong size or version 1 (nets without the kinematic skip).
WiimoteArmNets load_wiimote_arm_nets(const std::filesystem::path& file);

}  // namespace forcecap
