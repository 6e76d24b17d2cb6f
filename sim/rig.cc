// Scenario runner: scene, controller, physics loop, sensor streams, truth and physics checks.
#include "sim/rig.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "recon/body/humanoid.h"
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

}  // namespace

Session simulate_scenario(const Scenario& scenario, const SimulateOptions& options) {
  if (!(options.truth_rate_hz > 0)) throw std::invalid_argument("truth rate must be > 0");
  const Humanoid humanoid = make_humanoid(scenario.subject);
  ReferenceMotion reference = make_reference(scenario, humanoid);
  const ModelPtr model = compile_mjcf(scene_mjcf(humanoid, scenario));
  const mjModel* m = model.get();
  seat_reference(m, &reference);
  TrackingController controller(m, humanoid, reference);
  const BoardStaticsModel statics = make_board_statics(m, scenario.boards);
  SensorRig sensors(scenario.sensors, scenario.camera, scenario.seed);

  // ids of everything the loop reads
  const int pelvis = require(m, mjOBJ_BODY, "pelvis");
  const std::array<int, 2> move_site = {require(m, mjOBJ_SITE, "lhand_move"),
                                        require(m, mjOBJ_SITE, "rhand_move")};
  const std::array<int, 2> foot_site = {require(m, mjOBJ_SITE, "lfoot"), require(m, mjOBJ_SITE, "rfoot")};
  const std::array<int, 2> foot_geom = {require(m, mjOBJ_GEOM, "lfoot_geom"),
                                        require(m, mjOBJ_GEOM, "rfoot_geom")};
  std::array<int, 2> accel_adr{}, gyro_adr{};
  const std::array<const char*, 2> hands = {"lhand", "rhand"};
  for (int h = 0; h < 2; ++h) {
    accel_adr[h] = m->sensor_adr[require(m, mjOBJ_SENSOR, std::string(hands[h]) + "_accel")];
    gyro_adr[h] = m->sensor_adr[require(m, mjOBJ_SENSOR, std::string(hands[h]) + "_gyro")];
  }
  std::array<int, kNumSkeletonJoints> kin_site{};
  for (int j = 0; j < kNumSkeletonJoints; ++j) {
    kin_site[j] = require(m, mjOBJ_SITE, std::string("kin_") + skeleton_joint_names()[j]);
  }
  const double mass = m->body_subtreemass[pelvis];
  const double weight = mass * kGravity;
  const double h = m->opt.timestep;
  const Eigen::Vector3d gravity(0, 0, -kGravity);

  // session metadata
  Session session;
  SessionMeta& meta = session.meta;
  meta.source = "sim";
  meta.subject = scenario.subject;
  meta.boards = scenario.boards;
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

  // initial state: the reference's first frame, at rest on the boards
  DataPtr data(mj_makeData(m));
  mjData* d = data.get();
  {
    Eigen::VectorXd q0(m->nq), v0(m->nv);
    controller.reference_state(0.0, q0, v0);
    std::copy(q0.data(), q0.data() + m->nq, d->qpos);
    std::copy(v0.data(), v0.data() + m->nv, d->qvel);
  }
  // settle onto the boards before the clock starts, holding the first frame, so that the session
  // does not begin with the drop into the contacts' equilibrium depth
  for (int k = 0; k < static_cast<int>(kSettleS / h); ++k) {
    d->time = 0;
    mj_step1(m, d);
    controller.step(m, d);
    mj_step2(m, d);
  }
  d->time = 0;
  mj_forward(m, d);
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
  std::array<bool, 2> foot_loaded{{false, false}};
  std::array<Eigen::Vector2d, 2> foot_anchor;
  std::array<BoardReading, kNumBoards> reading;
  IdealSensorFrame frame;
  Eigen::VectorXd qpos_now(m->nq);
  PhysicsChecks& checks = meta.physics;

  for (long long k = 0; k <= steps; ++k) {
    // positions and velocities of state k
    mj_step1(m, d);
    mj_subtreeVel(m, d);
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

    // muscles, then forces and integration to state k + 1
    controller.step(m, d);
    std::copy(d->qpos, d->qpos + m->nq, qpos_now.data());
    mj_step2(m, d);

    // what state k's contacts did (kinematic fields still hold state k)
    prev_p = p;
    prev_l = l;
    prev_wrench = tree_contact_wrench(m, d, pelvis, com);
    read_boards(statics, m, d, &reading);

    // the devices
    frame.t = t;
    for (int b = 0; b < kNumBoards; ++b) frame.corner_load[b] = reading[b].corners;
    for (int s = 0; s < 2; ++s) {
      frame.move_pos[s] = vec3(d->site_xpos + 3 * move_site[s]);
      frame.imu_accel[s] = vec3(d->sensordata + accel_adr[s]);
      frame.imu_gyro[s] = vec3(d->sensordata + gyro_adr[s]);
    }
    for (int j = 0; j < kNumSkeletonJoints; ++j) frame.skeleton[j] = vec3(d->site_xpos + 3 * kin_site[j]);
    sensors.observe(frame, &session);

    // ground truth
    if (k % truth_stride == 0) {
      TruthRecord r;
      r.t = t;
      r.qpos = qpos_now;
      r.com = com;
      r.p = p;
      r.l = l;
      r.lhand = frame.move_pos[0];
      r.rhand = frame.move_pos[1];
      r.lfoot = vec3(d->site_xpos + 3 * foot_site[0]);
      r.rfoot = vec3(d->site_xpos + 3 * foot_site[1]);
      r.lgrf = reading[0].force;
      r.rgrf = reading[1].force;
      r.lcontact = reading[0].vertical > kContactLoadN;
      r.rcontact = reading[1].vertical > kContactLoadN;
      session.truth.push_back(std::move(r));
    }

    // foot slide: a loaded foot stays where it landed
    for (int f = 0; f < 2; ++f) {
      double load = 0;
      for (int i = 0; i < d->ncon; ++i) {
        const mjContact& con = d->contact[i];
        if (con.geom1 == foot_geom[f] || con.geom2 == foot_geom[f]) {
          load += contact_force_on_geom(m, d, i, foot_geom[f]).z();
        }
      }
      const Eigen::Vector2d at = vec3(d->site_xpos + 3 * foot_site[f]).head<2>();
      if (load <= kContactLoadN) {
        foot_loaded[f] = false;
      } else if (!foot_loaded[f]) {
        foot_loaded[f] = true;
        foot_anchor[f] = at;
      } else if (!checks.foot_slid && (at - foot_anchor[f]).norm() > kSlideLimitM) {
        checks.foot_slid = true;
        checks.failure = std::string(f == 0 ? "left" : "right") + " foot slid " +
                         format_time(100 * (at - foot_anchor[f]).norm()) + " cm at t = " + format_time(t) + " s";
      }
    }

    // fall: pelvis low or trunk tipped over
    const double pelvis_height = d->xpos[3 * pelvis + 2] - kBoardSurfaceHeight;
    const double tilt = std::acos(std::clamp(d->xmat[9 * pelvis + 8], -1.0, 1.0));
    if (pelvis_height < kFallHeightFraction * standing_pelvis || tilt > kFallTiltRad) {
      checks.fell = true;
      const std::string what = tilt > kFallTiltRad ? "trunk tilted " + format_time(tilt * 180 / M_PI) + " deg"
                                                   : "pelvis dropped to " + format_time(pelvis_height) + " m";
      checks.failure = (checks.failure.empty() ? "" : checks.failure + "; ") + "fell: " + what +
                       " at t = " + format_time(t) + " s";
      break;
    }
    if (options.progress && k % progress_stride == 0) options.progress(static_cast<double>(k) / steps);
  }
  sensors.finish(&session);

  checks.newton_residual_pct_bw =
      residual_steps > 0 ? 100 * std::sqrt(newton_sq / residual_steps) / weight : 0;
  checks.euler_residual_pct =
      residual_steps > 0 ? 100 * std::sqrt(euler_sq / residual_steps) / (weight * scenario.subject.height) : 0;
  if (options.progress) options.progress(1.0);
  return session;
}

}  // namespace forcecap
