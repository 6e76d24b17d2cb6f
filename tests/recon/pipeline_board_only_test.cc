// forcecap's board-only pose (recon/arms/board_only.h) on rig sessions with the hands hidden from
// the reconstruction: the same simulated session (body variation on) reconstructed by the default
// method with the Move hands and with no_hands (the hands stream ignored), scored after the
// calibration against the varied person's joints. In these scenarios the rig's arms hang at the
// sides after the calibration T-pose (sim/reference_solver.cc's neutral pose), which the
// board-only pose assumes but cannot see. Also the ankle lean (the ankles' share of the lean of the
// COM about them, against a pure ankle lean and the truth's), and the arms-down calibration stance
// (PipelineOptions::CalibrationStance::kArmsDown) against the T-pose's.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "recon/body/humanoid.h"
#include "recon/body/kinematics.h"
#include "recon/pipeline.h"
#include "recon/reconstruct.h"
#include "sim/metrics.h"
#include "sim/rig.h"
#include "sim/scenario.h"

namespace forcecap {
namespace {

namespace fs = std::filesystem;

// the quiet, lean and weight-shift scenarios of issue 13 (two tuned on, scenarios/train; one ci)
constexpr std::array<const char*, 3> kScenarios = {"scenarios/train/train_quiet_sway.yaml",
                                                   "scenarios/train/train_lean_diagonal.yaml",
                                                   "scenarios/ci/ci_weight_shift.yaml"};

struct Rig {
  Scenario scenario;
  Session session;
};

const TrainedModels& models() {
  static const TrainedModels m = load_trained_models(fs::path(FORCECAP_SOURCE_DATA_DIR) / "models" / "trained");
  return m;
}

const Rig& rig(int i) {
  static std::array<std::unique_ptr<Rig>, kScenarios.size()> rigs;
  std::unique_ptr<Rig>& r = rigs[static_cast<std::size_t>(i)];
  if (!r) {
    r = std::make_unique<Rig>();
    r->scenario = load_scenario(fs::path(FORCECAP_SOURCE_DATA_DIR) / kScenarios[static_cast<std::size_t>(i)]);
    r->session = simulate_scenario(r->scenario);
  }
  return *r;
}

std::vector<PoseRecord> after(const std::vector<PoseRecord>& poses, double t0) {
  std::vector<PoseRecord> out;
  for (const PoseRecord& p : poses)
    if (p.t >= t0) out.push_back(p);
  return out;
}

// the angle of the hip-to-neck line from the vertical, rad
double trunk_tilt(const BodyModel& body, BodyData& data, const Eigen::VectorXd& q) {
  set_state(body, data, q);
  const Eigen::Vector3d hips = 0.5 * (site_position(body, data, body.site("kin_lhip")) +
                                      site_position(body, data, body.site("kin_rhip")));
  const Eigen::Vector3d trunk = site_position(body, data, body.site("kin_neck")) - hips;
  return std::acos(std::clamp(trunk.normalized().z(), -1.0, 1.0));
}

// the lower of the two hands' drop below their shoulders as a share of the arm's length (1: the
// arm straight down, 0: the hand at shoulder height)
double hang(const BodyModel& body, BodyData& data, const Eigen::VectorXd& q) {
  set_state(body, data, q);
  double least = 1;
  for (const char* s : {"l", "r"}) {
    const Eigen::Vector3d shoulder = site_position(body, data, body.site((std::string("kin_") + s + "shoulder").c_str()));
    const Eigen::Vector3d hand = site_position(body, data, body.site((std::string(s) + "hand_move").c_str()));
    least = std::min(least, (shoulder.z() - hand.z()) / (shoulder - hand).norm());
  }
  return least;
}

struct Result {
  double mpjpe_cm = 0;
  double hand_err_cm = 0;
  double min_hang = 0;           // the least hang() over the scored frames
  double trunk_tilt_err_deg = 0; // RMS of the trunk tilt minus the truth's
  double max_trunk_tilt_deg = 0;
};

Result run_board_only(const Rig& r, const char* method) {
  ReconstructOptions options;
  options.pipeline = parse_method(method);
  const ReconstructResult rec = reconstruct_session(r.session, models(), options);
  const BodyModel body(make_humanoid(r.session.meta.subject));
  const BodyModel truth_body(simulated_humanoid(r.scenario));
  const std::vector<PoseRecord> scored = after(rec.poses, r.scenario.calibration_s);
  EXPECT_GT(scored.size(), 100u);
  const Metrics m = score_poses(truth_body, body, r.session.truth, scored);
  Result out;
  out.mpjpe_cm = m.mpjpe_cm;
  out.hand_err_cm = m.hand_err_cm;
  out.min_hang = 1;
  BodyData data(body), truth_data(truth_body);
  const std::vector<TruthRecord>& truth = r.session.truth;
  std::size_t j = 0;
  double sq = 0;
  for (const PoseRecord& p : scored) {
    while (j + 1 < truth.size() && truth[j + 1].t <= p.t + 1e-9) ++j;
    const double tilt = trunk_tilt(body, data, p.qpos);
    const double d = tilt - trunk_tilt(truth_body, truth_data, truth[j].qpos);
    sq += d * d;
    out.max_trunk_tilt_deg = std::max(out.max_trunk_tilt_deg, tilt * 180 / M_PI);
    out.min_hang = std::min(out.min_hang, hang(body, data, p.qpos));
  }
  out.trunk_tilt_err_deg = std::sqrt(sq / static_cast<double>(scored.size())) * 180 / M_PI;
  return out;
}

// MPJPE of the trivial answers held still from the first reconstructed frame (the calibration, the
// root where it put the pelvis): the T-pose, and the standing pose with every hinge at zero (the
// arms hanging straight); the better of the two, cm
double trivial_mpjpe_cm(const Rig& r, const char* method) {
  ReconstructOptions options;
  options.pipeline = parse_method(method);
  const ReconstructResult rec = reconstruct_session(r.session, models(), options);
  const BodyModel body(make_humanoid(r.session.meta.subject));
  const BodyModel truth_body(simulated_humanoid(r.scenario));
  std::vector<PoseRecord> held = after(rec.poses, r.scenario.calibration_s);
  Eigen::VectorXd standing = rec.poses.front().qpos;
  standing.tail(standing.size() - 7).setZero();
  double best = HUGE_VAL;
  for (const Eigen::VectorXd& q : {Eigen::VectorXd(rec.poses.front().qpos), standing}) {
    for (PoseRecord& p : held) p.qpos = q;
    best = std::min(best, score_poses(truth_body, body, r.session.truth, held).mpjpe_cm);
  }
  return best;
}

// the no_hands MPJPE against the trivial answer's, at most (measured worst 0.58, ci_weight_shift)
constexpr double kTrivialShare = 0.75;
// the least hang() of either hand over the scored frames, at least (measured 0.95-0.98; without
// the board-only pose 0.47-0.54)
constexpr double kMinHang = 0.9;
// RMS trunk tilt error against the truth's, deg, at most (measured 1.11, 3.10, 4.81)
constexpr double kMaxTrunkTiltErrDeg = 6.0;

TEST(BoardOnlyPose, WithinOneAndAHalfTimesTheMoveHandsMpjpe) {
  for (int i = 0; i < static_cast<int>(kScenarios.size()); ++i) {
    const Rig& r = rig(i);
    SCOPED_TRACE(r.scenario.name);
    ASSERT_FALSE(r.session.meta.physics.fell) << r.session.meta.physics.failure;
    const Result move = run_board_only(r, "forcecap");
    const Result board = run_board_only(r, "forcecap+no_hands");
    const Result before = run_board_only(r, "forcecap+no_hands+no_board_pose");
    const double trivial = trivial_mpjpe_cm(r, "forcecap+no_hands");
    std::printf("%s MPJPE cm: Move %.3f, no_hands %.3f (ratio %.3f), no_hands without the board-only "
                "pose %.3f (ratio %.3f), trivial %.3f\n",
                r.scenario.name.c_str(), move.mpjpe_cm, board.mpjpe_cm, board.mpjpe_cm / move.mpjpe_cm,
                before.mpjpe_cm, before.mpjpe_cm / move.mpjpe_cm, trivial);
    for (const auto& [name, x] : {std::pair{"Move", move}, std::pair{"no_hands", board},
                                  std::pair{"no_board_pose", before}}) {
      std::printf("  %-13s hand err %.2f cm, least hang %.2f, trunk tilt err %.2f deg (max tilt %.2f deg)\n",
                  name, x.hand_err_cm, x.min_hang, x.trunk_tilt_err_deg, x.max_trunk_tilt_deg);
    }
    EXPECT_LE(board.mpjpe_cm, 1.5 * move.mpjpe_cm);
    EXPECT_LT(board.mpjpe_cm, kTrivialShare * trivial);
    EXPECT_GE(board.min_hang, kMinHang);
    EXPECT_LE(board.trunk_tilt_err_deg, kMaxTrunkTiltErrDeg);
    // and better than before in every respect measured
    EXPECT_LT(board.mpjpe_cm, before.mpjpe_cm);
    EXPECT_GT(board.min_hang, before.min_hang);
  }
}

// The ankle lean. A pose's lean angle about the ankles is phi = atan(COM offset forward of the
// ankle joint centres' midpoint / COM height above it), the COM of the body above the ankles (the
// feet excluded: they stay flat on the boards), forward along the feet (heel to toe); a
// body that turns rigidly about the ankles (an inverted pendulum, the feet flat) changes phi by
// exactly its ankle dorsiflexion. The ankles' share of the lean is the least-squares slope of the
// mean dorsiflexion (-ankle_y, both sides) on phi over the scored frames: 1 for a pure ankle lean,
// 0 for a lean by the hips, knees and trunk alone.
double lean_angle(const BodyModel& body, BodyData& data, const Eigen::VectorXd& q) {
  set_state(body, data, q);
  const Eigen::Vector3d ankles = 0.5 * (site_position(body, data, body.site("kin_lfoot")) +
                                        site_position(body, data, body.site("kin_rfoot")));
  Eigen::Vector3d forward = site_position(body, data, body.site("ltoe")) - site_position(body, data, body.site("lheel")) +
                            site_position(body, data, body.site("rtoe")) - site_position(body, data, body.site("rheel"));
  forward.z() = 0;
  // the COM of the pendulum, the body above the ankles (the feet stay on the boards)
  const mjModel* m = body.model();
  Eigen::Vector3d moment = body.mass() * com(body, data);
  double mass = body.mass();
  for (const char* foot : {"lfoot", "rfoot"}) {
    const int b = mj_name2id(m, mjOBJ_BODY, foot);
    moment -= m->body_mass[b] * Eigen::Vector3d(data.d->xipos + 3 * b);
    mass -= m->body_mass[b];
  }
  const Eigen::Vector3d offset = moment / mass - ankles;
  return std::atan2(offset.dot(forward.normalized()), offset.z());
}

double dorsiflexion(const BodyModel& body, const Eigen::VectorXd& q) {
  return -0.5 * (q(body.qpos_index("lankle_y")) + q(body.qpos_index("rankle_y")));
}

struct AnkleShare {
  double share = 0;        // slope of the dorsiflexion on phi
  double phi_sd_deg = 0;   // the lean's spread over the scored frames
};

template <class Record>
AnkleShare ankle_share(const BodyModel& body, const std::vector<Record>& poses, double t0) {
  BodyData data(body);
  std::vector<double> phi, ankle;
  for (const Record& p : poses) {
    if (p.t < t0) continue;
    phi.push_back(lean_angle(body, data, p.qpos));
    ankle.push_back(dorsiflexion(body, p.qpos));
  }
  const double n = static_cast<double>(phi.size());
  double mp = 0, ma = 0;
  for (std::size_t i = 0; i < phi.size(); ++i) mp += phi[i] / n, ma += ankle[i] / n;
  double spp = 0, spa = 0;
  for (std::size_t i = 0; i < phi.size(); ++i) spp += (phi[i] - mp) * (phi[i] - mp), spa += (phi[i] - mp) * (ankle[i] - ma);
  return {spa / spp, std::sqrt(spp / n) * 180 / M_PI};
}

// RMS of the reconstruction's mean dorsiflexion minus the truth's over the scored frames, deg
double dorsiflexion_err_deg(const BodyModel& body, const std::vector<PoseRecord>& poses, const BodyModel& truth_body,
                            const std::vector<TruthRecord>& truth, double t0) {
  std::size_t j = 0;
  double sq = 0;
  int n = 0;
  for (const PoseRecord& p : poses) {
    if (p.t < t0) continue;
    while (j + 1 < truth.size() && truth[j + 1].t <= p.t + 1e-9) ++j;
    const double d = dorsiflexion(body, p.qpos) - dorsiflexion(truth_body, truth[j].qpos);
    sq += d * d;
    ++n;
  }
  return std::sqrt(sq / n) * 180 / M_PI;
}

// The share measured on a pure ankle lean: the standing body turned rigidly about the axis through
// the ankle joint centres (the world y axis, the feet along x) by alpha, the ankles dorsiflexed by
// alpha so the feet stay flat. The share must be 1 and the feet must not move.
TEST(BoardOnlyPose, AnkleShareOfAPureAnkleLeanIsOne) {
  const BodyModel body(make_humanoid(Subject{}));
  BodyData data(body);
  const int root = body.qpos_index("root");
  Eigen::VectorXd stand = Eigen::VectorXd::Zero(body.nq());
  stand(root + 2) = body.humanoid().standing_root_height;
  stand(root + 3) = 1;
  set_state(body, data, stand);
  const Eigen::Vector3d ankles = 0.5 * (site_position(body, data, body.site("kin_lfoot")) +
                                        site_position(body, data, body.site("kin_rfoot")));
  const Eigen::Vector3d ltoe = site_position(body, data, body.site("ltoe"));
  const Eigen::Vector3d rheel = site_position(body, data, body.site("rheel"));
  std::vector<PoseRecord> poses;
  double phi_range = 0;
  for (int k = 0; k <= 20; ++k) {
    const double alpha = -0.04 + 0.004 * k;  // rad, backward to forward
    const Eigen::AngleAxisd turn(alpha, Eigen::Vector3d::UnitY());
    PoseRecord p;
    p.t = 0.01 * k;
    p.qpos = stand;
    p.qpos.segment<3>(root) = ankles + turn * (stand.segment<3>(root) - ankles);
    const Eigen::Quaterniond quat(turn);
    p.qpos.segment<4>(root + 3) << quat.w(), quat.x(), quat.y(), quat.z();
    p.qpos(body.qpos_index("lankle_y")) = -alpha;
    p.qpos(body.qpos_index("rankle_y")) = -alpha;
    EXPECT_NEAR(dorsiflexion(body, p.qpos), alpha, 1e-12);
    set_state(body, data, p.qpos);
    EXPECT_LT((site_position(body, data, body.site("ltoe")) - ltoe).norm(), 1e-9) << alpha;
    EXPECT_LT((site_position(body, data, body.site("rheel")) - rheel).norm(), 1e-9) << alpha;
    phi_range = std::max(phi_range, std::abs(lean_angle(body, data, p.qpos) - lean_angle(body, data, stand) - alpha));
    poses.push_back(p);
  }
  EXPECT_LT(phi_range, 1e-9);  // phi turns with the body
  EXPECT_NEAR(ankle_share(body, poses, 0.0).share, 1.0, 1e-9);
}

// The sagittal sway and lean of scenarios/train, where the rig's subject leans at the ankles (truth
// share 1.14 and 0.91; in train_lean_diagonal it is 0.43, the rig leaning with the hips too); the
// ankle lean's weight was chosen on these two (docs/arms.md, "The ankle lean")
constexpr std::array<const char*, 2> kLeanScenarios = {"scenarios/train/train_quiet_sway.yaml",
                                                       "scenarios/train/train_lean_slow.yaml"};
// the truth's share, at least: the premise that these sessions lean at the ankles
constexpr double kMinTruthShare = 0.8;
// no_hands with the board-only pose's ankle lean: the ankles' share in [0.85, 1.25] (measured 1.12
// and 0.93; 0.86 and 0.68 before the ankle lean) and within 0.06 of the truth's (measured 0.017 and
// 0.016 off), the lean's spread at least 0.6 of the truth's (measured 0.82 and 0.76; held still it
// is 0), the mean dorsiflexion within 1 deg RMS of the truth's (measured 0.69 and 0.75 deg)
constexpr double kMinAnkleShare = 0.85;
constexpr double kMaxAnkleShare = 1.25;
constexpr double kMaxShareOffTruth = 0.06;
constexpr double kMinLeanSpread = 0.6;
constexpr double kMaxDorsiflexionErrDeg = 1.0;

TEST(BoardOnlyPose, AnklesCarryTheLean) {
  for (const char* path : kLeanScenarios) {
    Rig r;
    r.scenario = load_scenario(fs::path(FORCECAP_SOURCE_DATA_DIR) / path);
    r.session = simulate_scenario(r.scenario);
    SCOPED_TRACE(r.scenario.name);
    ASSERT_FALSE(r.session.meta.physics.fell) << r.session.meta.physics.failure;
    const BodyModel body(make_humanoid(r.session.meta.subject));
    const BodyModel truth_body(simulated_humanoid(r.scenario));
    const double t0 = r.scenario.calibration_s;
    ReconstructOptions options;
    options.pipeline = parse_method("forcecap+no_hands");
    const ReconstructResult rec = reconstruct_session(r.session, models(), options);
    const AnkleShare truth = ankle_share(truth_body, r.session.truth, t0);
    const AnkleShare board = ankle_share(body, rec.poses, t0);
    const double err = dorsiflexion_err_deg(body, rec.poses, truth_body, r.session.truth, t0);
    std::printf("%s ankle share: truth %.3f (lean sd %.3f deg), no_hands %.3f (lean sd %.3f deg), "
                "dorsiflexion err %.3f deg\n",
                r.scenario.name.c_str(), truth.share, truth.phi_sd_deg, board.share, board.phi_sd_deg, err);
    EXPECT_GE(truth.share, kMinTruthShare);
    EXPECT_GE(board.share, kMinAnkleShare);
    EXPECT_LE(board.share, kMaxAnkleShare);
    EXPECT_LE(std::abs(board.share - truth.share), kMaxShareOffTruth);
    EXPECT_GE(board.phi_sd_deg, kMinLeanSpread * truth.phi_sd_deg);
    EXPECT_LE(err, kMaxDorsiflexionErrDeg);
  }
}

// The arms-down calibration stance: the initial pose is the T-pose's but for the arms, which hang
// (each hand below its shoulder by nearly the arm's length), and the standing COM starts lower by
// the arms' mass times their drop over the body's mass, summed here body by body.
TEST(CalibrationStance, ArmsDownStartsWithTheArmsHangingAndTheLowerCom) {
  const Rig& r = rig(2);
  const Calibration cal = calibrate_session(r.session, ReconstructOptions{});
  const TrainedModels& m = models();
  PipelineOptions tpose_options = parse_method("forcecap+no_hands");
  PipelineOptions arms_options = tpose_options;
  arms_options.calibration_stance = PipelineOptions::CalibrationStance::kArmsDown;
  const PipelineModel tpose(r.session.meta.subject, cal, m.com_nets, m.pose_space, std::nullopt, tpose_options,
                            m.height_prior, m.com_ridge);
  const PipelineModel arms(r.session.meta.subject, cal, m.com_nets, m.pose_space, std::nullopt, arms_options,
                           m.height_prior, m.com_ridge);
  const BodyModel& body = arms.body();
  BodyData data(body);
  EXPECT_GT(hang(body, data, arms.initial_pose()), 0.99);
  EXPECT_LT(std::abs(hang(body, data, tpose.initial_pose())), 0.05);
  // the arm hinges alone differ
  for (const HumanoidJoint& j : body.humanoid().joints) {
    const bool arm = j.name.find("shoulder") != std::string::npos || j.name.find("elbow") != std::string::npos;
    const int i = body.qpos_index(j.name);
    if (!arm) {
      EXPECT_EQ(arms.initial_pose()(i), tpose.initial_pose()(i)) << j.name;
    }
  }
  EXPECT_EQ(arms.initial_pose().head<7>(), tpose.initial_pose().head<7>());
  // the COM drop, body by body: sum m_b (z_b(T-pose) - z_b(arms down)) / M
  const mjModel* mj = body.model();
  std::vector<double> z(static_cast<std::size_t>(mj->nbody));
  set_state(body, data, tpose.initial_pose());
  for (const int b : body.bodies()) z[static_cast<std::size_t>(b)] = data.d->xipos[3 * b + 2];
  set_state(body, data, arms.initial_pose());
  double drop = 0;
  for (const int b : body.bodies()) drop += mj->body_mass[b] * (z[static_cast<std::size_t>(b)] - data.d->xipos[3 * b + 2]);
  drop /= body.mass();
  const double model_drop = tpose.initial_com().z() - arms.initial_com().z();
  std::printf("arms-down standing COM %.4f m, T-pose %.4f m: drop %.2f cm (body by body %.2f cm)\n",
              arms.initial_com().z(), tpose.initial_com().z(), 100 * model_drop, 100 * drop);
  EXPECT_GT(drop, 0.02);  // the arms are about a tenth of the mass and drop by about 30 cm
  EXPECT_NEAR(model_drop, drop, 1e-9);
  EXPECT_NEAR(arms.initial_com().x(), tpose.initial_com().x(), 1e-9);
  EXPECT_NEAR(arms.initial_com().y(), tpose.initial_com().y(), 1e-9);
  // a pipeline started in the arms-down stance starts there
  Pipeline pipeline(arms);
  EXPECT_EQ(pipeline.pose().qpos, arms.initial_pose());
}

}  // namespace
}  // namespace forcecap
