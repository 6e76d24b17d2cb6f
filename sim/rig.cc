// Scenario runner: scene, controller, physics loop, sensor streams, truth and physics checks.
#include "sim/rig.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "recon/body/humanoid.h"
#include "sim/body_variation.h"
#include "sim/board_statics.h"
#include "sim/controller.h"
#include "sim/reference.h"
#include "sim/scene.h"
#include "sim/sensor_models.h"

namespace forcecap {

namespace {

constexpr double kGravity = 9.81;
constexpr double kContactLoadN = 20.0;      // a foot or board is "in contact" above this load
constexpr double kSlideLimitM = 0.02;       // a loaded foot may not move further from its landing
constexpr double kFallHeightFraction = 0.6; // pelvis below this fraction of its standing height
constexpr double kFallTiltRad = M_PI / 4;   // trunk tilt beyond this is a fall
constexpr double kSettleS = 0.3;            // settling on the boards before t = 0
constexpr int kLeftHandJoint = 7;           // lhand and rhand in skeleton_joint_names()
constexpr int kRightHandJoint = 8;

Eigen::Map<const Eigen::Vector3d> vec3(const mjtNum* p) { return Eigen::Map<const Eigen::Vector3d>(p); }

int require(const mjModel* m, mjtObj type, const std::string& name) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) throw std::invalid_argument("rig scene lacks " + name);
  return id;
}

std::string format_time(double t) {
  std::ostringstream s;
  s.precision(3);
  s << std::fixed << t;
  return s.str();
}

// the reference's root lifted so that the supporting soles touch the board tops at the start
void seat_reference(const mjModel* m, ReferenceMotion* reference) {
  DataPtr d(mj_makeData(m));
  std::copy(reference->qpos[0].data(), reference->qpos[0].data() + m->nq, d->qpos);
  mj_kinematics(m, d.get());
  double lowest = INFINITY;
  const std::array<bool, 2> support = reference->support.empty() ? std::array<bool, 2>{true, true}
                                                                 : reference->support[0];
  const std::array<std::array<const char*, 2>, 2> sole = {{{"lheel", "ltoe"}, {"rheel", "rtoe"}}};
  for (int f = 0; f < 2; ++f) {
    if (!support[f]) continue;
    for (const char* name : sole[f]) lowest = std::min(lowest, d->site_xpos[3 * require(m, mjOBJ_SITE, name) + 2]);
  }
  if (!std::isfinite(lowest)) return;
  const double lift = kBoardSurfaceHeight - lowest;
  for (Eigen::VectorXd& q : reference->qpos) q(2) += lift;
}

// ids of everything the loop reads
struct RigIds {
  int pelvis = -1;
  std::array<int, 2> move_site{}, foot_site{}, foot_geom{}, accel_adr{}, gyro_adr{};
  std::array<int, kNumSkeletonJoints> kin_site{};
};

RigIds find_ids(const mjModel* m) {
  RigIds ids;
  ids.pelvis = require(m, mjOBJ_BODY, "pelvis");
  ids.move_site = {require(m, mjOBJ_SITE, "lhand_move"), require(m, mjOBJ_SITE, "rhand_move")};
  ids.foot_site = {require(m, mjOBJ_SITE, "lfoot"), require(m, mjOBJ_SITE, "rfoot")};
  ids.foot_geom = {require(m, mjOBJ_GEOM, "lfoot_geom"), require(m, mjOBJ_GEOM, "rfoot_geom")};
  const std::array<const char*, 2> hands = {"lhand", "rhand"};
  for (int h = 0; h < 2; ++h) {
    ids.accel_adr[h] = m->sensor_adr[require(m, mjOBJ_SENSOR, std::string(hands[h]) + "_accel")];
    ids.gyro_adr[h] = m->sensor_adr[require(m, mjOBJ_SENSOR, std::string(hands[h]) + "_gyro")];
  }
  for (int j = 0; j < kNumSkeletonJoints; ++j) {
    ids.kin_site[j] = require(m, mjOBJ_SITE, std::string("kin_") + skeleton_joint_names()[j]);
  }
  return ids;
}

