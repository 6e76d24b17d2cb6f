// Retargeting a BVH clip to the humanoid: each mapped humanoid segment follows its BVH bone's
// global direction, its twist about the bone from the BVH joint's global rotation relative to a
// reference pose, hinge by hinge from the achieved parent rotation (method: docs/bvh.md).
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "recon/body/mjcf.h"
#include "sim/bvh.h"
#include "sim/bvh_rig.h"

namespace forcecap {

namespace {

// a time for a message: 1.5, 0.133 (four significant digits)
std::string seconds_text(double s) {
  std::ostringstream os;
  os.precision(4);
  os << s;
  return os.str();
}

using bvh_detail::axis_rotation;
using bvh_detail::decompose;
using bvh_detail::kMinBoneM;
using bvh_detail::RigBody;
using bvh_detail::wrap;
using bvh_detail::kPi;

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

// the humanoid at qpos zero and how each of its bodies is driven by the clip
struct Rig {
  std::unique_ptr<mjModel, ModelDeleter> model;
  std::unique_ptr<mjData, DataDeleter> data;
  std::vector<RigBody> bodies;          // in model order (parents first)
  std::vector<int> soles;               // the heel and toe sites, or every site when none
  int root_body = -1;

  Eigen::Vector3d xpos(int b) const { return Eigen::Vector3d(data->xpos + 3 * b); }
  Eigen::Matrix3d xmat(int b) const {
    return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(data->xmat + 9 * b);
  }
  Eigen::Vector3d end_pos(const RigBody& r) const {
    return r.end_body >= 0 ? xpos(r.end_body) : Eigen::Vector3d(data->site_xpos + 3 * r.end_site);
  }
  // the body of a joint group, -1 when the humanoid has none
  int body_of(const std::string& group) const {
    for (size_t b = 0; b < bodies.size(); ++b) {
      if (bodies[b].group == group) return static_cast<int>(b);
    }
    return -1;
  }
  int bvh_of(const std::string& group) const {
    const int b = body_of(group);
    return b < 0 ? -1 : bodies[static_cast<size_t>(b)].bvh;
  }
};

// the clip's reference pose and its frame conversion
struct Reference {
  std::vector<Eigen::Isometry3d> poses;  // global, file axes and units
  Eigen::Matrix3d to_world = Eigen::Matrix3d::Identity();  // rows: forward, left, up
  double metres_per_unit = 1;
  Eigen::Vector3d at(int joint) const { return poses[static_cast<size_t>(joint)].translation(); }
};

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

// rig bodies in model order (parents first), their hinges and driving BVH joints
void find_bodies(const BvhClip& clip, const JointMap& map, Rig& rig) {
  const mjModel* m = rig.model.get();
  const mjData* d = rig.data.get();
  rig.bodies.assign(static_cast<size_t>(m->nbody), RigBody{});
  for (int b = 1; b < m->nbody; ++b) {
    RigBody& r = rig.bodies[static_cast<size_t>(b)];
    r.parent = m->body_parentid[b];
    for (int j = m->body_jntadr[b]; j >= 0 && j < m->body_jntadr[b] + m->body_jntnum[b]; ++j) {
      if (m->jnt_type[j] == mjJNT_FREE) {
        r.root = true;
        r.group = "root";
        rig.root_body = b;
      } else if (m->jnt_type[j] == mjJNT_HINGE) {
        r.hinges.push_back(j);
        r.axes.push_back(Eigen::Vector3d(d->xaxis + 3 * j).normalized());
        r.group = group_of(mj_id2name(m, mjOBJ_JOINT, j));
      } else {
        throw std::invalid_argument("retarget_bvh: humanoid has a ball or slide joint");
      }
    }
    if (r.hinges.size() > 3) throw std::invalid_argument("retarget_bvh: more than 3 hinges");
    if (!r.group.empty()) r.bvh = mapped_joint(clip, map, r.group);
  }
  if (rig.root_body < 0) throw std::invalid_argument("retarget_bvh: humanoid has no free root");
}

// the joint that ends `joint`'s bone: among its children, descending past bones shorter than
// kMinBoneM, the one with the deepest subtree (a limb goes on, a twist or share bone ends), the
// first of equals; -1 when none has length
int bone_end(const BvhClip& clip, const Reference& ref, int joint) {
  const size_t n = clip.joints.size();
  std::vector<int> depth(n, 0);
  for (size_t j = n; j-- > 0;) {
    const int p = clip.joints[j].parent;
    if (p >= 0) depth[static_cast<size_t>(p)] = std::max(depth[static_cast<size_t>(p)], depth[j] + 1);
  }
  int best = -1;
  std::vector<char> below(n, 0);
  below[static_cast<size_t>(joint)] = 1;
  for (size_t j = static_cast<size_t>(joint) + 1; j < n; ++j) {
    const int p = clip.joints[j].parent;
    if (p < 0 || !below[static_cast<size_t>(p)]) continue;
    const double len = (ref.at(static_cast<int>(j)) - ref.at(joint)).norm() * ref.metres_per_unit;
    if (len < kMinBoneM) {
      below[j] = 1;  // descend past a bone without length
    } else if (best < 0 || depth[j] > depth[static_cast<size_t>(best)]) {
      best = static_cast<int>(j);
    }
  }
  return best;
}

// the BVH bone of mapped body b and the humanoid segment it drives: to the BVH joint of a child
// body when that is a descendant with length, else to bone_end(); a joint without a bone of its
// own follows the bone from its nearest ancestor with length
void choose_bone(const BvhClip& clip, const JointMap& map, const Reference& ref, Rig& rig, int b) {
  const mjModel* m = rig.model.get();
  RigBody& r = rig.bodies[static_cast<size_t>(b)];
  const auto long_enough = [&](int from, int to) {
    return (ref.at(to) - ref.at(from)).norm() * ref.metres_per_unit >= kMinBoneM;
  };
  for (int c = b + 1; c < m->nbody && r.bone_to < 0; ++c) {
    const RigBody& child = rig.bodies[static_cast<size_t>(c)];
    if (child.parent == b && child.bvh >= 0 && is_descendant(clip, child.bvh, r.bvh) &&
        long_enough(r.bvh, child.bvh)) {
      r.bone_from = r.bvh;
      r.bone_to = child.bvh;
      r.end_body = c;
    }
  }
  if (r.bone_to >= 0) return;
  r.bone_from = r.bvh;
  r.bone_to = bone_end(clip, ref, r.bvh);
  if (r.bone_to < 0) {
    r.bone_to = r.bvh;
    for (r.bone_from = clip.joints[static_cast<size_t>(r.bvh)].parent;
         r.bone_from >= 0 && !long_enough(r.bone_from, r.bvh);
         r.bone_from = clip.joints[static_cast<size_t>(r.bone_from)].parent) {
    }
    if (r.bone_from < 0) {
      const JointMapEntry* e = map.find(r.group);
      throw BvhError(map.file, e != nullptr ? e->line : 0,
                     "'" + clip.joints[static_cast<size_t>(r.bvh)].name + "' has no bone of "
                     "length above or below it to align '" + r.group + "' with");
    }
  }
  // the segment's far end: the child body or site closest in direction to the bone
  const Eigen::Vector3d bone = (ref.to_world * (ref.at(r.bone_to) - ref.at(r.bone_from))).normalized();
  double best = -2.0;
  const auto consider = [&](const Eigen::Vector3d& v, int body, int site) {
    if (v.norm() < 0.02) return;
    const double c = v.normalized().dot(bone);
    if (c > best) {
      best = c;
      r.end_body = body;
      r.end_site = site;
    }
  };
  for (int c = b + 1; c < m->nbody; ++c) {
    if (m->body_parentid[c] == b) consider(rig.xpos(c) - rig.xpos(b), c, -1);
  }
  for (int s = 0; s < m->nsite; ++s) {
    if (m->site_bodyid[s] != b) continue;
    consider(Eigen::Vector3d(rig.data->site_xpos + 3 * s) - rig.xpos(b), -1, s);
  }
  if (r.end_body < 0 && r.end_site < 0) {
    throw std::invalid_argument("retarget_bvh: humanoid body without a segment end");
  }
}

// the frame whose first axis is p and whose second is s made orthogonal to p
Eigen::Matrix3d frame(const Eigen::Vector3d& p, const Eigen::Vector3d& s) {
  Eigen::Matrix3d f;
  f.col(0) = p.normalized();
  f.col(1) = (s - f.col(0) * f.col(0).dot(s)).normalized();
  f.col(2) = f.col(0).cross(f.col(1));
  return f;
}

// the second axis of a bone's frame: forward (world x), else up, else left, the first at least
// 30 deg from both the humanoid's and the BVH's bone direction, else the one farthest from them
Eigen::Vector3d secondary(const Eigen::Vector3d& h, const Eigen::Vector3d& p) {
  const Eigen::Vector3d candidates[3] = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ(),
                                         Eigen::Vector3d::UnitY()};
  Eigen::Vector3d best = candidates[0];
  double best_cos = 2.0;
  for (const Eigen::Vector3d& s : candidates) {
    const double c = std::max(std::abs(h.dot(s)), std::abs(p.dot(s)));
    if (c < std::cos(30.0 * kPi / 180.0)) return s;
    if (c < best_cos) {
      best_cos = c;
      best = s;
    }
  }
  return best;
}

// per mapped body: the constant from its BVH joint's global rotation to its world rotation, which
// puts the segment on the bone and matches the frames (bone, forward) at the reference pose; the
// pelvis matches (bone up the spine, left hip minus right hip). A foot (two hinges, its segment
// ending at a sole site) follows its bone with a segment direction pitched to the bone's pitch at
// the reference pose: the BVH's ankle-to-toe-joint bone and the humanoid's ankle-to-sole-toe
// segment are different lines, and matching them would tilt a flat foot; so the reference pose's
// foot pitch is the humanoid's zero (flat, as the actor stands).
void align_bodies(const Reference& ref, Rig& rig) {
  const int lthigh = rig.body_of("lhip");
  const int rthigh = rig.body_of("rhip");
  const int lhip = rig.bvh_of("lhip");
  const int rhip = rig.bvh_of("rhip");
  std::vector<Eigen::Matrix3d> at_ref(rig.bodies.size(), Eigen::Matrix3d::Identity());
  for (int b = 1; b < rig.model->nbody; ++b) {
    RigBody& r = rig.bodies[static_cast<size_t>(b)];
    if (r.bvh < 0) {
      at_ref[static_cast<size_t>(b)] = at_ref[static_cast<size_t>(r.parent)];
      continue;
    }
    const Eigen::Matrix3d g = ref.poses[static_cast<size_t>(r.bvh)].linear();
    const Eigen::Vector3d p = (ref.to_world * (ref.at(r.bone_to) - ref.at(r.bone_from))).normalized();
    const bool foot = r.end_site >= 0 && r.hinges.size() == 2 && r.parent > 0 &&
                      rig.bodies[static_cast<size_t>(r.parent)].bvh >= 0;
    r.rest_dir = (rig.end_pos(r) - rig.xpos(b)).normalized();
    if (foot) {
      // the humanoid's foot direction pitched about the ankle's pitch axis to the BVH foot
      // bone's pitch in the shank's frame at the reference pose
      const Eigen::Vector3d local = at_ref[static_cast<size_t>(r.parent)].transpose() * p;
      const auto pitch = [](const Eigen::Vector3d& v) {
        return std::atan2(-v.z(), std::hypot(v.x(), v.y()));
      };
      r.rest_dir = axis_rotation(r.axes[1], pitch(local) - pitch(r.rest_dir)) * r.rest_dir;
      r.virtual_end = true;
    }
    Eigen::Vector3d s_hum = secondary(r.rest_dir, p);
    Eigen::Vector3d s_bvh = s_hum;
    if (r.root && lthigh > 0 && rthigh > 0 && lhip >= 0 && rhip >= 0) {
      s_hum = rig.xpos(lthigh) - rig.xpos(rthigh);
      s_bvh = ref.to_world * (ref.at(lhip) - ref.at(rhip));
      if (std::abs(s_bvh.normalized().dot(p)) > 0.95) s_bvh = s_hum;  // degenerate: hips along
    }
    const Eigen::Matrix3d a = frame(p, s_bvh) * frame(r.rest_dir, s_hum).transpose();
    r.offset = g.transpose() * ref.to_world.transpose() * a;
    at_ref[static_cast<size_t>(b)] = a;
  }
}

// per three-hinge limb body whose mapped child has one hinge (upper arm over elbow, thigh over
// knee): the child, the sign that makes the hinge bend, and the mapped grandchild that points
// away from the limb (the foot; the hand is welded to the forearm)
void find_swivels(Rig& rig) {
  const mjModel* m = rig.model.get();
  for (int b = 1; b < m->nbody; ++b) {
    RigBody& r = rig.bodies[static_cast<size_t>(b)];
    if (r.bvh < 0 || r.hinges.size() != 3) continue;
    for (int c = b + 1; c < m->nbody && r.hinge_child < 0; ++c) {
      const RigBody& child = rig.bodies[static_cast<size_t>(c)];
      if (child.parent != b || child.bvh < 0 || child.hinges.size() != 1) continue;
      const int j = child.hinges[0];
      r.hinge_child = c;
      r.hinge_sign = m->jnt_range[2 * j + 1] > -m->jnt_range[2 * j] ? 1.0 : -1.0;
      for (int f = c + 1; f < m->nbody && r.foot < 0; ++f) {
        const RigBody& foot = rig.bodies[static_cast<size_t>(f)];
        if (foot.parent != c || foot.bvh < 0) continue;
        const Eigen::Vector3d across = foot.rest_dir - r.rest_dir * r.rest_dir.dot(foot.rest_dir);
        if (across.norm() < 0.5) continue;
        r.foot = f;
        r.foot_sign = child.axes[0].dot(across.cross(r.rest_dir)) >= 0 ? 1.0 : -1.0;
      }
    }
  }
}

// A limb's twist about its bone where the humanoid cannot take the BVH's: an elbow or knee bends
// about one hinge, so the upper arm or thigh turns about its (exact) bone until that hinge's axis
// is normal to the plane of the limb's and the child's bones, fully past 25 deg of bend and not
// at all under 5 deg (the hinge plane is not defined by a straight limb; an arm keeps its
// joint's twist there). A leg also has its foot: the ankle has no yaw, so the foot's heading comes
// from the hip, and the thigh turns so that the knee and ankle-pitch axis is normal to the foot's
// direction across the thigh; when the knee's plane and the foot disagree (a tibia turned in the
// knee, which the humanoid lacks), the turn splits the difference so both miss by one angle.
Eigen::Matrix3d swivel(const Rig& rig, int b, const Eigen::Matrix3d& target,
                       const std::vector<Eigen::Vector3d>& bone) {
  const RigBody& r = rig.bodies[static_cast<size_t>(b)];
  const RigBody& child = rig.bodies[static_cast<size_t>(r.hinge_child)];
  const Eigen::Vector3d d = bone[static_cast<size_t>(b)];
  const Eigen::Vector3d axis = target * child.axes[0];
  const auto angle_to = [&](const Eigen::Vector3d& want) {
    return std::atan2(d.dot(axis.cross(want)), axis.dot(want));
  };
  const Eigen::Vector3d c = bone[static_cast<size_t>(r.hinge_child)];
  const double bend = std::acos(std::clamp(d.dot(c), -1.0, 1.0)) * 180.0 / kPi;
  const double x = std::clamp((bend - 5.0) / 20.0, 0.0, 1.0);
  const double w = x * x * (3 - 2 * x);
  const Eigen::Vector3d normal = d.cross(c);
  Eigen::Vector3d knee_axis =
      normal.norm() > 1e-9 ? Eigen::Vector3d(r.hinge_sign * normal.normalized()) : axis;
  // never more than a quarter turn: a bend against the hinge's range (a knee hyperextended) keeps
  // its plane and is held at the limit, instead of turning the limb half round
  if (knee_axis.dot(axis) < 0) knee_axis = -knee_axis;
  const double knee = angle_to(knee_axis);
  double phi = w * knee;
  if (r.foot > 0) {
    const Eigen::Vector3d f = bone[static_cast<size_t>(r.foot)];
    const Eigen::Vector3d across = f - d * d.dot(f);
    if (across.norm() > 0.3) {
      // knee and ankle pitch turn about parallel axes, so the foot lies in the knee's plane too;
      // its normal's sign is the foot's forward at a straight knee, else the bent knee's
      Eigen::Vector3d foot_axis = r.foot_sign * across.cross(d).normalized();
      if (w > 0 && foot_axis.dot(knee_axis) < 0) foot_axis = -foot_axis;
      // the turn that leaves the shank and the foot equally far from their bones: a turn off the
      // knee's plane tilts the shank by sin(bend) per radian, one off the foot's direction turns
      // the foot by |across|
      const double foot = angle_to(foot_axis);
      const double a = normal.norm();
      phi = foot + a / (a + across.norm()) * wrap(knee - foot);
    }
  }
  return axis_rotation(d, phi) * target;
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

// the subject's anterior at the reference pose in file axes, and where it came from: the map's
// `forward:`, else (left hip - right hip) x up, else +z for y up and -y for z up
Eigen::Vector3d find_forward(const JointMap& map, const Reference& ref, int lhip, int rhip,
                             std::string* source) {
  const Eigen::Vector3d up = Eigen::Vector3d::Unit(map.up_axis);
  if (map.forward) {
    *source = "map";
    return *map.forward;
  }
  if (lhip >= 0 && rhip >= 0) {
    Eigen::Vector3d left = ref.at(lhip) - ref.at(rhip);
    left -= up * up.dot(left);
    if (left.norm() * ref.metres_per_unit > 0.02) {
      *source = "hips";
      return left.cross(up).normalized();
    }
  }
  *source = "default";
  return map.up_axis == 2 ? Eigen::Vector3d(-Eigen::Vector3d::UnitY())
                          : Eigen::Vector3d(Eigen::Vector3d::UnitZ());
}

// file axes -> world axes: rows are forward, left = up x forward, up
Eigen::Matrix3d file_to_world(int up_axis, const Eigen::Vector3d& forward) {
  const Eigen::Vector3d up = Eigen::Vector3d::Unit(up_axis);
  Eigen::Matrix3d to_world;
  to_world.row(0) = forward.transpose();
  to_world.row(1) = up.cross(forward).transpose();
  to_world.row(2) = up.transpose();
  return to_world;
}

// mean of forward . (toe - ankle) over the mapped ankles whose bone ends below them, in [-1, 1];
// 0 when there is none
double toe_forward(const Reference& ref, const Rig& rig) {
  double sum = 0;
  int n = 0;
  for (const char* g : {"lankle", "rankle"}) {
    const int b = rig.body_of(g);
    if (b < 0) continue;
    const RigBody& r = rig.bodies[static_cast<size_t>(b)];
    if (r.bvh < 0 || r.bone_from != r.bvh) continue;
    sum += (ref.to_world * (ref.at(r.bone_to) - ref.at(r.bone_from))).normalized().x();
    ++n;
  }
  return n > 0 ? sum / n : 0.0;
}

// root translation scale, humanoid metres per file unit: the humanoid's thigh plus shank over the
// BVH's, which no pose changes; without mapped legs, the root's height above the soles over the
// root joint's above the reference pose's lowest point
double root_scale(const BvhClip& clip, const JointMap& map, const Reference& ref, const Rig& rig) {
  const int hip = rig.body_of("lhip");
  const int knee = rig.body_of("lknee");
  const int ankle = rig.body_of("lankle");
  if (hip > 0 && knee > 0 && ankle > 0 && rig.bvh_of("lhip") >= 0 && rig.bvh_of("lknee") >= 0 &&
      rig.bvh_of("lankle") >= 0) {
    const double humanoid = (rig.xpos(knee) - rig.xpos(hip)).norm() +
                            (rig.xpos(ankle) - rig.xpos(knee)).norm();
    const double bvh = (ref.at(rig.bvh_of("lknee")) - ref.at(rig.bvh_of("lhip"))).norm() +
                       (ref.at(rig.bvh_of("lankle")) - ref.at(rig.bvh_of("lknee"))).norm();
    if (bvh > 1e-12) return humanoid / bvh;
  }
  double sole = std::numeric_limits<double>::infinity();
  for (const int s : rig.soles) sole = std::min(sole, rig.data->site_xpos[3 * s + 2]);
  double lowest = std::numeric_limits<double>::infinity();
  for (const Eigen::Isometry3d& p : ref.poses) {
    lowest = std::min(lowest, p.translation()[map.up_axis]);
  }
  const int root = rig.bodies[static_cast<size_t>(rig.root_body)].bvh;
  const double bvh = ref.at(root)[map.up_axis] - lowest;
  if (!(bvh > 1e-9)) {
    throw BvhError(clip.file, clip.joints[static_cast<size_t>(root)].line,
                   "the root joint is not above the lowest point of the reference pose");
  }
  return (rig.xpos(rig.root_body).z() - (std::isfinite(sole) ? sole : 0.0)) / bvh;
}

// BVH joints on the chains of the mapped joints and their bones: only these are posed per sample
std::vector<char> needed_joints(const BvhClip& clip, const Rig& rig) {
  std::vector<char> needed(clip.joints.size(), 0);
  for (const RigBody& r : rig.bodies) {
    for (const int start : {r.bvh, r.bone_from, r.bone_to}) {
      for (int j = start; j >= 0; j = clip.joints[static_cast<size_t>(j)].parent) {
        needed[static_cast<size_t>(j)] = 1;
      }
    }
  }
  return needed;
}

// the clip's needed chains at a fractional frame position: global rotation and position of each
// joint, file axes and units (local rotations slerped, translations interpolated linearly)
struct Sample {
  std::vector<Eigen::Matrix3d> global;
  std::vector<Eigen::Vector3d> position;
};

void interpolate_chains(const BvhClip& clip, const std::vector<char>& needed, double pos,
                        Sample* out) {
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
      out->global[j] = q.toRotationMatrix();
      out->position[j] = t;
    } else {
      const size_t pp = static_cast<size_t>(p);
      out->global[j] = out->global[pp] * q;
      out->position[j] = out->position[pp] + out->global[pp] * t;
    }
  }
}

