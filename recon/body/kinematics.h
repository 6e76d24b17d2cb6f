// Kinematics of the humanoid over MuJoCo: a const BodyModel (the compiled body, alone or inside a
// bigger scene such as sim/'s boards and floor) and a BodyData holding every intermediate result,
// sized once. The free functions below allocate nothing per call.
//
// Vectors qpos and qvel are always the full vectors of the underlying mjModel (nq(), nv()); in the
// standalone model these are the humanoid's root + hinges, in a scene they may hold more. Jacobians
// are row-major 3 x nv (or 6 x nv) matrices, MuJoCo's own layout; columns of DOFs outside the
// humanoid are zero.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <mujoco/mujoco.h>

#include "recon/body/humanoid.h"

namespace forcecap {

// Row-major 3 x nv Jacobian (MuJoCo layout).
using Jacobian3 = Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>;
// Row-major 6 x nv matrix: rows 0..2 linear, rows 3..5 angular.
using Jacobian6 = Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::RowMajor>;

// The compiled body: owning (compiled from standalone_mjcf) or a view into an external scene.
class BodyModel {
 public:
  // Compiles standalone_mjcf(humanoid) from memory. Throws std::runtime_error with MuJoCo's error
  // text when compilation fails.
  explicit BodyModel(const Humanoid& humanoid);
  // Wraps an external model that contains the humanoid's bodies (not owned; it must outlive this
  // object). Throws std::invalid_argument when the model has no "pelvis" body.
  BodyModel(const mjModel* external, const Humanoid& humanoid);
  ~BodyModel();
  BodyModel(const BodyModel&) = delete;
  BodyModel& operator=(const BodyModel&) = delete;
  BodyModel(BodyModel&& other) noexcept;
  BodyModel& operator=(BodyModel&&) = delete;

  // The underlying MuJoCo model.
  const mjModel* model() const { return model_; }
  // Sizes of the full qpos and qvel of the underlying model.
  int nq() const { return model_->nq; }
  int nv() const { return model_->nv; }
  // Body id of the pelvis (the humanoid's root).
  int root_body() const { return root_; }
  // Site id by name. Throws std::invalid_argument on an unknown name.
  int site(const char* name) const;
  // First qpos address of a joint ("root" or a hinge name). Throws std::invalid_argument.
  int qpos_index(const std::string& joint) const;
  // First DOF address of a joint ("root" or a hinge name). Throws std::invalid_argument.
  int dof_index(const std::string& joint) const;
  // Total mass of the humanoid (the pelvis subtree), kg.
  double mass() const { return mass_; }
  // The humanoid this model was built from.
  const Humanoid& humanoid() const { return humanoid_; }
  // Body ids of the pelvis subtree, the pelvis first.
  const std::vector<int>& bodies() const { return bodies_; }

 private:
  void index();

  mjModel* owned_ = nullptr;
  const mjModel* model_ = nullptr;
  Humanoid humanoid_;
  int root_ = -1;
  double mass_ = 0;
  std::vector<int> bodies_;
};

// The mutable state: an mjData and Jacobian scratch, sized once for one BodyModel.
class BodyData {
 public:
  // Allocates the mjData for the model; the model must outlive this object.
  explicit BodyData(const BodyModel& model);
  ~BodyData();
  BodyData(const BodyData&) = delete;
  BodyData& operator=(const BodyData&) = delete;
  BodyData(BodyData&& other) noexcept;
  BodyData& operator=(BodyData&&) = delete;

  // MuJoCo's data; set_state fills its positions, COM quantities and (with qvel) velocities.
  mjData* d = nullptr;
};

// Sets qpos (size nq) and runs mj_kinematics and mj_comPos. Throws std::invalid_argument on a size
// mismatch.
void set_state(const BodyModel& model, BodyData& data, const Eigen::Ref<const Eigen::VectorXd>& qpos);
// Same, then sets qvel (size nv) and runs mj_comVel and mj_subtreeVel, so that the momenta below
// are valid.
void set_state(const BodyModel& model, BodyData& data, const Eigen::Ref<const Eigen::VectorXd>& qpos,
               const Eigen::Ref<const Eigen::VectorXd>& qvel);

// Centre of mass of the humanoid, world frame, m (after set_state).
Eigen::Vector3d com(const BodyModel& model, const BodyData& data);
// Linear momentum, kg m/s: mass times the COM velocity (after set_state with qvel).
Eigen::Vector3d linear_momentum(const BodyModel& model, const BodyData& data);
// Angular momentum about the COM, kg m^2/s (after set_state with qvel).
Eigen::Vector3d angular_momentum(const BodyModel& model, const BodyData& data);
// World position of a site, m (after set_state).
Eigen::Vector3d site_position(const BodyModel& model, const BodyData& data, int site);

// Jacobian of the COM position: dc = J qvel. Resized to 3 x nv if needed (no allocation when
// already sized).
void com_jacobian(const BodyModel& model, BodyData& data, Jacobian3& jac);
// Translational (and, when jacr is given, rotational) Jacobian of a site.
void site_jacobian(const BodyModel& model, const BodyData& data, int site, Jacobian3& jacp,
                   Jacobian3* jacr = nullptr);
// Centroidal momentum matrix A (6 x nv): [p; l] = A qvel, p linear momentum, l angular momentum
// about the COM. Its linear rows are the mass times the COM Jacobian. Needs set_state
// (positions); resized if needed. Uses mjData's crb (composite inertias) as scratch.
void centroidal_momentum_matrix(const BodyModel& model, BodyData& data, Jacobian6& a);

// out_v = q1 - q0 as a velocity over unit time (mj_differentiatePos); out_v has size nv.
void qpos_difference(const BodyModel& model, const Eigen::Ref<const Eigen::VectorXd>& q1,
                     const Eigen::Ref<const Eigen::VectorXd>& q0, Eigen::Ref<Eigen::VectorXd> out_v);
// qpos <- qpos + v dt on the configuration manifold (mj_integratePos; quaternions normalized).
void qpos_integrate(const BodyModel& model, Eigen::Ref<Eigen::VectorXd> qpos,
                    const Eigen::Ref<const Eigen::VectorXd>& v, double dt = 1.0);

}  // namespace forcecap
