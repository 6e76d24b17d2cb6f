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

Eigen::Vector3d vec3(const mjtNum* p) { return Eigen::Vector3d(p[0], p[1], p[2]); }

// res = I v for a spatial inertia in MuJoCo's 10-number layout (the inertia about the frame's
// origin: xx, yy, zz, xy, xz, yz; then the mass times the COM offset, x, y, z; then the mass) and
// a motion v = [angular; linear velocity of the origin]: res = [angular momentum about the
// origin; linear momentum]. What MuJoCo's internal mju_mulInertVec does (not in its public API).
void inertia_times_motion(const mjtNum* i, const mjtNum* v, mjtNum* res) {
  res[0] = i[0] * v[0] + i[3] * v[1] + i[4] * v[2] - i[8] * v[4] + i[7] * v[5];
  res[1] = i[3] * v[0] + i[1] * v[1] + i[5] * v[2] + i[8] * v[3] - i[6] * v[5];
  res[2] = i[4] * v[0] + i[5] * v[1] + i[2] * v[2] - i[7] * v[3] + i[6] * v[4];
  res[3] = i[8] * v[1] - i[7] * v[2] + i[9] * v[3];
  res[4] = i[6] * v[2] - i[8] * v[0] + i[9] * v[4];
  res[5] = i[7] * v[0] - i[6] * v[1] + i[9] * v[5];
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

BodyData::BodyData(const BodyModel& model) : d(mj_makeData(model.model())) {
  if (d == nullptr) throw std::runtime_error("BodyData: mj_makeData failed");
}

BodyData::~BodyData() {
  if (d != nullptr) mj_deleteData(d);
}

BodyData::BodyData(BodyData&& other) noexcept : d(std::exchange(other.d, nullptr)) {}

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
  mjData* d = data.d;
  a.resize(6, model.nv());
  a.setZero();
  // MuJoCo's com-based frame (world axes, origin at the subtree COM of the body's tree root, the
  // pelvis, i.e. the humanoid's COM) holds each body's spatial inertia (cinert) and each DOF's
  // motion axis (cdof) after set_state. The composite inertia of a body's subtree is the sum of
  // its bodies' inertias, accumulated leaf to root into mjData's crb (the values mj_crb would
  // give these bodies; nothing in set_state reads crb). DOF j moving at unit speed moves its
  // body's subtree rigidly about cdof_j, so column j of A is that composite inertia times cdof_j:
  // the subtree's momentum [angular about the COM; linear] in MuJoCo's order, swapped below.
  const std::vector<int>& bodies = model.bodies();
  for (const int b : bodies) mju_copy(d->crb + 10 * b, d->cinert + 10 * b, 10);
  for (auto it = bodies.rbegin(); it + 1 != bodies.rend(); ++it) {
    mju_addTo(d->crb + 10 * m->body_parentid[*it], d->crb + 10 * *it, 10);
  }
  for (const int b : bodies) {
    for (int j = m->body_dofadr[b]; j < m->body_dofadr[b] + m->body_dofnum[b]; ++j) {
      mjtNum h[6];
      inertia_times_motion(d->crb + 10 * b, d->cdof + 6 * j, h);
      for (int k = 0; k < 3; ++k) {
        a(k, j) = h[3 + k];
        a(3 + k, j) = h[k];
      }
    }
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
