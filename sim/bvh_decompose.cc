// Decomposing a humanoid body's rotation into its hinge angles for the BVH retargeting
// (method: docs/bvh.md, "Retargeting", step 5).
#include <algorithm>
#include <cmath>
#include <vector>

#include "sim/bvh_rig.h"

namespace forcecap::bvh_detail {

double wrap(double a) {
  while (a > kPi) a -= 2 * kPi;
  while (a <= -kPi) a += 2 * kPi;
  return a;
}

namespace {

// how far angles leave the body's joint ranges, summed (rad)
double limit_violation(const mjModel* m, const RigBody& body, const std::vector<double>& q) {
  double v = 0;
  for (size_t i = 0; i < q.size(); ++i) {
    const int j = body.hinges[i];
    if (!m->jnt_limited[j]) continue;
    v += std::max(0.0, m->jnt_range[2 * j] - q[i]) + std::max(0.0, q[i] - m->jnt_range[2 * j + 1]);
  }
  return v;
}

// the angle in [lo, hi] that maximizes A cos(x) + B sin(x): the free optimum, else an end
double best_in(double a_cos, double b_sin, double lo, double hi) {
  const double x = std::atan2(b_sin, a_cos);
  for (const double k : {0.0, 2 * kPi, -2 * kPi}) {
    if (x + k >= lo && x + k <= hi) return x + k;
  }
  const auto f = [&](double t) { return a_cos * std::cos(t) + b_sin * std::sin(t); };
  return f(lo) >= f(hi) ? lo : hi;
}

// A three-hinge rotation r (in the basis of the hinge axes: r = Rx(q0) Ry(q1) Rz(q2)) that the
// joint ranges cannot reach exactly: the segment's direction matters more than its twist, so the
// first two angles (which alone move a segment along the third axis) are chosen inside their
// ranges to bring the segment closest to its direction, by coordinate ascent from each Euler
// solution, then the third is the twist that best matches what remains.
std::vector<double> direction_first(const Eigen::Matrix3d& r, const Eigen::Matrix3d& basis,
                                    double sign, const RigBody& body, const mjModel* m,
                                    const std::vector<std::vector<double>>& starts) {
  const Eigen::Vector3d h = basis.transpose() * body.rest_dir;
  const Eigen::Vector3d d = r * h;
  const auto range = [&](int i, bool upper) {
    const int j = body.hinges[static_cast<size_t>(i)];
    if (!m->jnt_limited[j]) return upper ? kPi : -kPi;
    return m->jnt_range[2 * j + (upper ? 1 : 0)];
  };
  std::vector<double> best;
  double best_dot = -2;
  for (const std::vector<double>& start : starts) {
    double a = std::clamp(start[0], range(0, false), range(0, true));
    double b = std::clamp(start[1], range(1, false), range(1, true));
    for (int it = 0; it < 6; ++it) {
      const Eigen::Vector3d u = Eigen::AngleAxisd(b, Eigen::Vector3d::UnitY()) * h;
      a = best_in(d.y() * u.y() + d.z() * u.z(), d.z() * u.y() - d.y() * u.z(), range(0, false),
                  range(0, true));
      const Eigen::Vector3d e = Eigen::AngleAxisd(-a, Eigen::Vector3d::UnitX()) * d;
      b = best_in(e.x() * h.x() + e.z() * h.z(), e.x() * h.z() - e.z() * h.x(), range(1, false),
                  range(1, true));
    }
    const Eigen::Matrix3d swing = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()) *
                                  Eigen::AngleAxisd(b, Eigen::Vector3d::UnitY()).toRotationMatrix();
    const double dot = d.dot(swing * h);
    if (dot > best_dot + 1e-12) {
      const Eigen::Matrix3d rest = swing.transpose() * r;
      best = {a, b, sign * std::atan2(rest(1, 0) - rest(0, 1), rest(0, 0) + rest(1, 1))};
      best_dot = dot;
    }
  }
  return best;
}

}  // namespace

std::vector<double> decompose(const Eigen::Matrix3d& l, const RigBody& body, const mjModel* m,
                              const Eigen::VectorXd* prev) {
  const size_t n = body.hinges.size();
  std::vector<double> q(n, 0.0);
  if (n == 1) {
    // the angle about the axis that carries the segment closest to its target direction
    const Eigen::Vector3d& a = body.axes[0];
    const Eigen::Vector3d h = body.rest_dir - a * a.dot(body.rest_dir);
    const Eigen::Vector3d target = l * body.rest_dir;
    const Eigen::Vector3d t = target - a * a.dot(target);
    if (h.norm() > 1e-6 && t.norm() > 1e-6) {
      q[0] = std::atan2(a.dot(h.cross(t)), h.dot(t));
    } else {
      const Eigen::Quaterniond r(l);
      q[0] = 2.0 * std::atan2(a.dot(r.vec()), r.w());
    }
    return q;
  }
  Eigen::Matrix3d basis;
  basis.col(0) = body.axes[0];
  basis.col(1) = body.axes[1];
  basis.col(2) = n == 3 ? body.axes[2] : body.axes[0].cross(body.axes[1]);
  double sign = 1.0;
  if (basis.determinant() < 0) {
    basis.col(2) = -basis.col(2);
    sign = -1.0;
  }
  // l = Rx(q0) Ry(q1) Rz(q2) in the basis of the axes
  const Eigen::Matrix3d r = basis.transpose() * l * basis;
  q[1] = std::asin(std::clamp(r(0, 2), -1.0, 1.0));
  q[0] = std::atan2(-r(1, 2), r(2, 2));
  if (n == 2) return q;
  const double c = std::atan2(-r(0, 1), r(0, 0));
  q[2] = sign * c;
  const std::vector<double> alt{wrap(q[0] + kPi), wrap(kPi - q[1]), sign * wrap(c + kPi)};
  const double v = limit_violation(m, body, q);
  const double v_alt = limit_violation(m, body, alt);
  if (v > 1e-9 && v_alt > 1e-9) return direction_first(r, basis, sign, body, m, {q, alt});
  if (v_alt < v - 1e-9) return alt;
  if (v_alt > v + 1e-9 || prev == nullptr) return q;
  double d = 0;
  double d_alt = 0;
  for (size_t i = 0; i < n; ++i) {
    const double p = (*prev)[m->jnt_qposadr[body.hinges[i]]];
    d += std::abs(wrap(q[i] - p));
    d_alt += std::abs(wrap(alt[i] - p));
  }
  return d_alt < d ? alt : q;
}

}  // namespace forcecap::bvh_detail