// Each body's hinge angles into qpos, in tree order, from the achieved parent rotation (world is
// a scratch of one rotation per body). A mapped body's target: its BVH joint's global rotation
// times the body's offset, then swung so that the segment lies exactly on the bone. `tc` takes
// file axes to the world (the heading turn times the frame conversion); `prev` is the previous
// sample's qpos or null; bone (one per body) receives each mapped body's bone direction. With
// `clamp` false the joint limits are ignored (the check's measure of the method alone).
void body_angles(const Rig& rig, const Sample& sample, const Eigen::Matrix3d& tc,
                 const Eigen::VectorXd* prev, bool clamp, std::vector<Eigen::Matrix3d>* world,
                 Eigen::VectorXd* qpos, std::vector<Eigen::Vector3d>* bone) {
  const mjModel* m = rig.model.get();
  for (int b = 1; b < m->nbody; ++b) {
    const RigBody& r = rig.bodies[static_cast<size_t>(b)];
    if (r.bvh < 0) continue;
    (*bone)[static_cast<size_t>(b)] = (tc * (sample.position[static_cast<size_t>(r.bone_to)] -
                                             sample.position[static_cast<size_t>(r.bone_from)]))
                                          .normalized();
  }
  for (int b = 1; b < m->nbody; ++b) {
    const RigBody& r = rig.bodies[static_cast<size_t>(b)];
    const Eigen::Matrix3d parent = (*world)[static_cast<size_t>(r.parent)];
    if (r.bvh < 0) {
      (*world)[static_cast<size_t>(b)] = parent;
      continue;
    }
    Eigen::Matrix3d target = tc * sample.global[static_cast<size_t>(r.bvh)] * r.offset;
    const Eigen::Vector3d& d = (*bone)[static_cast<size_t>(b)];
    target = Eigen::Quaterniond::FromTwoVectors(target * r.rest_dir, d).toRotationMatrix() * target;
    if (r.hinge_child > 0) target = swivel(rig, b, target, *bone);
    if (r.root) {
      (*world)[static_cast<size_t>(b)] = target;
      continue;
    }
    const std::vector<double> angles = decompose(parent.transpose() * target, r, m, prev);
    Eigen::Matrix3d achieved = parent;
    for (size_t i = 0; i < r.hinges.size(); ++i) {
      const int j = r.hinges[i];
      double a = angles[i];
      if (clamp && m->jnt_limited[j]) {
        a = std::clamp(a, m->jnt_range[2 * j], m->jnt_range[2 * j + 1]);
      }
      (*qpos)[m->jnt_qposadr[j]] = a;
      achieved = achieved * axis_rotation(r.axes[i], a);
    }
    (*world)[static_cast<size_t>(b)] = achieved;
  }
}

