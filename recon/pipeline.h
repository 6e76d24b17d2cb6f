// The reconstruction pipeline: every stage of recon/ wired into one streaming loop (paper sections
// 4-6). A const PipelineModel (body, calibration, trained nets, pose space, options) and a Pipeline
// holding every stage's state, sized once; step() takes the samples that arrived since the last
// frame and returns that frame's pose, allocating nothing on the heap (neither operator new nor
// malloc) for every method but nlopt_full and a footskate cleanup set to FootskateOptions::kNlopt,
// whose nlopt_optimize calls allocate inside nlopt. Details: docs/algorithms.md, "Pipeline".
//
//   PipelineModel model(subject, calibration, nets, space, arm_nets, parse_method("paper_ik"));
//   Pipeline pipeline(model);
//   pipeline.reset();
//   for each frame: const PoseRecord& pose = pipeline.step(input);
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "recon/momenta/angular_momentum.h"
#include "recon/arms/arms.h"
#include "recon/arms/board_only.h"
#include "recon/momenta/calibration.h"
#include "recon/estimators/com_height_prior.h"
#include "recon/estimators/com_horizontal.h"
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

// Which variant of each stage runs, and the pipeline's own settings. Every combination goes
// through the same Pipeline::step. The measurements behind the defaults: docs/algorithms.md,
// "Pipeline" and "Vertical COM".
struct PipelineOptions {
  // Horizontal COM: the paper's cascade-correlation nets, the ZMP Kalman filter, their blend, or
  // forcecap's ridge (recon/estimators/com_horizontal.h).
  using HorizontalCom = HorizontalComMethod;
  // IK solver of Eq. 6: the paper's Fibonacci search, Levenberg-Marquardt in the same PCA
  // coordinates, nlopt over the full joint space, or forcecap's Levenberg-Marquardt over every
  // joint with the PCA as a Gaussian prior (recon/ik/joint_lm_ik.h).
  enum class Ik { kFibonacci, kGaussNewton, kNloptFull, kJointLm };
  // Hand and arm source: Move spheres (the paper's main set-up), Wiimote IMU nets, Kinect
  // skeleton, or none (forcecap's board-only pose, board_only below).
  enum class Hands { kMove, kWiimote, kKinect, kNone };
  // The stance held during the calibration period: the initial pose, whose COM height plus
  // stance_com_offset_m is the standing height the vertical COM starts from and leaks toward.
  // The T-pose (the rig and the hand trackers' sessions), or the arms hanging at the sides with
  // straight elbows (a board-only session; recon/arms/board_only.h's shoulder abduction).
  enum class CalibrationStance { kTPose, kArmsDown };

  // The ridge by default: the lowest horizontal error under cross-validation on scenarios/train.
  HorizontalCom com = HorizontalCom::kRidge;
  Ik ik = Ik::kFibonacci;
  Hands hands = Hands::kMove;
  CalibrationStance calibration_stance = CalibrationStance::kTPose;
  // forcecap's board-only pose (recon/arms/board_only.h): with hands kNone and board_only.enabled
  // the IK carries its stance prior (the arms hang, the trunk stays upright, the ankles lean as an
  // inverted pendulum: Pipeline sets their rest each frame); the other hand sources are untouched.
  BoardOnlyPoseOptions board_only;
  // The angular momentum term of Eq. 6 (Eq. 3 integrated); off zeroes its IK weight.
  bool angular_momentum = true;
  // The hip-to-foot footskate cleanup after the main IK.
  bool footskate_cleanup = true;
  // Pipeline frame rate, Hz (the resampled board clock).
  double rate_hz = 100;
  // Weight w of the nets in the fusion blend c = w c_nets + (1 - w) c_zmp.
  double fusion_net_weight = 0.5;
  // Standing COM height minus that of the straight-legged T-pose, m: a subject stands with soft
  // knees.
  double stance_com_offset_m = -0.02;
  // The height leak pulls toward the standing height with the arms where the last frame's IK put
  // them (false: the T-pose's): lowering the arms from the T-pose lowers the COM.
  bool arm_rest_height = true;
  // The learned COM height prior from the Move hands (recon/estimators/com_height_prior.h), used
  // when the model has one and both hands were tracked within height_prior_max_age_s, s; the
  // height leak then pulls toward it with these time constants, s.
  bool height_prior = true;
  double height_prior_leak_s = 0.1;
  double height_prior_velocity_leak_s = 3.0;
  double height_prior_max_age_s = 0.1;
  // forcecap's kinematic bounds on the vertical COM (HeightTargetOptions: bounds, upper_margin_m,
  // lower_margin_m): no higher than the standing height with the IK's arms, no lower than the Move
  // hands' reach allows.
  bool height_bounds = true;
  double height_upper_margin_m = 0.005;
  double height_lower_margin_m = 0.01;
  // The nets are re-anchored to the ZMP filter when the two differ by more than this, m, or the
  // nets' output is not finite.
  double nets_max_gap_m = 0.10;
  // Time constant of the low-pass on the horizontal COM velocity taken by differencing the COM
  // estimate, s (the linear momentum target of Eq. 6).
  double velocity_tau_s = 0.05;
  // After a reporting gap longer than vertical.long_gap_s (frames flagged kPoseBoardGap, the COM
  // held), the output COM moves from the held value to the live estimate linearly over this
  // time, s: the body moved during the gap, and a jump to where it is now (14 and 34 cm in one
  // frame after the real board's 2.5 and 8.7 s gaps) is no motion a body makes. 0.5 s moves 30 cm
  // at 0.6 m/s, a brisk sway.
  double gap_return_s = 0.5;
  // The method string this came from (parse_method), for descriptions.
  std::string method = "paper_ik";

