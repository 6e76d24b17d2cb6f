#include "recon/body/kinematics.h"

#include <array>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <utility>

#include <Eigen/Geometry>

#include "recon/body/mjcf.h"

namespace forcecap {
namespace {

using RowMatrix3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

Eigen::Vector3d vec3(const mjtNum* p) { return Eigen::Vector3d(p[0], p[1], p[2]); }

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

// compiles the body's MJCF (recon/body/mjcf.h)
mjModel* compile(const std::string& xml) {
  std::string error;
  mjModel* m = compile_mjcf(xml, "forcecap_humanoid.xml", &error);
  if (m == nullptr) throw std::runtime_error("humanoid MJCF: " + error);
  return m;
}

int joint_id(const mjModel* m, const std::string& joint) {
  const int id = mj_name2id(m, mjOBJ_JOINT, joint.c_str());
  if (id < 0) throw std::invalid_argument("unknown joint '" + joint + "'");
  return id;
}

void check_size(Eigen::Index got, int want, const char* what) {
  if (got != want) {
    throw std::invalid_argument(std::string(what) + " has size " + std::to_string(got) +
                                ", the model needs " + std::to_string(want));
  }
}

}  // namespace

BodyModel::BodyModel(const Humanoid& humanoid)
    : owned_(compile(standalone_mjcf(humanoid))), model_(owned_), humanoid_(humanoid) {
  index();
}

BodyModel::BodyModel(const mjModel* external, const Humanoid& humanoid)
    : model_(external), humanoid_(humanoid) {
  if (external == nullptr) throw std::invalid_argument("BodyModel: null mjModel");
  index();
}

BodyModel::~BodyModel() {
  if (owned_ != nullptr) mj_deleteModel(owned_);
}

BodyModel::BodyModel(BodyModel&& other) noexcept
    : owned_(std::exchange(other.owned_, nullptr)),
      model_(other.model_),
      humanoid_(std::move(other.humanoid_)),
      root_(other.root_),
      mass_(other.mass_),
      bodies_(std::move(other.bodies_)) {}

void BodyModel::index() {
  root_ = mj_name2id(model_, mjOBJ_BODY, "pelvis");
  if (root_ < 0) throw std::invalid_argument("BodyModel: the model has no body named 'pelvis'");
  mass_ = model_->body_subtreemass[root_];
  // bodies are numbered depth first, so the subtree follows the root contiguously
  bodies_.clear();
  for (int b = root_; b < model_->nbody; ++b) {
    int a = b;
    while (a > root_) a = model_->body_parentid[a];
    if (a == root_) bodies_.push_back(b);
  }
}

int BodyModel::site(const char* name) const {
  const int id = mj_name2id(model_, mjOBJ_SITE, name);
  if (id < 0) throw std::invalid_argument(std::string("unknown site '") + name + "'");
  return id;
}

int BodyModel::qpos_index(const std::string& joint) const {
  return model_->jnt_qposadr[joint_id(model_, joint)];
}

int BodyModel::dof_index(const std::string& joint) const {
  return model_->jnt_dofadr[joint_id(model_, joint)];
}

BodyData::BodyData(const BodyModel& model)
    : d(mj_makeData(model.model())), jacp(3, model.nv()), jacr(3, model.nv()) {
  if (d == nullptr) throw std::runtime_error("BodyData: mj_makeData failed");
}

BodyData::~BodyData() {
  if (d != nullptr) mj_deleteData(d);
}

BodyData::BodyData(BodyData&& other) noexcept
    : d(std::exchange(other.d, nullptr)), jacp(std::move(other.jacp)), jacr(std::move(other.jacr)) {}

void set_state(const BodyModel& model, BodyData& data, const Eigen::Ref<const Eigen::VectorXd>& qpos) {
  check_size(qpos.size(), model.nq(), "qpos");
  const mjModel* m = model.model();
  std::memcpy(data.d->qpos, qpos.data(), sizeof(mjtNum) * m->nq);
  // positions, then COM frames and subtree COMs
  mj_kinematics(m, data.d);
  mj_comPos(m, data.d);
}

void set_state(const BodyModel& model, BodyData& data, const Eigen::Ref<const Eigen::VectorXd>& qpos,
               const Eigen::Ref<const Eigen::VectorXd>& qvel) {
  check_size(qvel.size(), model.nv(), "qvel");
  set_state(model, data, qpos);
  const mjModel* m = model.model();
  std::memcpy(data.d->qvel, qvel.data(), sizeof(mjtNum) * m->nv);
  // body velocities, then subtree linear velocity and angular momentum
  mj_comVel(m, data.d);
  mj_subtreeVel(m, data.d);
}

Eigen::Vector3d com(const BodyModel& model, const BodyData& data) {
  return vec3(data.d->subtree_com + 3 * model.root_body());
}

Eigen::Vector3d linear_momentum(const BodyModel& model, const BodyData& data) {
  return model.mass() * vec3(data.d->subtree_linvel + 3 * model.root_body());
}

Eigen::Vector3d angular_momentum(const BodyModel& model, const BodyData& data) {
  return vec3(data.d->subtree_angmom + 3 * model.root_body());
}

Eigen::Vector3d site_position(const BodyModel& /*model*/, const BodyData& data, int site) {
  return vec3(data.d->site_xpos + 3 * site);
}

void com_jacobian(const BodyModel& model, BodyData& data, Jacobian3& jac) {
  jac.resize(3, model.nv());
  mj_jacSubtreeCom(model.model(), data.d, jac.data(), model.root_body());
}

void site_jacobian(const BodyModel& model, const BodyData& data, int site, Jacobian3& jacp,
                   Jacobian3* jacr) {
  jacp.resize(3, model.nv());
  if (jacr != nullptr) jacr->resize(3, model.nv());
  mj_jacSite(model.model(), data.d, jacp.data(), jacr != nullptr ? jacr->data() : nullptr, site);
}

void centroidal_momentum_matrix(const BodyModel& model, BodyData& data, Jacobian6& a) {
  const mjModel* m = model.model();
  a.resize(6, model.nv());
  a.setZero();
  const Eigen::Vector3d c = com(model, data);
  for (const int b : model.bodies()) {
    const double mb = m->body_mass[b];
    mj_jacBodyCom(m, data.d, data.jacp.data(), data.jacr.data(), b);
    // linear rows: sum of m_i J_i; angular rows: m_i (x_i - c) x J_i + R_i I_i R_i^T Jr_i
    const Eigen::Vector3d r = vec3(data.d->xipos + 3 * b) - c;
    const Eigen::Map<const RowMatrix3> rot(data.d->ximat + 9 * b);
    const Eigen::Matrix3d inertia =
        rot * vec3(m->body_inertia + 3 * b).asDiagonal() * rot.transpose();
    const Eigen::Matrix3d moment = mb * skew(r);
    a.topRows<3>().noalias() += mb * data.jacp;
    a.bottomRows<3>().noalias() += moment * data.jacp;
    a.bottomRows<3>().noalias() += inertia * data.jacr;
  }
}

void qpos_difference(const BodyModel& model, const Eigen::Ref<const Eigen::VectorXd>& q1,
                     const Eigen::Ref<const Eigen::VectorXd>& q0, Eigen::Ref<Eigen::VectorXd> out_v) {
  check_size(q1.size(), model.nq(), "q1");
  check_size(q0.size(), model.nq(), "q0");
  check_size(out_v.size(), model.nv(), "out_v");
  mj_differentiatePos(model.model(), out_v.data(), 1.0, q0.data(), q1.data());
}

void qpos_integrate(const BodyModel& model, Eigen::Ref<Eigen::VectorXd> qpos,
                    const Eigen::Ref<const Eigen::VectorXd>& v, double dt) {
  check_size(qpos.size(), model.nq(), "qpos");
  check_size(v.size(), model.nv(), "v");
  mj_integratePos(model.model(), qpos.data(), v.data(), dt);
}

}  // namespace forcecap
