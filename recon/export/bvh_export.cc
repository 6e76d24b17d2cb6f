// BVH export (recon/export/bvh_export.h).
#include "recon/export/bvh_export.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <Eigen/Geometry>

#include "recon/body/kinematics.h"

namespace forcecap {

namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

// one BVH joint: a body of the humanoid and the qpos address of its x, y and z hinge (-1: none)
struct BvhBody {
  int body = -1;
  int parent = -1;  // index into the list, -1 for the root
  std::string name;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // BVH axes, m
  std::array<int, 3> hinge{-1, -1, -1};
  bool leaf = false;
  Eigen::Vector3d end = Eigen::Vector3d::Zero();     // End Site offset, BVH axes, m
};

Eigen::Vector3d yup(const Eigen::Vector3d& v) { return Eigen::Vector3d(v.x(), v.z(), -v.y()); }

double segment_length(const Humanoid& h, const std::string& body) {
  for (const Segment& s : h.segments)
    if (s.body == body) return s.length;
  throw std::logic_error("no segment " + body);
}

// the End Site of a leaf body: the vertex for the head, the fingertip for a hand, the toe for a foot
Eigen::Vector3d end_site(const BodyModel& body, const std::string& name) {
  const mjModel* m = body.model();
  if (name.size() > 4 && name.substr(name.size() - 4) == "foot") {
    const int site = body.site((name.substr(0, 1) + "toe").c_str());
    return yup(Eigen::Vector3d(m->site_pos[3 * site], m->site_pos[3 * site + 1], m->site_pos[3 * site + 2]));
  }
  const double length = segment_length(body.humanoid(), name);
  return yup(Eigen::Vector3d(0, 0, name == "head" ? length : -length));
}

std::vector<BvhBody> skeleton(const BodyModel& body) {
  const mjModel* m = body.model();
  std::vector<BvhBody> out;
  std::vector<int> index(static_cast<std::size_t>(m->nbody), -1);
  for (const int b : body.bodies()) {
    BvhBody j;
    j.body = b;
    j.name = mj_id2name(m, mjOBJ_BODY, b);
    j.parent = b == body.root_body() ? -1 : index[static_cast<std::size_t>(m->body_parentid[b])];
    if (j.parent >= 0) j.offset = yup(Eigen::Vector3d(m->body_pos[3 * b], m->body_pos[3 * b + 1], m->body_pos[3 * b + 2]));
    int last_axis = -1;
    for (int k = 0; k < m->body_jntnum[b]; ++k) {
      const int jnt = m->body_jntadr[b] + k;
      if (m->jnt_type[jnt] != mjJNT_HINGE) continue;
      int axis = -1;
      for (int a = 0; a < 3; ++a)
        if (std::abs(m->jnt_axis[3 * jnt + a] - 1.0) < 1e-12) axis = a;
      // the Xrotation Zrotation Yrotation channels are the world x, y, z hinges in MuJoCo's order
      if (axis < 0 || axis <= last_axis) throw std::logic_error("hinges of " + j.name + " not along x, y, z in order");
      last_axis = axis;
      j.hinge[static_cast<std::size_t>(axis)] = m->jnt_qposadr[jnt];
    }
    index[static_cast<std::size_t>(b)] = static_cast<int>(out.size());
    out.push_back(j);
  }
  for (BvhBody& j : out) {
    j.leaf = true;
    for (const BvhBody& k : out)
      if (k.parent >= 0 && out[static_cast<std::size_t>(k.parent)].body == j.body) j.leaf = false;
    if (j.leaf) j.end = end_site(body, j.name);
  }
  return out;
}

std::string num(double v) {
  if (std::abs(v) < 5e-7) v = 0;  // no "-0.000000"
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6f", v);
  return buf;
}

void write_hierarchy(std::ostringstream& s, const std::vector<BvhBody>& joints, int j, int depth) {
  const std::string pad(2 * static_cast<std::size_t>(depth), ' ');
  const BvhBody& b = joints[static_cast<std::size_t>(j)];
  s << pad << (b.parent < 0 ? "ROOT " : "JOINT ") << b.name << "\n" << pad << "{\n";
  s << pad << "  OFFSET " << num(b.offset.x()) << " " << num(b.offset.y()) << " " << num(b.offset.z()) << "\n";
  s << pad << "  CHANNELS " << (b.parent < 0 ? "6 Xposition Yposition Zposition " : "3 ")
    << "Xrotation Zrotation Yrotation\n";
  for (std::size_t k = 0; k < joints.size(); ++k)
    if (joints[k].parent == j) write_hierarchy(s, joints, static_cast<int>(k), depth + 1);
  if (b.leaf) {
    s << pad << "  End Site\n" << pad << "  {\n" << pad << "    OFFSET " << num(b.end.x()) << " "
      << num(b.end.y()) << " " << num(b.end.z()) << "\n" << pad << "  }\n";
  }
  s << pad << "}\n";
}

// R = Rx(a) Rz(b) Ry(c): the angles (rad) with b in [-pi/2, pi/2]. At b = +-pi/2 only a - c
// (b > 0) or a + c is defined: a is then taken as `a_hint` and c follows from R.
Eigen::Vector3d xzy_angles(const Eigen::Matrix3d& r, double a_hint) {
  const double b = std::asin(std::clamp(-r(0, 1), -1.0, 1.0));
  // cos b below 1e-9: atan2 of the first column would be of rounding noise
  const double a = std::hypot(r(2, 1), r(1, 1)) < 1e-9 ? a_hint : std::atan2(r(2, 1), r(1, 1));
  // Rz(b) Ry(c) = Rx(a)^T R: its bottom row is (-sin c, 0, cos c)
  const Eigen::Matrix3d m = Eigen::AngleAxisd(-a, Eigen::Vector3d::UnitX()).toRotationMatrix() * r;
  return Eigen::Vector3d(a, b, std::atan2(-m(2, 0), m(2, 2)));
}

// the angle (deg) nearest to `previous` among angle + k 360
double unwrap(double angle, double previous) {
  return angle - 360.0 * std::round((angle - previous) / 360.0);
}

}  // namespace

