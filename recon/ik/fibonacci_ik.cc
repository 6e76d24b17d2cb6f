#include "recon/ik/fibonacci_ik.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace forcecap {

FibonacciIk::FibonacciIk(const BodyModel& model, const PoseSpace& space, const IkOptions& options)
    : objective_(model, space, options.weights),
      options_(options.fibonacci),
      trial_(Eigen::VectorXd::Zero(model.nq())),
      rotation_(Eigen::VectorXd::Zero(model.nv())) {
  const FibonacciOptions& o = options_;
  if (o.evaluations < 2 || o.evaluations > 40 || o.sweeps < 1 || o.max_components < 0 ||
      !(o.bracket_sigmas >= 0) || !(o.orientation_bracket >= 0) || !(o.sweep_shrink > 0)) {
    throw std::invalid_argument("FibonacciOptions: evaluations must be in 2..40, sweeps >= 1, "
                                "max_components >= 0, brackets >= 0, sweep_shrink > 0");
  }
  components_ = space.n_kept();
  if (o.max_components > 0) components_ = std::min(components_, o.max_components);
  fib_[0] = 1;
  fib_[1] = 1;
  for (std::size_t k = 2; k < fib_.size(); ++k) fib_[k] = fib_[k - 1] + fib_[k - 2];
}

double FibonacciIk::score() {
  ++evaluations_;
  objective_.evaluate(trial_);
  translation_ = objective_.best_translation();
  return objective_.cost_translated(translation_);
}

template <typename Apply>
void FibonacciIk::search(double half_width, Apply apply, Eigen::VectorXd& q, double& cost) {
  if (!(half_width > 0)) return;
  const int n = options_.evaluations;
  double best_x = 0;
  double best_f = cost;
  Eigen::Vector3d best_d = Eigen::Vector3d::Zero();
  bool improved = false;
  auto eval = [&](double x) {
    apply(q, x, trial_);
    const double f = score();
    if (f < best_f) {
      best_f = f;
      best_x = x;
      best_d = translation_;
      improved = true;
    }
    return f;
  };
  // fibonacci search: the interval shrinks by F(k-1)/F(k) per evaluation
  double a = -half_width;
  double b = half_width;
  double x1 = a + fib_[n - 2] / fib_[n] * (b - a);
  double x2 = a + fib_[n - 1] / fib_[n] * (b - a);
  double f1 = eval(x1);
  double f2 = eval(x2);
  for (int k = n; k > 2; --k) {
    // the last step would repeat the kept point: offset it by a small fraction of the interval
    const double offset = k == 3 ? 1e-3 * (b - a) : 0.0;
    if (f1 <= f2) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = a + fib_[k - 3] / fib_[k - 1] * (b - a) - offset;
      f1 = eval(x1);
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + fib_[k - 2] / fib_[k - 1] * (b - a) + offset;
      f2 = eval(x2);
    }
  }
  if (!improved) return;
  // move to the best trial with its root translation
  apply(q, best_x, trial_);
  q = trial_;
  q.segment<3>(objective_.root_qpos()) += best_d;
  cost = best_f;
}

double FibonacciIk::solve(const IkTargets& targets, const Eigen::VectorXd& q_prev,
                          Eigen::VectorXd& q) {
  objective_.set_frame(targets, q_prev);
  evaluations_ = 0;
  const BodyModel& model = objective_.model();
  const PoseSpace& space = objective_.space();
  const std::vector<int>& hinge_qpos = objective_.space_qpos();
  const int root_qpos = objective_.root_qpos();
  const int root_dof = objective_.root_dof();

  // root translation in closed form
  trial_ = q;
  double cost = score();
  q.segment<3>(root_qpos) += translation_;

  // a pca component moves every hinge of the space along its column
  int component = 0;
  auto along_component = [&](const Eigen::VectorXd& from, double delta, Eigen::VectorXd& to) {
    to = from;
    for (std::size_t j = 0; j < hinge_qpos.size(); ++j) {
      to(hinge_qpos[j]) += space.components(static_cast<Eigen::Index>(j), component) * delta;
    }
  };
  // a root rotation component turns the pelvis about its local axis
  int axis = 0;
  auto about_axis = [&](const Eigen::VectorXd& from, double delta, Eigen::VectorXd& to) {
    to = from;
    rotation_.setZero();
    rotation_(root_dof + 3 + axis) = delta;
    qpos_integrate(model, to, rotation_);
  };

  double scale = 1.0;
  for (int sweep = 0; sweep < options_.sweeps; ++sweep) {
    for (component = 0; component < components_; ++component) {
      const double sigma = std::sqrt(std::max(space.variance(component), 0.0));
      search(options_.bracket_sigmas * sigma * scale, along_component, q, cost);
    }
    for (axis = 0; axis < 3; ++axis) {
      search(options_.orientation_bracket * scale, about_axis, q, cost);
    }
    scale *= options_.sweep_shrink;
  }
  return cost;
}

}  // namespace forcecap
