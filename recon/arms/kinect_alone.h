// The camera-only baseline of the paper's Fig. 7 ("Kinect alone"): the full pose fitted to the
// 15 joint positions of the latest depth-camera skeleton, nothing else. Each frame is a damped
// Gauss-Newton (Levenberg-Marquardt) fit of the whole qpos in the tangent space, each joint's pull
// scaled by its tracking confidence, with a small pull toward the previous frame: a joint the
// camera loses (confidence 0) leaves its part of the body in the previous frame's pose, which is
// what a camera-only tracker does under occlusion. Method and defaults: docs/kinect_alone.md.
#pragma once

#include <array>

#include <Eigen/Core>

#include "recon/body/humanoid.h"
#include "recon/body/kinematics.h"
#include "recon/ik/lm_step.h"
#include "recon/reconstruct.h"
#include "recon/contract/samples.h"
#include "recon/contract/session.h"

namespace forcecap {

// Weights and iteration counts of the skeleton fit. A residual row is weight * confidence *
// (site - joint) for the joints and previous_weight * (q - q_prev) for the regularizer, so a
// weight is the inverse of the error that costs one unit.
struct SkeletonFitOptions {
  double joint_weight = 100.0;     // 1/m: 1 cm of a fully confident joint costs one unit
  double previous_weight = 0.05;   // 1/rad (1/m for the root translation): 20 rad cost one unit
  int iterations = 5;              // Gauss-Newton iterations per frame, warm-started
  int initial_iterations = 60;     // iterations of the first fit after construction or reset
  double initial_damping = 1e-3;   // Marquardt damping, relative to the normal-matrix diagonal
  int max_retries = 6;             // damping increases per iteration before giving up
};

// The const part of the skeleton fit: the body, the options, the kin_<name> site of each joint
// and the damping settings. The body must outlive it.
class SkeletonFitModel {
 public:
  // Throws std::invalid_argument for iteration counts below 1, negative weights, a damping that is
  // not positive or a body without the kin_ sites.
  explicit SkeletonFitModel(const BodyModel& body, const SkeletonFitOptions& options = {});

  const BodyModel& body() const { return body_; }
  const SkeletonFitOptions& options() const { return options_; }
  // The body site of skeleton joint j (recon/contract/samples.h order).
  int site(int j) const { return sites_[j]; }
  // Marquardt damping: max_retries, floor 1e-9, no ceiling, a failed Cholesky rejects the step.
  const LmSettings& lm() const { return lm_; }

 private:
  const BodyModel& body_;
  SkeletonFitOptions options_;
  std::array<int, kNumSkeletonJoints> sites_{};
  LmSettings lm_;
};

// The per-frame skeleton fit's state: the pose, this frame's targets and every buffer, sized at
// construction for one SkeletonFitModel; reset and fit take that model, and fit allocates nothing.
class SkeletonFit {
 public:
  // Starts from upright standing (qpos zero, root at the standing height).
  explicit SkeletonFit(const SkeletonFitModel& model);

  // Sets the pose the next fit starts from and is regularized toward; the next fit runs
  // initial_iterations. Throws std::invalid_argument when qpos does not have size nq.
  void reset(const SkeletonFitModel& model, const Eigen::Ref<const Eigen::VectorXd>& qpos);

  // Fits the pose to one skeleton sample, starting from and regularized toward the current pose,
  // and returns the confidence-weighted RMS distance between the kin_ sites and the joints, m
  // (0 when no joint has confidence). A joint with a non-finite position counts as confidence 0.
  double fit(const SkeletonFitModel& model, const SkeletonSample& sample);

  // The current pose (size nq), and the kinematics evaluated at it.
  const Eigen::VectorXd& qpos() const { return q_; }
  const BodyData& data() const { return data_; }

 private:
  // sets the state at q and returns the weighted cost of the current sample
  double evaluate(const SkeletonFitModel& model, const Eigen::Ref<const Eigen::VectorXd>& q);

  BodyData data_;
  std::array<Eigen::Vector3d, kNumSkeletonJoints> targets_{};
  std::array<double, kNumSkeletonJoints> weights_{};  // joint_weight * confidence
  bool first_ = true;
  Eigen::VectorXd q_;
  Eigen::VectorXd q_prev_;
  Eigen::VectorXd trial_;
  Eigen::VectorXd difference_;
  Eigen::VectorXd gradient_;
  Eigen::MatrixXd hessian_;
  LmWorkspace lm_;
  Jacobian3 jacp_;
};

// The camera-only baseline as a stream, one frame per step: the skeleton fit of the frame's latest
// sample, warm-started from the previous frame, and the frame's pose record (COM, momenta from the
// finite difference of qpos over the frame, the feet at sites lfoot and rfoot, no contacts,
// kPoseNoHands when the sample tracks neither hand). Sized at construction for one
// SkeletonFitModel; step allocates nothing on the heap.
class KinectAlone {
 public:
  // Starts from upright standing. Throws std::invalid_argument for a rate that is not positive.
  KinectAlone(const SkeletonFitModel& model, double rate_hz);

  // Back to upright standing; the next step runs the fit's initial iterations.
  void reset(const SkeletonFitModel& model);
  // The pose at frame time t from `sample` (the latest skeleton sample at or before t).
  const PoseRecord& step(const SkeletonFitModel& model, double t, const SkeletonSample& sample);
  const PoseRecord& pose() const { return out_; }

 private:
  double rate_hz_;
  SkeletonFit fit_;
  BodyData data_;
  int lfoot_;
  int rfoot_;
  bool first_ = true;
  Eigen::VectorXd standing_;
  Eigen::VectorXd previous_;
  Eigen::VectorXd qvel_;
  PoseRecord out_;
};

// Reconstructs a session from its skeleton stream alone: frames at rate_hz from the first to the
// last skeleton sample, each fitted to the latest sample at or before the frame time and
// warm-started from the previous frame (the first from upright standing): KinectAlone's poses.
// step_us holds each frame's wall time. Throws ReconstructError when the session has no skeleton
// samples and std::invalid_argument for a rate that is not positive.
ReconstructResult reconstruct_kinect_alone(const Session& session, const Humanoid& humanoid,
                                           double rate_hz = 100);

}  // namespace forcecap
