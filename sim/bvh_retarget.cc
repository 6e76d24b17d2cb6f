// Retargeting a BVH clip to the humanoid: each mapped humanoid segment follows its BVH bone's
// direction, hinge by hinge, from the achieved parent rotation (method: docs/bvh.md).
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "recon/body/mjcf.h"
#include "sim/bvh.h"

namespace forcecap {

namespace {

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};

// the humanoid's MuJoCo model, loaded from its standalone MJCF
std::unique_ptr<mjModel, ModelDeleter> load_humanoid(const Humanoid& humanoid) {
  std::string error;
  mjModel* m = compile_mjcf(standalone_mjcf(humanoid), "humanoid.xml", &error);
  if (m == nullptr) throw std::invalid_argument("retarget_bvh: humanoid model: " + error);
  return std::unique_ptr<mjModel, ModelDeleter>(m);
}

// one body of the humanoid and how it is driven
struct RigBody {
  int parent = -1;            // index in the rig (parents first), -1 for the pelvis
  bool root = false;
  std::vector<int> hinges;    // model joint ids, in the body's order
  std::vector<Eigen::Vector3d> axes;  // their world axes at qpos zero
  Eigen::Vector3d rest_dir = Eigen::Vector3d::UnitZ();  // the segment direction at qpos zero
  int bvh = -1;               // the driving BVH joint, -1 when unmapped
  Eigen::Matrix3d align = Eigen::Matrix3d::Identity();  // humanoid rest -> BVH rest
};

Eigen::Matrix3d axis_rotation(const Eigen::Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis).toRotationMatrix();
}

// angles about the body's hinge axes (applied in order) that best reproduce local rotation l
std::vector<double> decompose(const Eigen::Matrix3d& l, const RigBody& body) {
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
  const Eigen::Matrix3d m = basis.transpose() * l * basis;
  q[1] = std::asin(std::clamp(m(0, 2), -1.0, 1.0));
  q[0] = std::atan2(-m(1, 2), m(2, 2));
  if (n == 3) q[2] = sign * std::atan2(-m(0, 1), m(0, 0));
  return q;
}

bool is_descendant(const BvhClip& clip, int joint, int ancestor) {
  for (int j = clip.joints[static_cast<size_t>(joint)].parent; j >= 0;
       j = clip.joints[static_cast<size_t>(j)].parent) {
    if (j == ancestor) return true;
  }
  return false;
}

std::string group_of(const std::string& joint) {
  if (joint.size() > 2 && joint[joint.size() - 2] == '_') {
    const char c = joint.back();
    if (c == 'x' || c == 'y' || c == 'z') return joint.substr(0, joint.size() - 2);
  }
  return joint;
}

// the BVH joint that drives a humanoid joint group, -1 when unmapped (the root defaults to the
// hierarchy's root)
int mapped_joint(const BvhClip& clip, const JointMap& map, const std::string& group) {
  const JointMapEntry* e = map.find(group);
  if (e == nullptr) return group == "root" ? 0 : -1;
  const int j = clip.find_joint(e->bvh);
  if (j < 0) throw BvhError(map.file, e->line, "no joint '" + e->bvh + "' in " + clip.file);
  if (clip.joints[static_cast<size_t>(j)].end_site) {
    throw BvhError(map.file, e->line, "'" + e->bvh + "' is an End Site");
  }
  return j;
}

// file axes -> world axes: rows are forward, left = up x forward, up
Eigen::Matrix3d file_to_world(const BvhClip& clip, const JointMap& map,
                              const std::vector<Eigen::Isometry3d>& rest) {
  const Eigen::Vector3d up = Eigen::Vector3d::Unit(map.up_axis);
  Eigen::Vector3d forward = Eigen::Vector3d::UnitZ();
  if (map.up_axis == 2) forward = -Eigen::Vector3d::UnitY();
  if (map.forward) {
    forward = *map.forward;
  } else {
    const int lhip = mapped_joint(clip, map, "lhip");
    const int rhip = mapped_joint(clip, map, "rhip");
    if (lhip >= 0 && rhip >= 0) {
      Eigen::Vector3d left = rest[static_cast<size_t>(lhip)].translation() -
                             rest[static_cast<size_t>(rhip)].translation();
      left -= up * up.dot(left);
      if (left.norm() > 1e-9) forward = left.cross(up).normalized();
    }
  }
  Eigen::Matrix3d to_world;
  to_world.row(0) = forward.transpose();
  to_world.row(1) = up.cross(forward).transpose();
  to_world.row(2) = up.transpose();
  return to_world;
}

