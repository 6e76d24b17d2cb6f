// Board statics: contact forces on the plates -> truth force, COP and load-cell corner loads.
#include "sim/board_statics.h"

#include <stdexcept>

#include "recon/contract/board_geometry.h"
#include "sim/scene.h"

namespace forcecap {

BoardStaticsModel make_board_statics(const mjModel* m, const std::array<BoardPose, kNumBoards>& boards,
                                     double sensor_depth_m) {
  if (!(sensor_depth_m >= 0)) throw std::invalid_argument("load-cell depth must be >= 0");
  BoardStaticsModel model;
  model.boards = boards;
  model.sensor_depth_m = sensor_depth_m;
  for (int b = 0; b < kNumBoards; ++b) {
    model.plate_geom[b] = mj_name2id(m, mjOBJ_GEOM, kBoardPlateGeoms[b]);
    if (model.plate_geom[b] < 0) {
      throw std::invalid_argument(std::string("model has no geom ") + kBoardPlateGeoms[b]);
    }
  }
  return model;
}

Eigen::Vector3d contact_force_on_geom(const mjModel* m, const mjData* d, int contact, int geom) {
  // contact frame rows: normal (geom1 -> geom2), then two tangents; the force acts on geom2
  mjtNum local[6];
  mj_contactForce(m, d, contact, local);
  const mjContact& con = d->contact[contact];
  Eigen::Vector3d f = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) {
    f += local[k] * Eigen::Vector3d(con.frame[3 * k], con.frame[3 * k + 1], con.frame[3 * k + 2]);
  }
  return con.geom2 == geom ? f : Eigen::Vector3d(-f);
}

void read_boards(const BoardStaticsModel& model, const mjModel* m, const mjData* d,
                 std::array<BoardReading, kNumBoards>* out) {
  // per board: force sums and the first moments that locate the COP (board frame, top at z = 0)
  std::array<Eigen::Vector3d, kNumBoards> force;
  std::array<Eigen::Vector2d, kNumBoards> surface_moment, cell_moment;
  std::array<int, kNumBoards> count{};
  for (int b = 0; b < kNumBoards; ++b) {
    force[b].setZero();
    surface_moment[b].setZero();
    cell_moment[b].setZero();
  }
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& con = d->contact[i];
    for (int b = 0; b < kNumBoards; ++b) {
      const int plate = model.plate_geom[b];
      if (con.geom1 != plate && con.geom2 != plate) continue;
      // force of the plate on the other body, in the board frame
      const int other = con.geom1 == plate ? con.geom2 : con.geom1;
      const Eigen::Vector3d f_world = contact_force_on_geom(m, d, i, other);
      const Eigen::Matrix3d r = board_rotation(model.boards[b]);
      const Eigen::Vector3d f = r.transpose() * f_world;
      const Eigen::Vector3d p =
          world_to_board(model.boards[b], Eigen::Vector3d(con.pos[0], con.pos[1],
                                                          con.pos[2] - kBoardSurfaceHeight));
      force[b] += f_world;
      // first moment of the vertical load: sum p f_z - (p_z + depth) f_h, at the surface and at
      // the load-cell plane (moment balance of the plate about each plane)
      surface_moment[b] += p.head<2>() * f.z() - p.z() * f.head<2>();
      cell_moment[b] += p.head<2>() * f.z() - (p.z() + model.sensor_depth_m) * f.head<2>();
      ++count[b];
    }
  }
  for (int b = 0; b < kNumBoards; ++b) {
    BoardReading& r = (*out)[b];
    r.force = force[b];
    r.vertical = force[b].z();
    r.contacts = count[b];
    if (r.vertical > 0) {
      r.cop = surface_moment[b] / r.vertical;
      r.measured_cop = cell_moment[b] / r.vertical;
      r.corners = corner_loads_from_cop(r.vertical, r.measured_cop);
    } else {
      r.cop.setZero();
      r.measured_cop.setZero();
      r.corners = {0, 0, 0, 0};
    }
  }
}

ContactWrench tree_contact_wrench(const mjModel* m, const mjData* d, int root_body,
                                  const Eigen::Vector3d& point) {
  ContactWrench w;
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& con = d->contact[i];
    const bool in1 = m->body_rootid[m->geom_bodyid[con.geom1]] == root_body;
    const bool in2 = m->body_rootid[m->geom_bodyid[con.geom2]] == root_body;
    if (in1 == in2) continue;
    const Eigen::Vector3d f = contact_force_on_geom(m, d, i, in1 ? con.geom1 : con.geom2);
    const Eigen::Vector3d p(con.pos[0], con.pos[1], con.pos[2]);
    w.force += f;
    w.moment += (p - point).cross(f);
  }
  return w;
}

}  // namespace forcecap
