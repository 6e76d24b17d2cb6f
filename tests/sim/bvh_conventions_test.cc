// BVH files in the two exporter conventions that break a rest-pose retargeting, written here from
// one known motion so the truth is known:
//  - Maya-style joint orients (the Bandai Namco clips' layout and names): every bone along its
//    joint's own x axis, a random twist of each joint frame about its bone, the orientation baked
//    into the rotation channels, six channels on every joint, an extra joint_Root above the hips,
//    30 fps, centimetres; the pose with all rotations zero is no pose (bones end to end along x).
//  - CC_Base (Reallusion / iClone) style: with zero rotations every bone along its parent's +Y (the
//    limbs straight up), twist and share bones of zero length that move on their own, 60 fps.
// Both import with the shipped maps alone (models/bvh/bandai2.map, models/bvh/cc_base.map):
// segment directions of the humanoid (MuJoCo kinematics) against the BVH's forward kinematics,
// the pelvis's left-right axis against the hips', the forward direction found from the hips.
// Then the errors: implausible sizes, a reference frame outside the clip, swapped sides, and a
// retargeting check failure naming the joint and the time.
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
#include "sim/bvh.h"

namespace forcecap {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
const std::filesystem::path kConventionsSource = FORCECAP_SOURCE_DATA_DIR;

using V = Eigen::Vector3d;
using M = Eigen::Matrix3d;

M rot(const V& axis, double deg) { return Eigen::AngleAxisd(deg * kDeg, axis.normalized()).toRotationMatrix(); }

// one joint of a test skeleton: offset from the parent in the world frame (x forward, y left,
// z up) with the actor standing, arms hanging; `end` marks an End Site
struct Bone {
  std::string name;
  std::string parent;
  V offset;
  bool end = false;
};

// the standing skeleton in the Bandai Namco names (joint_Root above the hips)
std::vector<Bone> bandai_skeleton() {
  std::vector<Bone> b{{"joint_Root", "", V::Zero()},
                      {"Hips", "joint_Root", V(0, 0, 0.95)},
                      {"Spine", "Hips", V(0, 0, 0.10)},
                      {"Chest", "Spine", V(0, 0, 0.20)},
                      {"Neck", "Chest", V(0, 0, 0.22)},
                      {"Head", "Neck", V(0, 0, 0.08)},
                      {"", "Head", V::Zero(), true}};  // a zero End Site, as in the clips
  for (const double s : {1.0, -1.0}) {
    const std::string x = s > 0 ? "_L" : "_R";
    b.push_back({"Shoulder" + x, "Chest", V(0, s * 0.04, 0.18)});
    b.push_back({"UpperArm" + x, "Shoulder" + x, V(0, s * 0.14, 0)});
    b.push_back({"LowerArm" + x, "UpperArm" + x, V(0, 0, -0.28)});
    b.push_back({"Hand" + x, "LowerArm" + x, V(0, 0, -0.25)});
    b.push_back({"", "Hand" + x, V(0, 0, -0.08), true});
    b.push_back({"UpperLeg" + x, "Hips", V(0, s * 0.10, -0.07)});
    b.push_back({"LowerLeg" + x, "UpperLeg" + x, V(0, 0, -0.43)});
    b.push_back({"Foot" + x, "LowerLeg" + x, V(0, 0, -0.42)});
    b.push_back({"Toes" + x, "Foot" + x, V(0.14, 0, -0.03)});
    b.push_back({"", "Toes" + x, V(0.06, 0, 0), true});
  }
  return b;
}

// the standing skeleton in CC_Base names, with zero-length twist and share bones
std::vector<Bone> cc_skeleton() {
  std::vector<Bone> b{{"CC_Base_BoneRoot", "", V::Zero()},
                      {"CC_Base_Hip", "CC_Base_BoneRoot", V::Zero()},  // placed by its channels
                      {"CC_Base_Pelvis", "CC_Base_Hip", V::Zero()},
                      {"CC_Base_Waist", "CC_Base_Hip", V(0, 0, 0.10)},
                      {"CC_Base_Spine01", "CC_Base_Waist", V(0, 0, 0.10)},
                      {"CC_Base_Spine02", "CC_Base_Spine01", V(0, 0, 0.10)},
                      {"CC_Base_NeckTwist01", "CC_Base_Spine02", V(0, 0, 0.22)},
                      {"CC_Base_NeckTwist02", "CC_Base_NeckTwist01", V(0, 0, 0.04)},
                      {"CC_Base_Head", "CC_Base_NeckTwist02", V(0, 0, 0.04)},
                      {"", "CC_Base_Head", V(0, 0, 0.18), true}};
  for (const double s : {1.0, -1.0}) {
    const std::string x = s > 0 ? "CC_Base_L_" : "CC_Base_R_";
    b.push_back({x + "Clavicle", "CC_Base_Spine02", V(0, s * 0.04, 0.18)});
    b.push_back({x + "Upperarm", x + "Clavicle", V(0, s * 0.14, 0)});
    b.push_back({x + "UpperarmTwist01", x + "Upperarm", V::Zero()});
    b.push_back({"", x + "UpperarmTwist01", V::Zero(), true});
    b.push_back({x + "Forearm", x + "Upperarm", V(0, 0, -0.28)});
    b.push_back({x + "ElbowShareBone", x + "Forearm", V::Zero()});
    b.push_back({"", x + "ElbowShareBone", V::Zero(), true});
    b.push_back({x + "ForearmTwist01", x + "Forearm", V(0, 0, -0.001)});
    b.push_back({"", x + "ForearmTwist01", V::Zero(), true});
    b.push_back({x + "Hand", x + "Forearm", V(0, 0, -0.25)});
    b.push_back({"", x + "Hand", V(0, 0, -0.08), true});
    b.push_back({x + "Thigh", "CC_Base_Pelvis", V(0, s * 0.10, -0.07)});
    b.push_back({x + "ThighTwist01", x + "Thigh", V::Zero()});
    b.push_back({"", x + "ThighTwist01", V::Zero(), true});
    b.push_back({x + "Calf", x + "Thigh", V(0, 0, -0.43)});
    b.push_back({x + "KneeShareBone", x + "Calf", V::Zero()});
    b.push_back({"", x + "KneeShareBone", V::Zero(), true});
    b.push_back({x + "Foot", x + "Calf", V(0, 0, -0.42)});
    b.push_back({x + "ToeBase", x + "Foot", V(0.14, 0, -0.03)});
    b.push_back({"", x + "ToeBase", V(0.06, 0, 0), true});
  }
  return b;
}

// a pose: the hips' position (world, m) and joint rotations relative to the parent in world axes
struct ConventionsPose {
  V root = V(0, 0, 0.95);
  std::map<std::string, M> rotation;
};

// The known motion: frame 0 standing, facing `heading` deg; then random poses inside the
// humanoid's ranges (3-DOF joints up to 20 deg about random axes, elbows flexed 10..110 deg,
// knees 10..80 deg, ankles -15..15 deg about the lateral axis), the hips turning and tilting.
// `names` gives the BVH joint of each humanoid group.
std::vector<ConventionsPose> known_motion(const std::map<std::string, std::string>& names, int n,
                               double heading, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto axis = [&] { return V(u(rng), u(rng), u(rng) + 1e-3); };
  std::vector<ConventionsPose> poses;
  for (int i = 0; i < n; ++i) {
    ConventionsPose p;
    p.root = V(0.02 * i, 0.01 * u(rng), 0.93 + 0.02 * u(rng));
    p.rotation[names.at("root")] = rot(V::UnitZ(), heading + (i == 0 ? 0.0 : 15 * u(rng)));
    if (i == 0) {
      poses.push_back(p);
      continue;
    }
    p.rotation[names.at("root")] *= rot(axis(), 10 * u(rng));
    for (const char* g : {"lumbar", "thoracic", "neck", "lshoulder", "rshoulder", "lhip", "rhip"}) {
      p.rotation[names.at(g)] = rot(axis(), 20 * u(rng));
    }
    p.rotation[names.at("lelbow")] = rot(V::UnitY(), -(60 + 50 * u(rng)));
    p.rotation[names.at("relbow")] = rot(V::UnitY(), -(60 + 50 * u(rng)));
    p.rotation[names.at("lknee")] = rot(V::UnitY(), 45 + 35 * u(rng));
    p.rotation[names.at("rknee")] = rot(V::UnitY(), 45 + 35 * u(rng));
    p.rotation[names.at("lankle")] = rot(V::UnitY(), 15 * u(rng));
    p.rotation[names.at("rankle")] = rot(V::UnitY(), 15 * u(rng));
    poses.push_back(p);
  }
  return poses;
}

// a rotation as Euler angles in degrees about the axes in order (R = R_a0 R_a1 R_a2)
std::string euler_text(const M& r, const std::vector<int>& axes) {
  const V e = r.eulerAngles(axes[0], axes[1], axes[2]) / kDeg;
  std::ostringstream s;
  s.precision(12);
  s << e[0] << " " << e[1] << " " << e[2];
  return s.str();
}

// How a file lays out the joint frames: each joint's frame B (file axes) at the standing pose.
using FrameRule = std::function<M(const V& bone_dir_file, std::mt19937_64& rng)>;

// Writes the motion as a Y-up BVH in `unit` metres per file unit: each joint's frame is
// rule(direction of its first child bone), every rotation channel holds B_p^T R_j B_j and every
// offset B_p^T o_j (file axes); `six` gives every joint six channels, else the joints get three.
std::string write_bvh(const std::vector<Bone>& bones, const std::vector<ConventionsPose>& poses,
                      const FrameRule& rule, bool six, double unit, double frame_time,
                      std::uint64_t seed) {
  M c;  // file -> world: y up, file z forward
  c << 0, 0, 1, 1, 0, 0, 0, 1, 0;
  std::mt19937_64 rng(seed);
  std::map<std::string, M> frame;
  for (const Bone& b : bones) {
    if (b.end) continue;
    V dir = V::UnitZ();
    for (const Bone& child : bones) {
      if (child.parent == b.name && child.offset.norm() > 1e-6) {
        dir = child.offset.normalized();
        break;
      }
    }
    frame[b.name] = rule(c.transpose() * dir, rng);
  }
  const char* kChannels = "Zrotation Xrotation Yrotation";
  const std::vector<int> axes{2, 0, 1};
  std::ostringstream out;
  out.precision(12);
  std::vector<const Bone*> order;
  std::function<void(const Bone&, int)> write = [&](const Bone& b, int depth) {
    const std::string pad(static_cast<size_t>(depth), '\t');
    const M parent = b.parent.empty() ? M::Identity() : frame.at(b.parent);
    const V o = parent.transpose() * c.transpose() * b.offset / unit;
    if (b.end) {
      out << pad << "End Site\n" << pad << "{\n" << pad << "\tOFFSET " << o.x() << " " << o.y()
          << " " << o.z() << "\n" << pad << "}\n";
      return;
    }
    const bool pos = six || b.parent.empty() || b.name == bones[1].name;
    out << pad << (b.parent.empty() ? "ROOT " : "JOINT ") << b.name << "\n" << pad << "{\n"
        << pad << "\tOFFSET " << o.x() << " " << o.y() << " " << o.z() << "\n" << pad
        << "\tCHANNELS " << (pos ? "6 Xposition Yposition Zposition " : "3 ") << kChannels << "\n";
    order.push_back(&b);
    for (const Bone& child : bones) {
      if (child.parent == b.name) write(child, depth + 1);
    }
    out << pad << "}\n";
  };
  out << "HIERARCHY\n";
  write(bones.front(), 0);
  out << "MOTION\nFrames: " << poses.size() << "\nFrame Time: " << frame_time << "\n";
  for (const ConventionsPose& pose : poses) {
    for (const Bone* b : order) {
      const auto it = pose.rotation.find(b->name);
      const M r = it == pose.rotation.end() ? M::Identity() : it->second;
      const M parent = b->parent.empty() ? M::Identity() : frame.at(b->parent);
      const M local = parent.transpose() * c.transpose() * r * c * frame.at(b->name);
      const bool pos = six || b->parent.empty() || b->name == bones[1].name;
      if (pos) {
        // the hips' channels hold their place under the extra root; others their offset
        const V p = parent.transpose() * c.transpose() *
                    (b->name == bones[1].name ? pose.root : b->offset) / unit;
        out << p.x() << " " << p.y() << " " << p.z() << " ";
      }
      out << euler_text(local, axes) << " ";
    }
    out << "\n";
  }
  return out.str();
}

// a frame whose `axis` (0 = x, 1 = y) lies along d, turned by a random angle about d
FrameRule along(int axis) {
  return [axis](const V& d, std::mt19937_64& rng) {
    std::uniform_real_distribution<double> u(-180.0, 180.0);
    const V a = V::Unit(axis);
    return M(Eigen::Quaterniond::FromTwoVectors(a, d).toRotationMatrix() * rot(a, u(rng)));
  };
}

// the humanoid segments and the BVH bones they follow
struct Pair {
  const char* from;
  const char* to;  // body, or site when to_site
  bool to_site;
  std::string bvh_from;
  std::string bvh_to;
  // a foot: its BVH bone ends at the toe joint, its humanoid segment at the sole's toe, so the
  // humanoid segment must turn as the BVH bone's joint turns since frame 0 (flat, both)
  bool rigid = false;
};

// largest angle (deg) between humanoid segments and BVH bones over the frames
double worst_angle(const BvhClip& clip, const Humanoid& humanoid, const std::vector<Pair>& pairs,
                   const std::vector<Eigen::VectorXd>& qpos, double heading, double tolerance) {
  BodyModel model(humanoid);
  mjData* d = mj_makeData(model.model());
  M c;
  c << 0, 0, 1, 1, 0, 0, 0, 1, 0;
  const M to_world = rot(V::UnitZ(), -heading) * c;
  double worst = 0;
  std::map<std::string, V> first;  // rigid pairs: the humanoid segment at frame 0
  const std::vector<Eigen::Isometry3d> g0 = clip.global_poses(0);
  for (int f = 0; f < clip.num_frames(); ++f) {
    for (int i = 0; i < model.nq(); ++i) d->qpos[i] = qpos[static_cast<size_t>(f)][i];
    mj_kinematics(model.model(), d);
    const std::vector<Eigen::Isometry3d> g = clip.global_poses(f);
    for (const Pair& p : pairs) {
      const int from = mj_name2id(model.model(), mjOBJ_BODY, p.from);
      const int to = mj_name2id(model.model(), p.to_site ? mjOBJ_SITE : mjOBJ_BODY, p.to);
      const V a = p.to_site ? V(d->site_xpos + 3 * to) : V(d->xpos + 3 * to);
      const V h = (a - V(d->xpos + 3 * from)).normalized();
      const size_t jf = static_cast<size_t>(clip.find_joint(p.bvh_from));
      V b = (to_world * (g[static_cast<size_t>(clip.find_joint(p.bvh_to))].translation() -
                         g[jf].translation()))
                .normalized();
      if (p.rigid) {
        if (f == 0) first[p.from] = h;
        b = to_world * g[jf].linear() * g0[jf].linear().transpose() * to_world.transpose() *
            first[p.from];
      }
      const double err = std::acos(std::clamp(h.dot(b), -1.0, 1.0)) / kDeg;
      EXPECT_LT(err, tolerance) << "frame " << f << " " << p.from << " -> " << p.to;
      worst = std::max(worst, err);
    }
  }
  mj_deleteData(d);
  return worst;
}

std::vector<Pair> pairs_for(const std::map<std::string, std::string>& n, const std::string& lhand,
                            const std::string& rhand, const std::string& ltoe,
                            const std::string& rtoe, const std::string& head) {
  return {{"pelvis", "abdomen", false, n.at("root"), n.at("lumbar")},
          {"rthigh", "lthigh", false, n.at("rhip"), n.at("lhip")},
          {"abdomen", "thorax", false, n.at("lumbar"), n.at("thoracic")},
          {"thorax", "head", false, n.at("thoracic"), n.at("neck")},
          {"head", "kin_head", true, n.at("neck"), head},
          {"lupperarm", "lforearm", false, n.at("lshoulder"), n.at("lelbow")},
          {"rupperarm", "rforearm", false, n.at("rshoulder"), n.at("relbow")},
          {"lforearm", "lhand", false, n.at("lelbow"), lhand},
          {"rforearm", "rhand", false, n.at("relbow"), rhand},
          {"lthigh", "lshank", false, n.at("lhip"), n.at("lknee")},
          {"rthigh", "rshank", false, n.at("rhip"), n.at("rknee")},
          {"lshank", "lfoot", false, n.at("lknee"), n.at("lankle")},
          {"rshank", "rfoot", false, n.at("rknee"), n.at("rankle")},
          {"lfoot", "ltoe", true, n.at("lankle"), ltoe, true},
          {"rfoot", "rtoe", true, n.at("rankle"), rtoe, true}};
}

std::map<std::string, std::string> names_of(const JointMap& map) {
  std::map<std::string, std::string> n;
  for (const JointMapEntry& e : map.entries) n[e.humanoid] = e.bvh;
  return n;
}

class BvhConventions : public ::testing::Test {
 protected:
  void SetUp() override {
    bandai_map_ = load_joint_map(kConventionsSource / "models/bvh/bandai2.map");
    cc_map_ = load_joint_map(kConventionsSource / "models/bvh/cc_base.map");
  }
  // the Maya-style clip: 40 frames at 30 fps, facing 37 deg from the file's forward axis
  BvhClip maya_clip() const {
    const auto poses = known_motion(names_of(bandai_map_), 40, 37, 21);
    return parse_bvh(write_bvh(bandai_skeleton(), poses, along(0), true, 0.01, 1.0 / 30, 22),
                     "maya.bvh");
  }
  // the CC-style clip: 60 frames at 60 fps, facing -120 deg, twist bones moving on their own
  BvhClip cc_clip() const {
    auto poses = known_motion(names_of(cc_map_), 60, -120, 31);
    std::mt19937_64 rng(32);
    std::uniform_real_distribution<double> u(-60, 60);
    for (ConventionsPose& p : poses) {
      for (const char* t : {"CC_Base_L_UpperarmTwist01", "CC_Base_R_ThighTwist01",
                            "CC_Base_L_KneeShareBone", "CC_Base_R_ElbowShareBone"}) {
        p.rotation[t] = rot(V(u(rng), u(rng), 1), u(rng));
      }
    }
    return parse_bvh(write_bvh(cc_skeleton(), poses, along(1), false, 0.01, 1.0 / 60, 33),
                     "cc.bvh");
  }
  Humanoid humanoid_ = make_humanoid(Subject{1.70, 65.0, Sex::kFemale});
  JointMap bandai_map_;
  JointMap cc_map_;
};

TEST_F(BvhConventions, MayaJointOrientsFollowTheBonesWithTheShippedMap) {
  const BvhClip clip = maya_clip();
  // the zero pose is no pose: with every rotation zero the skeleton is not upright
  const std::vector<Eigen::Isometry3d> rest = clip.global_poses(-1);
  const double head_y = rest[static_cast<size_t>(clip.find_joint("Head"))].translation().y();
  EXPECT_LT(head_y, 50.0) << "the rest pose should not stand (head " << head_y << " cm up)";
  RetargetInfo info;
  const auto q = retarget_bvh(clip, bandai_map_, humanoid_, clip.frame_time, &info);
  ASSERT_EQ(q.size(), 40u);
  std::printf("maya-style: %s\n", info.describe().c_str());
  EXPECT_EQ(info.forward_source, "hips");
  // the subject faces 37 deg from the file's +z (forcecap's x) about y up
  EXPECT_NEAR(info.forward.z(), std::cos(37 * kDeg), 1e-6);
  EXPECT_NEAR(info.forward.x(), std::sin(37 * kDeg), 1e-6);
  EXPECT_NEAR(info.actor_height_m, 1.55, 1e-6);
  const double worst = worst_angle(clip, humanoid_,
                                   pairs_for(names_of(bandai_map_), "Hand_L", "Hand_R", "Toes_L",
                                             "Toes_R", "Head"),
                                   q, 37, 2.0);
  std::printf("maya-style: largest segment direction error %.2e deg\n", worst);
  // the first sample faces +x with a level pelvis and flat feet (the truth's frame 0)
  const Eigen::Quaterniond r0(q[0][3], q[0][4], q[0][5], q[0][6]);
  EXPECT_LT(Eigen::AngleAxisd(r0).angle() / kDeg, 1e-6);
  BodyModel model(humanoid_);
  mjData* d = mj_makeData(model.model());
  for (int i = 0; i < model.nq(); ++i) d->qpos[i] = q[0][i];
  mj_kinematics(model.model(), d);
  for (const char* side : {"l", "r"}) {
    const auto z = [&](const std::string& site) {
      return d->site_xpos[3 * mj_name2id(model.model(), mjOBJ_SITE, site.c_str()) + 2];
    };
    EXPECT_NEAR(z(std::string(side) + "heel"), z(std::string(side) + "toe"), 1e-6) << side;
  }
  mj_deleteData(d);
}

TEST_F(BvhConventions, CcBaseLimbsUpAndTwistBonesFollowTheBonesWithTheShippedMap) {
  const BvhClip clip = cc_clip();
  EXPECT_NEAR(clip.frame_time, 1.0 / 60, 1e-9);
  // with every rotation zero the limbs point straight up: the hips are the lowest joints
  const std::vector<Eigen::Isometry3d> rest = clip.global_poses(-1);
  const double foot_y = rest[static_cast<size_t>(clip.find_joint("CC_Base_L_Foot"))].translation().y();
  const double hip_y = rest[static_cast<size_t>(clip.find_joint("CC_Base_L_Thigh"))].translation().y();
  EXPECT_GT(foot_y, hip_y + 50.0);
  RetargetInfo info;
  const auto q = retarget_bvh(clip, cc_map_, humanoid_, clip.frame_time, &info);
  ASSERT_EQ(q.size(), 60u);
  std::printf("cc-style: %s\n", info.describe().c_str());
  EXPECT_TRUE(info.units_detected);
  EXPECT_EQ(info.units, BvhUnits::kCentimetres);
  EXPECT_EQ(info.forward_source, "hips");
  const double worst = worst_angle(clip, humanoid_,
                                   pairs_for(names_of(cc_map_), "CC_Base_L_Hand", "CC_Base_R_Hand",
                                             "CC_Base_L_ToeBase", "CC_Base_R_ToeBase",
                                             "CC_Base_Head"),
                                   q, -120, 2.0);
  std::printf("cc-style: largest segment direction error %.2e deg\n", worst);
  // the pelvis is not rolled at the first sample and the root scale is the legs' ratio
  const Eigen::Quaterniond r0(q[0][3], q[0][4], q[0][5], q[0][6]);
  EXPECT_LT(Eigen::AngleAxisd(r0).angle() / kDeg, 1e-6);
  EXPECT_GT(info.body_ratio, 0.9);
  EXPECT_LT(info.body_ratio, 1.1);
}

// the BvhError message of retarget_bvh, or "" when it succeeds
std::string retarget_error(const BvhClip& clip, const JointMap& map, const Humanoid& h) {
  try {
    retarget_bvh(clip, map, h, clip.frame_time);
  } catch (const BvhError& e) {
    return e.what();
  }
  return "";
}

JointMap edited(const JointMap& map, const std::string& from, const std::string& to) {
  std::ifstream in(map.file);
  std::ostringstream s;
  s << in.rdbuf();
  std::string text = s.str();
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return parse_joint_map(text, "edited.map");
}

TEST_F(BvhConventions, ImplausibleSizesNameTheUnitsAndTheReferencePose) {
  // the CC file's own rest pose (limbs up): the hips are the lowest joints
  const std::string rest = retarget_error(cc_clip(), edited(cc_map_, "reference: frame 0",
                                                            "reference: rest"), humanoid_);
  EXPECT_NE(rest.find("reference pose"), std::string::npos) << rest;
  EXPECT_NE(rest.find("not a"), std::string::npos) << rest;
  // centimetres read as metres: 155 m tall
  const std::string metres = retarget_error(maya_clip(), edited(bandai_map_, "units: cm",
                                                                "units: m"), humanoid_);
  EXPECT_NE(metres.find("155"), std::string::npos) << metres;
  EXPECT_NE(metres.find("units m"), std::string::npos) << metres;
  // centimetres read as millimetres: 15.5 cm tall
  const std::string mm = retarget_error(maya_clip(), edited(bandai_map_, "units: cm", "units: mm"),
                                        humanoid_);
  EXPECT_NE(mm.find("not a person's standing height"), std::string::npos) << mm;
  std::printf("errors:\n  %s\n  %s\n", rest.c_str(), metres.c_str());
}

TEST_F(BvhConventions, AReferenceFrameOutsideTheClipFailsAtItsLine) {
  const JointMap map = edited(bandai_map_, "reference: frame 0", "reference: frame 40");
  try {
    retarget_bvh(maya_clip(), map, humanoid_, 0.01);
    ADD_FAILURE() << "no error";
  } catch (const BvhError& e) {
    EXPECT_EQ(e.file(), "edited.map");
    EXPECT_EQ(e.line(), map.reference.line);
    EXPECT_NE(std::string(e.what()).find("frames are 0 to 39"), std::string::npos) << e.what();
  }
  // frame 39 is inside, and a later standing frame is as good a reference as the first
  const auto q = retarget_bvh(maya_clip(), edited(bandai_map_, "reference: frame 0",
                                                  "reference: frame 39"), humanoid_, 0.01);
  EXPECT_FALSE(q.empty());
}

TEST_F(BvhConventions, SwappedSidesAreNamed) {
  JointMap map = bandai_map_;
  for (JointMapEntry& e : map.entries) {
    const size_t l = e.bvh.find("_L");
    const size_t r = e.bvh.find("_R");
    if (l != std::string::npos) e.bvh.replace(l, 2, "_R");
    else if (r != std::string::npos) e.bvh.replace(r, 2, "_L");
  }
  const std::string error = retarget_error(maya_clip(), map, humanoid_);
  EXPECT_NE(error.find("swapped"), std::string::npos) << error;
}

TEST_F(BvhConventions, CheckFailureNamesTheJointsAndTheTime) {
  // a wrong map: the knees swapped, so each humanoid shank is asked to follow the other leg's
  JointMap map = bandai_map_;
  for (JointMapEntry& e : map.entries) {
    if (e.humanoid == "lknee") e.bvh = "LowerLeg_R";
    if (e.humanoid == "rknee") e.bvh = "LowerLeg_L";
  }
  const BvhClip clip = maya_clip();
  const std::string error = retarget_error(clip, map, humanoid_);
  std::printf("check failure (map): %s\n", error.c_str());
  EXPECT_NE(error.find("even without joint limits"), std::string::npos) << error;
  EXPECT_NE(error.find("joint map or the reference pose (frame 0)"), std::string::npos) << error;
  // every segment over the threshold is named with its BVH joint, its angle and its time, and
  // a joint of the swapped legs (a knee, or an ankle below it) is among them: which of them
  // crosses 15 degrees depends on the last bits of the knee's hinge-plane turn (gcc -O2 names
  // the right knee at 16.1 and both ankles, clang -O1 the ankles alone)
  RetargetInfo info;
  retarget_bvh(clip, map, humanoid_, clip.frame_time, &info,
               std::numeric_limits<double>::infinity());
  int named = 0;
  bool knee = false;
  for (const SegmentCheck& s : info.segments) {
    if (!(s.free_deg > kRetargetCheckDeg)) continue;
    char text[160];
    std::snprintf(text, sizeof text, "%s (%s) %.1f deg at t = %.3f s", s.group.c_str(),
                  s.bvh.c_str(), s.free_deg, s.free_time_s);
    EXPECT_NE(error.find(text), std::string::npos) << text << " in " << error;
    knee = knee || s.group.find("knee") != std::string::npos ||
           s.group.find("ankle") != std::string::npos;
    ++named;
  }
  EXPECT_GE(named, 1);
  EXPECT_TRUE(knee) << error;
}

TEST_F(BvhConventions, CheckFailureNamesAJointHeldAtItsLimit) {
  // frame 20 of 40 (t = 0.667 s) lifts the left toes 85 deg (the ankle stops at 40 degrees of
  // dorsiflexion): the retargeting follows it without limits, the ankle's limit holds the foot
  // 45 deg off its bone, over the 30-degree check
  auto poses = known_motion(names_of(bandai_map_), 40, 0, 41);
  poses[20].rotation["Foot_L"] = rot(V::UnitY(), -85);
  const BvhClip clip = parse_bvh(
      write_bvh(bandai_skeleton(), poses, along(0), true, 0.01, 1.0 / 30, 42), "ankle.bvh");
  const std::string error = retarget_error(clip, bandai_map_, humanoid_);
  std::printf("check failure (limits): %s\n", error.c_str());
  EXPECT_NE(error.find("lankle (Foot_L)"), std::string::npos) << error;
  EXPECT_NE(error.find("t = 0.667 s"), std::string::npos) << error;
  EXPECT_NE(error.find("with the joint limits"), std::string::npos) << error;
  EXPECT_NE(error.find("joint ranges"), std::string::npos) << error;
  EXPECT_EQ(error.find("rankle"), std::string::npos) << error;
  EXPECT_EQ(error.rfind(bandai_map_.file + ":" + std::to_string(bandai_map_.find("lankle")->line),
                        0),
            0u)
      << error;
}

}  // namespace
}  // namespace forcecap
