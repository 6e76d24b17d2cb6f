#include "recon/arms/board_only.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace forcecap {

namespace {

// a hinge's group weight by its name; the ankles (the inverted pendulum's pivot) are free
double group_weight(const std::string& joint, const BoardOnlyPoseOptions& o) {
  const auto has = [&](const char* part) { return joint.find(part) != std::string::npos; };
  if (has("lumbar") || has("thoracic") || has("neck")) return o.trunk_weight;
  if (has("shoulder") || has("elbow")) return o.arm_weight;
  if (has("hip")) return o.hip_weight;
  if (has("knee")) return o.knee_weight;
  if (has("ankle_y")) return o.ankle_weight;
  return 0.0;
}

}  // namespace

void set_hanging_arms(const BodyModel& body, double shoulder_abduction_rad, double elbow_flexion_rad,
                      Eigen::VectorXd& q) {
  if (q.size() != body.nq()) {
    throw std::invalid_argument("set_hanging_arms: pose of size " + std::to_string(q.size()) +
                                ", the body needs " + std::to_string(body.nq()));
  }
  // left abduction is +x, right -x (the T-pose is +-pi/2); elbow flexion is negative on both sides
  const std::array<const char*, 2> side = {"l", "r"};
  for (int s = 0; s < 2; ++s) {
    const double sign = s == 0 ? 1.0 : -1.0;
    const std::string p = side[static_cast<std::size_t>(s)];
    q(body.qpos_index(p + "shoulder_x")) = sign * shoulder_abduction_rad;
    q(body.qpos_index(p + "shoulder_y")) = 0;
    q(body.qpos_index(p + "shoulder_z")) = 0;
    q(body.qpos_index(p + "elbow")) = -elbow_flexion_rad;
  }
}

StancePrior board_only_stance(const BodyModel& body, const BoardOnlyPoseOptions& o) {
  for (const double v : {o.trunk_weight, o.arm_weight, o.hip_weight, o.knee_weight, o.ankle_weight,
                         o.shoulder_abduction_rad, o.elbow_flexion_rad}) {
    if (!(v >= 0) || !std::isfinite(v)) {
      throw std::invalid_argument("BoardOnlyPoseOptions: weights and angles must be finite and >= 0");
    }
  }
  StancePrior prior;
  prior.rest = Eigen::VectorXd::Zero(body.nq());
  prior.rest(body.qpos_index("root") + 3) = 1.0;  // identity orientation (the root is unweighted)
  set_hanging_arms(body, o.shoulder_abduction_rad, o.elbow_flexion_rad, prior.rest);
  prior.weight = Eigen::VectorXd::Zero(body.nv());
  const mjModel* m = body.model();
  const Eigen::VectorXi hinge_qpos = dof_limits(body).dof_qpos;
  for (int dof = 0; dof < body.nv(); ++dof) {
    if (hinge_qpos(dof) < 0) continue;
    const char* name = mj_id2name(m, mjOBJ_JOINT, m->dof_jntid[dof]);
    if (name != nullptr) prior.weight(dof) = group_weight(name, o);
  }
  return prior;
}

namespace {

int required_id(const mjModel* m, mjtObj type, const char* name) {
  const int id = mj_name2id(m, type, name);
  if (id < 0) throw std::invalid_argument(std::string("AnkleLeanModel: the body has no '") + name + "'");
  return id;
}

}  // namespace

AnkleLeanModel::AnkleLeanModel(const BodyModel& body) {
  const mjModel* m = body.model();
  ankle_qpos_ = {body.qpos_index("lankle_y"), body.qpos_index("rankle_y")};
  ankle_site_ = {required_id(m, mjOBJ_SITE, "kin_lfoot"), required_id(m, mjOBJ_SITE, "kin_rfoot")};
  foot_site_ = {required_id(m, mjOBJ_SITE, "lheel"), required_id(m, mjOBJ_SITE, "ltoe"),
                required_id(m, mjOBJ_SITE, "rheel"), required_id(m, mjOBJ_SITE, "rtoe")};
  foot_body_ = {required_id(m, mjOBJ_BODY, "lfoot"), required_id(m, mjOBJ_BODY, "rfoot")};
  for (const int b : foot_body_) feet_mass_ += m->body_mass[b];
}

double AnkleLeanModel::lean_of(const BodyModel& body, const BodyData& data, const Eigen::Vector3d& shift) const {
  const mjModel* m = body.model();
  const mjData* d = data.d;
  const auto site = [&](int id) { return Eigen::Vector3d(d->site_xpos + 3 * id); };
  const Eigen::Vector3d ankles = 0.5 * (site(ankle_site_[0]) + site(ankle_site_[1]));
  Eigen::Vector3d forward = site(foot_site_[1]) - site(foot_site_[0]) + site(foot_site_[3]) - site(foot_site_[2]);
  forward.z() = 0;
  // the COM of the body above the ankles, moved as the whole-body COM moves by shift
  const double mass = body.mass();
  Eigen::Vector3d moment = mass * (com(body, data) + shift);
  for (const int b : foot_body_) moment -= m->body_mass[b] * Eigen::Vector3d(d->xipos + 3 * b);
  const Eigen::Vector3d offset = moment / (mass - feet_mass_) - ankles;
  return std::atan2(offset.dot(forward.normalized()), offset.z());
}

double AnkleLeanModel::lean(const BodyModel& body, BodyData& data, const Eigen::VectorXd& q) const {
  set_state(body, data, q);
  return lean_of(body, data, Eigen::Vector3d::Zero());
}

void AnkleLeanModel::set_rest(const BodyModel& body, BodyData& data, const Eigen::VectorXd& q,
                              const Eigen::Vector3d& com_target, Eigen::VectorXd& rest) const {
  set_state(body, data, q);
  const double now = lean_of(body, data, Eigen::Vector3d::Zero());
  const double wanted = lean_of(body, data, com_target - com(body, data));
  const double change = std::clamp(wanted - now, -max_change_rad, max_change_rad);
  for (const int i : ankle_qpos_) rest(i) = q(i) - change;
}

}  // namespace forcecap