// The retargeting check and the floor: per mapped body, the worst angle between its segment
// (MuJoCo kinematics) and its bone over all samples, of the output and of the same retargeting
// without joint limits (`free`), worst first; then the whole motion shifted so that its lowest
// sole point is at z = 0.
std::vector<SegmentCheck> check_and_ground(const BvhClip& clip, Rig& rig, double dt_out,
                                           const std::vector<std::vector<Eigen::Vector3d>>& bones,
                                           const std::vector<Eigen::VectorXd>& free,
                                           std::vector<Eigen::VectorXd>* out) {
  const mjModel* m = rig.model.get();
  mjData* d = rig.data.get();
  std::vector<SegmentCheck> checks(static_cast<size_t>(m->nbody));
  for (int b = 1; b < m->nbody; ++b) {
    const RigBody& r = rig.bodies[static_cast<size_t>(b)];
    if (r.bvh >= 0) checks[static_cast<size_t>(b)] = {r.group, clip.joints[static_cast<size_t>(r.bvh)].name};
  }
  double min_z = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < out->size(); ++k) {
    for (const bool limited : {true, false}) {
      const Eigen::VectorXd& q = limited ? (*out)[k] : free[k];
      std::copy(q.data(), q.data() + m->nq, d->qpos);
      mj_kinematics(m, d);
      if (limited) {
        for (const int s : rig.soles) min_z = std::min(min_z, d->site_xpos[3 * s + 2]);
      }
      for (int b = 1; b < m->nbody; ++b) {
        const RigBody& r = rig.bodies[static_cast<size_t>(b)];
        if (r.bvh < 0) continue;
        const Eigen::Vector3d seg = r.virtual_end ? rig.xmat(b) * r.rest_dir
                                                  : (rig.end_pos(r) - rig.xpos(b)).normalized();
        const double c = std::clamp(seg.dot(bones[k][static_cast<size_t>(b)]), -1.0, 1.0);
        const double deg = std::acos(c) * 180.0 / kPi;
        SegmentCheck& check = checks[static_cast<size_t>(b)];
        double& worst = limited ? check.worst_deg : check.free_deg;
        if (deg > worst) {
          worst = deg;
          (limited ? check.time_s : check.free_time_s) = clip.start_s + static_cast<double>(k) * dt_out;
        }
      }
    }
  }
  if (std::isfinite(min_z)) {
    const int adr = m->jnt_qposadr[m->body_jntadr[rig.root_body]];
    for (Eigen::VectorXd& q : *out) q[adr + 2] -= min_z;
  }
  checks.erase(std::remove_if(checks.begin(), checks.end(),
                              [](const SegmentCheck& c) { return c.group.empty(); }),
               checks.end());
  std::stable_sort(checks.begin(), checks.end(), [](const SegmentCheck& a, const SegmentCheck& b) {
    return a.worst_deg > b.worst_deg;
  });
  return checks;
}

