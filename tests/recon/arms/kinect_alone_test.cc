// The camera-only baseline: a known pose (bent knees, raised arms, a lean) is recovered from its
// own 15 kin_ site positions; joints the camera loses leave their limbs in the previous pose; the
// fit respects the joint ranges; the session reconstruction frames, throws and allocates as
// documented.
#include "recon/arms/kinect_alone.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "recon/body/humanoid.h"
#include "recon/body/kinematics.h"
#include "recon/reconstruct.h"
#include "tests/recon/alloc_counter.h"

namespace forcecap {
namespace {

using Eigen::VectorXd;

class KinectAloneTest : public ::testing::Test {
 protected:
  KinectAloneTest() : humanoid_(make_humanoid(Subject{})), model_(humanoid_) {}

  VectorXd standing() const {
    VectorXd q = VectorXd::Zero(model_.nq());
    q(2) = humanoid_.standing_root_height;
    q(3) = 1.0;
    return q;
  }

  // crouched, leaning forward, turned, both arms raised forward, elbows bent
  VectorXd known_pose() const {
    VectorXd q = standing();
    q.head<3>() += Eigen::Vector3d(0.12, -0.06, -0.10);
    const Eigen::Quaterniond lean = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(0.25, Eigen::Vector3d::UnitY());
    q.segment<4>(3) << lean.w(), lean.x(), lean.y(), lean.z();
    set(q, "lhip_y", -0.6);
    set(q, "rhip_y", -0.4);
    set(q, "lknee", 0.9);
    set(q, "rknee", 0.6);
    set(q, "lankle_y", -0.2);
    set(q, "lumbar_y", 0.2);
    set(q, "thoracic_y", 0.1);
    set(q, "lshoulder_y", -1.4);
    set(q, "rshoulder_y", -0.8);
    set(q, "lelbow", -0.9);
    set(q, "relbow", -0.5);
    return q;
  }

  // largest distance between the kin_ sites of pose q and the sample's joints
  double max_joint_error_of(const VectorXd& q, const SkeletonSample& s) const {
    const SkeletonSample at = sample_of(q);
    double worst = 0;
    for (int j = 0; j < kNumSkeletonJoints; ++j) worst = std::max(worst, (at.pos[j] - s.pos[j]).norm());
    return worst;
  }

  void set(VectorXd& q, const char* joint, double value) const {
    q(model_.qpos_index(joint)) = value;
  }

  // the skeleton a perfect camera would report for pose q
  SkeletonSample sample_of(const VectorXd& q, double t = 0) const {
    BodyData data(model_);
    set_state(model_, data, q);
    SkeletonSample s;
    s.t = t;
    for (int j = 0; j < kNumSkeletonJoints; ++j) {
      const std::string site = std::string("kin_") + skeleton_joint_names()[j];
      s.pos[j] = site_position(model_, data, model_.site(site.c_str()));
      s.confidence[j] = 1.0;
    }
    return s;
  }

  // largest distance between the fitted kin_ sites and the sample's joints (confidence > 0 only)
  double max_joint_error(const SkeletonFit& fit, const SkeletonSample& s) const {
    double worst = 0;
    for (int j = 0; j < kNumSkeletonJoints; ++j) {
      if (s.confidence[j] == 0) continue;
      const std::string site = std::string("kin_") + skeleton_joint_names()[j];
      const double e =
          (site_position(model_, fit.data(), model_.site(site.c_str())) - s.pos[j]).norm();
      worst = std::max(worst, e);
    }
    return worst;
  }