// the humanoid at qpos zero and how each of its bodies is driven by the clip
struct Rig {
  std::unique_ptr<mjModel, ModelDeleter> model;
  std::unique_ptr<mjData, DataDeleter> data;
  std::vector<RigBody> bodies;          // in model order (parents first)
  std::vector<std::string> group_name;  // the joint group of each body, "" when welded
  std::vector<int> soles;               // the heel and toe sites, or every site when none
  int root_body = -1;

  Eigen::Vector3d xpos(int b) const { return Eigen::Vector3d(data->xpos + 3 * b); }
};

// rig bodies in model order (parents first); welded bodies follow their parent
void find_bodies(const BvhClip& clip, const JointMap& map, Rig& rig) {
  const mjModel* m = rig.model.get();
  const mjData* d = rig.data.get();
  rig.bodies.assign(static_cast<size_t>(m->nbody), RigBody{});
  rig.group_name.assign(static_cast<size_t>(m->nbody), std::string());
  for (int b = 1; b < m->nbody; ++b) {
    RigBody& r = rig.bodies[static_cast<size_t>(b)];
    std::string& group = rig.group_name[static_cast<size_t>(b)];
    r.parent = m->body_parentid[b];
    for (int j = m->body_jntadr[b]; j >= 0 && j < m->body_jntadr[b] + m->body_jntnum[b]; ++j) {
      if (m->jnt_type[j] == mjJNT_FREE) {
        r.root = true;
        group = "root";
      } else if (m->jnt_type[j] == mjJNT_HINGE) {
        r.hinges.push_back(j);
        r.axes.push_back(Eigen::Vector3d(d->xaxis + 3 * j).normalized());
        group = group_of(mj_id2name(m, mjOBJ_JOINT, j));
      } else {
        throw std::invalid_argument("retarget_bvh: humanoid has a ball or slide joint");
      }
    }
    if (r.hinges.size() > 3) throw std::invalid_argument("retarget_bvh: more than 3 hinges");
    if (!group.empty()) r.bvh = mapped_joint(clip, map, group);
  }
}

// the humanoid segment's and the BVH bone's rest directions of mapped body b: a child body
// driven by a descendant of its BVH joint fixes both, else the first child bone, matched to the
// closest child body or site; false when the bone has no length
bool rest_directions(const BvhClip& clip, const std::vector<Eigen::Isometry3d>& rest,
                     const Eigen::Matrix3d& to_world, const Rig& rig, int b, Eigen::Vector3d* bone,
                     Eigen::Vector3d* segment) {
  const mjModel* m = rig.model.get();
  const mjData* d = rig.data.get();
  const RigBody& r = rig.bodies[static_cast<size_t>(b)];
  const Eigen::Vector3d origin = rest[static_cast<size_t>(r.bvh)].translation();
  *bone = Eigen::Vector3d::Zero();
  *segment = Eigen::Vector3d::Zero();
  for (int c = b + 1; c < m->nbody && bone->isZero(); ++c) {
    const RigBody& child = rig.bodies[static_cast<size_t>(c)];
    if (child.parent == b && child.bvh >= 0 && is_descendant(clip, child.bvh, r.bvh)) {
      *bone = to_world * (rest[static_cast<size_t>(child.bvh)].translation() - origin);
      *segment = rig.xpos(c) - rig.xpos(b);
    }
  }
  if (!bone->isZero()) return true;
  for (size_t j = 0; j < clip.joints.size() && bone->isZero(); ++j) {
    if (clip.joints[j].parent == r.bvh) *bone = to_world * clip.joints[j].offset;
  }
  if (bone->norm() < 1e-12) return false;
  double best = -2.0;
  const auto consider = [&](const Eigen::Vector3d& v) {
    if (v.norm() < 0.02) return;
    const double c = v.normalized().dot(bone->normalized());
    if (c > best) {
      best = c;
      *segment = v;
    }
  };
  for (int c = b + 1; c < m->nbody; ++c) {
    if (m->body_parentid[c] == b) consider(rig.xpos(c) - rig.xpos(b));
  }
  for (int s = 0; s < m->nsite; ++s) {
    if (m->site_bodyid[s] == b) consider(Eigen::Vector3d(d->site_xpos + 3 * s) - rig.xpos(b));
  }
  if (segment->isZero()) *segment = *bone;
  return true;
}

