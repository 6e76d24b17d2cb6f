// Per-frame speed of every reconstruction stage on realistic inputs: one simulated session (a 2 s
// T-pose, then a one-leg stand, a squat and an arm swing; boards, Move, Wiimote and Kinect all on;
// the boards' measured report timing), resampled to the 100 Hz pipeline clock.
//
// In the manner of MuJoCo's step benchmarks, a streaming stage is warmed up on the T-pose frames,
// its state is snapshotted, and every iteration times one batch of the motion frames after the
// snapshot was restored (outside the timing). items_per_second is frames per CPU second and
// us_per_frame its inverse in microseconds. The IK objective, the IK solvers and the whole
// pipeline per method are timed together in bench/speed_bench.cc.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <benchmark/benchmark.h>

#include "recon/momenta/angular_momentum.h"
#include "recon/arms/arms.h"
#include "recon/momenta/calibration.h"
#include "recon/learn/cascor.h"
#include "recon/contract/data_paths.h"
#include "recon/momenta/com_horizontal_net.h"
#include "recon/estimators/com_horizontal_ridge.h"
#include "recon/estimators/com_horizontal_physics.h"
#include "recon/momenta/com_vertical.h"
#include "recon/momenta/feet.h"
#include "recon/body/humanoid.h"
#include "recon/body/kinematics.h"
#include "recon/ik/pose_space.h"
#include "recon/momenta/resample.h"
#include "recon/contract/session.h"
#include "sim/rig.h"
#include "sim/scenario.h"

namespace forcecap {
namespace {

// the scenario's own step only: the figures are for the step it names (no run at a finer one)
SimulateOptions at_its_step() {
  SimulateOptions o;
  o.max_step_halvings = 0;
  return o;
}

constexpr double kRateHz = 100.0;
constexpr double kDt = 1.0 / kRateHz;
constexpr double kCalibrationS = 2.0;
// Calls per timed batch of the stateless kinematics benchmarks.
constexpr int kCallsPerBatch = 32;

MotionSegment segment(const std::string& type, double duration) {
  MotionSegment s;
  s.type = type;
  s.duration = duration;
  return s;
}

// The benchmark session: short, but every stage sees motion it is built for.
Scenario bench_scenario() {
  Scenario s;
  s.name = "bench_stages";
  s.file = "bench_stages.yaml";
  s.calibration_s = kCalibrationS;
  s.seed = 21;
  s.sensors.move.enabled = true;
  s.sensors.imu.enabled = true;
  s.sensors.kinect.enabled = true;
  // segments and parameters of the CI scenarios (scenarios/ci/); the one-leg stand comes first, as
  // in ci_one_leg (after other segments the rig's controller lost the balance in it)
  MotionSegment squat = segment("squat", 4.0);
  squat.params = {{"depth", 0.15}, {"rate", 0.5}};
  MotionSegment swing = segment("arm_swing", 3.0);
  MotionSegment one_leg = segment("one_leg_stand", 6.0);
  one_leg.params = {{"lift", 0.06}};
  one_leg.text = {{"side", "left"}};
  s.motion = {one_leg, squat, swing};
  return s;
}

template <typename T>
std::vector<T> time_ordered(std::vector<T> v) {
  std::stable_sort(v.begin(), v.end(), [](const T& a, const T& b) { return a.t < b.t; });
  return v;
}

// Everything the benchmarks read: the session, its 100 Hz frames, the calibration, every stage's
// per-frame input, and the trained nets and pose space. Built once, constant afterwards.
struct Recording {
  Recording()
      : scenario(bench_scenario()),
        humanoid(make_humanoid(scenario.subject)),
        body(humanoid),
        session(simulate_scenario(scenario, at_its_step())) {
    if (session.meta.physics.fell) {
      throw std::runtime_error("benchmark session fell: " + session.meta.physics.failure);
    }
    boards = time_ordered(session.boards);
    hands = time_ordered(session.hands);
    imu = time_ordered(session.imu);
    skeleton = time_ordered(session.skeleton);
    slice_frames();
    // T-pose calibration on the still middle of the calibration period
    for (const ResampledFrame& f : frames) {
      if (f.t >= 0.5 && f.t <= kCalibrationS - 0.1) standing.push_back(f);
    }
    cal = calibrate_tpose(calibration_params, session.meta.boards, standing);
    stage_inputs();
    train_small_models();
  }

