// Tests of sim/bvh.cc: BVH clips are written here from known joint rotations (a CMU-style 31-joint
// skeleton, Y up, inches, 120 fps, ZYX channels; a game-style 22-joint skeleton, Z up, metres,
// 30 fps, six channels on every joint), parsed, retargeted, and the humanoid's segment directions
// from MuJoCo kinematics are compared with the BVH's own forward kinematics.
#include "sim/bvh.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include "recon/body/humanoid.h"
#include "recon/body/kinematics.h"

namespace forcecap {
namespace {

constexpr double kPiBvh = 3.14159265358979323846;
constexpr double kDegBvh = kPiBvh / 180.0;

const std::filesystem::path kBvhSource = FORCECAP_SOURCE_DATA_DIR;

// one bone of a test skeleton, offsets in the world frame (x forward, y left, z up), metres
struct TestBone {
  std::string name;
  std::string parent;
  Eigen::Vector3d offset;
  bool end = false;
};

struct Layout {
  std::vector<TestBone> bones;
  std::string root_channels;   // e.g. "Xposition Yposition Zposition Zrotation Yrotation Xrotation"
  std::string joint_channels;  // channels of every other joint
};

Layout cmu31() {
  using V = Eigen::Vector3d;
  Layout l;
  l.root_channels = "Xposition Yposition Zposition Zrotation Yrotation Xrotation";
  l.joint_channels = "Zrotation Yrotation Xrotation";
  auto& b = l.bones;
  b.push_back({"Hips", "", V(0, 0, 0)});
  for (const double s : {1.0, -1.0}) {
    const std::string p = s > 0 ? "Left" : "Right";
    b.push_back({s > 0 ? "LHipJoint" : "RHipJoint", "Hips", V(0, 0, 0)});
    b.push_back({p + "UpLeg", s > 0 ? "LHipJoint" : "RHipJoint", V(0, s * 0.09, -0.06)});
    b.push_back({p + "Leg", p + "UpLeg", V(0, 0, -0.42)});
    b.push_back({p + "Foot", p + "Leg", V(0, 0, -0.41)});
    b.push_back({p + "ToeBase", p + "Foot", V(0.13, 0, -0.06)});
    b.push_back({"", p + "ToeBase", V(0.05, 0, 0), true});
  }
  b.push_back({"LowerBack", "Hips", V(0, 0, 0.02)});
  b.push_back({"Spine", "LowerBack", V(0, 0, 0.12)});
  b.push_back({"Spine1", "Spine", V(0, 0, 0.12)});
  b.push_back({"Neck", "Spine1", V(0, 0, 0.16)});
  b.push_back({"Neck1", "Neck", V(0, 0, 0.05)});
  b.push_back({"Head", "Neck1", V(0, 0, 0.05)});
  b.push_back({"", "Head", V(0, 0, 0.15), true});
  for (const double s : {1.0, -1.0}) {
    const std::string p = s > 0 ? "Left" : "Right";
    const std::string t = s > 0 ? "LThumb" : "RThumb";
    b.push_back({p + "Shoulder", "Spine1", V(0, s * 0.03, 0.12)});
    b.push_back({p + "Arm", p + "Shoulder", V(0, s * 0.15, 0)});
    b.push_back({p + "ForeArm", p + "Arm", V(0, s * 0.29, 0)});
    b.push_back({p + "Hand", p + "ForeArm", V(0, s * 0.24, 0)});
    b.push_back({p + "FingerBase", p + "Hand", V(0, s * 0.04, 0)});
    b.push_back({p + "HandIndex1", p + "FingerBase", V(0, s * 0.03, 0)});
    b.push_back({"", p + "HandIndex1", V(0, s * 0.02, 0), true});
    b.push_back({t, p + "Hand", V(0.02, s * 0.02, 0)});
    b.push_back({"", t, V(0.02, s * 0.01, 0), true});
  }
  return l;
}

Layout game22() {
  using V = Eigen::Vector3d;
  Layout l;
  l.root_channels = "Xposition Yposition Zposition Xrotation Yrotation Zrotation";
  l.joint_channels = "Xposition Yposition Zposition Yrotation Xrotation Zrotation";
  auto& b = l.bones;
  b.push_back({"Hips", "", V(0, 0, 0)});
  b.push_back({"Spine", "Hips", V(0, 0, 0.10)});
  b.push_back({"Spine1", "Spine", V(0, 0, 0.12)});
  b.push_back({"Spine2", "Spine1", V(0, 0, 0.12)});
  b.push_back({"Neck", "Spine2", V(0, 0, 0.14)});
  b.push_back({"Head", "Neck", V(0, 0, 0.10)});
  b.push_back({"", "Head", V(0, 0, 0.18), true});
  for (const double s : {1.0, -1.0}) {
    const std::string p = s > 0 ? "Left" : "Right";
    b.push_back({p + "Shoulder", "Spine2", V(0, s * 0.04, 0.10)});
    b.push_back({p + "Arm", p + "Shoulder", V(0, s * 0.13, 0)});
    b.push_back({p + "ForeArm", p + "Arm", V(0, s * 0.28, 0)});
    b.push_back({p + "Hand", p + "ForeArm", V(0, s * 0.25, 0)});
    b.push_back({"", p + "Hand", V(0, s * 0.08, 0), true});
  }
  for (const double s : {1.0, -1.0}) {
    const std::string p = s > 0 ? "Left" : "Right";
    b.push_back({p + "UpLeg", "Hips", V(0, s * 0.10, -0.07)});
    b.push_back({p + "Leg", p + "UpLeg", V(0, 0, -0.43)});
    b.push_back({p + "Foot", p + "Leg", V(0, 0, -0.42)});
    b.push_back({p + "Toe", p + "Foot", V(0.14, 0, -0.07)});
    b.push_back({"", p + "Toe", V(0.06, 0, 0), true});
  }
  return l;
}

// a pose: root position (world, m) and joint rotations relative to the parent (world axes)
struct BvhPose {
  Eigen::Vector3d root = Eigen::Vector3d(0, 0, 0.95);
  std::map<std::string, Eigen::Matrix3d> rotation;
};

// file axes -> world axes, the second route to the frame conversion in retarget_bvh
Eigen::Matrix3d file_to_world(int up_axis) {
  Eigen::Matrix3d c;
  if (up_axis == 1) {
    c << 0, 0, 1, 1, 0, 0, 0, 1, 0;  // y up, facing +z
  } else {
    c << 0, -1, 0, 1, 0, 0, 0, 0, 1;  // z up, facing -y
  }
  return c;
}

std::vector<std::string> split(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

// writes a BVH clip of the layout: `up_axis` 1 or 2, `unit` metres per file unit
std::string write_test_bvh(const Layout& layout, const std::vector<BvhPose>& poses, int up_axis,
                      double unit, double frame_time) {
  const Eigen::Matrix3d c = file_to_world(up_axis);
  std::ostringstream out;
  out.precision(12);
  std::vector<const TestBone*> order;  // joints with channels, in file order
  const auto children = [&](const std::string& name) {
    std::vector<const TestBone*> v;
    for (const TestBone& b : layout.bones) {
      if (b.parent == name && !name.empty()) v.push_back(&b);
    }
    return v;
  };
  // hierarchy, tab-indented
  std::function<void(const TestBone&, int)> write = [&](const TestBone& b, int depth) {
    const std::string pad(static_cast<size_t>(depth), '\t');
    const Eigen::Vector3d o = c.transpose() * b.offset / unit;
    if (b.end) {
      out << pad << "End Site\n" << pad << "{\n"
          << pad << "\tOFFSET " << o.x() << " " << o.y() << " " << o.z() << "\n" << pad << "}\n";
      return;
    }
    const std::string ch = b.parent.empty() ? layout.root_channels : layout.joint_channels;
    out << pad << (b.parent.empty() ? "ROOT " : "JOINT ") << b.name << "\n" << pad << "{\n"
        << pad << "\tOFFSET " << o.x() << " " << o.y() << " " << o.z() << "\n"
        << pad << "\tCHANNELS " << split(ch).size() << " " << ch << "\n";
    order.push_back(&b);
    for (const TestBone* child : children(b.name)) write(*child, depth + 1);
    out << pad << "}\n";
  };
  out << "HIERARCHY\n";
  write(layout.bones.front(), 0);
  out << "MOTION\nFrames: " << poses.size() << "\nFrame Time: " << frame_time << "\n";

  // frames: positions in file axes and units, Euler angles in channel order
  for (const BvhPose& pose : poses) {
    for (const TestBone* b : order) {
      const auto it = pose.rotation.find(b->name);
      const Eigen::Matrix3d r_world = it == pose.rotation.end() ? Eigen::Matrix3d::Identity()
                                                                : it->second;
      const Eigen::Matrix3d r = c.transpose() * r_world * c;
      const Eigen::Vector3d p =
          c.transpose() * (b->parent.empty() ? pose.root : b->offset) / unit;
      const std::vector<std::string> ch =
          split(b->parent.empty() ? layout.root_channels : layout.joint_channels);
      std::vector<int> axes;
      for (const std::string& name : ch) {
        if (name.find("rotation") != std::string::npos) axes.push_back(name[0] - 'X');
      }
      const Eigen::Vector3d euler = r.eulerAngles(axes[0], axes[1], axes[2]) / kDegBvh;
      size_t k = 0;
      for (const std::string& name : ch) {
        if (name.find("position") != std::string::npos) {
          out << p[name[0] - 'X'] << " ";
        } else {
          out << euler[static_cast<Eigen::Index>(k++)] << " ";
        }
      }
    }
    out << "\n";
  }
  return out.str();
}

std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

Eigen::Matrix3d axis_rot(const Eigen::Vector3d& axis, double deg) {
  return Eigen::AngleAxisd(deg * kDegBvh, axis.normalized()).toRotationMatrix();
}

// the humanoid's kinematics at a qpos, by MuJoCo
class Kinematics {
 public:
  explicit Kinematics(const Humanoid& h) : model_(h), data_(mj_makeData(model_.model())) {}
  ~Kinematics() { mj_deleteData(data_); }
  void set(const Eigen::VectorXd& q) {
    ASSERT_EQ(q.size(), model_.nq());
    for (int i = 0; i < model_.nq(); ++i) data_->qpos[i] = q[i];
    mj_kinematics(model_.model(), data_);
  }
  Eigen::Vector3d body(const char* name) const {
    const int id = mj_name2id(model_.model(), mjOBJ_BODY, name);
    EXPECT_GE(id, 0) << name;
    return Eigen::Vector3d(data_->xpos + 3 * id);
  }
  Eigen::Vector3d site(const char* name) const {
    const int id = mj_name2id(model_.model(), mjOBJ_SITE, name);
    EXPECT_GE(id, 0) << name;
    return Eigen::Vector3d(data_->site_xpos + 3 * id);
  }
  int qpos(const std::string& joint) const { return model_.qpos_index(joint); }

 private:
  BodyModel model_;
  mjData* data_;
};

// humanoid segment (from body to body or site) against BVH bone (from joint to joint)
struct SegmentPair {
  const char* from;
  const char* to;
  bool to_site;
  std::string bvh_from;
  std::string bvh_to;
};

std::vector<SegmentPair> segment_pairs(const JointMap& map, const BvhClip& clip) {
  const auto j = [&](const char* g) { return map.find(g)->bvh; };
  const auto first_child = [&](const char* g) {
    const int p = clip.find_joint(j(g));
    for (const BvhJoint& b : clip.joints) {
      if (b.parent == p) return b.name;
    }
    return std::string();
  };
  return {{"lupperarm", "lforearm", false, j("lshoulder"), j("lelbow")},
          {"rupperarm", "rforearm", false, j("rshoulder"), j("relbow")},
          {"lforearm", "lhand", false, j("lelbow"), first_child("lelbow")},
          {"rforearm", "rhand", false, j("relbow"), first_child("relbow")},
          {"lthigh", "lshank", false, j("lhip"), j("lknee")},
          {"rthigh", "rshank", false, j("rhip"), j("rknee")},
          {"lshank", "lfoot", false, j("lknee"), j("lankle")},
          {"rshank", "rfoot", false, j("rknee"), j("rankle")},
          {"lfoot", "ltoe", true, j("lankle"), first_child("lankle")},
          {"rfoot", "rtoe", true, j("rankle"), first_child("rankle")},
          {"abdomen", "thorax", false, j("lumbar"), j("thoracic")},
          {"rthigh", "lthigh", false, j("rhip"), j("lhip")},
          {"head", "kin_head", true, j("neck"), first_child("neck")}};
}

// largest angle (deg) between humanoid segments and BVH bones over frames (output = clip frames);
// measured 1.5e-6 deg (the 12 digits of the written angles), asserted below 1e-3 deg
double max_direction_error(const BvhClip& clip, const JointMap& map, const Humanoid& humanoid,
                           const std::vector<Eigen::VectorXd>& qpos, double heading_deg) {
  Kinematics kin(humanoid);
  const Eigen::Matrix3d c = axis_rot(Eigen::Vector3d::UnitZ(), -heading_deg) *
                            file_to_world(map.up_axis);
  double worst = 0;
  // a foot's BVH bone ends at the toe joint, its humanoid segment at the sole's toe: the segment
  // must turn as the BVH foot joint turns from the rest pose (flat in both)
  std::map<std::string, Eigen::Vector3d> rest_foot;
  {
    Eigen::VectorXd zero = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(qpos[0].size()));
    zero[3] = 1;
    kin.set(zero);
    for (const char* side : {"l", "r"}) {
      rest_foot[std::string(side) + "foot"] =
          (kin.site((std::string(side) + "toe").c_str()) - kin.body((std::string(side) + "foot").c_str()))
              .normalized();
    }
  }
  for (int f = 0; f < clip.num_frames(); ++f) {
    kin.set(qpos[static_cast<size_t>(f)]);
    const std::vector<Eigen::Isometry3d> g = clip.global_poses(f);
    for (const SegmentPair& s : segment_pairs(map, clip)) {
      const Eigen::Vector3d a = s.to_site ? kin.site(s.to) : kin.body(s.to);
      const Eigen::Vector3d h = (a - kin.body(s.from)).normalized();
      const size_t jf = static_cast<size_t>(clip.find_joint(s.bvh_from));
      Eigen::Vector3d b =
          (c * (g[static_cast<size_t>(clip.find_joint(s.bvh_to))].translation() -
                g[jf].translation()))
              .normalized();
      if (rest_foot.count(s.from) > 0) {
        b = c * g[jf].linear() * file_to_world(map.up_axis).transpose() * rest_foot[s.from];
      }
      const double err = std::acos(std::clamp(h.dot(b), -1.0, 1.0)) / kDegBvh;
      EXPECT_LT(err, 1e-3) << "frame " << f << " segment " << s.from << "->" << s.to;
      worst = std::max(worst, err);
    }
  }
  return worst;
}

// random poses within the humanoid's ranges; the first frame's root yaw is `heading_deg`
std::vector<BvhPose> random_poses(const JointMap& map, int n, double heading_deg, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto axis = [&] { return Eigen::Vector3d(u(rng), u(rng), u(rng) + 1e-3); };
  std::vector<BvhPose> poses;
  for (int i = 0; i < n; ++i) {
    BvhPose p;
    p.root = Eigen::Vector3d(0.3 * i, 0.1 * u(rng), 0.9 + 0.03 * u(rng));
    p.rotation["Hips"] = axis_rot(Eigen::Vector3d::UnitZ(), heading_deg + 10 * i) *
                         (i == 0 ? Eigen::Matrix3d::Identity() : axis_rot(axis(), 10 * u(rng)));
    for (const char* g : {"lumbar", "thoracic", "neck"}) {
      p.rotation[map.find(g)->bvh] = axis_rot(axis(), 10 * u(rng));
    }
    for (const char* g : {"lshoulder", "rshoulder", "lhip", "rhip"}) {
      p.rotation[map.find(g)->bvh] = axis_rot(axis(), 15 * u(rng));
    }
    const double elbow = 60 + 50 * u(rng);
    p.rotation[map.find("lelbow")->bvh] = axis_rot(Eigen::Vector3d::UnitZ(), -elbow);
    p.rotation[map.find("relbow")->bvh] = axis_rot(Eigen::Vector3d::UnitZ(), elbow * 0.8);
    p.rotation[map.find("lknee")->bvh] = axis_rot(Eigen::Vector3d::UnitY(), 50 + 40 * u(rng));
    p.rotation[map.find("rknee")->bvh] = axis_rot(Eigen::Vector3d::UnitY(), 50 + 40 * u(rng));
    p.rotation[map.find("lankle")->bvh] = axis_rot(Eigen::Vector3d::UnitY(), 15 * u(rng));
    p.rotation[map.find("rankle")->bvh] = axis_rot(Eigen::Vector3d::UnitY(), 15 * u(rng));
    poses.push_back(p);
  }
  return poses;
}

class BvhTest : public ::testing::Test {
 protected:
  void SetUp() override {
    cmu_map_ = load_joint_map(kBvhSource / "models/bvh/cmu31.map");
    game_map_ = load_joint_map(kBvhSource / "models/bvh/game22.map");
  }
  Humanoid humanoid_ = make_humanoid(Subject{1.75, 70.0, Sex::kMale});
  JointMap cmu_map_;
  JointMap game_map_;
};

TEST_F(BvhTest, ParsesCmuLayoutCountsOffsetsAndUnits) {
  const std::vector<BvhPose> poses = random_poses(cmu_map_, 4, 0, 1);
  const BvhClip clip =
      parse_bvh(write_test_bvh(cmu31(), poses, 1, 0.0254, 1.0 / 120), "cmu.bvh");
  int joints = 0;
  int ends = 0;
  for (const BvhJoint& j : clip.joints) (j.end_site ? ends : joints)++;
  EXPECT_EQ(joints, 31);
  EXPECT_EQ(ends, 7);
  EXPECT_EQ(clip.num_channels(), 6 + 30 * 3);
  EXPECT_EQ(clip.num_frames(), 4);
  EXPECT_NEAR(clip.frame_time, 1.0 / 120, 1e-12);
  // LeftForeArm offset: 0.29 m along world y = file x, in inches
  const BvhJoint& fore = clip.joints[static_cast<size_t>(clip.find_joint("LeftForeArm"))];
  EXPECT_NEAR(fore.offset.x(), 0.29 / 0.0254, 1e-9);
  EXPECT_NEAR(fore.offset.y(), 0.0, 1e-12);
  EXPECT_EQ(clip.joints[static_cast<size_t>(fore.parent)].name, "LeftArm");
  EXPECT_EQ(clip.joints[static_cast<size_t>(clip.find_joint("Hips"))].channels.size(), 6u);
  EXPECT_EQ(clip.joints[1].channels[0], BvhChannel::kZrotation);
  // height: toe end 0.95 m below the hips, head end 0.67 m above
  EXPECT_NEAR(clip.rest_height(1) * 0.0254, 1.62, 1e-9);
  EXPECT_EQ(detect_units(clip.rest_height(1), clip.file), BvhUnits::kInches);
  EXPECT_EQ(detect_units(162.0, "x"), BvhUnits::kCentimetres);
  EXPECT_EQ(detect_units(1.62, "x"), BvhUnits::kMetres);
  EXPECT_THROW(detect_units(0.01, "x"), BvhError);

  // the parser's forward kinematics equals the poses' own, chained in world axes
  const std::vector<Eigen::Isometry3d> g = clip.global_poses(2);
  const BvhPose& p = poses[2];
  const Eigen::Matrix3d r_hips = p.rotation.at("Hips");
  const Eigen::Matrix3d r_spine = r_hips * p.rotation.at("LowerBack");
  const Eigen::Vector3d spine = p.root + r_hips * Eigen::Vector3d(0, 0, 0.02) +
                                r_spine * Eigen::Vector3d(0, 0, 0.12);
  const Eigen::Vector3d parsed =
      file_to_world(1) * g[static_cast<size_t>(clip.find_joint("Spine"))].translation() * 0.0254;
  EXPECT_LT((parsed - spine).norm(), 1e-9);
}

TEST_F(BvhTest, ParsesGameLayoutWithPositionChannelsOnEveryJoint) {
  const std::vector<BvhPose> poses = random_poses(game_map_, 3, 0, 2);
  const BvhClip clip = parse_bvh(write_test_bvh(game22(), poses, 2, 1.0, 1.0 / 30), "game.bvh");
  int joints = 0;
  for (const BvhJoint& j : clip.joints) joints += j.end_site ? 0 : 1;
  EXPECT_EQ(joints, 22);
  EXPECT_EQ(clip.joints.size(), 27u);
  EXPECT_EQ(clip.num_channels(), 22 * 6);
  const int leg = clip.find_joint("LeftLeg");
  EXPECT_EQ(clip.joints[static_cast<size_t>(leg)].channels[3], BvhChannel::kYrotation);
  // position channels on a non-root joint replace its offset
  EXPECT_LT((clip.local_translation(1, leg) - Eigen::Vector3d(0, 0, -0.43)).norm(), 1e-12);
  EXPECT_EQ(detect_units(clip.rest_height(2), clip.file), BvhUnits::kMetres);
}

TEST_F(BvhTest, KnownRotationsGiveTheSameSegmentDirections) {
  // elbow flexed 60 deg, shoulder abducted 45 deg from hanging, hip flexed 30 deg, heading 30 deg
  BvhPose p;
  p.rotation["Hips"] = axis_rot(Eigen::Vector3d::UnitZ(), 30);
  p.rotation["LeftArm"] = axis_rot(Eigen::Vector3d::UnitX(), -45);
  p.rotation["LeftForeArm"] = axis_rot(Eigen::Vector3d::UnitZ(), -60);
  p.rotation["RightUpLeg"] = axis_rot(Eigen::Vector3d::UnitY(), -30);
  p.rotation["RightArm"] = axis_rot(Eigen::Vector3d::UnitX(), 90);
  const BvhClip clip = parse_bvh(write_test_bvh(cmu31(), {p, p}, 1, 0.0254, 1.0 / 120), "known.bvh");
  const std::vector<Eigen::VectorXd> q = retarget_bvh(clip, cmu_map_, humanoid_, clip.frame_time);
  ASSERT_EQ(q.size(), 2u);
  Kinematics kin(humanoid_);
  const Eigen::VectorXd& q0 = q[0];
  EXPECT_NEAR(q0[kin.qpos("lelbow")], -60 * kDegBvh, 1e-6);
  EXPECT_NEAR(q0[kin.qpos("lshoulder_x")], 45 * kDegBvh, 1e-6);
  EXPECT_NEAR(q0[kin.qpos("lshoulder_y")], 0, 1e-6);
  EXPECT_NEAR(q0[kin.qpos("lshoulder_z")], 0, 1e-6);
  EXPECT_NEAR(q0[kin.qpos("rhip_y")], -30 * kDegBvh, 1e-6);
  EXPECT_NEAR(q0[kin.qpos("rshoulder_x")], 0, 1e-6);  // right arm brought down to the side
  EXPECT_NEAR(q0[kin.qpos("lknee")], 0, 1e-9);
  // heading turned to +x, start at the origin, identity root orientation
  EXPECT_NEAR(q0[0], 0, 1e-12);
  EXPECT_NEAR(q0[1], 0, 1e-12);
  EXPECT_NEAR(std::abs(q0[3]), 1.0, 1e-9);
  const double err = max_direction_error(clip, cmu_map_, humanoid_, q, 30);
  std::printf("known rotations: largest segment direction error %.2e deg\n", err);
  // the lowest sole point is at z = 0
  kin.set(q0);
  const double lowest = std::min({kin.site("lheel").z(), kin.site("ltoe").z(),
                                  kin.site("rheel").z(), kin.site("rtoe").z()});
  EXPECT_NEAR(lowest, 0.0, 1e-9);
}

TEST_F(BvhTest, RandomPosesGiveTheSameSegmentDirectionsInBothLayouts) {
  const std::vector<BvhPose> cmu_poses = random_poses(cmu_map_, 12, -70, 3);
  const BvhClip cmu = parse_bvh(write_test_bvh(cmu31(), cmu_poses, 1, 0.0254, 1.0 / 120), "cmu.bvh");
  const double e1 = max_direction_error(
      cmu, cmu_map_, humanoid_, retarget_bvh(cmu, cmu_map_, humanoid_, cmu.frame_time), -70);
  const std::vector<BvhPose> game_poses = random_poses(game_map_, 12, 140, 4);
  const BvhClip game = parse_bvh(write_test_bvh(game22(), game_poses, 2, 1.0, 1.0 / 30), "game.bvh");
  const double e2 = max_direction_error(
      game, game_map_, humanoid_, retarget_bvh(game, game_map_, humanoid_, game.frame_time), 140);
  std::printf("random poses: largest segment direction error cmu %.2e deg, game %.2e deg\n", e1,
              e2);
}

TEST_F(BvhTest, ClampsToLimitsAndLeavesUnmappedJointsAtZero) {
  BvhPose p;
  p.rotation["LeftLeg"] = axis_rot(Eigen::Vector3d::UnitY(), -40);       // knee hyperextended
  p.rotation["RightForeArm"] = axis_rot(Eigen::Vector3d::UnitZ(), -30);  // elbow bent backwards
  p.rotation["Neck"] = axis_rot(Eigen::Vector3d::UnitX(), 30);
  p.rotation["Neck1"] = axis_rot(Eigen::Vector3d::UnitY(), 20);
  const BvhClip clip = parse_bvh(write_test_bvh(cmu31(), {p}, 1, 0.0254, 1.0 / 120), "clamp.bvh");
  std::string text = read_text(kBvhSource / "models/bvh/cmu31.map");
  text.replace(text.find("neck       Neck"), 15, "");
  const JointMap map = parse_joint_map(text, "no_neck.map");
  // the check would refuse the clamped knee (40 deg off its bone); turned off, it reports it
  EXPECT_THROW(retarget_bvh(clip, map, humanoid_, 0.01), BvhError);
  RetargetInfo info;
  const std::vector<Eigen::VectorXd> q =
      retarget_bvh(clip, map, humanoid_, 0.01, &info, std::numeric_limits<double>::infinity());
  ASSERT_EQ(q.size(), 1u);
  Kinematics kin(humanoid_);
  const auto limit = [&](const std::string& name, bool upper) {
    for (const HumanoidJoint& j : humanoid_.joints) {
      if (j.name == name) return upper ? j.upper : j.lower;
    }
    ADD_FAILURE() << name;
    return 0.0;
  };
  // the shank is off its bone by the hyperextension beyond the knee's limit
  const auto knee = std::find_if(info.segments.begin(), info.segments.end(),
                                 [](const SegmentCheck& c) { return c.group == "lknee"; });
  ASSERT_NE(knee, info.segments.end());
  EXPECT_NEAR(knee->worst_deg, 40.0 + limit("lknee", false) / kDegBvh, 1e-6);
  EXPECT_EQ(knee->bvh, "LeftLeg");
  // the limits as compiled from the MJCF's 12 written digits
  EXPECT_NEAR(q[0][kin.qpos("lknee")], limit("lknee", false), 1e-10);
  // an elbow bent backwards: the upper arm turns toward a forward bend until its twist range
  // stops it, and the check reports the forearm off its bone
  EXPECT_GE(q[0][kin.qpos("relbow")], limit("relbow", false));
  EXPECT_LE(q[0][kin.qpos("relbow")], limit("relbow", true));
  const auto elbow = std::find_if(info.segments.begin(), info.segments.end(),
                                  [](const SegmentCheck& c) { return c.group == "relbow"; });
  ASSERT_NE(elbow, info.segments.end());
  EXPECT_GT(elbow->worst_deg, 15.0);
  for (const char* j : {"neck_x", "neck_y", "neck_z"}) EXPECT_EQ(q[0][kin.qpos(j)], 0.0) << j;
}

TEST_F(BvhTest, RootMappedBelowAMovingReferenceJoint) {
  // the same motion with the hips under a rotated, translated "Reference" root joint
  const std::vector<BvhPose> poses = random_poses(cmu_map_, 6, 20, 7);
  Layout layout = cmu31();
  const Eigen::Vector3d hips_offset(0, 0, 0.1);
  layout.bones.front().parent = "Reference";
  layout.bones.front().offset = hips_offset;
  layout.bones.insert(layout.bones.begin(), TestBone{"Reference", "", Eigen::Vector3d::Zero()});
  std::vector<BvhPose> moved = poses;
  const Eigen::Matrix3d r = axis_rot(Eigen::Vector3d(0.2, 0.1, 1.0), 40);
  for (BvhPose& p : moved) {
    p.rotation["Reference"] = r;
    p.rotation["Hips"] = r.transpose() * p.rotation["Hips"];
    p.root = p.root - r * hips_offset;
  }
  const BvhClip plain = parse_bvh(write_test_bvh(cmu31(), poses, 1, 0.0254, 1.0 / 120), "plain.bvh");
  const BvhClip nested = parse_bvh(write_test_bvh(layout, moved, 1, 0.0254, 1.0 / 120), "ref.bvh");
  const auto a = retarget_bvh(plain, cmu_map_, humanoid_, 0.01);
  const auto b = retarget_bvh(nested, cmu_map_, humanoid_, 0.01);
  ASSERT_EQ(a.size(), b.size());
  double worst = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    Eigen::VectorXd d = a[i] - b[i];
    if (a[i].segment<4>(3).dot(b[i].segment<4>(3)) < 0) {
      d.segment<4>(3) = a[i].segment<4>(3) + b[i].segment<4>(3);
    }
    worst = std::max(worst, d.cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-6);
}

TEST_F(BvhTest, YUpAndZUpVersionsGiveTheSameQpos) {
  const std::vector<BvhPose> poses = random_poses(cmu_map_, 10, 25, 5);
  const BvhClip y_up = parse_bvh(write_test_bvh(cmu31(), poses, 1, 0.0254, 1.0 / 120), "y.bvh");
  Layout z_layout = cmu31();
  z_layout.root_channels = "Xposition Yposition Zposition Yrotation Xrotation Zrotation";
  z_layout.joint_channels = "Xposition Yposition Zposition Xrotation Zrotation Yrotation";
  const BvhClip z_up = parse_bvh(write_test_bvh(z_layout, poses, 2, 1.0, 1.0 / 120), "z.bvh");
  std::string z_text = read_text(kBvhSource / "models/bvh/cmu31.map");
  z_text.replace(z_text.find("up: y"), 5, "up: z");
  const JointMap z_map = parse_joint_map(z_text, "z.map");
  const auto qy = retarget_bvh(y_up, cmu_map_, humanoid_, 0.01);
  const auto qz = retarget_bvh(z_up, z_map, humanoid_, 0.01);
  ASSERT_EQ(qy.size(), qz.size());
  double worst = 0;
  for (size_t i = 0; i < qy.size(); ++i) {
    Eigen::VectorXd a = qy[i];
    Eigen::VectorXd b = qz[i];
    if (a.segment<4>(3).dot(b.segment<4>(3)) < 0) b.segment<4>(3) *= -1;
    worst = std::max(worst, (a - b).cwiseAbs().maxCoeff());
  }
  std::printf("y up vs z up: largest qpos difference %.2e\n", worst);
  EXPECT_LT(worst, 1e-6);
}

TEST_F(BvhTest, ResamplingPreservesASmoothSignal) {
  // knee flexion 40 + 30 sin(2 pi 0.7 t) deg at 120 fps for 2 s, resampled to 100 Hz
  const auto knee = [](double t) { return 40 + 30 * std::sin(2 * kPiBvh * 0.7 * t); };
  std::vector<BvhPose> poses;
  for (int i = 0; i <= 240; ++i) {
    BvhPose p;
    p.root = Eigen::Vector3d(0.2 * i / 240.0, 0, 0.9);
    p.rotation["LeftLeg"] = axis_rot(Eigen::Vector3d::UnitY(), knee(i / 120.0));
    p.rotation["Hips"] = axis_rot(Eigen::Vector3d::UnitZ(), 20 * std::sin(2 * kPiBvh * 0.5 * i / 120.0));
    poses.push_back(p);
  }
  const BvhClip clip = parse_bvh(write_test_bvh(cmu31(), poses, 1, 0.0254, 1.0 / 120), "sine.bvh");
  const auto q = retarget_bvh(clip, cmu_map_, humanoid_, 0.01);
  ASSERT_EQ(q.size(), 201u);
  Kinematics kin(humanoid_);
  const int k = kin.qpos("lknee");
  double worst_knee = 0;
  double worst_yaw = 0;
  for (size_t i = 0; i < q.size(); ++i) {
    const double t = 0.01 * static_cast<double>(i);
    worst_knee = std::max(worst_knee, std::abs(q[i][k] / kDegBvh - knee(t)));
    const Eigen::Quaterniond r(q[i][3], q[i][4], q[i][5], q[i][6]);
    const Eigen::Vector3d fwd = r * Eigen::Vector3d::UnitX();
    const double yaw = std::atan2(fwd.y(), fwd.x()) / kDegBvh;
    worst_yaw = std::max(worst_yaw, std::abs(yaw - 20 * std::sin(2 * kPiBvh * 0.5 * t)));
  }
  std::printf("resampling 120 -> 100 Hz: knee error %.2e deg, root yaw error %.2e deg\n",
              worst_knee, worst_yaw);
  // linear interpolation error bound h^2/8 max|f''|: 30 (2 pi 0.7)^2 / (8 * 120^2) = 5e-3 deg
  EXPECT_LT(worst_knee, 6e-3);
  EXPECT_LT(worst_yaw, 6e-3);
}

// a small valid clip, line numbers noted in the malformed cases below
const char* const kSmall =
    "HIERARCHY\n"                                                      // 1
    "ROOT Hips\n"                                                      // 2
    "{\n"                                                              // 3
    "  OFFSET 0 0 0\n"                                                 // 4
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"  // 5
    "  JOINT LeftUpLeg\n"                                              // 6
    "  {\n"                                                            // 7
    "    OFFSET 0.1 -0.05 0\n"                                         // 8
    "    CHANNELS 3 Zrotation Xrotation Yrotation\n"                   // 9
    "    End Site\n"                                                   // 10
    "    {\n"                                                          // 11
    "      OFFSET 0 -0.8 0\n"                                          // 12
    "    }\n"                                                          // 13
    "  }\n"                                                            // 14
    "}\n"                                                              // 15
    "MOTION\n"                                                         // 16
    "Frames: 3\n"                                                      // 17
    "Frame Time: 0.0333333\n"                                          // 18
    "0 0.9 0 0 0 0 0 0 0\n"                                            // 19
    "0 0.9 0 1 2 3 4 5 6\n"                                            // 20
    "0 0.9 0 2 4 6 8 10 12\n";                                         // 21

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? s : s.replace(at, from.size(), to);
}

void expect_error_at(const std::string& text, int line, const std::string& what) {
  try {
    parse_bvh(text, "bad.bvh");
    ADD_FAILURE() << "no error for " << what;
  } catch (const BvhError& e) {
    EXPECT_EQ(e.line(), line) << what << ": " << e.what();
    EXPECT_EQ(e.file(), "bad.bvh");
    EXPECT_EQ(std::string(e.what()).rfind("bad.bvh:" + std::to_string(line) + ": ", 0), 0u);
  }
}

TEST(BvhParse, SmallClipWithCrlfAndTabs) {
  std::string crlf;
  for (const char c : std::string(kSmall)) {
    if (c == '\n') crlf += "\r\n";
    else if (c == ' ') crlf += "\t";
    else crlf += c;
  }
  const BvhClip a = parse_bvh(kSmall, "a.bvh");
  const BvhClip b = parse_bvh(crlf, "b.bvh");
  ASSERT_EQ(a.num_frames(), 3);
  EXPECT_EQ(a.joints.size(), 3u);
  EXPECT_EQ(b.joints.size(), 3u);
  EXPECT_EQ((a.frames - b.frames).norm(), 0.0);
  EXPECT_EQ(a.frames(2, 8), 12.0);
  // rotation order Z X Y as written: R = Rz Rx Ry
  const Eigen::Quaterniond q = a.local_rotation(2, 1);
  const Eigen::Matrix3d expected = axis_rot(Eigen::Vector3d::UnitZ(), 8) *
                                   axis_rot(Eigen::Vector3d::UnitX(), 10) *
                                   axis_rot(Eigen::Vector3d::UnitY(), 12);
  EXPECT_LT((q.toRotationMatrix() - expected).norm(), 1e-12);
}

// clip_from keeps the frames from the one nearest the start: 0 is the clip itself, a start between
// frames rounds to the nearer one, and one that leaves under two frames (or is negative) throws.
TEST(BvhParse, ClipFromKeepsTheFramesFromTheNearestOne) {
  const BvhClip a = parse_bvh(kSmall, "a.bvh");
  ASSERT_EQ(a.num_frames(), 3);
  EXPECT_EQ((clip_from(a, 0).frames - a.frames).norm(), 0.0);
  const BvhClip b = clip_from(a, 0.6 * a.frame_time);  // nearer frame 1 than frame 0
  ASSERT_EQ(b.num_frames(), 2);
  EXPECT_EQ((b.frames - a.frames.bottomRows(2)).norm(), 0.0);
  EXPECT_EQ(b.frame_time, a.frame_time);
  EXPECT_EQ(b.start_s, a.frame_time);  // the frame's own time, not the start as asked
  EXPECT_EQ(clip_from(a, 0.4 * a.frame_time).start_s, 0.0);
  EXPECT_EQ(b.joints.size(), a.joints.size());
  EXPECT_EQ(clip_from(a, 0.4 * a.frame_time).num_frames(), 3);
  EXPECT_THROW(clip_from(a, 1.6 * a.frame_time), std::invalid_argument);
  EXPECT_THROW(clip_from(a, -0.01), std::invalid_argument);
  EXPECT_THROW(clip_from(a, std::nan("")), std::invalid_argument);
}

TEST(BvhParse, EveryMalformedVariantNamesItsLine) {
  const std::string s = kSmall;
  expect_error_at("", 1, "empty file");
  expect_error_at(replace(s, "HIERARCHY", "HIERARCHX"), 1, "bad first keyword");
  expect_error_at(replace(s, "  JOINT LeftUpLeg", "  JOIN LeftUpLeg"), 6, "bad keyword");
  expect_error_at(replace(s, "OFFSET 0.1 -0.05 0", "OFFSET 0.1 abc 0"), 8, "text in an offset");
  expect_error_at(replace(s, "CHANNELS 3 Z", "CHANNELS 9 Z"), 9, "channel count above 6");
  expect_error_at(replace(s, "CHANNELS 3 Zrotation Xrotation Yrotation",
                          "CHANNELS 3 Zrotation Xrotation Wrotation"), 9, "unknown channel");
  expect_error_at(replace(s, "CHANNELS 3 Zrotation Xrotation Yrotation",
                          "CHANNELS 3 Zrotation Xrotation Xrotation"), 9, "repeated channel");
  expect_error_at(replace(s, "0 0.9 0 1 2 3 4 5 6", "0 0.9 0 1 2 3 4 5"), 20, "short frame");
  expect_error_at(replace(s, "0 0.9 0 1 2 3 4 5 6", "0 0.9 0 1 2 3 4 5 6 7"), 20, "long frame");
  expect_error_at(replace(s, "0 0.9 0 2 4 6", "0 0.9 0 2 4x 6"), 21, "text in a number");
  expect_error_at(replace(s, "0 0.9 0 2 4 6", "0 0.9 0 2 nan 6"), 21, "nan in a frame");
  expect_error_at(replace(s, "Frames: 3", "Frames: 5"), 17, "fewer frames than declared");
  expect_error_at(replace(s, "Frames: 3", "Frames: 2"), 21, "more frames than declared");
  expect_error_at(replace(s, "Frames: 3", "Frames: 1000000000"), 17, "huge frame count");
  expect_error_at(replace(s, "Frames: 3", "Frames: 99999999999999999999"), 17, "overflow");
  expect_error_at(replace(s, "Frames: 3", "Frames: -1"), 17, "negative count");
  expect_error_at(replace(s, "Frame Time: 0.0333333", "Frame Time: 0"), 18, "zero frame time");
  expect_error_at(replace(s, "MOTION\n", "\n"), 17, "missing MOTION");
  expect_error_at(replace(s, "    }\n  }\n}\n", "    }\n  }\n"), 15, "unbalanced braces");
  expect_error_at(replace(s, "  }\n}\n", "  }\n}\n}\n"), 16, "extra closing brace");
  expect_error_at(replace(s, "  JOINT LeftUpLeg", "  JOINT Hips"), 6, "duplicate joint name");
  expect_error_at(s.substr(0, s.find("Frame Time")), 18, "truncated header");

  // a hierarchy nested deeper than the limit fails cleanly
  std::string deep =
      "HIERARCHY\nROOT j0\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Zrotation\n";
  for (int i = 1; i < 300; ++i) {
    deep += "JOINT j" + std::to_string(i) + "\n{\nOFFSET 0 0 0\nCHANNELS 0\n";
  }
  try {
    parse_bvh(deep, "deep.bvh");
    ADD_FAILURE() << "no error for deep nesting";
  } catch (const BvhError& e) {
    EXPECT_NE(std::string(e.what()).find("deeper"), std::string::npos) << e.what();
  }
}

TEST(BvhParse, SeededMutationsOnlyEverRaiseBvhError) {
  std::mt19937_64 rng(11);
  const std::string base = kSmall;
  const std::string alphabet = "{}\n\r\t -.e0123456789OFFSETCHANNELSJOINTEnd Site:MOTIONFrames";
  int errors = 0;
  for (int i = 0; i < 5000; ++i) {
    std::string t = base;
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits && !t.empty(); ++e) {
      const size_t at = rng() % t.size();
      switch (rng() % 3) {
        case 0: t[at] = alphabet[rng() % alphabet.size()]; break;
        case 1: t.erase(at, 1 + rng() % 8); break;
        default: t.insert(at, 1, alphabet[rng() % alphabet.size()]); break;
      }
    }
    try {
      parse_bvh(t, "m.bvh");
    } catch (const BvhError& e) {
      ++errors;
      EXPECT_GE(e.line(), 1);
    }
  }
  EXPECT_GT(errors, 1000);
}