Eigen::Vector3d continuous_xzy_deg(const Eigen::Vector3d& angles, const Eigen::Vector3d* previous) {
  if (!previous) return angles;
  // the two triples of one rotation, Rx(a) Rz(b) Ry(c) = Rx(a + 180) Rz(180 - b) Ry(c + 180),
  // each wrapped to the previous frame's; the nearer one (sum of squared steps) is kept
  const Eigen::Vector3d other(angles[0] + 180.0, 180.0 - angles[1], angles[2] + 180.0);
  Eigen::Vector3d best;
  double best_d = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& candidate : {angles, other}) {
    Eigen::Vector3d c;
    for (int k = 0; k < 3; ++k) c[k] = unwrap(candidate[k], (*previous)[k]);
    const double d = (c - *previous).squaredNorm();
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

Eigen::Matrix3d yup_from_world() {
  Eigen::Matrix3d c;
  c << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  return c;
}

std::string format_bvh(const ExportData& data) {
  require_even_clock(data, "BVH");
  const BodyModel body(data.humanoid);
  const std::vector<BvhBody> joints = skeleton(body);
  std::ostringstream s;
  s << "HIERARCHY\n";
  write_hierarchy(s, joints, 0, 0);
  s << "MOTION\nFrames: " << data.frames.size() << "\n";
  char buf[48];
  std::snprintf(buf, sizeof buf, "Frame Time: %.8f\n", data.frame_time);
  s << buf;
  const Eigen::Matrix3d c = yup_from_world();
  // each joint's channel triple of the previous frame: the next is chosen nearest to it
  std::vector<Eigen::Vector3d> previous(joints.size());
  for (std::size_t f = 0; f < data.frames.size(); ++f) {
    const Eigen::VectorXd& q = data.frames[f].pose.qpos;
    const Eigen::Vector3d root = yup(q.head<3>());
    const Eigen::Quaterniond quat(q[3], q[4], q[5], q[6]);
    const double a_hint = f > 0 ? previous[0][0] / kRadToDeg : 0.0;
    const Eigen::Vector3d root_angles =
        kRadToDeg * xzy_angles(c * quat.normalized().toRotationMatrix() * c.transpose(), a_hint);
    s << num(root.x()) << " " << num(root.y()) << " " << num(root.z());
    for (std::size_t j = 0; j < joints.size(); ++j) {
      Eigen::Vector3d angles = root_angles;
      if (j > 0) {
        const std::array<int, 3>& h = joints[j].hinge;
        auto angle = [&](int axis) { return h[static_cast<std::size_t>(axis)] < 0 ? 0.0 : kRadToDeg * q[h[static_cast<std::size_t>(axis)]]; };
        // world x -> BVH X, world y -> BVH -Z, world z -> BVH Y
        angles = Eigen::Vector3d(angle(0), -angle(1), angle(2));
      }
      angles = continuous_xzy_deg(angles, f > 0 ? &previous[j] : nullptr);
      previous[j] = angles;
      s << " " << num(angles[0]) << " " << num(angles[1]) << " " << num(angles[2]);
    }
    s << "\n";
  }
  return s.str();
}

}  // namespace forcecap
