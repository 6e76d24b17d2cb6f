// The reconstruction's inverse kinematics (paper section 6): one entry point over three solvers of
// the same Eq. 6 objective (recon/ik/ik_objective.h) and the optional footskate cleanup. Details,
// parameters and measured speeds: docs/ik.md.
//
//   const IkModel model(body, space, options);   // const: options, the solver's constants
//   IkSolver ik(model);                          // state: workspaces and the pose, sized once
//   ik.reset(model, q0);                         // the first pose
//   for each frame: const Eigen::VectorXd& q = ik.solve(model, targets);
//
// Each frame is warm-started from the previous solution, which is also the q_prev of the momenta.
#pragma once

#include <memory>

#include <Eigen/Core>

#include "recon/ik/ik_objective.h"
#include "recon/body/kinematics.h"
#include "recon/ik/pose_space.h"

namespace forcecap {

// The paper's solver: 1-D Fibonacci searches along PCA components, then root orientation.
struct FibonacciOptions {
  int evaluations = 6;           // cost evaluations per 1-D search (Fibonacci search, >= 2)
  int sweeps = 2;                // passes over all coordinates per frame
  int max_components = 0;        // PCA components searched, by importance; 0 = every kept one
  double bracket_sigmas = 0.5;   // search half-width in standard deviations of the component
  double orientation_bracket = 0.05;  // search half-width of each root rotation component, rad
  double sweep_shrink = 0.4;     // bracket factor from one sweep to the next
  // start each frame from the previous pose projected onto the pose space (as GaussNewtonOptions)
  bool project_warm_start = false;
};

// Levenberg-Marquardt in the same coordinates (root 6 + PCA z).
struct GaussNewtonOptions {
  int iterations = 4;            // Jacobian evaluations per frame
  int max_retries = 4;           // damping increases per iteration before giving up the step
  double relative_tolerance = 1e-4;  // stop when a step lowers the cost by less than this fraction
  double initial_damping = 1e-3; // Marquardt factor on the diagonal of J^T J
  double min_damping = 1e-7;
  double max_damping = 1e6;
  // start each frame from the previous pose projected onto the pose space (the search's state is
  // z): otherwise what the footskate cleanup and the initial T-pose put off the space stays in the
  // pose, because no step along the components can remove it (docs/ik.md, "Gauss-Newton")
  bool project_warm_start = true;
};

// Full joint space (root + every hinge) with nlopt, the slow baseline.
struct NloptFullOptions {
  int max_evaluations = 200;     // objective + gradient calls per frame
  double relative_tolerance = 1e-10;  // on the cost
};

// Hip-to-foot IK on each loaded leg after the main solve: the same bounded least-squares problem
// by one of two solvers. kDampedLeastSquares (the default) is box-constrained Levenberg-Marquardt
// on the six leg hinges and allocates nothing; kNlopt is nlopt's LD_SLSQP, kept to compare against
// (nlopt_optimize allocates on every call). History and measurements: docs/ik.md.
struct FootskateOptions {
  enum Solver { kDampedLeastSquares, kNlopt };
  Solver solver = kDampedLeastSquares;
  double foot_weight = 1000.0;   // 1/m on heel and toe positions (1 mm costs one unit)
  double stay_weight = 0.1;      // 1/rad toward the main solution's leg angles
  // damped least squares
  int max_iterations = 20;       // kinematics passes per leg, rejected steps included
  double cost_tolerance = 1e-8;  // stop when a step is predicted to lower the cost by less than
                                 // this fraction of it
  double initial_damping = 1e-4; // Marquardt factor on the diagonal of J^T J
  // nlopt
  int max_evaluations = 60;      // nlopt calls per leg
  double relative_tolerance = 1e-12;  // on the leg cost
  double absolute_tolerance = 0;      // on the leg cost (0.5 is 1 mm of foot error); 0 = off
};

// forcecap's solver: Levenberg-Marquardt over every joint with the pose space as a Gaussian prior
// and the joint limits, optionally after a coarse PCA-space stage (recon/ik/joint_lm_ik.h).
struct JointLmOptions {
  // Jacobian evaluations of the PCA-space stage (0: none; measured no better on scenarios/train)
  int coarse_iterations = 0;
  int iterations = 3;            // Jacobian evaluations of the joint-space stage per frame
  int max_retries = 4;           // damping increases per iteration before giving up the step
  double relative_tolerance = 1e-4;  // stop when a step lowers the cost by less than this fraction
  double initial_damping = 1e-3; // Marquardt factor on the diagonal of the normal matrix
  double min_damping = 1e-7;
  double max_damping = 1e6;
  // scale of the Gaussian prior's cost: 1 is the Gaussian fitted to the examples, whose one
  // standard deviation along a component costs 0.5
  double prior_weight = 1.0;
  double min_sigma_perp = 0.02;  // rad: floor of the prior's deviation off the kept components
};

struct IkOptions {
  enum Solver { kFibonacci, kGaussNewton, kNloptFull, kJointLm };
  Solver solver = kFibonacci;
  bool footskate_cleanup = false;
  IkWeights weights;
  FibonacciOptions fibonacci;
  GaussNewtonOptions gauss_newton;
  NloptFullOptions nlopt;
  JointLmOptions joint_lm;
  FootskateOptions footskate;
};

struct FibonacciModel;
struct GaussNewtonModel;
struct NloptModel;
struct JointLmModel;
struct FootskateModel;
class FibonacciIk;
class GaussNewtonIk;
class NloptIk;
class JointLmIk;
class FootskateCleanup;

// The IK stage's const Model: the body, the pose space, the options and the derived constants of
// the chosen solver and of the cleanup (built once, checked at construction). The body and the
// pose space must outlive it; it is movable.
class IkModel {
 public:
  // Throws std::invalid_argument on a pose space that does not match the body or bad options.
  IkModel(const BodyModel& body, const PoseSpace& space, const IkOptions& options);
  ~IkModel();
  IkModel(IkModel&&) noexcept;
  IkModel& operator=(IkModel&&) = delete;
  IkModel(const IkModel&) = delete;
  IkModel& operator=(const IkModel&) = delete;