  // stage settings; dt fields are overwritten from rate_hz when the pipeline is built. The
  // reporting-gap time is vertical.board_gap_s, the angular momentum high-pass angular.highpass_s.
  ResampleParams resample;
  ComVerticalParams vertical;
  ComHorizontalPhysicsParams physics;
  ComRidgeParams ridge;
  AngularMomentumParams angular;
  FeetParams feet;
  ArmOptions arms;
  IkOptions ik_options;
};

// Parses a method string: "forcecap" (the default: "paper_ik" with forcecap's joint-space IK),
// "paper_ik" (the paper's Fibonacci search over the PCA pose space as the IK, with forcecap's COM
// estimators: the horizontal COM ridge, the height prior, the kinematic height bounds, the weight
// bias state, the arms' rest height; PipelineOptions{} is this method), "paper_published" (the
// paper as published), or words joined with '+' that modify "paper_ik" in order, e.g.
// "forcecap+physics_com+no_cleanup". The words and their meaning are method_help()'s table,
// the one list (docs/algorithms.md, "Pipeline", names the same). Throws std::invalid_argument
// naming the unknown word; the word "paper" (this hybrid's name before session 17, a name that
// claimed the paper) is refused with a message naming "paper_ik" and "paper_published".
PipelineOptions parse_method(const std::string& method);

// The words parse_method accepts, one per line as "  word: meaning", for help texts.
const char* method_help();

// Whether a method needs the trained horizontal COM nets / ridge / the Wiimote arm nets.
bool method_needs_com_nets(const PipelineOptions& options);
bool method_needs_com_ridge(const PipelineOptions& options);
bool method_needs_arm_nets(const PipelineOptions& options);

// The constant part of the pipeline: the body, the calibration, the trained models and every
// stage's Model. Movable (nothing refers into it but a Pipeline, which must not outlive it).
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
  PipelineModel(PipelineModel&&) noexcept = default;
  PipelineModel(const PipelineModel&) = delete;
  PipelineModel& operator=(const PipelineModel&) = delete;
  PipelineModel& operator=(PipelineModel&&) = delete;

  const Humanoid& humanoid() const { return humanoid_; }
  const BodyModel& body() const { return shared_->body; }
  const Calibration& calibration() const { return calibration_; }
  const PoseSpace& pose_space() const { return shared_->pose_space; }
  const WiimoteArmNets* arm_nets() const { return shared_->arm_nets ? &*shared_->arm_nets : nullptr; }
  // The COM height prior, or null when the model has none.
  const HeightPrior* height_prior() const { return height_target_.prior(); }
  // The horizontal COM ridge, or null when the model has none.
  const ComRidge* com_ridge() const { return horizontal_.ridge(); }
  const PipelineOptions& options() const { return options_; }
  bool calibrated() const { return calibration_.weight_n > 0; }
  // Frame period, s.
  double dt() const { return 1.0 / options_.rate_hz; }
  // The starting pose (size nq): the calibration stance (T-pose or arms down), soles on the board
  // surface, the pelvis above the middle of the calibrated feet.
  const Eigen::VectorXd& initial_pose() const { return initial_pose_; }
  // COM at the start, world, m: horizontally that of the initial pose, vertically the standing
  // height (the initial pose's plus stance_com_offset_m).
  const Eigen::Vector3d& initial_com() const { return initial_com_; }
  // Heel and toe site of foot b (0 left) minus its sole-centre site in the initial pose, m: the
  // feet stage's sole-centre targets become heel and toe targets by these offsets (the feet keep
  // the heading of the calibration stance).
  const Eigen::Vector3d& heel_offset(int b) const { return heel_offset_[b]; }
  const Eigen::Vector3d& toe_offset(int b) const { return toe_offset_[b]; }

  // The stages' Models, in the order of Pipeline::step.
  const ResampleModel& resample() const { return resample_; }
  const ComVerticalModel& vertical() const { return vertical_; }
  const HeightTargetModel& height_target() const { return height_target_; }
  const ComHorizontalModel& horizontal() const { return horizontal_; }
  const AngularMomentumModel& angular() const { return angular_; }
  const FeetModel& feet() const { return feet_; }
  const ArmModel& arms() const { return arms_; }
  const IkModel& ik() const { return ik_; }
  // The board-only pose's ankle lean (recon/arms/board_only.h).
  const AnkleLeanModel& ankle_lean() const { return ankle_lean_; }
  // The board-only pose's ankle lean is on: no hand source, the board-only pose with an ankle weight.
  bool ankle_lean_on() const;

 private:
  PipelineOptions options_;  // first: checked before any stage is built
  Humanoid humanoid_;
  // the body, the pose space and the arm nets, on the heap: the arm and IK Models refer to them
  // and stay valid when the PipelineModel moves
  struct Shared {
    BodyModel body;
    PoseSpace pose_space;
    std::optional<WiimoteArmNets> arm_nets;
  };
  std::unique_ptr<const Shared> shared_;
  Calibration calibration_;
  Eigen::VectorXd initial_pose_;
  Eigen::Vector3d initial_com_ = Eigen::Vector3d::Zero();
  std::array<Eigen::Vector3d, kNumBoards> heel_offset_{};
  std::array<Eigen::Vector3d, kNumBoards> toe_offset_{};
  ResampleModel resample_;
  ComVerticalModel vertical_;
  HeightTargetModel height_target_;
  ComHorizontalModel horizontal_;
  AngularMomentumModel angular_;
  FeetModel feet_;
  ArmModel arms_;
  IkModel ik_;
  AnkleLeanModel ankle_lean_;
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