// per mapped body: the rotation that takes the humanoid segment's rest direction to the bone's
void align_bodies(const BvhClip& clip, const std::vector<Eigen::Isometry3d>& rest,
                  const Eigen::Matrix3d& to_world, Rig& rig) {
  for (int b = 1; b < rig.model->nbody; ++b) {
    RigBody& r = rig.bodies[static_cast<size_t>(b)];
    if (r.bvh < 0 || r.root) continue;
    Eigen::Vector3d bone, segment;
    if (!rest_directions(clip, rest, to_world, rig, b, &bone, &segment)) continue;
    if (bone.norm() < 1e-12 || segment.norm() < 1e-12) continue;
    r.rest_dir = segment.normalized();
    r.align = Eigen::Quaterniond::FromTwoVectors(r.rest_dir, bone.normalized()).toRotationMatrix();
  }
}

// sole sites: the heel and toe sites, or every site when the body has none
std::vector<int> sole_sites(const mjModel* m) {
  std::vector<int> soles;
  for (int s = 0; s < m->nsite; ++s) {
    const std::string name = mj_id2name(m, mjOBJ_SITE, s) ? mj_id2name(m, mjOBJ_SITE, s) : "";
    const bool heel = name.size() >= 4 && name.compare(name.size() - 4, 4, "heel") == 0;
    const bool toe = name.size() >= 3 && name.compare(name.size() - 3, 3, "toe") == 0;
    if (heel || toe) soles.push_back(s);
  }
  if (soles.empty()) {
    for (int s = 0; s < m->nsite; ++s) soles.push_back(s);
  }
  return soles;
}

// the humanoid, its bodies' drivers and alignments, its soles and its root body
Rig make_rig(const BvhClip& clip, const JointMap& map, const Humanoid& humanoid,
             const std::vector<Eigen::Isometry3d>& rest, const Eigen::Matrix3d& to_world) {
  Rig rig;
  rig.model = load_humanoid(humanoid);
  rig.data.reset(mj_makeData(rig.model.get()));
  mj_kinematics(rig.model.get(), rig.data.get());
  find_bodies(clip, map, rig);
  align_bodies(clip, rest, to_world, rig);
  rig.soles = sole_sites(rig.model.get());
  return rig;
}

// root translation scale: humanoid hip height over BVH hip height, both above the soles
double root_scale(const BvhClip& clip, const JointMap& map, const std::vector<Eigen::Isometry3d>& rest,
                  Rig& rig) {
  const mjModel* m = rig.model.get();
  const mjData* d = rig.data.get();
  double sole = std::numeric_limits<double>::infinity();
  for (const int s : rig.soles) sole = std::min(sole, d->site_xpos[3 * s + 2]);
  double lowest = std::numeric_limits<double>::infinity();
  for (const Eigen::Isometry3d& p : rest) lowest = std::min(lowest, p.translation()[map.up_axis]);
  int hip_body = -1;
  for (int b = 1; b < m->nbody; ++b) {
    if (rig.group_name[static_cast<size_t>(b)] == "lhip") hip_body = b;
  }
  rig.root_body = [&] {
    for (int b = 1; b < m->nbody; ++b) {
      if (rig.bodies[static_cast<size_t>(b)].root) return b;
    }
    throw std::invalid_argument("retarget_bvh: humanoid has no free root joint");
  }();
  const RigBody& root = rig.bodies[static_cast<size_t>(rig.root_body)];
  const bool use_hip = hip_body > 0 && rig.bodies[static_cast<size_t>(hip_body)].bvh >= 0;
  const int scale_joint = use_hip ? rig.bodies[static_cast<size_t>(hip_body)].bvh : root.bvh;
  const int scale_body = use_hip ? hip_body : rig.root_body;
  const double bvh_leg = rest[static_cast<size_t>(scale_joint)].translation()[map.up_axis] - lowest;
  const double humanoid_leg = rig.xpos(scale_body).z() - (std::isfinite(sole) ? sole : 0.0);
  if (!(bvh_leg > 1e-9)) {
    throw BvhError(clip.file, clip.joints[static_cast<size_t>(scale_joint)].line,
                   "the hip joint is not above the lowest point of the rest pose");
  }
  return humanoid_leg / bvh_leg;
}

