// The reconstruction pipeline: every stage of recon/ wired into one streaming loop (paper sections
// 4-6). A const PipelineModel (body, calibration, trained nets, pose space, options) and a Pipeline
// holding every stage's state, sized once; step() takes the samples that arrived since the last
// frame and returns that frame's pose, allocating nothing on the heap (neither operator new nor
// malloc) for every method but nlopt_full and a footskate cleanup set to FootskateOptions::kNlopt,
// whose nlopt_optimize calls allocate inside nlopt. Details: docs/algorithms.md, "Pipeline".
//
//   PipelineModel model(subject, calibration, nets, space, arm_nets, parse_method("paper"));
//   Pipeline pipeline(model);
//   pipeline.reset();
//   for each frame: const PoseRecord& pose = pipeline.step(input);
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "recon/momenta/angular_momentum.h"
#include "recon/arms/arms.h"
#include "recon/momenta/calibration.h"
#include "recon/estimators/com_height_prior.h"
#include "recon/momenta/com_horizontal_net.h"
#include "recon/estimators/com_horizontal_physics.h"
#include "recon/estimators/com_horizontal_ridge.h"
#include "recon/momenta/com_vertical.h"
#include "recon/momenta/feet.h"
#include "recon/body/humanoid.h"
#include "recon/ik/ik.h"
#include "recon/body/kinematics.h"
#include "recon/ik/pose_space.h"
#include "recon/momenta/resample.h"
#include "recon/contract/samples.h"

namespace forcecap {

// Which variant of each stage runs. Every combination goes through the same Pipeline::step.
struct PipelineOptions {
  // Horizontal COM: the paper's cascade-correlation nets, the ZMP Kalman filter, their blend
  // c = w c_nets + (1 - w) c_physics with w = fusion_net_weight, or forcecap's learned linear
  // filter over the ZMP filter and the COP history (recon/estimators/com_horizontal_ridge.h).
  enum class HorizontalCom { kNets, kPhysics, kFusion, kRidge };
  // IK solver of Eq. 6: the paper's Fibonacci search, Levenberg-Marquardt in the same PCA
  // coordinates, or nlopt over the full joint space.
  enum class Ik { kFibonacci, kGaussNewton, kNloptFull };
  // Hand and arm source: Move spheres (the paper's main set-up), Wiimote IMU nets, Kinect
  // skeleton, or none (the arms follow the pose space alone).
  enum class Hands { kMove, kWiimote, kKinect, kNone };