// the session's metadata: source, subject, boards, devices and their rates
SessionMeta session_meta(const Scenario& scenario, const Humanoid& humanoid) {
  SessionMeta meta;
  meta.source = "sim";
  meta.subject = scenario.subject;
  meta.boards = scenario.boards;
  // one board under both feet: the parked plate is not part of the recording (it has no stream)
  if (scenario.single_board) meta.board_present = {true, false};
  meta.camera = scenario.camera;
  meta.devices = {"boards"};
  if (scenario.sensors.move.enabled) meta.devices.push_back("hands");
  if (scenario.sensors.imu.enabled) meta.devices.push_back("imu");
  if (scenario.sensors.kinect.enabled) meta.devices.push_back("skeleton");
  meta.board_rate_hz = 1.0 / scenario.sensors.boards.mean_interval_s;
  meta.hand_rate_hz = scenario.sensors.move.rate_hz;
  meta.imu_rate_hz = scenario.sensors.imu.rate_hz;
  meta.skeleton_rate_hz = scenario.sensors.kinect.rate_hz;
  meta.scenario = scenario.name;
  meta.seed = scenario.seed;
  meta.qpos_names = qpos_names(humanoid);
  return meta;
}

// the reference's first frame, at rest on the boards: settled before the clock starts, holding
// the first frame, so that the session does not begin with the drop into the contacts'
// equilibrium depth
void settle(const mjModel* m, mjData* d, TrackingController& controller) {
  Eigen::VectorXd q0(m->nq), v0(m->nv);
  controller.reference_state(0.0, q0, v0);
  std::copy(q0.data(), q0.data() + m->nq, d->qpos);
  std::copy(v0.data(), v0.data() + m->nv, d->qvel);
  for (int k = 0; k < static_cast<int>(kSettleS / m->opt.timestep); ++k) {
    d->time = 0;
    mj_step1(m, d);
    controller.step(m, d);
    mj_step2(m, d);
  }
  d->time = 0;
  mj_forward(m, d);
}

// the ideal device signals of the current step; the Move spheres sit move_offset (hand frame) off
// the palm centre
void observe_devices(const mjData* d, const RigIds& ids, const std::array<BoardReading, kNumBoards>& reading,
                     const std::array<Eigen::Vector3d, 2>& move_offset, double t, IdealSensorFrame* frame) {
  frame->t = t;
  for (int b = 0; b < kNumBoards; ++b) frame->corner_load[b] = reading[b].corners;
  for (int s = 0; s < 2; ++s) {
    frame->move_pos[s] = vec3(d->site_xpos + 3 * ids.move_site[s]);
    if (!move_offset[s].isZero(0)) {
      const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> rot(d->site_xmat + 9 * ids.move_site[s]);
      frame->move_pos[s] += rot * move_offset[s];
    }
    frame->imu_accel[s] = vec3(d->sensordata + ids.accel_adr[s]);
    frame->imu_gyro[s] = vec3(d->sensordata + ids.gyro_adr[s]);
  }
  for (int j = 0; j < kNumSkeletonJoints; ++j) frame->skeleton[j] = vec3(d->site_xpos + 3 * ids.kin_site[j]);
}

// foot slide: a loaded foot stays where it landed
struct SlideCheck {
  std::array<bool, 2> loaded{{false, false}};
  std::array<Eigen::Vector2d, 2> anchor;

  void step(const mjModel* m, const mjData* d, const RigIds& ids, double t, PhysicsChecks* checks) {
    for (int f = 0; f < 2; ++f) {
      double load = 0;
      for (int i = 0; i < d->ncon; ++i) {
        const mjContact& con = d->contact[i];
        if (con.geom1 == ids.foot_geom[f] || con.geom2 == ids.foot_geom[f]) {
          load += contact_force_on_geom(m, d, i, ids.foot_geom[f]).z();
        }
      }
      const Eigen::Vector2d at = vec3(d->site_xpos + 3 * ids.foot_site[f]).head<2>();
      if (load <= kContactLoadN) {
        loaded[f] = false;
      } else if (!loaded[f]) {
        loaded[f] = true;
        anchor[f] = at;
      } else if (!checks->foot_slid && (at - anchor[f]).norm() > kSlideLimitM) {
        checks->foot_slid = true;
        checks->failure = std::string(f == 0 ? "left" : "right") + " foot slid " +
                          format_time(100 * (at - anchor[f]).norm()) + " cm at t = " + format_time(t) + " s";
      }
    }
  }
};

