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

#include "recon/momenta/calibration.h"
#include "recon/learn/cascor.h"
#include "recon/ik/ik_objective.h"
#include "recon/body/kinematics.h"
#include "recon/contract/samples.h"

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
  void correct_by_net(int hand);
  void step_gyro_gravity(int hand);
  void step_skeleton(const ArmFrameInput& input);
  void fuse();

  const ArmModel& model_;
  BodyData data_;
  Eigen::VectorXd body_pose_;
  Eigen::VectorXd work_;
  Jacobian3 jacp_;
  Jacobian3 jacr_;
  std::vector<double> scratch_;
  std::array<ArmAngles, 2> angles_{};             // the stage's output
  std::array<ArmAngles, 2> base_{};               // baseline angles (its own closed loop)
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
// t_k = t0 + k dt, the raw IMU samples of that hand and, optionally, the true body pose (size nq of
// the reference body make_humanoid(Subject{})) of every frame, whose trunk carries the baseline's
// arm; without poses the trunk is the canonical one (root at the origin, every other joint 0).
struct ArmSequence {
  int hand = 0;
  double t0 = 0;
  double dt = 0.01;
  std::vector<ArmAngles> q;
  std::vector<ImuSample> imu;
  std::vector<Eigen::VectorXd> pose;  // empty, or one per frame
};

// Frame averages of a sequence's IMU samples of its hand: frame k averages the samples with
// t in (t_k - dt, t_k]; a frame without samples holds the previous average (zero before the first).
void average_imu_per_frame(const ArmSequence& seq, std::vector<Eigen::Vector3d>* accel,
                           std::vector<Eigen::Vector3d>* gyro);

// The gyro-gravity baseline's angles of every frame of a sequence, run as the streaming stage runs
// it (ArmTracker with WiimoteMethod::kGyroGravity on the reference body, reset to the first true
// angles, fed the samples with t <= t_k at frame k). Throws std::invalid_argument on a bad sequence.
std::vector<ArmAngles> baseline_arm_angles(const ArmSequence& seq);

// Appends the rows of one sequence, given its baseline angles (n entries): rows k = 0 .. n - 1 with
// X = [baseline(k), accel(k), gyro(k)] (the frame averages of average_imu_per_frame, the samples
// the stage has at frame k) and target q(k) - baseline(k): the paper's map to the arm angles, as a
// correction of the baseline of the same frame. Throws std::invalid_argument on a bad sequence.
void append_arm_rows(const ArmSequence& seq, const std::vector<ArmAngles>& baseline,
                     std::vector<double>* inputs, std::vector<double>* targets);

// Training matrices of every sequence of one hand: rows x kArmNetInputs and rows x kArmJoints.
// Throws std::invalid_argument on a bad sequence or no rows.
void build_arm_training(const std::vector<ArmSequence>& sequences, int hand,
                        Eigen::MatrixXd* inputs, Eigen::MatrixXd* targets);

// Training schedule of the Wiimote nets.
struct ArmTrainOptions {
  CascorOptions cascor;
  // train_wiimote_arm_nets: every validation_every-th session (per hand, 1-based position
  // validation_every, 2 validation_every, ...) is held out to choose the gain; a hand with fewer
  // sessions than validation_every holds out its last one
  int validation_every = 4;
  // gains tried on the held-out sessions; the one with the smallest mean hand error is kept
  std::vector<double> gains = {0.0, 0.25, 0.5, 0.75, 1.0};
  double max_correction_rad = 0.3;
};

// Trains the correction net of one hand on every sequence of that hand. Throws
// std::invalid_argument on bad sequences or options.
CascorNet train_arm_net(const std::vector<ArmSequence>& sequences, int hand,
                        const ArmTrainOptions& options, CascorReport* report = nullptr);

// Mean distance (m) of the hand (Move site) of the corrected angles, base + clamp(gain net), from
// the true hand, over every frame of the sequences, on the reference body with each sequence's
// trunk. gain 0 is the baseline's error. Throws std::invalid_argument on bad sequences.
double arm_hand_error(const WiimoteArmNets& nets, double gain,
                      const std::vector<ArmSequence>& sequences);

// What train_wiimote_arm_nets measured on its held-out sessions: the mean hand error (m) of each
// tried gain, in ArmTrainOptions::gains order, and the kept gain.
struct ArmTrainReport {
  std::vector<double> validation_hand_error_m;
  double gain = 0;
  std::size_t train_sequences = 0;
  std::size_t validation_sequences = 0;
};

// Trains both nets on the sequences outside the validation share and chooses the gain on the
// validation share (a gain of 0, the baseline, wins when the nets do not help there). Throws
// std::invalid_argument on bad sequences or options, or when a hand has fewer than 2 sequences.
WiimoteArmNets train_wiimote_arm_nets(const std::vector<ArmSequence>& sequences, double frame_dt,
                                      const ArmTrainOptions& options,
                                      ArmTrainReport* report = nullptr);

// Writes both nets as one JSON file: {"format": "forcecap.wiimote_arm_nets", "version": 3,
// "frame_dt": s, "gain": g, "max_correction_rad": rad, "left": <network>, "right": <network>}
// (networks as in recon/learn/cascor.h).
void save_wiimote_arm_nets(const WiimoteArmNets& nets, const std::filesystem::path& file);
// Reads such a file; throws ModelFileError naming the file on I/O failure, malformed content, a
// bad checksum, nets of the wrong size, a negative gain or bound, or versions 1 and 2 (nets of
// other formulations).
WiimoteArmNets load_wiimote_arm_nets(const std::filesystem::path& file);

}  // namespace forcecap