  // The ridge by default: under two-fold cross-validation on scenarios/train (every model trained
  // on one half, scored on the other) its horizontal RMSE was 1.43 cm against 2.20 for the nets
  // and 1.89 for the fusion blend (docs/algorithms.md).
  HorizontalCom com = HorizontalCom::kRidge;
  Ik ik = Ik::kFibonacci;
  Hands hands = Hands::kMove;
  // The angular momentum term of Eq. 6 (Eq. 3 integrated); off zeroes its IK weight.
  bool angular_momentum = true;
  // The hip-to-foot footskate cleanup after the main IK.
  bool footskate_cleanup = true;
  // Pipeline frame rate, Hz (the resampled board clock).
  double rate_hz = 100;
  // Weight of the nets in the fusion blend. 0.5: on the train suite the two estimators' errors
  // are of the same size and weakly correlated, so the even blend is close to the best fixed one.
  double fusion_net_weight = 0.5;
  // Standing COM height minus that of the straight-legged T-pose, m: a subject stands with soft
  // knees. Measured on scenarios/train: the truth's T-pose COM sits 2.0 cm below the body
  // model's straight-legged one.
  double stance_com_offset_m = -0.02;
  // The vertical COM's height leak pulls toward the standing height of the body with its arms
  // where the last frame's IK put them, not toward the T-pose's: lowering the arms from the
  // calibration T-pose lowers the COM by 2-4 cm (measured on scenarios/train), and a leak toward
  // the T-pose height biased every frame after the calibration by that much. The arms follow the
  // hand source (Move, Wiimote, Kinect), so the rest height is the T-pose's standing height plus
  // the COM change of the arm joints alone, by forward kinematics of the body model.
  bool arm_rest_height = true;
  // The learned COM height prior from the Move hands (recon/estimators/com_height_prior.h), when the model
  // has one and both hands were tracked within height_prior_max_age_s: the height leak then pulls
  // toward the prior's height with time constant height_prior_leak_s (and the velocity leak has
  // height_prior_velocity_leak_s) instead of toward the standing height. Move hands only (the
  // Wiimote's hands come from the pose itself, the Kinect's are lost in the crouches the prior is
  // for). Chosen by two-fold cross-validation on scenarios/train (models trained on one half,
  // evaluated on the other; paper method), mean vertical RMSE / MPJPE by height / velocity leak:
  // 2 s / 2 s 3.71 / 6.59 cm, 1 s / 2 s 3.10 / 6.50, 0.5 s / 2 s 2.75 / 6.10, 0.3 s / 3 s
  // 2.57 / 5.97, 0.2 s / 3 s 2.51 / 5.89, 0.1 s / 3 s 2.47 / 5.88, 0.1 s / 5 s 2.46 / 5.89,
  // 0.05 s / 5 s 2.46 / 5.78. Below about 0.1 s the prior sets the height's slow part alone and
  // the force's double integral only what is faster than about 1.6 Hz.
  bool height_prior = true;
  double height_prior_leak_s = 0.1;
  double height_prior_velocity_leak_s = 3.0;
  double height_prior_max_age_s = 0.1;
  // Time constant of a high-pass on the integrated angular momentum, s (0: off). Eq. 3 turns a
  // horizontal COM error into a torque bias (1 cm at 700 N is 7 N m), above the decay's stillness
  // threshold during motion, so the integral ramps without bound (74 kg m^2/s RMS on one-leg
  // standing) and the IK twists the body to follow it; the high-pass keeps the swings of L and
  // bounds a constant bias b to b * tau. 0.2 s: on scenarios/train (paper method) MPJPE averaged
  // 27.7 cm without it, 22.4 cm at 0.2 s, 24.4 cm at 0.5 s, 26.2 cm at 1.5 s.
  double angular_momentum_highpass_s = 0.2;
  // The nets' closed loop is re-anchored to the ZMP filter's estimate when the two differ by more
  // than this, m, or the nets' output is not finite: a net that runs away on loads unlike its
  // training data (a board lost, a jump) recovers instead of taking the pose with it. 10 cm is
  // several times the largest difference seen on the train suite.
  double nets_max_gap_m = 0.10;
  // A board silent for longer than this, s, is in a reporting gap: the vertical COM filter then
  // takes the total load of the last frame before the gap instead of the sum of the held board
  // loads. The board's held load is stale while the load moves between the boards (a weight
  // shift), and the sum then jumps by the load that moved: on scenarios/train a 0.38 s gap during
  // a fast weight shift put 70 kg m/s into the vertical momentum. The total is the smoother
  // signal, since the body's vertical acceleration changes slowly. When the gap ends, the gap's
  // frames are corrected after the fact to the linear blend between the totals before and after
  // it (ComVertical::correct). 25 ms is 2.5 times the measured median report interval (9.9 ms).
  double board_gap_s = 0.025;
  // Time constant of the low-pass on the horizontal COM velocity taken by differencing the COM
  // estimate, s (the linear momentum target of Eq. 6).
  double velocity_tau_s = 0.05;
  // The method string this came from (parse_method), for descriptions.
  std::string method = "paper";