  // the resampled frames, and the reports, hand, IMU and skeleton samples that belong to each
  void slice_frames() {
    const double t_end = session.truth.back().t;
    // resampled frames and the reports, hand, IMU and skeleton samples that belong to each
    ResampleParams rp;
    rp.rate_hz = kRateHz;
    frames = resample_stream(rp, boards, kDt, t_end);
    std::size_t b = 0, h = 0, i = 0, s = 0;
    for (const ResampledFrame& f : frames) {
      while (b < boards.size() && boards[b].t <= f.t) ++b;
      while (h < hands.size() && hands[h].t <= f.t) ++h;
      while (i < imu.size() && imu[i].t <= f.t) ++i;
      while (s < skeleton.size() && skeleton[s].t <= f.t) ++s;
      boards_end.push_back(b);
      hands_end.push_back(h);
      imu_end.push_back(i);
      skeleton_end.push_back(s);
      if (f.t < kCalibrationS) motion_begin = boards_end.size();
    }
  }

  void stage_inputs() {
    // per-frame stage inputs from the boards, truth where a stage takes an upstream estimate
    Eigen::VectorXd v(body.nv());
    const auto truth_at = [&](double t) {
      const long j = std::lround(t / kDt);
      return static_cast<std::size_t>(
          std::clamp<long>(j, 1, static_cast<long>(session.truth.size()) - 2));
    };
    std::array<Eigen::Vector3d, kNumBoards> last_cop = cal.cop_world;
    for (const ResampledFrame& f : frames) {
      FrameLoads l{};
      FeetInput in;
      for (int k = 0; k < kNumBoards; ++k) {
        const std::array<double, kNumCorners> tared = tared_load(cal, k, f.load[k]);
        for (int c = 0; c < kNumCorners; ++c) l[k * kNumCorners + c] = tared[c];
        in.fz[k] = tared[0] + tared[1] + tared[2] + tared[3];
        board_cop_world(cal.boards[k], tared, &last_cop[k]);
        in.cop[k] = last_cop[k];
      }
      loads.push_back(l);
      board_input.push_back(in);
      fz_total.push_back(in.fz[0] + in.fz[1]);

      const std::size_t j = truth_at(f.t);
      const TruthRecord& r = session.truth[j];
      truth.push_back(j);
      const double mass = cal.mass_kg;
      com_acc.push_back((session.truth[j + 1].p - session.truth[j - 1].p) / (2 * kDt * mass));
      qpos_difference(body, r.qpos, session.truth[j - 1].qpos, v);
      qvel.push_back(v / kDt);
    }
  }