// The streaming pipeline: every stage's Data, sized at construction.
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
  // with NaN, infinite or out-of-range values are dropped and flag the frame kPoseBadSample; a
  // board silent for longer than the resampler's stale time flags kPoseNoLeftBoard /
  // kPoseNoRightBoard (its last load is held), longer than vertical.long_gap_s kPoseBoardGap (the
  // COM held, then blended back over gap_return_s). Throws std::invalid_argument for a frame time not after the previous one.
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
  long dropped_samples() const { return resample_.dropped_total; }
  // The last frame's intermediate results, for tests and plots.
  const ResampledFrame& resampled() const { return frame_; }
  const ArmTargets& arm_targets() const { return arms_.targets(); }
  const IkTargets& ik_targets() const { return targets_; }
  const Eigen::Vector3d& com_physics() const { return horizontal_.com_physics; }
  const Eigen::Vector3d& com_nets() const { return horizontal_.com_nets; }
  // Times the nets were re-anchored to the ZMP filter since reset (nets_max_gap_m).
  long nets_reanchored() const { return horizontal_.nets.reanchored; }

 private:
  // the steps of one frame, in order
  void compute(const FrameInput& input);
  std::uint32_t resample(const FrameInput& input);
  std::uint32_t validate_samples(const FrameInput& input);
  void output_uncalibrated(std::uint32_t flags);
  void step_vertical(const TaredFrame& tared);
  void step_horizontal(const TaredFrame& tared);
  Eigen::Vector3d through_gap(const Eigen::Vector3d& live, std::uint32_t flags);
  const Eigen::Vector3d& step_angular(const TaredFrame& tared, const Eigen::Vector3d& c);
  const ArmTargets& step_arms(const FrameInput& input);
  std::uint32_t set_ik_targets(const Eigen::Vector3d& c, const Eigen::Vector3d& l, const ArmTargets& arms);
  void output(const Eigen::VectorXd& q, std::uint32_t flags);
  void record_time(double us);

  const PipelineModel& model_;
  const double dt_;
  ResampleData resample_;
  ComVerticalData vertical_;
  ComHorizontalData horizontal_;
  AngularMomentumData angular_;
  FeetData feet_;
  ArmTracker arms_;
  IkSolver ik_;
  HeightTargetData height_target_;
  // the board-only pose's ankle lean: the kinematics of the last pose, and this frame's stance rest
  // (empty when the ankle lean is off)
  BodyData lean_data_;
  Eigen::VectorXd stance_rest_;

  ResampledFrame frame_;
  IkTargets targets_;
  PoseRecord out_;
  bool first_frame_ = true;
  double last_t_ = 0;
  // latest valid samples of the hand tracker and the skeleton, and this frame's valid IMU samples
  HandSample hand_;
  bool have_hand_ = false;
  SkeletonSample skeleton_;
  bool have_skeleton_ = false;
  std::array<ImuSample, kPipelineMaxImuPerFrame> imu_{};
  int imu_count_ = 0;
  // both Move hands tracked within height_prior_max_age_s this frame, and their midpoint (x, y)
  bool move_hands_fresh_ = false;
  Eigen::Vector2d hands_mid_ = Eigen::Vector2d::Zero();
  // the COM held through a long reporting gap, and the time left of the return after it, s
  Eigen::Vector3d gap_com_ = Eigen::Vector3d::Zero();
  bool in_long_gap_ = false;
  double gap_return_left_s_ = 0;

  std::array<float, kPipelineTimingFrames> timing_{};
  int timing_count_ = 0;
  int timing_next_ = 0;
  double last_us_ = 0;
};

}  // namespace forcecap