TEST(JointMapParse, OptionsEntriesAndErrors) {
  const JointMap m = parse_joint_map(
      "# comment\nup: z\r\nforward: -x   # trailing\nunits: cm\n\nroot\tpelvis_joint\nlknee  LK\n",
      "m.map");
  EXPECT_EQ(m.up_axis, 2);
  ASSERT_TRUE(m.forward.has_value());
  EXPECT_EQ(*m.forward, -Eigen::Vector3d::UnitX());
  ASSERT_TRUE(m.units.has_value());
  EXPECT_EQ(*m.units, BvhUnits::kCentimetres);
  ASSERT_EQ(m.entries.size(), 2u);
  EXPECT_EQ(m.find("lknee")->bvh, "LK");
  EXPECT_EQ(m.find("lknee")->line, 7);
  EXPECT_EQ(m.find("lhip"), nullptr);

  const auto error_line = [](const std::string& text) {
    try {
      parse_joint_map(text, "bad.map");
    } catch (const BvhError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("bad.map:", 0), 0u);
      return e.line();
    }
    return -1;
  };
  EXPECT_EQ(error_line("root Hips\nelbow LeftForeArm\n"), 2);
  EXPECT_EQ(error_line("up: x\n"), 1);
  EXPECT_EQ(error_line("# c\nforward: q\n"), 2);
  EXPECT_EQ(error_line("units: ft\n"), 1);
  EXPECT_EQ(error_line("scale: 2\n"), 1);
  // an option given twice fails at the second line (the first names itself in the message)
  EXPECT_EQ(error_line("reference: frame 0\nroot Hips\nreference: rest\n"), 3);
  EXPECT_EQ(error_line("up: y\nup: z\n"), 2);
  EXPECT_EQ(error_line("lknee A\nlknee B\n"), 2);
  EXPECT_EQ(error_line("lknee A\nrknee A\n"), 2);
  EXPECT_EQ(error_line("lknee A B\n"), 1);
  EXPECT_EQ(error_line("up: y\nforward: -y\n"), 2);

  // the reference pose: a frame of the clip (default frame 0) or the file's rest pose
  EXPECT_FALSE(m.reference.rest);
  EXPECT_EQ(m.reference.frame, 0);
  EXPECT_EQ(m.reference.line, 0);
  const JointMap r = parse_joint_map("units: mm\nreference: frame 12  # standing\n", "r.map");
  EXPECT_EQ(r.reference.frame, 12);
  EXPECT_EQ(r.reference.line, 2);
  EXPECT_EQ(r.reference.describe(), "frame 12");
  EXPECT_EQ(*r.units, BvhUnits::kMillimetres);
  EXPECT_TRUE(parse_joint_map("reference: rest\n", "r.map").reference.rest);
  EXPECT_EQ(error_line("root Hips\nreference: frame -1\n"), 2);
  EXPECT_EQ(error_line("reference: frame\n"), 1);
  EXPECT_EQ(error_line("reference: frame 2.5\n"), 1);
  EXPECT_EQ(error_line("reference: first\n"), 1);
  EXPECT_EQ(error_line("reference: rest 3\n"), 1);
  EXPECT_EQ(detect_units(1700.0, "x"), BvhUnits::kMillimetres);
  EXPECT_THROW(detect_units(400.0, "x"), BvhError);
}

