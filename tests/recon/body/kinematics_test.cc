#include "recon/body/kinematics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "tests/recon/alloc_counter.h"

namespace forcecap {
namespace {

using Eigen::Vector3d;
using Eigen::VectorXd;
using RowMatrix3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

constexpr double kStep = 1e-6;  // central difference step

Vector3d vec3(const mjtNum* p) { return Vector3d(p[0], p[1], p[2]); }
Eigen::Matrix3d mat3(const mjtNum* p) { return Eigen::Map<const RowMatrix3>(p); }

// angular velocity from R(t - h) and R(t + h): [w]x = dR/dt R^T
Vector3d angular_velocity(const Eigen::Matrix3d& minus, const Eigen::Matrix3d& plus,
                          const Eigen::Matrix3d& r, double h) {
  const Eigen::Matrix3d w = (plus - minus) / (2 * h) * r.transpose();
  return Vector3d(w(2, 1) - w(1, 2), w(0, 2) - w(2, 0), w(1, 0) - w(0, 1)) / 2;
}

// a random pose within the joint limits and a random velocity, for any model holding the body
void random_state(const BodyModel& bm, std::mt19937_64& rng, VectorXd& q, VectorXd& v) {
  const mjModel* m = bm.model();
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  q = Eigen::Map<const VectorXd>(m->qpos0, m->nq);
  for (int j = 0; j < m->njnt; ++j) {
    const int a = m->jnt_qposadr[j];
    if (m->jnt_type[j] == mjJNT_FREE) {
      for (int k = 0; k < 3; ++k) q[a + k] += 0.1 * unit(rng);
      Eigen::Vector4d quat(normal(rng), normal(rng), normal(rng), normal(rng));
      q.segment<4>(a + 3) = quat.normalized();
    } else {
      const double lo = std::max(m->jnt_range[2 * j], -0.8);
      const double hi = std::min(m->jnt_range[2 * j + 1], 0.8);
      q[a] = lo + (hi - lo) * (0.5 + 0.5 * unit(rng));
    }
  }
  v.resize(m->nv);
  for (int i = 0; i < m->nv; ++i) v[i] = normal(rng);
}

class Kinematics : public ::testing::Test {
 protected:
  Kinematics() : humanoid(make_humanoid({1.75, 70.0, Sex::kMale})), model(humanoid), data(model) {
    std::mt19937_64 rng(20260101);
    random_state(model, rng, q, v);
  }

  // qpos displaced along a velocity direction
  VectorXd moved(const VectorXd& dir, double h) const {
    VectorXd out = q;
    qpos_integrate(model, out, dir, h);
    return out;
  }

