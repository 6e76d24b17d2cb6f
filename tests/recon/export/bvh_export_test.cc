// The BVH export read back by the project's own BVH reader (sim/bvh.h): every joint's rotation,
// every joint position by forward kinematics, and every hinge angle against the poses written.
#include <cmath>
#include <numbers>
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "recon/body/kinematics.h"
#include "recon/export/bvh_export.h"
#include "sim/bvh.h"
#include "tests/recon/export/export_fixture.h"

namespace forcecap {
namespace {

constexpr double kDegExport = 180.0 / std::numbers::pi;

// random poses: every hinge uniform over its range, the root anywhere in a 2 m box with any
// orientation (so that the root's Euler angles cover the whole sphere, gimbal region included)
ExportData random_motion(const Subject& subject, int frames, std::uint64_t seed) {
  ExportData data;
  data.humanoid = make_humanoid(subject);
  data.qpos_names = qpos_names(data.humanoid);
  data.frame_time = 1.0 / 120;
  data.evenly_spaced = true;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> n(0, 1);
  for (int f = 0; f < frames; ++f) {
    ExportFrame frame;
    frame.pose.t = f * data.frame_time;
    Eigen::VectorXd q(7 + static_cast<long>(data.humanoid.joints.size()));
    q.head<3>() = Eigen::Vector3d(2 * u(rng) - 1, 2 * u(rng) - 1, 2 * u(rng));
    Eigen::Vector4d quat(n(rng), n(rng), n(rng), n(rng));
    q.segment<4>(3) = quat.normalized();
    for (std::size_t j = 0; j < data.humanoid.joints.size(); ++j) {
      const HumanoidJoint& joint = data.humanoid.joints[j];
      q[7 + static_cast<long>(j)] = joint.lower + (joint.upper - joint.lower) * u(rng);
    }
    frame.pose.qpos = q;
    data.frames.push_back(frame);
  }
  return data;
}

Eigen::Matrix3d xmat(const mjData* d, int body) {
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->xmat + 9 * body);
}

double angle_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return kDegExport * Eigen::AngleAxisd(a.transpose() * b).angle();
}