  // stage settings; dt fields are overwritten from rate_hz when the pipeline is built
  ResampleParams resample;
  ComVerticalParams vertical;
  ComHorizontalPhysicsParams physics;
  ComRidgeParams ridge;
  AngularMomentumParams angular;
  FeetParams feet;
  ArmOptions arms;
  IkOptions ik_options;
};

// Parses a method string: "paper" (the paper's stages: Fibonacci IK, Move hands, angular momentum,
// footskate cleanup, with forcecap's two COM estimators: the horizontal COM ridge and the vertical
// height prior) or "paper" modified by words joined with '+', or one word alone, which modifies
// "paper":
//   nets_com      the paper's cascade-correlation nets for the horizontal COM instead of the ridge
//   physics_com   ZMP Kalman filter instead of the ridge
//   fusion_com    blend of nets and ZMP filter
//   ridge_com     the ridge (the default; for explicit method strings)
//   no_angmom     drop the angular momentum term
//   no_cleanup    drop the footskate cleanup
//   gauss_newton  Levenberg-Marquardt IK in the PCA space
//   nlopt_full    nlopt IK over the full joint space
//   wiimote       Wiimote IMU arm nets instead of Move hands
//   wiimote_gyro  Wiimote IMU by the gyro-gravity baseline
//   kinect        Kinect skeleton hands
//   no_hands      no hand targets
// e.g. "physics_com+no_cleanup". Throws std::invalid_argument naming the unknown word.
PipelineOptions parse_method(const std::string& method);

// The words parse_method accepts, one per line with their meaning, for help texts.
const char* method_help();

// Whether a method needs the trained horizontal COM nets / ridge / the Wiimote arm nets.
bool method_needs_com_nets(const PipelineOptions& options);
bool method_needs_com_ridge(const PipelineOptions& options);
bool method_needs_arm_nets(const PipelineOptions& options);

// The constant part of the pipeline. Not copyable or movable (the stages keep references into
// it); hold it by unique_ptr when it must travel.
class PipelineModel {
 public:
  // Builds the body of `subject` and keeps the calibration, nets, pose space and options. A
  // calibration with weight_n <= 0 means "not calibrated yet": the pipeline then outputs the
  // T-pose flagged kPoseNotCalibrated. Throws std::invalid_argument when the method needs nets
  // that are empty, or the pose space does not match the body.
  PipelineModel(const Subject& subject, const Calibration& calibration, ComHorizontalNets com_nets,
                PoseSpace pose_space, std::optional<WiimoteArmNets> arm_nets,
                const PipelineOptions& options, std::optional<HeightPrior> height_prior = std::nullopt,
                std::optional<ComRidge> com_ridge = std::nullopt);
  PipelineModel(const PipelineModel&) = delete;
  PipelineModel& operator=(const PipelineModel&) = delete;

  const Humanoid& humanoid() const { return humanoid_; }
  const BodyModel& body() const { return body_; }
  const Calibration& calibration() const { return calibration_; }
  const ComHorizontalNets& com_nets() const { return com_nets_; }
  const PoseSpace& pose_space() const { return pose_space_; }
  const WiimoteArmNets* arm_nets() const { return arm_nets_ ? &*arm_nets_ : nullptr; }
  // The COM height prior, or null when the model has none.
  const HeightPrior* height_prior() const { return height_prior_ ? &*height_prior_ : nullptr; }
  // The horizontal COM ridge, or null when the model has none.
  const ComRidge* com_ridge() const { return com_ridge_ ? &*com_ridge_ : nullptr; }
  const PipelineOptions& options() const { return options_; }
  bool calibrated() const { return calibration_.weight_n > 0; }
  // Frame period, s.
  double dt() const { return 1.0 / options_.rate_hz; }
  // The starting pose (size nq): T-pose, soles on the board surface, the pelvis above the middle
  // of the calibrated feet.
  const Eigen::VectorXd& initial_pose() const { return initial_pose_; }
  // COM at the start, world, m: horizontally that of the initial pose, vertically the standing
  // height (the initial pose's plus stance_com_offset_m).
  const Eigen::Vector3d& initial_com() const { return initial_com_; }
  // Heel and toe site of foot b (0 left) minus its sole-centre site in the initial pose, m: the
  // feet stage's sole-centre targets become heel and toe targets by these offsets (the feet keep
  // the heading of the calibration stance).
  const Eigen::Vector3d& heel_offset(int b) const { return heel_offset_[b]; }
  const Eigen::Vector3d& toe_offset(int b) const { return toe_offset_[b]; }

 private:
  Humanoid humanoid_;
  BodyModel body_;
  Calibration calibration_;
  ComHorizontalNets com_nets_;
  PoseSpace pose_space_;
  std::optional<WiimoteArmNets> arm_nets_;
  std::optional<HeightPrior> height_prior_;
  std::optional<ComRidge> com_ridge_;
  PipelineOptions options_;
  Eigen::VectorXd initial_pose_;
  Eigen::Vector3d initial_com_ = Eigen::Vector3d::Zero();
  std::array<Eigen::Vector3d, kNumBoards> heel_offset_{};
  std::array<Eigen::Vector3d, kNumBoards> toe_offset_{};
};

// The samples that arrived since the last frame, each stream in time order, and the frame time.
// Pointers may be null when their count is 0.
struct FrameInput {
  double t = 0;  // frame time, s; strictly increasing from frame to frame
  const BoardSample* boards = nullptr;
  int board_count = 0;
  const HandSample* hands = nullptr;
  int hand_count = 0;
  const ImuSample* imu = nullptr;
  int imu_count = 0;
  const SkeletonSample* skeleton = nullptr;
  int skeleton_count = 0;
};

// Frames of step timing kept, most recent last.
inline constexpr int kPipelineTimingFrames = 4096;
// Most IMU samples used per frame (more are dropped and flagged kPoseBadSample).
inline constexpr int kPipelineMaxImuPerFrame = 32;

// The streaming pipeline: every stage's state, sized at construction.
class Pipeline {
 public:
  // The model must outlive the pipeline. Throws std::invalid_argument from the stages' checks.
  explicit Pipeline(const PipelineModel& model);
  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  // Starts a new sequence at the model's initial pose (every stage at rest, no board history).
  void reset();

