// The paper's IK solver (section 6): coordinate search on the Eq. 6 objective over the root and the
// PCA coefficients. Per frame: the root translation in closed form (every term is affine in it, see
// IkObjective::best_translation), then one 1-D Fibonacci search per PCA component in order of
// importance over a bracket around the current value (half-width bracket_sigmas standard deviations
// of the component), then the three root rotation components likewise, for a number of sweeps
// whose brackets shrink by sweep_shrink. Every trial pose is scored with its own best root
// translation, which costs no extra kinematics. Details: docs/ik.md.
#pragma once

#include <array>

#include <Eigen/Core>

#include "recon/ik/ik.h"
#include "recon/ik/ik_objective.h"

namespace forcecap {

// The solver's const part: its options, the number of components searched and the Fibonacci
// numbers of the search.
struct FibonacciModel {
  // Throws std::invalid_argument on bad options (evaluations outside 2..40, sweeps < 1, negative
  // brackets).
  FibonacciModel(const PoseSpace& space, const IkOptions& options);

  FibonacciOptions options;
  int components = 0;            // PCA components searched, by importance
  std::array<double, 48> fib{};  // F(0) = F(1) = 1, F(k) = F(k-1) + F(k-2)
};

// The solver's state: the objective's workspace and the trial pose, sized at construction.
class FibonacciIk {
 public:
  // Throws std::invalid_argument on a pose space that does not match the body.
  FibonacciIk(const BodyModel& model, const PoseSpace& space, const IkOptions& options);

  // Solves one frame: q holds the warm start on entry and the solution on return (size nq);
  // q_prev is the previous frame's pose. Returns the final cost. Allocates nothing.
  double solve(const FibonacciModel& fm, const IkTargets& targets, const Eigen::VectorXd& q_prev,
               Eigen::VectorXd& q);

  // Cost evaluations (kinematics passes) of the last solve.
  int evaluations() const { return evaluations_; }
  const IkObjective& objective() const { return objective_; }

 private:
  // cost of trial_ with its best root translation, kept in translation_
  double score();
  // 1-D Fibonacci search of delta in [-half_width, half_width] along a coordinate; moves q to the
  // best trial when it beats cost
  template <typename Apply>
  void search(const FibonacciModel& fm, double half_width, Apply apply, Eigen::VectorXd& q,
              double& cost);

  IkObjective objective_;
  Eigen::VectorXd trial_;
  Eigen::VectorXd rotation_;
  Eigen::Vector3d translation_ = Eigen::Vector3d::Zero();
  Eigen::VectorXd hinges_;  // scratch of the warm start's projection
  Eigen::VectorXd z_;
  int evaluations_ = 0;
};

}  // namespace forcecap