  const BodyModel& body() const { return *body_; }
  const PoseSpace& space() const { return *space_; }
  const IkOptions& options() const { return options_; }
  // The chosen solver's constants (null for the others) and the cleanup's (null when it is off).
  const FibonacciModel* fibonacci() const { return fibonacci_.get(); }
  const GaussNewtonModel* gauss_newton() const { return gauss_newton_.get(); }
  const NloptModel* nlopt() const { return nlopt_.get(); }
  const JointLmModel* joint_lm() const { return joint_lm_.get(); }
  const FootskateModel* footskate() const { return footskate_.get(); }
  // The pose the IK starts from before a reset: upright at the standing height.
  const Eigen::VectorXd& neutral_pose() const { return neutral_; }

 private:
  const BodyModel* body_;
  const PoseSpace* space_;
  IkOptions options_;
  std::unique_ptr<const FibonacciModel> fibonacci_;
  std::unique_ptr<const GaussNewtonModel> gauss_newton_;
  std::unique_ptr<const NloptModel> nlopt_;
  std::unique_ptr<const JointLmModel> joint_lm_;
  std::unique_ptr<const FootskateModel> footskate_;
  Eigen::VectorXd neutral_;
};

// The IK stage's mutable Data: the chosen solver's and the cleanup's workspaces and the pose of the
// sequence, sized at construction for one IkModel; reset and solve take that model. solve
// allocates nothing for kFibonacci, kGaussNewton and kJointLm, with or without the default footskate
// cleanup; kNloptFull and the FootskateOptions::kNlopt cleanup allocate inside nlopt only.
class IkSolver {
 public:
  explicit IkSolver(const IkModel& model);
  ~IkSolver();
  IkSolver(const IkSolver&) = delete;
  IkSolver& operator=(const IkSolver&) = delete;

  // Starts a sequence at pose q0 (size nq): the previous pose and the warm start of the next frame.
  // Throws std::invalid_argument on a wrong size.
  void reset(const IkModel& model, const Eigen::VectorXd& q0);
  // Solves one frame from the previous solution; returns the pose (size nq).
  const Eigen::VectorXd& solve(const IkModel& model, const IkTargets& targets);
  // The last solution.
  const Eigen::VectorXd& pose() const { return q_; }

 private:
  std::unique_ptr<FibonacciIk> fibonacci_;
  std::unique_ptr<GaussNewtonIk> gauss_newton_;
  std::unique_ptr<NloptIk> nlopt_;
  std::unique_ptr<JointLmIk> joint_lm_;
  std::unique_ptr<FootskateCleanup> cleanup_;
  Eigen::VectorXd q_;
  Eigen::VectorXd q_prev_;
};

}  // namespace forcecap