  // One frame: takes the samples since the last frame and returns the pose at input.t. Samples
  // with NaN or infinite values are dropped and flag the frame kPoseBadSample; a board silent for
  // longer than the resampler's stale time flags kPoseNoLeftBoard / kPoseNoRightBoard (its last
  // load is held). Throws std::invalid_argument for a frame time not after the previous one.
  const PoseRecord& step(const FrameInput& input);

  // The last frame's pose.
  const PoseRecord& pose() const { return out_; }
  // Wall time of the last step, microseconds.
  double last_step_us() const { return last_us_; }
  // Step times of the last timing_count() frames, microseconds, oldest first after
  // timing_start(): entry i is timing()[(timing_start() + i) % kPipelineTimingFrames].
  const std::array<float, kPipelineTimingFrames>& timing() const { return timing_; }
  int timing_count() const { return timing_count_; }
  int timing_start() const { return timing_count_ < kPipelineTimingFrames ? 0 : timing_next_; }
  // Board samples the resampler dropped since reset (NaN, negative, out of order).
  long dropped_samples() const { return resampler_->dropped_total(); }
  // The last frame's intermediate results, for tests and plots.
  const ResampledFrame& resampled() const { return frame_; }
  const ArmTargets& arm_targets() const { return arms_.targets(); }
  const IkTargets& ik_targets() const { return targets_; }
  const Eigen::Vector3d& com_physics() const { return com_physics_; }
  const Eigen::Vector3d& com_nets() const { return com_nets_; }
  // Times the nets were re-anchored to the ZMP filter since reset (nets_max_gap_m).
  long nets_reanchored() const { return nets_reanchored_; }

 private:
  void compute(const FrameInput& input);
  void record_time(double us);

  const PipelineModel& model_;
  const double dt_;
  std::optional<BoardResampler> resampler_;
  ComVertical vertical_;
  ComHorizontalPhysics physics_;
  std::optional<ComHorizontalEstimator> nets_;
  ComRidgeFeatures ridge_features_;
  AngularMomentum angular_;
  Feet feet_;
  ArmModel arm_model_;
  ArmTracker arms_;
  IkModel ik_model_;
  IkSolver ik_;
  // the standing pose with the IK's arms (arm_rest_height), its kinematics and the arm joints
  Eigen::VectorXd rest_pose_;
  BodyData rest_data_;
  std::array<int, 2 * kArmJoints> arm_qpos_{};
  double tpose_com_z_ = 0;  // COM height of the initial pose, body model, m

  ResampledFrame frame_;
  IkTargets targets_;
  PoseRecord out_;
  Eigen::Vector3d com_physics_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d com_nets_ = Eigen::Vector3d::Zero();
  Eigen::Vector2d com_xy_prev_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d vel_xy_ = Eigen::Vector2d::Zero();
  long nets_reanchored_ = 0;
  Eigen::Vector3d l_low_ = Eigen::Vector3d::Zero();  // low-passed integral of Eq. 3
  double fz_before_gap_ = 0;  // total load of the last frame with no board in a reporting gap
  int gap_frames_ = 0;        // frames of the current reporting gap
  bool was_silent_ = false;   // a board was in a reporting gap at the previous frame
  bool first_frame_ = true;
  double last_t_ = 0;
  // latest valid samples of the hand tracker and the skeleton, and this frame's valid IMU samples
  HandSample hand_;
  bool have_hand_ = false;
  SkeletonSample skeleton_;
  bool have_skeleton_ = false;
  std::array<ImuSample, kPipelineMaxImuPerFrame> imu_{};

  std::array<float, kPipelineTimingFrames> timing_{};
  int timing_count_ = 0;
  int timing_next_ = 0;
  double last_us_ = 0;
};

}  // namespace forcecap