  Humanoid humanoid;
  BodyModel model;
  BodyData data;
  VectorXd q;
  VectorXd v;
};

TEST_F(Kinematics, ComIsTheMassWeightedBodyComs) {
  set_state(model, data, q);
  const mjModel* m = model.model();
  Vector3d sum = Vector3d::Zero();
  double mass = 0;
  for (int b = 1; b < m->nbody; ++b) {
    sum += m->body_mass[b] * vec3(data.d->xipos + 3 * b);
    mass += m->body_mass[b];
  }
  EXPECT_NEAR(mass, 70.0, 1e-9);
  EXPECT_NEAR(model.mass(), 70.0, 1e-9);
  EXPECT_LT((com(model, data) - sum / mass).norm(), 1e-12);
}

TEST_F(Kinematics, LinearMomentumIsMassTimesComVelocity) {
  set_state(model, data, moved(v, kStep));
  const Vector3d plus = com(model, data);
  set_state(model, data, moved(v, -kStep));
  const Vector3d minus = com(model, data);
  set_state(model, data, q, v);
  const Vector3d fd = model.mass() * (plus - minus) / (2 * kStep);
  const double residual = (linear_momentum(model, data) - fd).norm();
  std::printf("linear momentum residual %.3g kg m/s (|p| %.3g)\n", residual, fd.norm());
  EXPECT_LT(residual, 1e-8 * std::max(1.0, fd.norm()));
}

TEST_F(Kinematics, AngularMomentumIsTheSumOverBodies) {
  const mjModel* m = model.model();
  const int nb = m->nbody;
  std::vector<Vector3d> x_minus(nb), x_plus(nb);
  std::vector<Eigen::Matrix3d> r_minus(nb), r_plus(nb);
  set_state(model, data, moved(v, -kStep));
  for (int b = 1; b < nb; ++b) {
    x_minus[b] = vec3(data.d->xipos + 3 * b);
    r_minus[b] = mat3(data.d->ximat + 9 * b);
  }
  set_state(model, data, moved(v, kStep));
  for (int b = 1; b < nb; ++b) {
    x_plus[b] = vec3(data.d->xipos + 3 * b);
    r_plus[b] = mat3(data.d->ximat + 9 * b);
  }
  set_state(model, data, q, v);
  const Vector3d c = com(model, data);
  Vector3d l = Vector3d::Zero();
  for (int b = 1; b < nb; ++b) {
    const Vector3d x = vec3(data.d->xipos + 3 * b);
    const Eigen::Matrix3d r = mat3(data.d->ximat + 9 * b);
    const Vector3d vel = (x_plus[b] - x_minus[b]) / (2 * kStep);
    const Vector3d w = angular_velocity(r_minus[b], r_plus[b], r, kStep);
    const Eigen::Matrix3d inertia = r * vec3(m->body_inertia + 3 * b).asDiagonal() * r.transpose();
    l += m->body_mass[b] * (x - c).cross(vel) + inertia * w;
  }
  const double residual = (angular_momentum(model, data) - l).norm();
  std::printf("angular momentum residual %.3g kg m^2/s (|L| %.3g)\n", residual, l.norm());
  EXPECT_LT(residual, 1e-8 * std::max(1.0, l.norm()));
}

TEST_F(Kinematics, ComJacobianMatchesFiniteDifferences) {
  set_state(model, data, q);
  Jacobian3 jac;
  com_jacobian(model, data, jac);
  ASSERT_EQ(jac.cols(), model.nv());
  double worst = 0;
  for (int j = 0; j < model.nv(); ++j) {
    const VectorXd e = VectorXd::Unit(model.nv(), j);
    set_state(model, data, moved(e, kStep));
    const Vector3d plus = com(model, data);
    set_state(model, data, moved(e, -kStep));
    const Vector3d minus = com(model, data);
    worst = std::max(worst, (jac.col(j) - (plus - minus) / (2 * kStep)).norm());
  }
  std::printf("com jacobian worst column residual %.3g m\n", worst);
  EXPECT_LT(worst, 5e-9);
}

TEST_F(Kinematics, SiteJacobiansMatchFiniteDifferences) {
  for (const char* name : {"lhand_move", "rhand_imu", "rfoot", "ltoe", "kin_head"}) {
    const int site = model.site(name);
    set_state(model, data, q);
    Jacobian3 jacp;
    Jacobian3 jacr;
    site_jacobian(model, data, site, jacp, &jacr);
    const Eigen::Matrix3d r = mat3(data.d->site_xmat + 9 * site);
    double worst_p = 0;
    double worst_r = 0;
    for (int j = 0; j < model.nv(); ++j) {
      const VectorXd e = VectorXd::Unit(model.nv(), j);
      set_state(model, data, moved(e, kStep));
      const Vector3d p_plus = site_position(model, data, site);
      const Eigen::Matrix3d r_plus = mat3(data.d->site_xmat + 9 * site);
      set_state(model, data, moved(e, -kStep));
      const Vector3d p_minus = site_position(model, data, site);
      const Eigen::Matrix3d r_minus = mat3(data.d->site_xmat + 9 * site);
      worst_p = std::max(worst_p, (jacp.col(j) - (p_plus - p_minus) / (2 * kStep)).norm());
      worst_r = std::max(worst_r, (jacr.col(j) - angular_velocity(r_minus, r_plus, r, kStep)).norm());
    }
    std::printf("%s jacobian worst residual: translation %.3g, rotation %.3g\n", name, worst_p, worst_r);
    EXPECT_LT(worst_p, 5e-9) << name;
    EXPECT_LT(worst_r, 5e-9) << name;
  }
}

TEST_F(Kinematics, CentroidalMatrixTimesVelocityIsTheMomenta) {
  set_state(model, data, q, v);
  Jacobian6 a;
  centroidal_momentum_matrix(model, data, a);
  const Eigen::Matrix<double, 6, 1> h = a * v;
  const double p_residual = (h.head<3>() - linear_momentum(model, data)).norm();
  const double l_residual = (h.tail<3>() - angular_momentum(model, data)).norm();
  std::printf("centroidal residuals: p %.3g, l %.3g\n", p_residual, l_residual);
  EXPECT_LT(p_residual, 1e-12);
  EXPECT_LT(l_residual, 1e-12);
  // the linear rows are the mass times the COM Jacobian
  Jacobian3 jac;
  com_jacobian(model, data, jac);
  EXPECT_LT((a.topRows<3>() - model.mass() * jac).norm(), 1e-10);
}

TEST_F(Kinematics, DifferenceInvertsIntegration) {
  VectorXd moved_q = q;
  qpos_integrate(model, moved_q, v, 0.3);
  VectorXd back(model.nv());
  qpos_difference(model, moved_q, q, back);
  EXPECT_LT((back - 0.3 * v).norm(), 1e-9);
  // the root quaternion stays unit length
  EXPECT_NEAR(moved_q.segment<4>(3).norm(), 1.0, 1e-12);
}

TEST_F(Kinematics, StepsAllocateNothing) {
  Jacobian3 jac(3, model.nv());
  Jacobian3 jacr(3, model.nv());
  Jacobian6 a(6, model.nv());
  VectorXd dq(model.nv());
  VectorXd q2 = q;
  const int site = model.site("lhand_move");
  // the counter sees an ordinary heap allocation
  const long before_probe = testing::allocation_count();
  void* (*volatile allocate)(std::size_t) = std::malloc;
  void* probe = allocate(64);
  const long probe_count = testing::allocation_count() - before_probe;
  std::free(probe);
  ASSERT_GE(probe_count, 1);
  const long before = testing::allocation_count();
  set_state(model, data, q, v);
  const Vector3d sum = com(model, data) + linear_momentum(model, data) + angular_momentum(model, data) +
                       site_position(model, data, site);
  com_jacobian(model, data, jac);
  site_jacobian(model, data, site, jac, &jacr);
  centroidal_momentum_matrix(model, data, a);
  qpos_integrate(model, q2, v, 0.01);
  qpos_difference(model, q2, q, dq);
  EXPECT_EQ(testing::allocation_count() - before, 0);
  EXPECT_TRUE(sum.allFinite());
}

TEST_F(Kinematics, BadInputThrows) {
  EXPECT_THROW(model.site("no_such_site"), std::invalid_argument);
  EXPECT_THROW(model.qpos_index("no_such_joint"), std::invalid_argument);
  EXPECT_THROW(model.dof_index("no_such_joint"), std::invalid_argument);
  EXPECT_THROW(set_state(model, data, VectorXd::Zero(3)), std::invalid_argument);
  EXPECT_THROW(set_state(model, data, q, VectorXd::Zero(3)), std::invalid_argument);
  EXPECT_EQ(model.qpos_index("root"), 0);
  EXPECT_EQ(model.qpos_index("lknee"), 7 + 20);
  EXPECT_EQ(model.dof_index("lknee"), 6 + 20);
}

// compiles a scene string the way sim/ does, through a virtual file system
mjModel* load_scene(const std::string& xml) {
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  mj_makeEmptyFileVFS(vfs.get(), "scene.xml", static_cast<int>(xml.size()));
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), "scene.xml")], xml.data(), xml.size());
  char error[1024] = "";
  mjModel* m = mj_loadXML("scene.xml", vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  EXPECT_NE(m, nullptr) << error;
  return m;
}

