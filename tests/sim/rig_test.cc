#include "sim/rig.h"

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>

#include "recon/contract/board_geometry.h"
#include "sim/body_variation.h"
#include "sim/controller.h"
#include "sim/reference.h"
#include "sim/scene.h"
#include "tests/recon/alloc_counter.h"

namespace forcecap {
namespace {

namespace fs = std::filesystem;

// COM second-difference route of Newton on the 8 cm squat at 1 ms, percent of body weight
// (measured 0.0014; the same route with the force one step early gives 0.019)
constexpr double kComRouteLimitPct = 0.005;

// a subject on the CI board layout, every noise term off and a negligible quantum
Scenario base_scenario(const std::string& name) {
  Scenario s;
  s.name = name;
  s.file = name + ".yaml";
  s.boards = {{{0.0, 0.17, M_PI / 2}, {0.0, -0.17, -M_PI / 2}}};
  s.calibration_s = 1.0;
  s.seed = 11;
  s.timestep = 0.001;
  s.sensors.boards.noise_scale = 0;
  s.sensors.boards.quantum_kg = 1e-6;
  s.sensors.boards.dropout_prob = 0;
  s.sensors.imu.enabled = true;
  return s;
}

Scenario quiet_stand() {
  Scenario s = base_scenario("test_quiet_stand");
  MotionSegment seg;
  seg.type = "quiet_stand";
  seg.duration = 2.0;
  s.motion = {seg};
  return s;
}

Scenario short_squat() {
  Scenario s = base_scenario("test_short_squat");
  MotionSegment seg;
  seg.type = "squat";
  seg.duration = 2.0;
  seg.params = {{"depth", 0.08}, {"rate", 0.5}};
  s.motion = {seg};
  return s;
}

void expect_sound(const Session& session) {
  const PhysicsChecks& c = session.meta.physics;
  EXPECT_FALSE(c.fell) << c.failure;
  EXPECT_FALSE(c.foot_slid) << c.failure;
  EXPECT_TRUE(c.failure.empty()) << c.failure;
  EXPECT_LT(c.newton_residual_pct_bw, kSoundNewtonResidualPctBw);
  EXPECT_LT(c.euler_residual_pct, 1.0);
  EXPECT_GT(c.newton_residual_pct_bw, 0.0);
  std::printf("%s: newton %.5f %%, euler %.5f %%\n", session.meta.scenario.c_str(),
              c.newton_residual_pct_bw, c.euler_residual_pct);
}

// the truth momentum against the mass times the backward difference of the truth COM: MuJoCo's
// semi-implicit Euler moves positions with the new velocity, c(k) = c(k-1) + h v(k) up to an O(h)
// curvature term (measured under 0.009 kg m/s at 1 ms; a one-step offset gives 0.05)
void expect_momentum_matches_com(const Session& session, double mass, double tolerance) {
  ASSERT_GT(session.truth.size(), 10u);
  double worst = 0, worst_t = 0, peak = 0;
  for (std::size_t i = 1; i < session.truth.size(); ++i) {
    const TruthRecord& a = session.truth[i - 1];
    const TruthRecord& b = session.truth[i];
    const Eigen::Vector3d fd = mass * (b.com - a.com) / (b.t - a.t);
    peak = std::max(peak, session.truth[i].p.norm());
    if ((fd - session.truth[i].p).norm() > worst) {
      worst = (fd - session.truth[i].p).norm();
      worst_t = session.truth[i].t;
    }
  }
  std::printf("momentum vs m dCOM/dt: worst %.5f kg m/s at t %.3f, peak |p| %.4f\n", worst, worst_t, peak);
  EXPECT_LT(worst, tolerance);
}

TEST(Rig, QuietStandIsSoundAndCornerLoadsSumToTheTruth) {
  const Scenario scenario = quiet_stand();
  SimulateOptions options;
  options.truth_rate_hz = 1000;  // one truth row per step, to pair with every board report
  const Session session = simulate_scenario(scenario, options);
  expect_sound(session);
  // sound at the scenario's step: run once, at that step
  EXPECT_EQ(session.meta.physics.timestep_s, scenario.timestep);
  EXPECT_EQ(session.meta.notes, "");
  const Humanoid humanoid = make_humanoid(scenario.subject);
  double mass = 0;
  for (const Segment& s : humanoid.segments) mass += s.mass;
  expect_momentum_matches_com(session, mass, 0.01);

  // each report carries the load of the latest step at or before it: the vertical GRF of that step
  ASSERT_GT(session.boards.size(), 50u);
  double worst = 0;
  for (const BoardSample& b : session.boards) {
    const auto it = std::upper_bound(session.truth.begin(), session.truth.end(), b.t + 1e-9,
                                     [](double t, const TruthRecord& r) { return t < r.t; });
    ASSERT_NE(it, session.truth.begin());
    const TruthRecord& r = *std::prev(it);
    const double fz = b.board == 0 ? r.lgrf.z() : r.rgrf.z();
    worst = std::max(worst, std::abs(total_load(b.load) - fz));
  }
  std::printf("corner sum vs truth vertical GRF: worst %.6f N\n", worst);
  EXPECT_LT(worst, 0.1);

  // standing still: both boards carry the body, and together its weight
  const TruthRecord& last = session.truth.back();
  EXPECT_TRUE(last.lcontact && last.rcontact);
  EXPECT_NEAR(last.lgrf.z() + last.rgrf.z(), mass * 9.81, 0.01 * mass * 9.81);
  EXPECT_EQ(session.meta.qpos_names.size(), static_cast<std::size_t>(last.qpos.size()));
  EXPECT_FALSE(session.imu.empty());
  EXPECT_FALSE(session.hands.empty());
}

TEST(Rig, ShortSquatIsSound) {
  const Scenario scenario = short_squat();
  SimulateOptions options;
  options.truth_rate_hz = 1000;  // one truth row per step
  const Session session = simulate_scenario(scenario, options);
  expect_sound(session);
  const Humanoid humanoid = make_humanoid(scenario.subject);
  double mass = 0;
  for (const Segment& s : humanoid.segments) mass += s.mass;
  expect_momentum_matches_com(session, mass, 0.01);
  // the body really squats: the COM goes down by a good part of the requested depth
  double top = -INFINITY, bottom = INFINITY;
  for (const TruthRecord& r : session.truth) {
    top = std::max(top, r.com.z());
    bottom = std::min(bottom, r.com.z());
  }
  EXPECT_GT(top - bottom, 0.04);
}

std::string file_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

TEST(Rig, SameScenarioAndSeedGiveBitIdenticalSessions) {
  Scenario scenario = quiet_stand();
  scenario.motion[0].duration = 1.0;
  scenario.sensors.boards.noise_scale = 1;
  scenario.sensors.boards.quantum_kg = 0.01;
  const fs::path root = fs::path(FORCECAP_TEST_TMP) / "rig_determinism";
  fs::remove_all(root);
  write_session(root / "a", simulate_scenario(scenario));
  write_session(root / "b", simulate_scenario(scenario));
  int files = 0;
  for (const auto& entry : fs::directory_iterator(root / "a")) {
    const fs::path other = root / "b" / entry.path().filename();
    ASSERT_TRUE(fs::exists(other)) << other;
    EXPECT_EQ(file_bytes(entry.path()), file_bytes(other)) << entry.path().filename();
    ++files;
  }
  EXPECT_GE(files, 3);
  // a different seed changes the board stream
  scenario.seed += 1;
  write_session(root / "c", simulate_scenario(scenario));
  EXPECT_NE(file_bytes(root / "a" / "boards.csv"), file_bytes(root / "c" / "boards.csv"));
}

TEST(Rig, ControllerActsOnHingesOnlyAndAllocatesNothing) {
  const Scenario scenario = short_squat();
  const Humanoid humanoid = make_humanoid(scenario.subject);
  const ReferenceMotion reference = make_reference(scenario, humanoid);
  const ModelPtr model = compile_mjcf(scene_mjcf(humanoid, scenario));
  const mjModel* m = model.get();
  TrackingController controller(m, humanoid, reference);
  DataPtr data(mj_makeData(m));
  std::copy(reference.qpos[0].data(), reference.qpos[0].data() + m->nq, data->qpos);
  ASSERT_EQ(m->nu, static_cast<int>(humanoid.joints.size()));
  double largest = 0;
  long allocations = 0;
  for (int k = 0; k < 1500; ++k) {
    mj_step1(m, data.get());
    const long before = testing::allocation_count();
    controller.step(m, data.get());
    allocations += testing::allocation_count() - before;
    for (int a = 0; a < m->nu; ++a) {
      ASSERT_GE(data->ctrl[a], m->actuator_ctrlrange[2 * a]);
      ASSERT_LE(data->ctrl[a], m->actuator_ctrlrange[2 * a + 1]);
      largest = std::max(largest, std::abs(data->ctrl[a]));
    }
    mj_step2(m, data.get());
    for (int i = 0; i < 6; ++i) {
      ASSERT_EQ(data->qfrc_actuator[i], 0.0) << "root dof " << i << " at step " << k;
      ASSERT_EQ(data->qfrc_passive[i], 0.0) << "root dof " << i << " at step " << k;
    }
  }
  for (int i = 0; i < 6 * m->nbody; ++i) ASSERT_EQ(data->xfrc_applied[i], 0.0);
  EXPECT_EQ(allocations, 0) << "the controller's step allocated";
  // the motors do work: the legs carry the body
  EXPECT_GT(largest, 10.0);
}

// both routes of Newton's law from the truth at one row per step: F(k) the board forces of the
// step k -> k+1 (no floor contact in these scenarios), p the momentum, c the COM
struct NewtonRoutes {
  double momentum_pct = 0;  // RMS |(p(k+1) - p(k)) / h - m g - F(k)|, percent of body weight
  double com_pct = 0;       // RMS |m (c(k+1) - 2 c(k) + c(k-1)) / h^2 - m g - F(k)|, same units
};

NewtonRoutes newton_routes(const Session& session, double mass, double h) {
  const Eigen::Vector3d gravity(0, 0, -9.81);
  const std::vector<TruthRecord>& r = session.truth;
  double sq_p = 0, sq_c = 0;
  std::size_t n_p = 0, n_c = 0;
  for (std::size_t k = 0; k + 1 < r.size(); ++k) {
    const Eigen::Vector3d force = r[k].lgrf + r[k].rgrf;
    sq_p += ((r[k + 1].p - r[k].p) / h - mass * gravity - force).squaredNorm();
    ++n_p;
    if (k == 0) continue;
    const Eigen::Vector3d accel = (r[k + 1].com - 2 * r[k].com + r[k - 1].com) / (h * h);
    sq_c += (mass * accel - mass * gravity - force).squaredNorm();
    ++n_c;
  }
  const double weight = mass * 9.81;
  return {100 * std::sqrt(sq_p / static_cast<double>(n_p)) / weight,
          100 * std::sqrt(sq_c / static_cast<double>(n_c)) / weight};
}

TEST(Rig, NewtonHoldsByTheMomentumAndByTheComSecondDifference) {
  const Scenario scenario = short_squat();
  SimulateOptions options;
  options.truth_rate_hz = 1.0 / scenario.timestep;  // one truth row per step
  const Session session = simulate_scenario(scenario, options);
  expect_sound(session);
  double mass = 0;
  for (const Segment& seg : make_humanoid(scenario.subject).segments) mass += seg.mass;
  const NewtonRoutes routes = newton_routes(session, mass, scenario.timestep);
  std::printf("newton: metadata %.5f %%, momentum route %.5f %%, COM route %.5f %%\n",
              session.meta.physics.newton_residual_pct_bw, routes.momentum_pct, routes.com_pct);
  // the momentum route from the truth is the metadata's own computation (feet only on boards),
  // less its last step, for which the truth has no row (measured: 2e-4 relative)
  EXPECT_NEAR(routes.momentum_pct, session.meta.physics.newton_residual_pct_bw,
              1e-3 * session.meta.physics.newton_residual_pct_bw);
  // the COM route carries the O(h) curvature term of positions moved by the new velocity
  EXPECT_LT(routes.com_pct, kComRouteLimitPct);
  // a one-step error in the force would show: pairing F(k - 1) instead is far worse
  double sq = 0;
  for (std::size_t k = 1; k + 1 < session.truth.size(); ++k) {
    const TruthRecord &a = session.truth[k - 1], &b = session.truth[k], &c = session.truth[k + 1];
    const Eigen::Vector3d accel = (c.com - 2 * b.com + a.com) / (scenario.timestep * scenario.timestep);
    sq += (mass * accel - mass * Eigen::Vector3d(0, 0, -9.81) - (a.lgrf + a.rgrf)).squaredNorm();
  }
  const double shifted = 100 * std::sqrt(sq / static_cast<double>(session.truth.size() - 2)) / (mass * 9.81);
  std::printf("newton, COM route with the force one step early: %.5f %%\n", shifted);
  EXPECT_GT(shifted, 2 * routes.com_pct);
}

// a weight shift far beyond what the feet can hold: the COM swings 0.14 m at 1 Hz
Scenario infeasible_shift() {
  Scenario s = base_scenario("test_infeasible_shift");
  MotionSegment seg;
  seg.type = "weight_shift";
  seg.duration = 4.0;
  seg.params = {{"amplitude", 0.4}, {"rate", 1.0}};
  s.motion = {seg};
  return s;
}

TEST(Rig, InfeasibleMotionFallsAndSaysWhen) {
  const Scenario scenario = infeasible_shift();
  const Session session = simulate_scenario(scenario);
  const PhysicsChecks& c = session.meta.physics;
  ASSERT_TRUE(c.fell);
  EXPECT_NE(c.failure.find("fell: "), std::string::npos) << c.failure;
  EXPECT_NE(c.failure.find(" at t = "), std::string::npos) << c.failure;
  // a fall is the controller's, not the step's: the run is not repeated at a finer one
  EXPECT_EQ(c.timestep_s, scenario.timestep);
  EXPECT_EQ(session.meta.notes, "");
  // the run stops at the fall
  ASSERT_FALSE(session.truth.empty());
  EXPECT_LT(session.truth.back().t, scenario.duration() - 0.1);
  std::printf("infeasible shift: %s\n", c.failure.c_str());
}

TEST(Rig, SimulateCommandExitsNonZeroOnAFall) {
  const fs::path dir = fs::path(FORCECAP_TEST_TMP) / "rig_fall";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path file = dir / "test_fall.yaml";
  std::ofstream(file) << "name: test_fall\n"
                         "subject: {height: 1.75, mass: 70, sex: male}\n"
                         "calibration: 1.0\n"
                         "motion:\n"
                         "  - {type: weight_shift, duration: 4, amplitude: 0.4, rate: 1.0}\n";
  const std::string quiet = " > " + (dir / "out.txt").string() + " 2>&1";
  const int fall = std::system((std::string(FORCECAP_BINARY) + " simulate " + file.string() + " -o " +
                                (dir / "session").string() + quiet).c_str());
  ASSERT_NE(fall, -1);
  EXPECT_TRUE(WIFEXITED(fall));
  EXPECT_EQ(WEXITSTATUS(fall), 1);
  EXPECT_NE(file_bytes(dir / "out.txt").find("FAILED"), std::string::npos);
  // the same command on a sound scenario exits 0
  std::ofstream(dir / "test_stand.yaml") << "name: test_stand\n"
                                            "subject: {height: 1.75, mass: 70, sex: male}\n"
                                            "calibration: 1.0\n"
                                            "motion:\n"
                                            "  - {type: quiet_stand, duration: 1}\n";
  const int stand = std::system((std::string(FORCECAP_BINARY) + " simulate " +
                                 (dir / "test_stand.yaml").string() + " -o " +
                                 (dir / "stand").string() + quiet).c_str());
  EXPECT_TRUE(WIFEXITED(stand));
  EXPECT_EQ(WEXITSTATUS(stand), 0);
}

TEST(Rig, SlipperyBoardsLetALoadedFootSlide) {
  Scenario scenario = base_scenario("test_slippery");
  scenario.friction = 0.02;  // ice: the shear of this weight shift is about 6 % of the load
  MotionSegment seg;
  seg.type = "weight_shift";
  seg.duration = 5.0;  // two cycles at 0.4 Hz
  seg.params = {{"amplitude", 0.3}, {"rate", 0.4}};
  scenario.motion = {seg};
  const Session session = simulate_scenario(scenario);
  const PhysicsChecks& c = session.meta.physics;
  EXPECT_TRUE(c.foot_slid) << c.failure;
  EXPECT_NE(c.failure.find("foot slid"), std::string::npos) << c.failure;
  std::printf("slippery: %s\n", c.failure.c_str());
  // the same motion on the rig's friction holds
  scenario.friction = Scenario().friction;
  const Session sound = simulate_scenario(scenario);
  EXPECT_FALSE(sound.meta.physics.foot_slid) << sound.meta.physics.failure;
  EXPECT_FALSE(sound.meta.physics.fell) << sound.meta.physics.failure;
}

}  // namespace
}  // namespace forcecap

