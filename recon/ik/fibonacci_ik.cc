#include "recon/ik/fibonacci_ik.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace forcecap {

FibonacciModel::FibonacciModel(const PoseSpace& space, const IkOptions& ik_options)
    : options(ik_options.fibonacci) {
  const FibonacciOptions& o = options;
  if (o.evaluations < 2 || o.evaluations > 40 || o.sweeps < 1 || o.max_components < 0 ||
      !(o.bracket_sigmas >= 0) || !(o.orientation_bracket >= 0) || !(o.sweep_shrink > 0)) {
    throw std::invalid_argument("FibonacciOptions: evaluations must be in 2..40, sweeps >= 1, "
                                "max_components >= 0, brackets >= 0, sweep_shrink > 0");
  }
  components = space.n_kept();
  if (o.max_components > 0) components = std::min(components, o.max_components);
  fib[0] = 1;
  fib[1] = 1;
  for (std::size_t k = 2; k < fib.size(); ++k) fib[k] = fib[k - 1] + fib[k - 2];
}

FibonacciIk::FibonacciIk(const BodyModel& model, const PoseSpace& space, const IkOptions& options)
    : objective_(model, space, options.weights),
      trial_(Eigen::VectorXd::Zero(model.nq())),
      rotation_(Eigen::VectorXd::Zero(model.nv())),
      hinges_(Eigen::VectorXd::Zero(space.n_dof())),
      z_(Eigen::VectorXd::Zero(space.n_kept())) {}

double FibonacciIk::score() {
  ++evaluations_;
  objective_.evaluate(trial_);
  translation_ = objective_.best_translation();
  return objective_.cost_translated(translation_);
}

template <typename Apply>
void FibonacciIk::search(const FibonacciModel& fm, double half_width, Apply apply,
                         Eigen::VectorXd& q, double& cost) {
  if (!(half_width > 0)) return;
  const int n = fm.options.evaluations;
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
  double x1 = a + fm.fib[n - 2] / fm.fib[n] * (b - a);
  double x2 = a + fm.fib[n - 1] / fm.fib[n] * (b - a);
  double f1 = eval(x1);
  double f2 = eval(x2);
  for (int k = n; k > 2; --k) {
    // the last step would repeat the kept point: offset it by a small fraction of the interval
    const double offset = k == 3 ? 1e-3 * (b - a) : 0.0;
    if (f1 <= f2) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = a + fm.fib[k - 3] / fm.fib[k - 1] * (b - a) - offset;
      f1 = eval(x1);
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + fm.fib[k - 2] / fm.fib[k - 1] * (b - a) + offset;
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

double FibonacciIk::solve(const FibonacciModel& fm, const IkTargets& targets,
                          const Eigen::VectorXd& q_prev, Eigen::VectorXd& q) {
  objective_.set_frame(targets, q_prev);
  evaluations_ = 0;
  const BodyModel& model = objective_.model();
  const PoseSpace& space = objective_.space();
  const std::vector<int>& hinge_qpos = objective_.space_qpos();
  const int root_qpos = objective_.root_qpos();
  const int root_dof = objective_.root_dof();

  if (fm.options.project_warm_start) {
    project_pose_onto_space(space, hinge_qpos, q, hinges_, z_);
  }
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
  for (int sweep = 0; sweep < fm.options.sweeps; ++sweep) {
    for (component = 0; component < fm.components; ++component) {
      const double sigma = std::sqrt(std::max(space.variance(component), 0.0));
      search(fm, fm.options.bracket_sigmas * sigma * scale, along_component, q, cost);
    }
    for (axis = 0; axis < 3; ++axis) {
      search(fm, fm.options.orientation_bracket * scale, about_axis, q, cost);
    }
    scale *= fm.options.sweep_shrink;
  }
  return cost;
}

}  // namespace forcecap