// One board under both feet: what each foot receives from the plate (the board reading is their
// sum), world frame, N; the per-foot truth the two-board rig reads off each board.
std::array<Eigen::Vector3d, 2> foot_plate_forces(const mjModel* m, const mjData* d, const RigIds& ids,
                                                 int plate_geom) {
  std::array<Eigen::Vector3d, 2> out{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& con = d->contact[i];
    if (con.geom1 != plate_geom && con.geom2 != plate_geom) continue;
    for (int f = 0; f < 2; ++f) {
      if (con.geom1 == ids.foot_geom[f] || con.geom2 == ids.foot_geom[f]) {
        out[f] += contact_force_on_geom(m, d, i, ids.foot_geom[f]);
      }
    }
  }
  return out;
}

// the truth's forces on the feet and their contacts: each board's reading with two boards, each
// foot's force from the plate with one
void feet_truth(bool single_board, const mjModel* m, const mjData* d, const RigIds& ids, int plate_geom,
                const std::array<BoardReading, kNumBoards>& reading, TruthRecord* r) {
  if (single_board) {
    const std::array<Eigen::Vector3d, 2> feet = foot_plate_forces(m, d, ids, plate_geom);
    r->lgrf = feet[0];
    r->rgrf = feet[1];
    r->lcontact = r->lgrf.z() > kContactLoadN;
    r->rcontact = r->rgrf.z() > kContactLoadN;
  } else {
    r->lgrf = reading[0].force;
    r->rgrf = reading[1].force;
    r->lcontact = reading[0].vertical > kContactLoadN;
    r->rcontact = reading[1].vertical > kContactLoadN;
  }
}

// fall: pelvis low or trunk tipped over; true (and the failure recorded) when it fell
bool fell(const mjData* d, int pelvis, double standing_pelvis, double t, PhysicsChecks* checks) {
  const double pelvis_height = d->xpos[3 * pelvis + 2] - kBoardSurfaceHeight;
  const double tilt = std::acos(std::clamp(d->xmat[9 * pelvis + 8], -1.0, 1.0));
  if (!(pelvis_height < kFallHeightFraction * standing_pelvis || tilt > kFallTiltRad)) return false;
  checks->fell = true;
  const std::string what = tilt > kFallTiltRad ? "trunk tilted " + format_time(tilt * 180 / M_PI) + " deg"
                                               : "pelvis dropped to " + format_time(pelvis_height) + " m";
  checks->failure = (checks->failure.empty() ? "" : checks->failure + "; ") + "fell: " + what +
                    " at t = " + format_time(t) + " s";
  return true;
}

}  // namespace

Humanoid simulated_humanoid(const Scenario& scenario) {
  const BodyVariation variation = draw_body_variation(scenario.variation, scenario.seed, scenario.boards);
  return varied_humanoid(scenario.subject, scenario.variation, variation);
}