  // small nets, pose space and arm nets trained on this session
  void train_small_models() {
    // small horizontal COM nets trained on this session
    ComSequence seq;
    seq.body_weight_n = cal.weight_n;
    seq.loads = loads;
    for (const std::size_t j : truth) seq.com.push_back(session.truth[j].com);
    ComTrainOptions topt;
    topt.cascor.max_hidden = 3;
    topt.cascor.pool_size = 4;
    topt.cascor.candidate_epochs = 60;
    topt.cascor.seed = 3;
    topt.feedback_passes = 0;
    com_nets = train_com_horizontal({seq}, topt);
    Eigen::MatrixXd inputs, targets;
    build_com_training({seq}, 0, &inputs, &targets);
    for (Eigen::Index r = 0; r < inputs.rows(); ++r) {
      std::array<double, kComNetInputs> row{};
      for (int c = 0; c < kComNetInputs; ++c) row[c] = inputs(r, c);
      net_rows.push_back(row);
    }

    // pose space of the session's hinge angles
    const int n = static_cast<int>(humanoid.joints.size());
    Eigen::MatrixXd poses(static_cast<Eigen::Index>(session.truth.size()), n);
    for (std::size_t r = 0; r < session.truth.size(); ++r) {
      poses.row(static_cast<Eigen::Index>(r)) = session.truth[r].qpos.tail(n).transpose();
    }
    std::vector<std::string> names;
    for (const HumanoidJoint& joint : humanoid.joints) names.push_back(joint.name);
    space = fit_pose_space(poses, names);

    // small Wiimote arm nets trained on this session
    arm_nets.frame_dt = kDt;
    ArmTrainOptions aopt;
    aopt.cascor.max_hidden = 2;
    aopt.cascor.pool_size = 4;
    aopt.cascor.candidate_epochs = 30;
    aopt.cascor.seed = 5;
    for (int hand = 0; hand < 2; ++hand) {
      ArmSequence arm;
      arm.hand = hand;
      arm.t0 = session.truth.front().t;
      arm.dt = kDt;
      std::array<int, kArmJoints> index{};
      for (int k = 0; k < kArmJoints; ++k) index[k] = body.qpos_index(arm_joint_names(hand)[k]);
      for (const TruthRecord& r : session.truth) {
        ArmAngles q;
        for (int k = 0; k < kArmJoints; ++k) q[k] = r.qpos[index[k]];
        arm.q.push_back(q);
      }
      for (const ImuSample& sample : imu) {
        if (sample.hand == hand) arm.imu.push_back(sample);
      }
      arm_nets.net[hand] = train_arm_net({arm}, hand, aopt);
    }
  }

  std::size_t motion_frames() const { return frames.size() - motion_begin; }
  const Eigen::VectorXd& qpos(std::size_t k) const { return session.truth[truth[k]].qpos; }