// BVH joints on the chains of the mapped ones: only these are rotated per frame
std::vector<char> needed_joints(const BvhClip& clip, const Rig& rig) {
  std::vector<char> needed(clip.joints.size(), 0);
  for (int b = 1; b < rig.model->nbody; ++b) {
    for (int j = rig.bodies[static_cast<size_t>(b)].bvh; j >= 0;
         j = clip.joints[static_cast<size_t>(j)].parent) {
      needed[static_cast<size_t>(j)] = 1;
    }
  }
  return needed;
}

// The clip's needed chains at a fractional frame position: global rotation and position of each
// joint, file axes and units.
void interpolate_chains(const BvhClip& clip, const std::vector<char>& needed, double pos,
                        std::vector<Eigen::Matrix3d>* global, std::vector<Eigen::Vector3d>* position) {
  const int nf = clip.num_frames();
  const int f0 = std::min(static_cast<int>(std::floor(pos)), nf - 1);
  const int f1 = std::min(f0 + 1, nf - 1);
  const double s = pos - f0;
  for (size_t j = 0; j < clip.joints.size(); ++j) {
    if (!needed[j]) continue;
    const int jj = static_cast<int>(j);
    const Eigen::Quaterniond q = clip.local_rotation(f0, jj).slerp(s, clip.local_rotation(f1, jj));
    const Eigen::Vector3d t =
        (1 - s) * clip.local_translation(f0, jj) + s * clip.local_translation(f1, jj);
    const int p = clip.joints[j].parent;
    if (p < 0) {
      (*global)[j] = q.toRotationMatrix();
      (*position)[j] = t;
    } else {
      const size_t pp = static_cast<size_t>(p);
      (*global)[j] = (*global)[pp] * q;
      (*position)[j] = (*position)[pp] + (*global)[pp] * t;
    }
  }
}

// Each body's hinge angles into qpos from its rotation, in tree order, from the achieved parent
// rotation (world is a scratch of one rotation per body); `turn` is the heading correction.
void body_angles(const Rig& rig, const std::vector<Eigen::Matrix3d>& bvh_global,
                 const Eigen::Matrix3d& to_world, const Eigen::Matrix3d& turn,
                 std::vector<Eigen::Matrix3d>* world, Eigen::VectorXd* qpos) {
  const mjModel* m = rig.model.get();
  for (int b = 1; b < m->nbody; ++b) {
    const RigBody& r = rig.bodies[static_cast<size_t>(b)];
    const Eigen::Matrix3d parent = (*world)[static_cast<size_t>(r.parent)];
    if (r.bvh < 0 && !r.root) {
      (*world)[static_cast<size_t>(b)] = parent;
      continue;
    }
    const Eigen::Matrix3d target = turn * to_world * bvh_global[static_cast<size_t>(r.bvh)] *
                                   to_world.transpose() * r.align;
    if (r.root) {
      (*world)[static_cast<size_t>(b)] = target;
      continue;
    }
    const std::vector<double> angles = decompose(parent.transpose() * target, r);
    Eigen::Matrix3d achieved = parent;
    for (size_t i = 0; i < r.hinges.size(); ++i) {
      const int j = r.hinges[i];
      double a = angles[i];
      if (m->jnt_limited[j]) a = std::clamp(a, m->jnt_range[2 * j], m->jnt_range[2 * j + 1]);
      (*qpos)[m->jnt_qposadr[j]] = a;
      achieved = achieved * axis_rotation(r.axes[i], a);
    }
    (*world)[static_cast<size_t>(b)] = achieved;
  }
}

