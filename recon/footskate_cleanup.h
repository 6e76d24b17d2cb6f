// Footskate cleanup (paper section 6): after the main IK, a small hip-to-foot IK per loaded leg
// moves the six leg hinges (hip x/y/z, knee, ankle x/y) so that the heel and toe sites reach their
// targets, staying close to the main solution's leg angles, within the joint limits. Solved with
// nlopt's LD_SLSQP and an analytic gradient (MuJoCo site Jacobians). The nlopt problems are
// created once; nlopt_optimize allocates its own work arrays on each call. Details: docs/ik.md.
#pragma once

#include <array>

#include <Eigen/Core>

#include "recon/ik.h"
#include "recon/ik_objective.h"
#include "recon/kinematics.h"

namespace forcecap {

class FootskateCleanup {
 public:
  // Throws std::invalid_argument on bad options or a body without the leg joints.
  FootskateCleanup(const BodyModel& model, const FootskateOptions& options);
  ~FootskateCleanup();
  FootskateCleanup(const FootskateCleanup&) = delete;
  FootskateCleanup& operator=(const FootskateCleanup&) = delete;

  // Moves the legs of the feet marked loaded in targets (whose heel or toe weight is positive)
  // toward their heel and toe targets; q (size nq) is updated in place.
  void apply(const IkTargets& targets, Eigen::VectorXd& q);

  // Largest heel/toe distance to its target over the pinned feet after the last apply, m (0 when
  // no foot was pinned).
  double max_error() const { return max_error_; }

 private:
  struct Leg {
    void* opt = nullptr;  // nlopt_opt
    std::array<int, 6> qpos{};
    std::array<int, 6> dof{};
    std::array<double, 6> lower{};
    std::array<double, 6> upper{};
    int heel = 0;
    int toe = 0;
  };
  static double leg_cost(unsigned n, const double* x, double* grad, void* self);

  const BodyModel& model_;
  FootskateOptions options_;
  BodyData data_;
  std::array<Leg, 2> legs_{};
  Eigen::VectorXd q_;
  Jacobian3 heel_jac_;
  Jacobian3 toe_jac_;
  const Leg* leg_ = nullptr;
  std::array<double, 6> start_{};
  Eigen::Vector3d heel_target_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d toe_target_ = Eigen::Vector3d::Zero();
  double max_error_ = 0;
};

}  // namespace forcecap
