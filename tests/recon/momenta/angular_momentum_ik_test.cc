// Can the angular momentum term of Eq. 6 help the pose at all? The IK alone (Fibonacci, the
// shipped pose space) on a simulated swing of both arms, every other target from the rig's truth
// (COM, linear momentum, hands, heels and toes), once without the angular momentum term and once
// with the TRUE angular momentum as its target, at the default weight and ten times it. The
// measurement behind docs/algorithms.md, "Angular momentum: does the term help?".
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "recon/body/humanoid.h"
#include "recon/body/kinematics.h"
#include "recon/ik/ik.h"
#include "recon/pipeline.h"
#include "recon/reconstruct.h"
#include "sim/metrics.h"
#include "sim/rig.h"
#include "sim/scenario.h"

namespace forcecap {
namespace {

constexpr double kAmIkCalibrationS = 2.0;
constexpr double kAmIkDt = 0.01;

struct Swing {
  Scenario scenario;
  Session session;
};

const Swing& swing() {
  static const Swing s = [] {
    Swing out;
    out.scenario.name = "angular_momentum_ik_test_arm_swing";
    out.scenario.calibration_s = kAmIkCalibrationS;
    MotionSegment m;
    m.type = "arm_swing";
    m.duration = 4.0;
    m.params["amplitude"] = 60;
    m.params["rate"] = 1.0;
    m.text["phase"] = "both";
    out.scenario.motion.push_back(m);
    out.scenario.seed = 13;
    out.session = simulate_scenario(out.scenario);
    return out;
  }();
  return s;
}

// the truth record nearest t (truth sorted by time)
const TruthRecord& nearest(const std::vector<TruthRecord>& truth, double t, std::size_t* i) {
  while (*i + 1 < truth.size() && std::abs(truth[*i + 1].t - t) <= std::abs(truth[*i].t - t)) ++*i;
  return truth[*i];
}

// The IK over the frames after the calibration with the truth's targets; l_weight multiplies the
// angular momentum weight (0: the term off). Returns the scores against the truth.
Metrics ik_with_true_targets(double l_weight, double saturation, bool hands = true) {
  const Swing& s = swing();
  const TrainedModels models =
      load_trained_models(std::filesystem::path(FORCECAP_SOURCE_DATA_DIR) / "models" / "trained");
  const BodyModel body(make_humanoid(s.session.meta.subject));
  const BodyModel truth_body(simulated_humanoid(s.scenario));
  BodyData truth_data(truth_body);
  IkOptions options = parse_method("paper_ik").ik_options;
  options.solver = IkOptions::kFibonacci;
  options.footskate_cleanup = false;
  options.weights.angular_momentum *= l_weight > 0 ? l_weight : 1.0;
  options.weights.angular_momentum_saturation = saturation;
  const IkModel model(body, models.pose_space, options);
  IkSolver solver(model);
  std::size_t i = 0;
  solver.reset(model, nearest(s.session.truth, kAmIkCalibrationS, &i).qpos);
  std::vector<PoseRecord> poses;
  for (double t = kAmIkCalibrationS + kAmIkDt; t < s.session.truth.back().t - kAmIkDt; t += kAmIkDt) {
    const TruthRecord& tr = nearest(s.session.truth, t, &i);
    set_state(truth_body, truth_data, tr.qpos);
    IkTargets targets;
    targets.dt = kAmIkDt;
    targets.com = com(truth_body, truth_data);
    targets.linear_momentum = tr.p;
    targets.angular_momentum = tr.l;
    targets.angular_momentum_weight = l_weight > 0 ? 1.0 : 0.0;
    for (int k = 0; k < kIkSiteCount; ++k)
      targets.sites[static_cast<std::size_t>(k)] =
          site_position(truth_body, truth_data, truth_body.site(kIkSiteNames[static_cast<std::size_t>(k)]));
    if (!hands) targets.site_weight[kLeftHand] = targets.site_weight[kRightHand] = 0;
    PoseRecord p;
    p.t = tr.t;
    p.qpos = solver.solve(model, targets);
    p.com = targets.com;
    p.l = tr.l;
    poses.push_back(p);
  }
  return score_poses(truth_body, body, s.session.truth, poses);
}

TEST(AngularMomentumIk, TrueAngularMomentumAsTheTarget) {
  const Swing& s = swing();
  ASSERT_FALSE(s.session.meta.physics.fell) << s.session.meta.physics.failure;
  const double kInf = std::numeric_limits<double>::infinity();
  const Metrics off = ik_with_true_targets(0, 1.0);
  const Metrics cauchy = ik_with_true_targets(1, 1.0);
  const Metrics quadratic = ik_with_true_targets(1, kInf);
  const Metrics strong = ik_with_true_targets(10, kInf);
  // without the hands the arms' swing is visible to the IK only through L
  const Metrics off_nohands = ik_with_true_targets(0, 1.0, false);
  const Metrics cauchy_nohands = ik_with_true_targets(1, 1.0, false);
  const Metrics quadratic_nohands = ik_with_true_targets(1, kInf, false);
  const Metrics strong_nohands = ik_with_true_targets(10, kInf, false);
  std::printf("IK with the truth's targets on a both-arms swing, MPJPE cm / angle deg / hand cm:\n"
              "  no L term               %.3f / %.2f / %.3f\n"
              "  true L, Cauchy, w 0.1   %.3f / %.2f / %.3f\n"
              "  true L, quadratic, 0.1  %.3f / %.2f / %.3f\n"
              "  true L, quadratic, 1.0  %.3f / %.2f / %.3f\n"
              "without hand targets:\n"
              "  no L term               %.3f / %.2f / %.3f\n"
              "  true L, Cauchy, w 0.1   %.3f / %.2f / %.3f\n"
              "  true L, quadratic, 0.1  %.3f / %.2f / %.3f\n"
              "  true L, quadratic, 1.0  %.3f / %.2f / %.3f\n",
              off.mpjpe_cm, off.joint_angle_err_deg, off.hand_err_cm, cauchy.mpjpe_cm,
              cauchy.joint_angle_err_deg, cauchy.hand_err_cm, quadratic.mpjpe_cm,
              quadratic.joint_angle_err_deg, quadratic.hand_err_cm, strong.mpjpe_cm,
              strong.joint_angle_err_deg, strong.hand_err_cm, off_nohands.mpjpe_cm,
              off_nohands.joint_angle_err_deg, off_nohands.hand_err_cm, cauchy_nohands.mpjpe_cm,
              cauchy_nohands.joint_angle_err_deg, cauchy_nohands.hand_err_cm,
              quadratic_nohands.mpjpe_cm, quadratic_nohands.joint_angle_err_deg,
              quadratic_nohands.hand_err_cm, strong_nohands.mpjpe_cm,
              strong_nohands.joint_angle_err_deg, strong_nohands.hand_err_cm);
  for (const Metrics* m : {&off, &cauchy, &quadratic, &strong, &off_nohands, &strong_nohands})
    EXPECT_GT(m->frames, 300);
  // Measured (gcc release): with the hands 2.19 cm without the term, 2.15 with the true L
  // (Cauchy), 2.16 (quadratic), 3.29 at ten times the weight; without the hands 11.24, 11.23,
  // 11.24 and 11.78. Even the true angular momentum moves the pose by under 5 % at the default
  // weight, with or without the hands, and a term strong enough to steer the pose makes it worse:
  // the IK's L(q) is a one-frame difference (q - q_prev) / h, a velocity target with no position
  // anchor, which the frame-by-frame search can only follow by moving every frame.
  EXPECT_LT(std::abs(cauchy.mpjpe_cm - off.mpjpe_cm), 0.05 * off.mpjpe_cm);
  EXPECT_LT(std::abs(cauchy_nohands.mpjpe_cm - off_nohands.mpjpe_cm), 0.05 * off_nohands.mpjpe_cm);
  EXPECT_GT(strong.mpjpe_cm, 1.2 * off.mpjpe_cm);
  EXPECT_GT(strong_nohands.mpjpe_cm, off_nohands.mpjpe_cm);
  // the hands are the arms' information: without them the swing is lost whatever L says
  EXPECT_GT(off_nohands.hand_err_cm, 10 * off.hand_err_cm);
}

}  // namespace
}  // namespace forcecap