namespace {

// One run of the rig at the model's timestep: the varied person (humanoid) on the boards where
// they really stand (variation.boards), following the seated reference, observed by the
// scenario's devices.
Session run_rig(const mjModel* m, const Scenario& scenario, const Humanoid& humanoid,
                const ReferenceMotion& reference, const BodyVariation& variation,
                const SimulateOptions& options) {
  TrackingController controller(m, humanoid, reference);
  const BoardStaticsModel statics = make_board_statics(m, variation.boards);
  SensorRig sensors(scenario.sensors, scenario.camera, scenario.seed);
  const RigIds ids = find_ids(m);
  const int pelvis = ids.pelvis;
  const double mass = m->body_subtreemass[pelvis];
  const double weight = mass * kGravity;
  const double h = m->opt.timestep;
  const Eigen::Vector3d gravity(0, 0, -kGravity);

  Session session;
  session.meta = session_meta(scenario, humanoid);  // the nominal boards: what was calibrated
  DataPtr data(mj_makeData(m));
  mjData* d = data.get();
  settle(m, d, controller);
  const double standing_pelvis = d->xpos[3 * pelvis + 2] - kBoardSurfaceHeight;

  const long long steps = std::llround(scenario.duration() / h);
  const long long truth_stride = std::max(1LL, std::llround(1.0 / (options.truth_rate_hz * h)));
  const long long progress_stride = std::max(1LL, steps / 100);
  session.truth.reserve(static_cast<std::size_t>(steps / truth_stride + 2));

  // per-step state of the checks
  Eigen::Vector3d prev_p = Eigen::Vector3d::Zero(), prev_l = Eigen::Vector3d::Zero();
  ContactWrench prev_wrench;
  double newton_sq = 0, euler_sq = 0;
  long long residual_steps = 0;
  SlideCheck slide;
  std::array<BoardReading, kNumBoards> reading;
  IdealSensorFrame frame;
  Eigen::VectorXd qpos_now(m->nq);
  PhysicsChecks& checks = session.meta.physics;

  for (long long k = 0; k <= steps; ++k) {
    // positions and velocities of state k, then the muscles for it (the controller computes the
    // subtree velocities read below; without a next step they are computed here)
    mj_step1(m, d);
    if (k < steps) {
      controller.step(m, d);
    } else {
      mj_subtreeVel(m, d);
    }
    const double t = d->time;
    const Eigen::Vector3d com = vec3(d->subtree_com + 3 * pelvis);
    const Eigen::Vector3d p = mass * vec3(d->subtree_linvel + 3 * pelvis);
    const Eigen::Vector3d l = vec3(d->subtree_angmom + 3 * pelvis);

    // Newton and Euler over the last step: momentum change against gravity and contacts
    if (k > 0) {
      const Eigen::Vector3d newton = (p - prev_p) / h - mass * gravity - prev_wrench.force;
      const Eigen::Vector3d euler = (l - prev_l) / h - prev_wrench.moment;
      newton_sq += newton.squaredNorm();
      euler_sq += euler.squaredNorm();
      ++residual_steps;
    }
    if (k == steps) break;

    // forces and integration to state k + 1
    std::copy(d->qpos, d->qpos + m->nq, qpos_now.data());
    mj_step2(m, d);

    // what state k's contacts did (kinematic fields still hold state k)
    prev_p = p;
    prev_l = l;
    prev_wrench = tree_contact_wrench(m, d, pelvis, com);
    read_boards(statics, m, d, &reading);
    observe_devices(d, ids, reading, variation.move_offset, t, &frame);
    sensors.observe(frame, &session);

    // ground truth
    if (k % truth_stride == 0) {
      TruthRecord r;
      r.t = t;
      r.qpos = qpos_now;
      r.com = com;
      r.p = p;
      r.l = l;
      r.lhand = frame.skeleton[kLeftHandJoint];  // the palm centres, not the spheres
      r.rhand = frame.skeleton[kRightHandJoint];
      r.lfoot = vec3(d->site_xpos + 3 * ids.foot_site[0]);
      r.rfoot = vec3(d->site_xpos + 3 * ids.foot_site[1]);
      feet_truth(scenario.single_board, m, d, ids, statics.plate_geom[0], reading, &r);
      session.truth.push_back(std::move(r));
    }
    slide.step(m, d, ids, t, &checks);
    if (fell(d, pelvis, standing_pelvis, t, &checks)) break;
    if (options.progress && k % progress_stride == 0) options.progress(static_cast<double>(k) / steps);
  }
  sensors.finish(&session);
  // the parked board of a single-board rig is absent: no stream, as from a real set-up with one
  if (scenario.single_board) {
    session.boards.erase(std::remove_if(session.boards.begin(), session.boards.end(),
                                        [](const BoardSample& b) { return b.board == 1; }),
                         session.boards.end());
  }

  checks.newton_residual_pct_bw =
      residual_steps > 0 ? 100 * std::sqrt(newton_sq / residual_steps) / weight : 0;
  checks.euler_residual_pct =
      residual_steps > 0 ? 100 * std::sqrt(euler_sq / residual_steps) / (weight * scenario.subject.height) : 0;
  checks.timestep_s = h;
  if (options.progress) options.progress(1.0);
  return session;
}

// a number with three decimals (1.148)
std::string three_decimals(double v) { return format_time(v); }

// a number with as few digits as it needs (1, 0.5)
std::string plain_number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// a step in milliseconds ("2 ms", "0.5 ms")
std::string step_text(double h) { return plain_number(1000 * h) + " ms"; }

}  // namespace