// the humanoid, its bodies' drivers, bones and alignments at the reference pose; fills the size,
// forward and scale parts of info
Rig make_rig(const BvhClip& clip, const JointMap& map, const Humanoid& humanoid, Reference* ref,
             RetargetInfo* info) {
  Rig rig;
  rig.model = load_humanoid(humanoid);
  rig.data.reset(mj_makeData(rig.model.get()));
  mj_kinematics(rig.model.get(), rig.data.get());
  find_bodies(clip, map, rig);
  rig.soles = sole_sites(rig.model.get());
  ref->poses = clip.global_poses(map.reference.rest ? -1 : map.reference.frame);
  const int lhip = rig.bvh_of("lhip");
  const int rhip = rig.bvh_of("rhip");
  const bvh_detail::ReferenceSize size = bvh_detail::reference_size(
      clip, map, ref->poses, rig.bodies[static_cast<size_t>(rig.root_body)].bvh, lhip, rhip);
  ref->metres_per_unit = size.metres_per_unit;
  info->forward = find_forward(map, *ref, lhip, rhip, &info->forward_source);
  ref->to_world = file_to_world(map.up_axis, info->forward);
  for (int b = 1; b < rig.model->nbody; ++b) {
    if (rig.bodies[static_cast<size_t>(b)].bvh >= 0) choose_bone(clip, map, *ref, rig, b);
  }
  align_bodies(*ref, rig);
  find_swivels(rig);
  bvh_detail::check_toes_forward(map, toe_forward(*ref, rig), info->forward_source);
  info->reference = map.reference.describe();
  info->units = size.units;
  info->units_detected = size.detected;
  info->actor_height_m = size.height_m;
  info->actor_hip_height_m = size.hip_height_m;
  info->scale = root_scale(clip, map, *ref, rig);
  info->body_ratio = info->scale / size.metres_per_unit;
  bvh_detail::check_body_ratio(clip, map, info->body_ratio);
  return rig;
}

}  // namespace