TEST_F(BvhTest, JointMapNamingAMissingJointFailsAtItsLine) {
  const BvhClip clip = parse_bvh(kSmall, "small.bvh");
  const JointMap map = parse_joint_map("root Hips\n\nlhip LeftUpLeg\nlknee LeftLeg\n", "small.map");
  try {
    retarget_bvh(clip, map, humanoid_, 0.01);
    ADD_FAILURE() << "no error";
  } catch (const BvhError& e) {
    EXPECT_EQ(e.file(), "small.map");
    EXPECT_EQ(e.line(), 4);
  }
  EXPECT_THROW(retarget_bvh(clip, cmu_map_, humanoid_, 0.0), std::invalid_argument);
}

TEST_F(BvhTest, LoadsFromFiles) {
  const std::filesystem::path dir = FORCECAP_TEST_TMP;
  std::filesystem::create_directories(dir);
  const std::filesystem::path file = dir / "bvh_test_game.bvh";
  std::ofstream(file) << write_test_bvh(game22(), random_poses(game_map_, 2, 0, 6), 2, 1.0, 1.0 / 30);
  const BvhClip clip = load_bvh(file);
  EXPECT_EQ(clip.num_frames(), 2);
  EXPECT_EQ(clip.file, file.string());
  try {
    load_bvh(dir / "missing.bvh");
    ADD_FAILURE() << "no error";
  } catch (const BvhError& e) {
    EXPECT_EQ(e.line(), 0);
  }
}

}  // namespace
}  // namespace forcecap