  Humanoid humanoid_;
  BodyModel model_;
  SkeletonFitModel fit_model_{model_};
};

TEST_F(KinectAloneTest, RecoversAKnownPoseFromStanding) {
  SkeletonFit fit(fit_model_);
  const SkeletonSample s = sample_of(known_pose());
  const double rms = fit.fit(fit_model_, s);
  const double worst = max_joint_error(fit, s);
  // the trivial answer, the standing pose the fit starts from
  const SkeletonSample start = sample_of(standing());
  double start_worst = 0;
  for (int j = 0; j < kNumSkeletonJoints; ++j)
    start_worst = std::max(start_worst, (start.pos[j] - s.pos[j]).norm());
  std::printf("known pose from standing: rms %.3g m, worst joint %.3g m (standing: worst %.3g m)\n",
              rms, worst, start_worst);
  EXPECT_LT(worst, 0.01);
  EXPECT_LT(rms, 0.01);
  EXPECT_LT(worst, 0.05 * start_worst);
}

TEST_F(KinectAloneTest, LostLowerBodyKeepsThePreviousLegPose) {
  SkeletonFit fit(fit_model_);
  fit.reset(fit_model_, known_pose());
  fit.fit(fit_model_, sample_of(known_pose()));
  const VectorXd before = fit.qpos();

  // the arms move and so do the legs, but the camera loses hips, knees and feet
  VectorXd moved = known_pose();
  set(moved, "lshoulder_y", -0.4);
  set(moved, "rshoulder_y", -1.6);
  set(moved, "relbow", -1.2);
  set(moved, "lknee", 0.2);
  set(moved, "rhip_y", -1.0);
  SkeletonSample s = sample_of(moved, 1.0 / 30);
  for (SkeletonJoint j : {SkeletonJoint::kLHip, SkeletonJoint::kRHip, SkeletonJoint::kLKnee,
                          SkeletonJoint::kRKnee, SkeletonJoint::kLFoot, SkeletonJoint::kRFoot}) {
    s.confidence[static_cast<int>(j)] = 0;
  }
  fit.fit(fit_model_, s);

  double leg_change = 0;
  for (const HumanoidJoint& joint : humanoid_.joints) {
    const std::string& n = joint.name;
    const std::string limb = n.substr(1, n.find('_') - 1);  // lknee has no '_': to the end
    if (limb != "hip" && limb != "knee" && limb != "ankle") continue;
    const int a = model_.qpos_index(joint.name);
    leg_change = std::max(leg_change, std::abs(fit.qpos()(a) - before(a)));
  }
  const double arm_error = max_joint_error(fit, s);
  std::printf("lost legs: largest leg hinge change %.3g rad, worst tracked joint %.3g m\n",
              leg_change, arm_error);
  EXPECT_LT(leg_change, 1e-9);
  EXPECT_LT(arm_error, 0.01);
  // the legs did not follow the (unseen) new knee angle
  EXPECT_NEAR(fit.qpos()(model_.qpos_index("lknee")), before(model_.qpos_index("lknee")), 1e-9);
}

TEST_F(KinectAloneTest, UnreachableTargetsStayInsideTheJointRanges) {
  SkeletonFit fit(fit_model_);
  SkeletonSample s = sample_of(known_pose());
  // hands a metre behind the head and feet far apart: no pose in range reaches them
  s.pos[static_cast<int>(SkeletonJoint::kLHand)] += Eigen::Vector3d(-1.0, 0.2, 0.8);
  s.pos[static_cast<int>(SkeletonJoint::kRHand)] += Eigen::Vector3d(-1.0, -0.2, 0.8);
  s.pos[static_cast<int>(SkeletonJoint::kLFoot)] += Eigen::Vector3d(0.0, 0.8, 0.3);
  fit.fit(fit_model_, s);
  const mjModel* m = model_.model();
  int limited = 0;
  for (int j = 0; j < m->njnt; ++j) {
    if (m->jnt_type[j] != mjJNT_HINGE || m->jnt_limited[j] == 0) continue;
    ++limited;
    const double q = fit.qpos()(m->jnt_qposadr[j]);
    EXPECT_GE(q, m->jnt_range[2 * j]) << mj_id2name(m, mjOBJ_JOINT, j);
    EXPECT_LE(q, m->jnt_range[2 * j + 1]) << mj_id2name(m, mjOBJ_JOINT, j);
  }
  EXPECT_GT(limited, 20);
}

TEST_F(KinectAloneTest, SessionWithoutSkeletonThrows) {
  Session session;
  session.meta.scenario = "crouch";
  EXPECT_THROW(reconstruct_kinect_alone(session, humanoid_), ReconstructError);
  session.skeleton.push_back(sample_of(standing()));
  EXPECT_THROW(reconstruct_kinect_alone(session, humanoid_, 0.0), std::invalid_argument);
}

TEST_F(KinectAloneTest, SessionFramesFollowTheLatestSample) {
  // a still pose seen at 30 Hz for half a second, the hands lost in the last sample
  Session session;
  const VectorXd q = known_pose();
  for (int k = 0; k <= 15; ++k) session.skeleton.push_back(sample_of(q, 2.0 + k / 30.0));
  session.skeleton.back().confidence[static_cast<int>(SkeletonJoint::kLHand)] = 0;
  session.skeleton.back().confidence[static_cast<int>(SkeletonJoint::kRHand)] = 0;
  const ReconstructResult r = reconstruct_kinect_alone(session, humanoid_, 100);
  ASSERT_EQ(r.poses.size(), 51u);  // 2.0 .. 2.5 s at 100 Hz
  ASSERT_EQ(r.step_us.size(), r.poses.size());
  EXPECT_DOUBLE_EQ(r.poses.front().t, 2.0);
  EXPECT_NEAR(r.poses.back().t, 2.5, 1e-9);

  // the truth's COM from the pose itself; the feet from the pose with the ankle angle the camera
  // cannot see (it has no toe joint) left at the standing value
  BodyData data(model_);
  set_state(model_, data, q);
  const Eigen::Vector3d com_truth = com(model_, data);
  VectorXd flat_ankle = q;
  set(flat_ankle, "lankle_y", 0.0);
  set_state(model_, data, flat_ankle);
  const Eigen::Vector3d lfoot_truth = site_position(model_, data, model_.site("lfoot"));
  const PoseRecord& last = r.poses[r.poses.size() - 2];
  const double com_error = (last.com - com_truth).norm();
  const double foot_error = (last.lfoot - lfoot_truth).norm();
  std::printf("still pose: com error %.3g m, left foot error %.3g m, |p| %.3g kg m/s, "
              "median step %.0f us\n",
              com_error, foot_error, last.p.norm(), percentile(r.step_us, 50));
  EXPECT_LT(com_error, 0.01);
  EXPECT_LT(foot_error, 0.01);
  // the trivial answer, the standing pose, is decimetres off in both
  set_state(model_, data, standing());
  EXPECT_LT(com_error, 0.1 * (com(model_, data) - com_truth).norm());
  EXPECT_LT(foot_error, 0.1 * (site_position(model_, data, model_.site("lfoot")) - lfoot_truth).norm());
  EXPECT_LT(last.p.norm(), 0.05);
  EXPECT_LT(last.l.norm(), 0.05);
  EXPECT_EQ(last.flags, kPoseOk);
  EXPECT_FALSE(last.lcontact || last.rcontact);
  EXPECT_EQ(r.poses.back().flags, kPoseNoHands);
  // momentum of the second frame is the finite difference of the first two
  VectorXd v(model_.nv());
  qpos_difference(model_, r.poses[1].qpos, r.poses[0].qpos, v);
  set_state(model_, data, r.poses[1].qpos, v * 100.0);
  EXPECT_LT((linear_momentum(model_, data) - r.poses[1].p).norm(), 1e-9);
}

TEST_F(KinectAloneTest, FitAllocatesNothing) {
  SkeletonFit fit(fit_model_);
  const SkeletonSample a = sample_of(known_pose());
  VectorXd other = known_pose();
  other(model_.qpos_index("lshoulder_y")) = -0.5;
  const SkeletonSample b = sample_of(other);
  fit.fit(fit_model_, a);
  const long before = testing::allocation_count();
  fit.fit(fit_model_, b);
  fit.fit(fit_model_, a);
  const long after = testing::allocation_count();
  EXPECT_EQ(after - before, 0);
}

// the streaming form allocates nothing per frame after the first: 300 frames of a moving pose,
// some samples with both hands lost (flagged) and one with a non-finite joint; the stream follows
// the moving arm
TEST_F(KinectAloneTest, StreamStepAllocatesNothing) {
  KinectAlone stream(fit_model_, 100.0);
  constexpr int kFrames = 300;
  std::vector<SkeletonSample> samples;
  std::vector<double> shoulder;
  for (int k = 0; k < kFrames; ++k) {
    VectorXd q = known_pose();
    shoulder.push_back(-1.4 + 0.6 * std::sin(0.05 * k));
    set(q, "lshoulder_y", shoulder.back());
    samples.push_back(sample_of(q, 0.01 * k));
    if (k % 25 == 7) {
      samples.back().confidence[static_cast<int>(SkeletonJoint::kLHand)] = 0;
      samples.back().confidence[static_cast<int>(SkeletonJoint::kRHand)] = 0;
    }
    if (k == 101) samples.back().pos[0].x() = std::nan("");
  }
  stream.step(fit_model_, 0.0, samples[0]);
  const long before = testing::allocation_count();
  int flagged = 0;
  double worst_shoulder = 0;
  const int shoulder_index = model_.qpos_index("lshoulder_y");
  for (int k = 1; k < kFrames; ++k) {
    const PoseRecord& pose = stream.step(fit_model_, 0.01 * k, samples[k]);
    flagged += (pose.flags & kPoseNoHands) != 0;
    worst_shoulder = std::max(worst_shoulder, std::abs(pose.qpos(shoulder_index) - shoulder[k]));
  }
  const long after = testing::allocation_count();
  std::printf("stream: worst shoulder error %.2e rad over %d frames\n", worst_shoulder, kFrames);
  EXPECT_EQ(after - before, 0);
  EXPECT_EQ(flagged, 12);  // k = 7, 32, ..., 282
  // the arm swings 1.2 rad (0.03 rad per frame at most) from perfect samples: the warm-started fit
  // follows to 1.75e-6 rad (measured); a fit that lagged one frame would be 0.03 off
  EXPECT_LT(worst_shoulder, 1e-4);
  // and reset starts again from standing, with the initial iterations
  stream.reset(fit_model_);
  const PoseRecord& again = stream.step(fit_model_, 0.0, samples[0]);
  EXPECT_LT(max_joint_error_of(again.qpos, samples[0]), 0.01);
  EXPECT_THROW(KinectAlone(fit_model_, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace forcecap