// feet: the lowest sole point of the whole motion at z = 0
void ground_soles(Rig& rig, std::vector<Eigen::VectorXd>* out) {
  const mjModel* m = rig.model.get();
  mjData* d = rig.data.get();
  double min_z = std::numeric_limits<double>::infinity();
  for (const Eigen::VectorXd& q : *out) {
    std::copy(q.data(), q.data() + m->nq, d->qpos);
    mj_kinematics(m, d);
    for (const int s : rig.soles) min_z = std::min(min_z, d->site_xpos[3 * s + 2]);
  }
  if (std::isfinite(min_z)) {
    const int adr = m->jnt_qposadr[m->body_jntadr[rig.root_body]];
    for (Eigen::VectorXd& q : *out) q[adr + 2] -= min_z;
  }
}

}  // namespace

std::vector<Eigen::VectorXd> retarget_bvh(const BvhClip& clip, const JointMap& map,
                                          const Humanoid& humanoid, double dt_out) {
  if (!(dt_out > 0) || !std::isfinite(dt_out)) {
    throw std::invalid_argument("retarget_bvh: dt_out must be positive");
  }
  if (clip.num_frames() == 0) throw BvhError(clip.file, 0, "the clip has no frames");
  const double duration = clip.frame_time * (clip.num_frames() - 1);
  if (duration / dt_out > 1e7) throw std::invalid_argument("retarget_bvh: too many output frames");
  if (!map.units) detect_units(clip.rest_height(map.up_axis), clip.file);

  const std::vector<Eigen::Isometry3d> rest = clip.global_poses(-1);
  const Eigen::Matrix3d to_world = file_to_world(clip, map, rest);
  Rig rig = make_rig(clip, map, humanoid, rest, to_world);
  const double scale = root_scale(clip, map, rest, rig);
  const std::vector<char> needed = needed_joints(clip, rig);
  const mjModel* m = rig.model.get();
  const RigBody& root = rig.bodies[static_cast<size_t>(rig.root_body)];
  const int root_adr = m->jnt_qposadr[m->body_jntadr[rig.root_body]];

  const size_t nj = clip.joints.size();
  const int nf = clip.num_frames();
  const int n_out = static_cast<int>(std::floor(duration / dt_out + 1e-9)) + 1;
  std::vector<Eigen::VectorXd> out;
  out.reserve(static_cast<size_t>(n_out));
  std::vector<Eigen::Matrix3d> bvh_global(nj);
  std::vector<Eigen::Vector3d> bvh_position(nj);
  std::vector<Eigen::Matrix3d> world(static_cast<size_t>(m->nbody), Eigen::Matrix3d::Identity());
  Eigen::Matrix3d turn = Eigen::Matrix3d::Identity();
  Eigen::Vector3d start = Eigen::Vector3d::Zero();
  for (int k = 0; k < n_out; ++k) {
    const double pos = std::min(k * dt_out / clip.frame_time, static_cast<double>(nf - 1));
    interpolate_chains(clip, needed, pos, &bvh_global, &bvh_position);
    const Eigen::Vector3d root_file = bvh_position[static_cast<size_t>(root.bvh)];
    // heading: the root's initial forward turned to +x, its initial position to x = y = 0
    if (k == 0) {
      const Eigen::Vector3d heading = to_world * bvh_global[static_cast<size_t>(root.bvh)] *
                                      to_world.transpose() * Eigen::Vector3d::UnitX();
      const double yaw = std::hypot(heading.x(), heading.y()) > 1e-9
                             ? std::atan2(heading.y(), heading.x())
                             : 0.0;
      turn = axis_rotation(Eigen::Vector3d::UnitZ(), -yaw);
      start = turn * to_world * root_file * scale;
    }
    Eigen::VectorXd qpos = Eigen::VectorXd::Zero(m->nq);
    body_angles(rig, bvh_global, to_world, turn, &world, &qpos);
    const Eigen::Vector3d root_pos = turn * to_world * root_file * scale - start;
    const Eigen::Quaterniond root_q(world[static_cast<size_t>(rig.root_body)]);
    qpos.segment<3>(root_adr) = root_pos;
    qpos[root_adr + 3] = root_q.w();
    qpos.segment<3>(root_adr + 4) = root_q.vec();
    out.push_back(std::move(qpos));
  }
  ground_soles(rig, &out);
  return out;
}

}  // namespace forcecap