TEST(BvhExport, RandomPosesReadBackByTheProjectsParser) {
  const Subject subject{1.68, 61.0, Sex::kFemale};
  const ExportData data = random_motion(subject, 300, 15);
  const BvhClip clip = parse_bvh(format_bvh(data), "random.bvh");
  const BodyModel body(data.humanoid);
  BodyData state(body);
  const mjModel* m = body.model();
  const Eigen::Matrix3d c = yup_from_world();
  ASSERT_EQ(clip.num_frames(), 300);
  EXPECT_NEAR(clip.frame_time, 1.0 / 120, 1e-8);

  double worst_local = 0, worst_global = 0, worst_pos_mm = 0, worst_hinge = 0, worst_end_mm = 0;
  for (int f = 0; f < clip.num_frames(); ++f) {
    const Eigen::VectorXd& q = data.frames[static_cast<std::size_t>(f)].pose.qpos;
    set_state(body, state, q);
    const std::vector<Eigen::Isometry3d> fk = clip.global_poses(f);
    for (std::size_t j = 0; j < clip.joints.size(); ++j) {
      const BvhJoint& bj = clip.joints[j];
      if (bj.end_site) {
        // the foot's End Site is the toe site at sole level
        if (bj.name == "lfoot/End" || bj.name == "rfoot/End") {
          const Eigen::Vector3d toe = site_position(body, state, body.site(bj.name[0] == 'l' ? "ltoe" : "rtoe"));
          worst_end_mm = std::max(worst_end_mm, 1000 * (c.transpose() * fk[j].translation() - toe).norm());
        }
        continue;
      }
      const int b = mj_name2id(m, mjOBJ_BODY, bj.name.c_str());
      ASSERT_GE(b, 0) << bj.name;
      // the same rotation a second way: MuJoCo's world frames of the body and its parent
      const Eigen::Matrix3d world = xmat(state.d, b);
      const Eigen::Matrix3d local = bj.parent < 0 ? world : xmat(state.d, m->body_parentid[b]).transpose() * world;
      const Eigen::Matrix3d from_file = clip.local_rotation(f, static_cast<int>(j)).toRotationMatrix();
      worst_local = std::max(worst_local, angle_deg(c * local * c.transpose(), from_file));
      worst_global = std::max(worst_global, angle_deg(c * world * c.transpose(), fk[j].linear()));
      const Eigen::Vector3d xpos(state.d->xpos[3 * b], state.d->xpos[3 * b + 1], state.d->xpos[3 * b + 2]);
      worst_pos_mm = std::max(worst_pos_mm, 1000 * (c.transpose() * fk[j].translation() - xpos).norm());
      // each hinge's angle straight from its channel: X = x hinge, Z = -(y hinge), Y = z hinge,
      // up to the writer's choice among the triples of one rotation (continuous_xzy_deg: these
      // random poses jump from frame to frame): the hinges' triple or (X + 180, 180 - Z, Y + 180),
      // each modulo 360
      if (bj.parent < 0) continue;
      Eigen::Vector3d hinges = Eigen::Vector3d::Zero(), channels = Eigen::Vector3d::Zero();
      for (int k = 0; k < m->body_jntnum[b]; ++k) {
        const int jnt = m->body_jntadr[b] + k;
        if (m->jnt_type[jnt] != mjJNT_HINGE) continue;
        const int axis = m->jnt_axis[3 * jnt] > 0.5 ? 0 : m->jnt_axis[3 * jnt + 1] > 0.5 ? 1 : 2;
        hinges[axis] = (axis == 1 ? -1 : 1) * kDegExport * q[m->jnt_qposadr[jnt]];
      }
      for (int axis = 0; axis < 3; ++axis) {
        const BvhChannel want = axis == 0 ? BvhChannel::kXrotation : axis == 1 ? BvhChannel::kZrotation : BvhChannel::kYrotation;
        int col = -1;
        for (std::size_t ch = 0; ch < bj.channels.size(); ++ch)
          if (bj.channels[ch] == want) col = bj.first_channel + static_cast<int>(ch);
        ASSERT_GE(col, 0);
        channels[axis] = clip.frames(f, col);
      }
      auto off = [](const Eigen::Vector3d& x, const Eigen::Vector3d& y) {
        double worst = 0;
        for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(std::remainder(x[k] - y[k], 360.0)));
        return worst;
      };
      const Eigen::Vector3d other(hinges[0] + 180, 180 - hinges[1], hinges[2] + 180);
      worst_hinge = std::max(worst_hinge, std::min(off(channels, hinges), off(channels, other)));
    }
  }
  EXPECT_LT(worst_local, 0.01) << "joint rotations, deg";
  EXPECT_LT(worst_global, 0.01) << "segment orientations, deg";
  EXPECT_LT(worst_hinge, 0.01) << "hinge angles, deg";
  EXPECT_LT(worst_pos_mm, 0.1) << "joint positions, mm";
  EXPECT_LT(worst_end_mm, 0.1) << "toe End Sites, mm";
  // a wrong axis mapping or channel order shows as degrees, not hundredths
  std::printf("worst: local %.2e deg, global %.2e deg, hinge %.2e deg, joints %.2e mm, toes %.2e mm\n",
              worst_local, worst_global, worst_hinge, worst_pos_mm, worst_end_mm);
}

TEST(BvhExport, SkeletonIsTheHumanoidsInMetresYUp) {
  const Subject subject{1.83, 82.0, Sex::kMale};
  const ExportData data = random_motion(subject, 2, 3);
  const BvhClip clip = parse_bvh(format_bvh(data), "skeleton.bvh");
  const BodyModel body(data.humanoid);
  // one BVH joint per body, named as the body, in the body order
  std::vector<std::string> names;
  for (const BvhJoint& j : clip.joints)
    if (!j.end_site) names.push_back(j.name);
  ASSERT_EQ(names.size(), body.bodies().size());
  for (std::size_t i = 0; i < names.size(); ++i)
    EXPECT_EQ(names[i], mj_id2name(body.model(), mjOBJ_BODY, body.bodies()[i]));
  // the rest pose stands sole to vertex at the subject's height along Y: the importer's units
  // (metres, Blender's scale 1) and up axis are right
  EXPECT_NEAR(clip.rest_height(1), subject.height, 1e-5);
  EXPECT_EQ(detect_units(clip.rest_height(1), "skeleton.bvh"), BvhUnits::kMetres);
  const BvhJoint& root = clip.joints[0];
  ASSERT_EQ(root.channels.size(), 6u);
  EXPECT_EQ(root.channels[0], BvhChannel::kXposition);
  EXPECT_EQ(root.channels[3], BvhChannel::kXrotation);
  EXPECT_EQ(root.channels[4], BvhChannel::kZrotation);
  EXPECT_EQ(root.channels[5], BvhChannel::kYrotation);
  // the left shoulder lies toward -Z (BVH Z is the subject's right)
  const int lupperarm = clip.find_joint("lupperarm");
  ASSERT_GE(lupperarm, 0);
  EXPECT_LT(clip.joints[static_cast<std::size_t>(lupperarm)].offset.z(), -0.1);
}