namespace forcecap {
namespace {

// a still T-pose on boards placed off their calibrated pose, with a varied body and the Move
// spheres held off the palms; no board or Move noise, no latency
Scenario varied_quiet_stand() {
  Scenario s = quiet_stand();
  s.name = "test_varied_stand";
  s.motion[0].duration = 1.0;
  s.variation.enabled = true;
  s.variation.board_position = 0.03;
  s.variation.board_yaw_deg = 1.0;
  s.sensors.move.noise_m = 0;
  s.sensors.move.latency_s = 0;
  return s;
}

// the load-weighted COP of both boards over [t0, t1], through the given board poses
Eigen::Vector2d mean_cop(const Session& session, const std::array<BoardPose, kNumBoards>& poses, double t0,
                         double t1) {
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double weight = 0;
  std::array<const BoardSample*, kNumBoards> latest{};
  for (const BoardSample& s : session.boards) {
    latest[s.board] = &s;
    if (s.t < t0 || s.t > t1 || latest[0] == nullptr || latest[1] == nullptr) continue;
    for (int b = 0; b < kNumBoards; ++b) {
      Eigen::Vector2d cop;
      if (!board_cop(latest[b]->load, &cop)) continue;
      const double fz = total_load(latest[b]->load);
      sum += fz * board_to_world(poses[b], Eigen::Vector3d(cop.x(), cop.y(), 0)).head<2>();
      weight += fz;
    }
  }
  return sum / weight;
}

TEST(RigVariation, PhysicsUsesThePerturbedBoardsWhileTheSessionSaysTheNominalOnes) {
  const Scenario scenario = varied_quiet_stand();
  const BodyVariation v = draw_body_variation(scenario.variation, scenario.seed, scenario.boards);
  const Session session = simulate_scenario(scenario);
  expect_sound(session);
  for (int b = 0; b < kNumBoards; ++b) {
    EXPECT_EQ(session.meta.boards[b].x, scenario.boards[b].x);
    EXPECT_EQ(session.meta.boards[b].y, scenario.boards[b].y);
    EXPECT_EQ(session.meta.boards[b].yaw, scenario.boards[b].yaw);
  }
  const double shift = (Eigen::Vector2d(v.boards[0].x, v.boards[0].y) - Eigen::Vector2d(scenario.boards[0].x, scenario.boards[0].y)).norm();
  ASSERT_GT(shift, 0.005) << "this seed's draw is too small to test with";

  // standing still in the T-pose, the COP is the COM: through the true poses, not the nominal ones
  Eigen::Vector2d com = Eigen::Vector2d::Zero();
  int n = 0;
  for (const TruthRecord& r : session.truth) {
    if (r.t >= 0.2 && r.t <= 0.9) com += r.com.head<2>(), ++n;
  }
  com /= n;
  const Eigen::Vector2d cop_true = mean_cop(session, v.boards, 0.2, 0.9);
  const Eigen::Vector2d cop_nominal = mean_cop(session, session.meta.boards, 0.2, 0.9);
  std::printf("COP - COM: true boards %.2f mm, nominal boards %.2f mm (left board moved %.1f mm)\n",
              1000 * (cop_true - com).norm(), 1000 * (cop_nominal - com).norm(), 1000 * shift);
  EXPECT_LT((cop_true - com).norm(), 0.002);
  EXPECT_GT((cop_nominal - com).norm(), 0.003);

  // the stance soles stand on the true board centres
  const TruthRecord& r = session.truth[session.truth.size() / 2];
  const std::array<Eigen::Vector3d, 2> feet = {r.lfoot, r.rfoot};
  for (int b = 0; b < kNumBoards; ++b) {
    const Eigen::Vector2d centre(v.boards[b].x, v.boards[b].y);
    EXPECT_LT((feet[b].head<2>() - centre).norm(), 0.005) << "board " << b;
  }
}

TEST(RigVariation, TheMoveSpheresSitOffThePalmsByTheDrawnOffset) {
  const Scenario scenario = varied_quiet_stand();
  const BodyVariation v = draw_body_variation(scenario.variation, scenario.seed, scenario.boards);
  SimulateOptions options;
  options.truth_rate_hz = 1000;  // one truth row per step
  const Session session = simulate_scenario(scenario, options);
  ASSERT_GT(v.move_offset[0].norm(), 0.003);
  ASSERT_FALSE(session.hands.empty());
  double worst = 0;
  std::size_t ti = 0;
  for (const HandSample& h : session.hands) {
    if (h.t > 0.9) break;  // the still T-pose of the calibration (the arms then come down)
    while (ti + 1 < session.truth.size() &&
           std::abs(session.truth[ti + 1].t - h.t) <= std::abs(session.truth[ti].t - h.t)) ++ti;
    const TruthRecord& r = session.truth[ti];  // within half a step of the sample; the body is still
    // the truth hands are the palm centres; the spheres are off them by the offset in the hand frame
    worst = std::max(worst, std::abs((h.left - r.lhand).norm() - v.move_offset[0].norm()));
    worst = std::max(worst, std::abs((h.right - r.rhand).norm() - v.move_offset[1].norm()));
  }
  std::printf("sphere offsets %.1f and %.1f mm; worst |sphere - palm| error %.4f mm\n",
              1000 * v.move_offset[0].norm(), 1000 * v.move_offset[1].norm(), 1000 * worst);
  EXPECT_LT(worst, 5e-5);
}

TEST(RigVariation, OffSimulatesTheNominalBodyOnTheNominalBoards) {
  Scenario scenario = quiet_stand();
  scenario.variation.enabled = false;
  EXPECT_EQ(simulated_humanoid(scenario).body_xml, make_humanoid(scenario.subject).body_xml);
  scenario.variation.enabled = true;
  EXPECT_NE(simulated_humanoid(scenario).body_xml, make_humanoid(scenario.subject).body_xml);
  // on: the truth body is the one drawn from the seed, every time
  EXPECT_EQ(simulated_humanoid(scenario).body_xml, simulated_humanoid(scenario).body_xml);
}

}  // namespace
}  // namespace forcecap