TEST(KinematicsScene, ExternalModelGivesTheSameQuantities) {
  const Humanoid h = make_humanoid({1.62, 58.0, Sex::kFemale});
  // a free ball before the humanoid shifts every qpos and dof address; a floor and a board add geoms
  const std::string xml = std::string("<mujoco><compiler angle=\"radian\"/><worldbody>") +
                          "<geom name=\"floor\" type=\"plane\" size=\"5 5 0.1\"/>" +
                          "<body name=\"ball\" pos=\"1 0 1\"><freejoint name=\"ball\"/>"
                          "<geom type=\"sphere\" size=\"0.1\" mass=\"2\"/></body>" +
                          "<body name=\"board\" pos=\"0 0.2 0.02\"><geom type=\"box\" size=\"0.25 0.15 0.02\"/></body>" +
                          h.body_xml + "</worldbody></mujoco>";
  mjModel* scene = load_scene(xml);
  ASSERT_NE(scene, nullptr);
  {
    const BodyModel alone(h);
    const BodyModel inside(scene, h);
    BodyData alone_data(alone);
    BodyData inside_data(inside);
    EXPECT_NEAR(inside.mass(), 58.0, 1e-9);
    EXPECT_EQ(inside.qpos_index("root"), 7);
    EXPECT_EQ(inside.dof_index("root"), 6);
    EXPECT_EQ(inside.bodies().size(), alone.bodies().size());

    std::mt19937_64 rng(99);
    VectorXd q;
    VectorXd v;
    random_state(alone, rng, q, v);
    VectorXd qs(inside.nq());
    VectorXd vs(inside.nv());
    qs.head<7>() << 1, 0, 1, 1, 0, 0, 0;
    qs.tail(alone.nq()) = q;
    vs.head<6>().setConstant(3.0);
    vs.tail(alone.nv()) = v;
    set_state(alone, alone_data, q, v);
    set_state(inside, inside_data, qs, vs);
    EXPECT_LT((com(alone, alone_data) - com(inside, inside_data)).norm(), 1e-12);
    EXPECT_LT((linear_momentum(alone, alone_data) - linear_momentum(inside, inside_data)).norm(), 1e-10);
    EXPECT_LT((angular_momentum(alone, alone_data) - angular_momentum(inside, inside_data)).norm(), 1e-10);
    const int site = inside.site("rhand_move");
    EXPECT_LT((site_position(alone, alone_data, alone.site("rhand_move")) -
               site_position(inside, inside_data, site)).norm(), 1e-12);

    // the ball's columns are zero, the humanoid's equal the standalone matrix
    Jacobian6 a_alone;
    Jacobian6 a_inside;
    centroidal_momentum_matrix(alone, alone_data, a_alone);
    centroidal_momentum_matrix(inside, inside_data, a_inside);
    EXPECT_EQ(a_inside.leftCols<6>().norm(), 0.0);
    EXPECT_LT((a_inside.rightCols(alone.nv()) - a_alone).norm(), 1e-10);
    Jacobian3 j_inside;
    com_jacobian(inside, inside_data, j_inside);
    EXPECT_LT(j_inside.leftCols<6>().norm(), 1e-15);
    EXPECT_LT((inside.mass() * j_inside - a_inside.topRows<3>()).norm(), 1e-10);
  }
  mj_deleteModel(scene);
}

TEST(KinematicsScene, ModelWithoutPelvisThrows) {
  mjModel* scene = load_scene("<mujoco><worldbody><body name=\"box\"><geom type=\"box\" size=\"1 1 1\"/></body></worldbody></mujoco>");
  ASSERT_NE(scene, nullptr);
  EXPECT_THROW((void)BodyModel(scene, make_humanoid({})), std::invalid_argument);
  mj_deleteModel(scene);
}

}  // namespace
}  // namespace forcecap