std::string step_words(const PhysicsChecks& checks) {
  return checks.timestep_s > 0 ? " at a " + step_text(checks.timestep_s) + " step" : std::string();
}

std::string rig_failure(const PhysicsChecks& c) {
  if (c.fell || c.foot_slid)
    return "the rig failed: " + (c.failure.empty() ? std::string(c.fell ? "fell" : "a foot slid") : c.failure);
  if (!(c.newton_residual_pct_bw < kSoundNewtonResidualPctBw)) {
    char why[160];
    std::snprintf(why, sizeof why, "the rig's Newton residual is %.2f %% of body weight (limit %g %%)%s",
                  c.newton_residual_pct_bw, kSoundNewtonResidualPctBw, step_words(c).c_str());
    return why;
  }
  return "";
}

Session simulate_scenario(const Scenario& scenario, const SimulateOptions& options) {
  if (!(options.truth_rate_hz > 0)) throw std::invalid_argument("truth rate must be > 0");
  if (!(options.max_step_halvings >= 0 && options.max_step_halvings <= kMaxStepHalvings))
    throw std::invalid_argument("max_step_halvings must be in 0.." + std::to_string(kMaxStepHalvings));
  if (!(options.sound_newton_residual_pct_bw > 0))
    throw std::invalid_argument("sound_newton_residual_pct_bw must be > 0");
  // the person and the room as they are: their own body, the boards where they really stand
  const BodyVariation variation = draw_body_variation(scenario.variation, scenario.seed, scenario.boards);
  const Humanoid humanoid = varied_humanoid(scenario.subject, scenario.variation, variation);
  Scenario physical = scenario;
  physical.boards = variation.boards;
  ReferenceMotion reference = make_reference(physical, humanoid);
  if (options.note)
    for (const std::string& n : reference.notes) options.note(n);
  // a run that stood but whose momentum does not follow its contact forces (the contacts chatter
  // at that step) is run again at half the step, from the start
  const double limit = options.sound_newton_residual_pct_bw;
  const std::string limit_text = "(limit " + plain_number(limit) + " % of body weight)";
  std::string coarser;  // the steps tried before, with their residuals
  for (int halving = 0;; ++halving) {
    const ModelPtr model = compile_mjcf(scene_mjcf(humanoid, physical));
    if (halving == 0) seat_reference(model.get(), &reference);
    Session session = run_rig(model.get(), scenario, humanoid, reference, variation, options);
    PhysicsChecks& c = session.meta.physics;
    const std::string residual = three_decimals(c.newton_residual_pct_bw) + " %";
    const bool coarse = !(c.newton_residual_pct_bw < limit);
    const bool failed = c.fell || c.foot_slid;
    if (failed && halving > 0) {
      // the finer step fell where the coarser stood: both are said
      c.failure += "; at a " + step_text(c.timestep_s) + " step, run there because its Newton residual was " +
                   coarser + " " + limit_text;
    } else if (failed && coarse) {
      // not run again (the controller failed; which step holds it is chaotic), but said
      c.failure += "; its Newton residual was " + residual + " of body weight at the scenario's " +
                   step_text(c.timestep_s) + " step " + limit_text + ": the step may be too coarse for its contacts";
    }
    if (!coarse || failed || halving == options.max_step_halvings) {
      if (halving > 0) {
        session.meta.notes = "the rig ran at a " + step_text(c.timestep_s) + " step: its Newton residual was " +
                             coarser + " " + limit_text;
        if (coarse && !failed) session.meta.notes += ", and is " + residual + " there, still over it";
      }
      return session;
    }
    coarser += (coarser.empty() ? residual + " of body weight" : ", " + residual) + " at " + step_text(c.timestep_s);
    if (options.note) {
      options.note("the rig's Newton residual is " + residual + " of body weight at a " + step_text(c.timestep_s) +
                   " step " + limit_text + ": the step is too coarse for this motion's contacts; simulating again at " +
                   step_text(c.timestep_s / 2));
    }
    physical.timestep /= 2;
  }
}

}  // namespace forcecap