  Scenario scenario;
  Humanoid humanoid;
  BodyModel body;
  Session session;
  std::vector<BoardSample> boards;
  std::vector<HandSample> hands;
  std::vector<ImuSample> imu;
  std::vector<SkeletonSample> skeleton;
  std::vector<ResampledFrame> frames;
  // per frame: one past the last sample of each stream dated at or before the frame time
  std::vector<std::size_t> boards_end, hands_end, imu_end, skeleton_end;
  std::size_t motion_begin = 0;  // first frame after the T-pose
  CalibrationParams calibration_params;
  std::vector<ResampledFrame> standing;
  Calibration cal;
  std::vector<FrameLoads> loads;        // tared corner loads
  std::vector<FeetInput> board_input;   // each board's COP (held when unloaded) and load
  std::vector<double> fz_total;
  std::vector<std::size_t> truth;       // truth record of each frame
  std::vector<Eigen::Vector3d> com_acc;
  std::vector<Eigen::VectorXd> qvel;
  ComHorizontalNets com_nets;
  std::vector<std::array<double, kComNetInputs>> net_rows;
  PoseSpace space;
  WiimoteArmNets arm_nets;
};

const Recording& recording() {
  static const Recording r;
  return r;
}

// Frames per CPU second (items_per_second) and microseconds per frame.
void report_frames(benchmark::State& state, double frames_per_iteration) {
  const double frames = static_cast<double>(state.iterations()) * frames_per_iteration;
  state.SetItemsProcessed(static_cast<std::int64_t>(frames));
  state.counters["us_per_frame"] =
      benchmark::Counter(frames * 1e-6, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// Times batches of the motion frames: `restore` (untimed) puts the stage back to its snapshot,
// then `step(k)` runs frame k for every motion frame.
template <typename Restore, typename Step>
void run_batches(benchmark::State& state, const Recording& rec, Restore restore, Step step) {
  for (auto _ : state) {
    state.PauseTiming();
    restore();
    state.ResumeTiming();
    for (std::size_t k = rec.motion_begin; k < rec.frames.size(); ++k) step(k);
  }
  report_frames(state, static_cast<double>(rec.motion_frames()));
}

// Times batches of kCallsPerBatch calls on the state of one frame, which rotates over every frame;
// `prepare(k)` (untimed) sets frame k up.
template <typename Prepare, typename Call>
void run_calls(benchmark::State& state, const Recording& rec, Prepare prepare, Call call) {
  std::size_t k = 0;
  for (auto _ : state) {
    state.PauseTiming();
    k = (k + 1) % rec.frames.size();
    prepare(k);
    state.ResumeTiming();
    for (int i = 0; i < kCallsPerBatch; ++i) call(k);
  }
  report_frames(state, kCallsPerBatch);
}

// The samples of one stream that frame k takes: those after frame k - 1 up to frame k.
template <typename T>
void frame_slice(const std::vector<T>& v, const std::vector<std::size_t>& end, std::size_t k,
                 const T** first, int* count) {
  const std::size_t begin = k == 0 ? 0 : end[k - 1];
  *first = v.data() + begin;
  *count = static_cast<int>(end[k] - begin);
}

void BM_BoardResampler(benchmark::State& state) {
  const Recording& rec = recording();
  ResampleParams rp;
  rp.rate_hz = kRateHz;
  BoardResampler warm(rp);
  ResampledFrame out;
  std::size_t next = 0;
  const auto step = [&](BoardResampler& r, std::size_t k) {
    for (; next < rec.boards_end[k]; ++next) r.add(rec.boards[next]);
    r.frame(rec.frames[k].t, &out);
  };
  for (std::size_t k = 0; k < rec.motion_begin; ++k) step(warm, k);
  const BoardResampler snapshot = warm;
  const std::size_t snapshot_next = next;
  std::optional<BoardResampler> live;
  run_batches(
      state, rec,
      [&] {
        live.emplace(snapshot);
        next = snapshot_next;
      },
      [&](std::size_t k) {
        step(*live, k);
        benchmark::DoNotOptimize(out);
      });
  state.counters["reports_per_frame"] =
      static_cast<double>(rec.boards.size()) / static_cast<double>(rec.frames.size());
}
BENCHMARK(BM_BoardResampler);

void BM_CalibrateTpose(benchmark::State& state) {
  const Recording& rec = recording();
  for (auto _ : state) {
    Calibration cal =
        calibrate_tpose(rec.calibration_params, rec.session.meta.boards, rec.standing);
    benchmark::DoNotOptimize(cal);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["us_per_call"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * 1e-6,
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["window_frames"] = static_cast<double>(rec.standing.size());
}
BENCHMARK(BM_CalibrateTpose)->Unit(benchmark::kMicrosecond);

// the calibration applied to one frame: tare and COP of both boards
void BM_CalibrationApply(benchmark::State& state) {
  const Recording& rec = recording();
  std::array<Eigen::Vector3d, kNumBoards> cop = rec.cal.cop_world;
  run_batches(
      state, rec, [] {},
      [&](std::size_t k) {
        for (int b = 0; b < kNumBoards; ++b) {
          const std::array<double, kNumCorners> tared =
              tared_load(rec.cal, b, rec.frames[k].load[b]);
          board_cop_world(rec.cal.boards[b], tared, &cop[b]);
        }
        benchmark::DoNotOptimize(cop);
      });
}
BENCHMARK(BM_CalibrationApply);

void BM_ComVertical(benchmark::State& state) {
  const Recording& rec = recording();
  ComVerticalParams params;
  params.dt = kDt;
  ComVertical warm(params, rec.cal.mass_kg, rec.session.truth.front().com.z());
  for (std::size_t k = 0; k < rec.motion_begin; ++k) warm.step(rec.fz_total[k]);
  const ComVertical snapshot = warm;
  std::optional<ComVertical> live;
  run_batches(
      state, rec, [&] { live.emplace(snapshot); },
      [&](std::size_t k) {
        live->step(rec.fz_total[k]);
        benchmark::DoNotOptimize(live->state());
      });
}
BENCHMARK(BM_ComVertical);

ComHorizontalPhysicsInput physics_input(const Recording& rec, std::size_t k) {
  ComHorizontalPhysicsInput in;
  in.cop = rec.board_input[k].cop;
  in.fz = rec.board_input[k].fz;
  in.com_z = rec.session.truth[rec.truth[k]].com.z() - kBoardSurfaceHeight;
  in.com_z_acc = rec.com_acc[k].z();
  return in;
}

void BM_ComHorizontalPhysics(benchmark::State& state) {
  const Recording& rec = recording();
  ComHorizontalPhysicsParams params;
  params.dt = kDt;
  std::vector<ComHorizontalPhysicsInput> inputs;
  for (std::size_t k = 0; k < rec.frames.size(); ++k) inputs.push_back(physics_input(rec, k));
  ComHorizontalPhysics warm(params, rec.session.truth.front().com.head<2>());
  for (std::size_t k = 0; k < rec.motion_begin; ++k) warm.step(inputs[k]);
  const ComHorizontalPhysics snapshot = warm;
  std::optional<ComHorizontalPhysics> live;
  run_batches(
      state, rec, [&] { live.emplace(snapshot); },
      [&](std::size_t k) {
        live->step(inputs[k]);
        benchmark::DoNotOptimize(live->state());
      });
}
BENCHMARK(BM_ComHorizontalPhysics);

void BM_ComHorizontalEstimator(benchmark::State& state) {
  const Recording& rec = recording();
  ComHorizontalEstimator warm(rec.com_nets, rec.cal.weight_n);
  warm.reset(rec.session.truth.front().com.head<2>(), rec.loads.front());
  for (std::size_t k = 0; k < rec.motion_begin; ++k) warm.step(rec.loads[k]);
  const ComHorizontalEstimator snapshot = warm;
  std::optional<ComHorizontalEstimator> live;
  run_batches(
      state, rec, [&] { live.emplace(snapshot); },
      [&](std::size_t k) { benchmark::DoNotOptimize(live->step(rec.loads[k])); });
  state.counters["hidden_units"] = rec.com_nets.net[0].n_hidden() + rec.com_nets.net[1].n_hidden();
}
BENCHMARK(BM_ComHorizontalEstimator);

// the horizontal COM ridge (recon/estimators/com_horizontal_ridge.h): features and prediction, with the ZMP
// filter's states precomputed (the filter is benchmarked above)
void BM_ComRidge(benchmark::State& state) {
  const Recording& rec = recording();
  const ComRidge ridge = load_com_ridge(model_path("trained/com_ridge.json"));
  ComHorizontalPhysicsParams params;
  params.dt = kDt;
  ComHorizontalPhysics zmp(params, rec.session.truth.front().com.head<2>());
  std::vector<ComRidgeInput> inputs;
  for (std::size_t k = 0; k < rec.frames.size(); ++k) {
    const ComHorizontalPhysicsInput pin = physics_input(rec, k);
    zmp.step(pin);
    inputs.push_back(ridge_input(zmp.state(), pin.fz, rec.cal.weight_n, rec.cal.feet_midpoint(), nullptr));
  }
  ComRidgeParams rp;
  rp.dt = kDt;
  ComRidgeFeatures warm(rp);
  for (std::size_t k = 0; k < rec.motion_begin; ++k) warm.step(inputs[k]);
  const ComRidgeFeatures snapshot = warm;
  std::optional<ComRidgeFeatures> live;
  run_batches(
      state, rec, [&] { live.emplace(snapshot); },
      [&](std::size_t k) {
        benchmark::DoNotOptimize(ridge.predict(live->step(inputs[k]), inputs[k].feet_mid));
      });
}
BENCHMARK(BM_ComRidge);

// one evaluation of the x net on the session's input rows
void BM_CascorPredict(benchmark::State& state) {
  const Recording& rec = recording();
  const CascorNet& net = rec.com_nets.net[0];
  std::vector<double> scratch(cascor_scratch_size(net));
  double out = 0;
  std::size_t row = 0;
  for (auto _ : state) {
    cascor_predict(net, rec.net_rows[row].data(), &out, scratch.data());
    benchmark::DoNotOptimize(out);
    row = row + 1 == rec.net_rows.size() ? 0 : row + 1;
  }
  report_frames(state, 1.0);
  state.counters["hidden_units"] = net.n_hidden();
}
BENCHMARK(BM_CascorPredict);

void BM_AngularMomentum(benchmark::State& state) {
  const Recording& rec = recording();
  AngularMomentumParams params;
  params.dt = kDt;
  std::vector<AngularMomentumInput> inputs;
  for (std::size_t k = 0; k < rec.frames.size(); ++k) {
    AngularMomentumInput in;
    in.cop = rec.board_input[k].cop;
    in.fz = rec.board_input[k].fz;
    in.com = rec.session.truth[rec.truth[k]].com;
    in.com_acc = rec.com_acc[k];
    inputs.push_back(in);
  }
  AngularMomentum warm(params, rec.cal.mass_kg);
  for (std::size_t k = 0; k < rec.motion_begin; ++k) warm.step(inputs[k]);
  const AngularMomentum snapshot = warm;
  std::optional<AngularMomentum> live;
  run_batches(
      state, rec, [&] { live.emplace(snapshot); },
      [&](std::size_t k) {
        live->step(inputs[k]);
        benchmark::DoNotOptimize(live->state());
      });
}
BENCHMARK(BM_AngularMomentum);

void BM_Feet(benchmark::State& state) {
  const Recording& rec = recording();
  FeetParams params;
  params.dt = kDt;
  Feet warm(params, rec.cal);
  for (std::size_t k = 0; k < rec.motion_begin; ++k) warm.step(rec.board_input[k]);
  const Feet snapshot = warm;
  std::optional<Feet> live;
  int lifts = 0;
  run_batches(
      state, rec, [&] { live.emplace(snapshot); },
      [&](std::size_t k) {
        live->step(rec.board_input[k]);
        benchmark::DoNotOptimize(live->state());
      });
  // lifts in one pass, outside the timing: the one-leg stand must have exercised the lift logic
  Feet count = snapshot;
  bool was_lifted = false;
  for (std::size_t k = rec.motion_begin; k < rec.frames.size(); ++k) {
    count.step(rec.board_input[k]);
    const bool lifted = count.state().foot[0].phase == FootPhase::kLifted ||
                        count.state().foot[1].phase == FootPhase::kLifted;
    if (lifted && !was_lifted) ++lifts;
    was_lifted = lifted;
  }
  state.counters["lifts_per_pass"] = lifts;
}
BENCHMARK(BM_Feet);

void BM_PoseProject(benchmark::State& state) {
  const Recording& rec = recording();
  const int n = rec.space.n_dof();
  Eigen::VectorXd z(rec.space.n_kept());
  run_batches(
      state, rec, [] {},
      [&](std::size_t k) {
        pose_project(rec.space, rec.qpos(k).tail(n), z);
        benchmark::DoNotOptimize(z.data());
      });
  state.counters["components"] = rec.space.n_kept();
}
BENCHMARK(BM_PoseProject);

void BM_PoseReconstruct(benchmark::State& state) {
  const Recording& rec = recording();
  const int n = rec.space.n_dof();
  std::vector<Eigen::VectorXd> zs;
  for (std::size_t k = 0; k < rec.frames.size(); ++k) {
    Eigen::VectorXd z(rec.space.n_kept());
    pose_project(rec.space, rec.qpos(k).tail(n), z);
    zs.push_back(z);
  }
  Eigen::VectorXd q(n);
  run_batches(
      state, rec, [] {},
      [&](std::size_t k) {
        pose_reconstruct(rec.space, zs[k], q);
        benchmark::DoNotOptimize(q.data());
      });
  state.counters["components"] = rec.space.n_kept();
}
BENCHMARK(BM_PoseReconstruct);

void BM_SetStatePositions(benchmark::State& state) {
  const Recording& rec = recording();
  BodyData data(rec.body);
  run_batches(
      state, rec, [] {},
      [&](std::size_t k) {
        set_state(rec.body, data, rec.qpos(k));
        benchmark::DoNotOptimize(data.d->subtree_com);
      });
}
BENCHMARK(BM_SetStatePositions);

void BM_SetStateWithVelocity(benchmark::State& state) {
  const Recording& rec = recording();
  BodyData data(rec.body);
  run_batches(
      state, rec, [] {},
      [&](std::size_t k) {
        set_state(rec.body, data, rec.qpos(k), rec.qvel[k]);
        benchmark::DoNotOptimize(data.d->subtree_angmom);
      });
}
BENCHMARK(BM_SetStateWithVelocity);

void BM_ComJacobian(benchmark::State& state) {
  const Recording& rec = recording();
  BodyData data(rec.body);
  Jacobian3 jac(3, rec.body.nv());
  run_calls(
      state, rec, [&](std::size_t k) { set_state(rec.body, data, rec.qpos(k)); },
      [&](std::size_t) {
        com_jacobian(rec.body, data, jac);
        benchmark::DoNotOptimize(jac.data());
      });
}
BENCHMARK(BM_ComJacobian);

void BM_CentroidalMomentumMatrix(benchmark::State& state) {
  const Recording& rec = recording();
  BodyData data(rec.body);
  Jacobian6 a(6, rec.body.nv());
  run_calls(
      state, rec, [&](std::size_t k) { set_state(rec.body, data, rec.qpos(k)); },
      [&](std::size_t) {
        centroidal_momentum_matrix(rec.body, data, a);
        benchmark::DoNotOptimize(a.data());
      });
}
BENCHMARK(BM_CentroidalMomentumMatrix);

// the arm stage on every source of the session: Move hands, Wiimote IMU, Kinect skeleton
void run_arms(benchmark::State& state, WiimoteMethod method) {
  const Recording& rec = recording();
  ArmOptions options;
  options.frame_dt = kDt;
  options.wiimote = method;
  const ArmModel model(rec.body, options, &rec.arm_nets);
  ArmTracker arms(model);
  const auto input = [&](std::size_t k) {
    ArmFrameInput in;
    in.t = rec.frames[k].t;
    if (rec.hands_end[k] > 0) in.hands = &rec.hands[rec.hands_end[k] - 1];
    frame_slice(rec.imu, rec.imu_end, k, &in.imu, &in.imu_count);
    if (rec.skeleton_end[k] > 0) in.skeleton = &rec.skeleton[rec.skeleton_end[k] - 1];
    in.body_pose = &rec.qpos(k);
    return in;
  };
  // the tracker holds an mjData and cannot be copied: the snapshot is a reset to the first pose
  run_batches(
      state, rec, [&] { arms.reset(model, rec.qpos(rec.motion_begin)); },
      [&](std::size_t k) { benchmark::DoNotOptimize(arms.step(model, input(k)).hand); });
}

void BM_ArmsGyroGravity(benchmark::State& state) { run_arms(state, WiimoteMethod::kGyroGravity); }
void BM_ArmsNet(benchmark::State& state) { run_arms(state, WiimoteMethod::kNet); }
BENCHMARK(BM_ArmsGyroGravity);
BENCHMARK(BM_ArmsNet);

}  // namespace
}  // namespace forcecap