std::vector<Eigen::VectorXd> retarget_bvh(const BvhClip& clip, const JointMap& map,
                                          const Humanoid& humanoid, double dt_out,
                                          RetargetInfo* info_out, double check_deg) {
  if (!(dt_out > 0) || !std::isfinite(dt_out)) {
    throw std::invalid_argument("retarget_bvh: dt_out must be positive");
  }
  const int nf = clip.num_frames();
  if (nf == 0) throw BvhError(clip.file, 0, "the clip has no frames");
  const double duration = clip.duration_s();
  if (duration / dt_out > 1e7) throw std::invalid_argument("retarget_bvh: too many output frames");
  if (!map.reference.rest && map.reference.frame >= nf) {
    throw BvhError(map.file, map.reference.line,
                   "reference frame " + std::to_string(map.reference.frame) + " is outside " +
                       clip.file + ", whose frames " +
                       (clip.start_s > 0
                            ? "from the segment's start_s (clip time " + seconds_text(clip.start_s) + " s) "
                            : "") +
                       "are 0 to " + std::to_string(nf - 1));
  }
  RetargetInfo info;
  Reference ref;
  Rig rig = make_rig(clip, map, humanoid, &ref, &info);
  const std::vector<char> needed = needed_joints(clip, rig);
  const mjModel* m = rig.model.get();
  const int root_joint = rig.bodies[static_cast<size_t>(rig.root_body)].bvh;
  const int root_adr = m->jnt_qposadr[m->body_jntadr[rig.root_body]];
  const int lhip = rig.bvh_of("lhip");
  const int rhip = rig.bvh_of("rhip");
  const auto root_position = [&](const Sample& s) {
    if (lhip < 0 || rhip < 0) return s.position[static_cast<size_t>(root_joint)];
    return Eigen::Vector3d(0.5 * (s.position[static_cast<size_t>(lhip)] +
                                  s.position[static_cast<size_t>(rhip)]));
  };

  const size_t nj = clip.joints.size();
  const int n_out = static_cast<int>(std::floor(duration / dt_out + 1e-9)) + 1;
  std::vector<Eigen::VectorXd> out;
  std::vector<Eigen::VectorXd> free;  // the same without joint limits, for the check
  out.reserve(static_cast<size_t>(n_out));
  free.reserve(static_cast<size_t>(n_out));
  std::vector<std::vector<Eigen::Vector3d>> bones(
      static_cast<size_t>(n_out), std::vector<Eigen::Vector3d>(static_cast<size_t>(m->nbody)));
  Sample sample{std::vector<Eigen::Matrix3d>(nj), std::vector<Eigen::Vector3d>(nj)};
  std::vector<Eigen::Matrix3d> world(static_cast<size_t>(m->nbody), Eigen::Matrix3d::Identity());
  Eigen::Matrix3d tc = ref.to_world;
  Eigen::Vector3d start = Eigen::Vector3d::Zero();
  for (int k = 0; k < n_out; ++k) {
    const double pos = std::min(k * dt_out / clip.frame_time, static_cast<double>(nf - 1));
    interpolate_chains(clip, needed, pos, &sample);
    if (k == 0) {
      // heading: the reference pose's forward, carried by the root joint to the first frame,
      // turned to +x; the first root position to x = y = 0
      const Eigen::Matrix3d g0 = sample.global[static_cast<size_t>(root_joint)];
      const Eigen::Matrix3d gr = ref.poses[static_cast<size_t>(root_joint)].linear();
      const Eigen::Vector3d heading =
          ref.to_world * g0 * gr.transpose() * ref.to_world.transpose() * Eigen::Vector3d::UnitX();
      const double yaw = std::hypot(heading.x(), heading.y()) > 1e-9
                             ? std::atan2(heading.y(), heading.x())
                             : 0.0;
      tc = axis_rotation(Eigen::Vector3d::UnitZ(), -yaw) * ref.to_world;
      start = tc * root_position(sample) * info.scale;
    }
    Eigen::VectorXd qfree = Eigen::VectorXd::Zero(m->nq);
    body_angles(rig, sample, tc, free.empty() ? nullptr : &free.back(), false, &world, &qfree,
                &bones[static_cast<size_t>(k)]);
    const Eigen::Quaterniond free_q(world[static_cast<size_t>(rig.root_body)]);
    qfree[root_adr + 3] = free_q.w();
    qfree.segment<3>(root_adr + 4) = free_q.vec();
    free.push_back(std::move(qfree));
    Eigen::VectorXd qpos = Eigen::VectorXd::Zero(m->nq);
    body_angles(rig, sample, tc, out.empty() ? nullptr : &out.back(), true, &world, &qpos,
                &bones[static_cast<size_t>(k)]);
    const Eigen::Quaterniond root_q(world[static_cast<size_t>(rig.root_body)]);
    qpos.segment<3>(root_adr) = tc * root_position(sample) * info.scale - start;
    qpos[root_adr + 3] = root_q.w();
    qpos.segment<3>(root_adr + 4) = root_q.vec();
    out.push_back(std::move(qpos));
  }
  info.segments = check_and_ground(clip, rig, dt_out, bones, free, &out);
  if (info_out != nullptr) *info_out = info;
  bvh_detail::enforce_check(clip, map, info.segments, check_deg);
  return out;
}

}  // namespace forcecap
