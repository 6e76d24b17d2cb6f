// forcecap's board-only pose (recon/arms/board_only.h): the stance prior's weights by joint group,
// and the ankle lean's target checked against a pose built a second way, the body turned rigidly
// about the axis through its ankle joint centres.
#include "recon/arms/board_only.h"

#include <cmath>
#include <string>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "recon/body/humanoid.h"

namespace forcecap {
namespace {

// a standing pose on soft knees, as the rig stands (knee 0.4 rad, hip flexion 0.13 rad, the ankles
// dorsiflexed 0.26 rad), every hinge sagittal so that the hip, knee and ankle pitch axes are
// parallel to the world y axis
Eigen::VectorXd soft_knees(const BodyModel& body) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(body.nq());
  const int root = body.qpos_index("root");
  q(root + 2) = body.humanoid().standing_root_height;
  q(root + 3) = 1;
  for (const char* s : {"l", "r"}) {
    q(body.qpos_index(std::string(s) + "knee")) = 0.4;
    q(body.qpos_index(std::string(s) + "hip_y")) = -0.13;
    q(body.qpos_index(std::string(s) + "ankle_y")) = -0.26;
  }
  set_hanging_arms(body, 0.1, 0.2, q);
  return q;
}

// q turned by alpha about the world y axis through the ankle joint centres, the ankles dorsiflexed
// by alpha so that the feet stay where they are
Eigen::VectorXd turned(const BodyModel& body, const Eigen::VectorXd& q, double alpha) {
  BodyData data(body);
  set_state(body, data, q);
  const Eigen::Vector3d ankles = 0.5 * (site_position(body, data, body.site("kin_lfoot")) +
                                        site_position(body, data, body.site("kin_rfoot")));
  const int root = body.qpos_index("root");
  const Eigen::AngleAxisd turn(alpha, Eigen::Vector3d::UnitY());
  Eigen::VectorXd out = q;
  out.segment<3>(root) = ankles + turn * (q.segment<3>(root) - ankles);
  const Eigen::Quaterniond quat(turn);
  out.segment<4>(root + 3) << quat.w(), quat.x(), quat.y(), quat.z();
  for (const char* a : {"lankle_y", "rankle_y"}) out(body.qpos_index(a)) -= alpha;
  return out;
}

TEST(AnkleLean, TurningAboutTheAnklesChangesTheLeanByTheTurn) {
  const BodyModel body(make_humanoid(Subject{}));
  const AnkleLeanModel model(body);
  BodyData data(body);
  const Eigen::VectorXd q = soft_knees(body);
  set_state(body, data, q);
  const Eigen::Vector3d toe = site_position(body, data, body.site("ltoe"));
  const double phi0 = model.lean(body, data, q);
  for (const double alpha : {-0.04, -0.01, 0.003, 0.02, 0.045}) {
    const Eigen::VectorXd p = turned(body, q, alpha);
    set_state(body, data, p);
    ASSERT_LT((site_position(body, data, body.site("ltoe")) - toe).norm(), 1e-9) << alpha;  // feet fixed
    EXPECT_NEAR(model.lean(body, data, p) - phi0, alpha, 1e-9) << alpha;
    // the COM target of the turned pose asks q's ankles for exactly the turn; nothing else moves
    set_state(body, data, p);
    const Eigen::Vector3d target = com(body, data);
    Eigen::VectorXd rest = Eigen::VectorXd::Constant(body.nq(), 7.0);
    model.set_rest(body, data, q, target, rest);
    for (const char* a : {"lankle_y", "rankle_y"}) {
      EXPECT_NEAR(rest(body.qpos_index(a)), q(body.qpos_index(a)) - alpha, 1e-9) << a << " " << alpha;
    }
    int changed = 0;
    for (int i = 0; i < body.nq(); ++i) changed += rest(i) != 7.0;
    EXPECT_EQ(changed, 2);
  }
}

// a COM target far ahead (a jump after a reporting gap) moves the ankles' rest by the clamp alone
TEST(AnkleLean, AFarTargetIsClamped) {
  const BodyModel body(make_humanoid(Subject{}));
  const AnkleLeanModel model(body);
  BodyData data(body);
  const Eigen::VectorXd q = soft_knees(body);
  set_state(body, data, q);
  Eigen::VectorXd rest = q;
  for (const double sign : {1.0, -1.0}) {
    model.set_rest(body, data, q, com(body, data) + Eigen::Vector3d(sign * 0.3, 0, 0), rest);
    EXPECT_NEAR(rest(body.qpos_index("lankle_y")), q(body.qpos_index("lankle_y")) - sign * AnkleLeanModel::max_change_rad,
                1e-12);
  }
  // a sideways target is no forward lean
  set_state(body, data, q);
  model.set_rest(body, data, q, com(body, data) + Eigen::Vector3d(0, 0.05, 0), rest);
  EXPECT_NEAR(rest(body.qpos_index("rankle_y")), q(body.qpos_index("rankle_y")), 1e-3);
}

// the stance prior's weights by group: the ankle pitch by ankle_weight, the ankle roll free
TEST(BoardOnlyStance, WeighsTheAnklePitchAlone) {
  const BodyModel body(make_humanoid(Subject{}));
  BoardOnlyPoseOptions o;
  o.ankle_weight = 17;
  const StancePrior prior = board_only_stance(body, o);
  EXPECT_EQ(prior.weight(body.dof_index("lankle_y")), 17);
  EXPECT_EQ(prior.weight(body.dof_index("rankle_y")), 17);
  EXPECT_EQ(prior.weight(body.dof_index("lankle_x")), 0);
  EXPECT_EQ(prior.weight(body.dof_index("lknee")), o.knee_weight);
  EXPECT_EQ(prior.weight(body.dof_index("lshoulder_x")), o.arm_weight);
  o.ankle_weight = -1;
  EXPECT_THROW(board_only_stance(body, o), std::invalid_argument);
}

}  // namespace
}  // namespace forcecap