TEST(BvhExport, RootEulerAnglesStayContinuous) {
  // a full turn about the vertical in 1 degree steps: no 360 degree jumps between frames
  ExportData data = random_motion(Subject{}, 400, 4);
  for (std::size_t f = 0; f < data.frames.size(); ++f) {
    const double yaw = 0.5 * static_cast<double>(f) * std::numbers::pi / 180 * 2;
    const Eigen::Quaterniond q(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()));
    data.frames[f].pose.qpos.segment<4>(3) << q.w(), q.x(), q.y(), q.z();
  }
  const BvhClip clip = parse_bvh(format_bvh(data), "turn.bvh");
  double largest_step = 0;
  for (int f = 1; f < clip.num_frames(); ++f)
    for (int k = 3; k < 6; ++k) largest_step = std::max(largest_step, std::abs(clip.frames(f, k) - clip.frames(f - 1, k)));
  EXPECT_LT(largest_step, 5.0);
}

TEST(BvhExport, UnevenPosesAreRefusedNamingTheLine) {
  ExportData data = random_motion(Subject{}, 5, 5);
  data.session = "/s";
  data.frames[3].pose.t += 0.004;
  data.evenly_spaced = false;
  try {
    format_bvh(data);
    FAIL() << "no error";
  } catch (const ExportError& e) {
    EXPECT_EQ(e.file(), "/s/poses.csv");
    EXPECT_EQ(e.line(), 5);  // the header is line 1, pose 3 line 5
    EXPECT_NE(e.reason().find("BVH needs evenly spaced poses"), std::string::npos) << e.reason();
  }
}

}  // namespace
}  // namespace forcecap

namespace forcecap {
namespace {

// The file as a BVH consumer that knows nothing of the writer reads it: sim/bvh.h's retargeting
// (bone directions matched segment by segment, docs/bvh.md) with a joint map that only names the
// joints, the up axis, the units and the rest pose. The motion it recovers on the same humanoid
// puts every joint centre within millimetres of where the exported poses had it.
TEST(BvhExport, RetargetingTheFileRecoversTheMotion) {
  const testing::ExportedSession& e = testing::exported_session();
  const BvhClip clip = parse_bvh(format_bvh(e.data), "session.bvh");
  const JointMap map = parse_joint_map(
      "up: y\nunits: m\nreference: rest\n"
      "root pelvis\nlumbar abdomen\nthoracic thorax\nneck head\n"
      "lshoulder lupperarm\nlelbow lforearm\nrshoulder rupperarm\nrelbow rforearm\n"
      "lhip lthigh\nlknee lshank\nlankle lfoot\nrhip rthigh\nrknee rshank\nrankle rfoot\n",
      "forcecap.map");
  RetargetInfo info;
  const std::vector<Eigen::VectorXd> q = retarget_bvh(clip, map, e.data.humanoid, e.data.frame_time, &info);
  ASSERT_GE(q.size(), e.data.frames.size() - 1);
  EXPECT_EQ(info.forward_source, "hips");
  EXPECT_NEAR(info.forward.x(), 1.0, 1e-6);  // the subject faces BVH +X, forcecap's +x
  EXPECT_NEAR(info.body_ratio, 1.0, 1e-6);
  const BodyModel body(e.data.humanoid);
  BodyData a(body), b(body);
  double worst_mm = 0;
  for (std::size_t f = 0; f + 1 < e.data.frames.size(); f += 5) {
    set_state(body, a, e.data.frames[f].pose.qpos);
    set_state(body, b, q[f]);
    // relative to the pelvis: the retargeting moves the motion to start at x = y = 0, soles at 0
    for (const int id : body.bodies()) {
      Eigen::Vector3d pa, pb;
      for (int k = 0; k < 3; ++k) {
        pa[k] = a.d->xpos[3 * id + k] - a.d->xpos[3 * body.root_body() + k];
        pb[k] = b.d->xpos[3 * id + k] - b.d->xpos[3 * body.root_body() + k];
      }
      worst_mm = std::max(worst_mm, 1000 * (pa - pb).norm());
    }
  }
  std::printf("retargeted joint centres vs the exported poses: worst %.3f mm; %s\n", worst_mm, info.describe().c_str());
  // what remains is the retargeting's own (a bone direction leaves the ankle's and the
  // forearm's twist to its reference-pose rule): 2.3 mm and 0.7 degrees measured; a mirrored or
  // swapped axis in the file moves joints by centimetres and turns the forward direction
  EXPECT_LT(worst_mm, 5.0);
  ASSERT_FALSE(info.segments.empty());
  EXPECT_LT(info.segments.front().worst_deg, 2.0);
}

}  // namespace
}  // namespace forcecap

namespace forcecap {
namespace {

// the two Euler triples continuous_xzy_deg chooses between are one rotation, computed a second way
TEST(BvhExport, TheTwoXzyTriplesAreOneRotation) {
  std::mt19937_64 rng(16);
  std::uniform_real_distribution<double> u(-400, 400);
  auto xzy = [](const Eigen::Vector3d& deg) {
    const Eigen::Vector3d r = deg / kDegExport;
    return (Eigen::AngleAxisd(r[0], Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(r[1], Eigen::Vector3d::UnitZ()) *
            Eigen::AngleAxisd(r[2], Eigen::Vector3d::UnitY())).toRotationMatrix();
  };
  double worst = 0;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d angles(u(rng), u(rng), u(rng)), previous(u(rng), u(rng), u(rng));
    const Eigen::Vector3d chosen = continuous_xzy_deg(angles, &previous);
    worst = std::max(worst, angle_deg(xzy(angles), xzy(chosen)));
    // and it is the nearest of the candidates: never farther than the given triple wrapped
    Eigen::Vector3d wrapped;
    for (int k = 0; k < 3; ++k) wrapped[k] = previous[k] + std::remainder(angles[k] - previous[k], 360.0);
    EXPECT_LE((chosen - previous).squaredNorm(), (wrapped - previous).squaredNorm() + 1e-9);
    for (int k = 0; k < 3; ++k) EXPECT_LE(std::abs(chosen[k] - previous[k]), 180.0 + 1e-9);
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_EQ(continuous_xzy_deg(Eigen::Vector3d(10, 95, -170), nullptr), Eigen::Vector3d(10, 95, -170));
}

// A bend of the root forward through +90 and back through -90 degrees (the Euler angles' middle
// one, BVH Z: exactly 90 at two frames), while it turns past 180 and 360 about the vertical and
// a hinge, stored wrapped to (-180, 180] the way an atan2 gives it, turns past 180: every channel
// steps as little as the rotation does, and the project's reader gets the rotations back.
TEST(BvhExport, ChannelsStayContinuousThroughABendPast90AndATurnPast180) {
  ExportData data = random_motion(Subject{}, 481, 6);
  const Eigen::Matrix3d c = yup_from_world();
  const long hinge = 7;  // the first hinge of the humanoid
  for (std::size_t f = 0; f < data.frames.size(); ++f) {
    const double i = static_cast<double>(f);
    // pitch 0 -> 120 -> -120 -> 0 in 1 degree steps
    const double pitch = f <= 120 ? i : f <= 360 ? 240 - i : i - 480;
    const double roll = 20 + 10 * std::sin(i / 40), yaw = 100 + 0.625 * i;
    const Eigen::Matrix3d bvh = (Eigen::AngleAxisd(roll / kDegExport, Eigen::Vector3d::UnitX()) *
                                 Eigen::AngleAxisd(pitch / kDegExport, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(yaw / kDegExport, Eigen::Vector3d::UnitY())).toRotationMatrix();
    const Eigen::Quaterniond q(c.transpose() * bvh * c);
    Eigen::VectorXd& qpos = data.frames[f].pose.qpos;
    qpos.head<3>() = Eigen::Vector3d(0, 0, 1);
    qpos.segment<4>(3) << q.w(), q.x(), q.y(), q.z();
    qpos.tail(qpos.size() - 7).setZero();
    qpos[hinge] = std::remainder(150 + 0.25 * i, 360.0) / kDegExport;  // 150 .. 270 degrees, wrapped
  }
  const BvhClip clip = parse_bvh(format_bvh(data), "bend.bvh");
  const BodyModel body(data.humanoid);
  BodyData state(body), before(body);
  const mjModel* m = body.model();
  double worst_rotation_step = 0, worst_channel_step = 0, worst_local = 0;
  for (int f = 0; f < clip.num_frames(); ++f) {
    set_state(body, state, data.frames[static_cast<std::size_t>(f)].pose.qpos);
    if (f > 0) set_state(body, before, data.frames[static_cast<std::size_t>(f - 1)].pose.qpos);
    for (std::size_t j = 0; j < clip.joints.size(); ++j) {
      const BvhJoint& bj = clip.joints[j];
      if (bj.end_site) continue;
      const int b = mj_name2id(m, mjOBJ_BODY, bj.name.c_str());
      auto local = [&](const mjData* d) {
        return bj.parent < 0 ? xmat(d, b) : Eigen::Matrix3d(xmat(d, m->body_parentid[b]).transpose() * xmat(d, b));
      };
      worst_local = std::max(worst_local, angle_deg(c * local(state.d) * c.transpose(),
                                                    clip.local_rotation(f, static_cast<int>(j)).toRotationMatrix()));
      if (f == 0) continue;
      worst_rotation_step = std::max(worst_rotation_step, angle_deg(local(before.d), local(state.d)));
      for (std::size_t ch = 0; ch < bj.channels.size(); ++ch) {
        if (bj.channels[ch] == BvhChannel::kXposition || bj.channels[ch] == BvhChannel::kYposition ||
            bj.channels[ch] == BvhChannel::kZposition) {
          continue;
        }
        const int col = bj.first_channel + static_cast<int>(ch);
        worst_channel_step = std::max(worst_channel_step, std::abs(clip.frames(f, col) - clip.frames(f - 1, col)));
      }
    }
  }
  std::printf("largest step: rotation %.2f deg, channel %.2f deg; rotations read back within %.2e deg\n",
              worst_rotation_step, worst_channel_step, worst_local);
  EXPECT_LT(worst_rotation_step, 3.0);  // the motion is smooth: a few degrees a frame at most
  // the other branch at the bend would step 140 degrees, a wrap 360
  EXPECT_LT(worst_channel_step, 30.0);
  EXPECT_LT(worst_local, 0.01);
  // the hinge's channel went on past 180 to 270 instead of wrapping to -90
  int jnt = -1;
  for (int k = 0; k < m->njnt; ++k)
    if (m->jnt_qposadr[k] == hinge) jnt = k;
  ASSERT_GE(jnt, 0);
  const int axis = m->jnt_axis[3 * jnt] > 0.5 ? 0 : m->jnt_axis[3 * jnt + 1] > 0.5 ? 1 : 2;
  const int j = clip.find_joint(mj_id2name(m, mjOBJ_BODY, m->jnt_bodyid[jnt]));
  ASSERT_GE(j, 0);
  const BvhJoint& bj = clip.joints[static_cast<std::size_t>(j)];
  const BvhChannel want = axis == 0 ? BvhChannel::kXrotation : axis == 1 ? BvhChannel::kZrotation : BvhChannel::kYrotation;
  int col = -1;
  for (std::size_t ch = 0; ch < bj.channels.size(); ++ch)
    if (bj.channels[ch] == want) col = bj.first_channel + static_cast<int>(ch);
  ASSERT_GE(col, 0);
  EXPECT_NEAR(clip.frames(clip.num_frames() - 1, col), (axis == 1 ? -1 : 1) * 270.0, 1e-4);
}

}  // namespace
}  // namespace forcecap
