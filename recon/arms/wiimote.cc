#include "recon/arms/wiimote.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "recon/arms/arms.h"
#include "recon/body/humanoid.h"

namespace forcecap {

namespace {

bool finite3(const Eigen::Vector3d& v) { return v.allFinite(); }

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

// site frame x axis (column 0 of the row-major site_xmat) in the world
Eigen::Vector3d site_x_axis(const BodyData& data, int site) {
  const double* m = data.d->site_xmat + 9 * site;
  return {m[0], m[3], m[6]};
}

Eigen::Matrix3d site_rotation(const BodyData& data, int site) {
  const double* m = data.d->site_xmat + 9 * site;
  Eigen::Matrix3d r;
  r << m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8];
  return r;
}

void check_sequence(const ArmSequence& seq, std::size_t index) {
  const std::string where = "arm sequence " + std::to_string(index) + ": ";
  if (seq.hand != 0 && seq.hand != 1) throw std::invalid_argument(where + "hand must be 0 or 1");
  if (!(seq.dt > 0) || !std::isfinite(seq.dt)) throw std::invalid_argument(where + "dt must be > 0");
  if (seq.q.size() < 2) throw std::invalid_argument(where + "fewer than 2 frames");
  for (const ArmAngles& q : seq.q)
    if (!q.allFinite()) throw std::invalid_argument(where + "non-finite joint angle");
  for (const ImuSample& s : seq.imu)
    if (!std::isfinite(s.t) || !finite3(s.accel) || !finite3(s.gyro))
      throw std::invalid_argument(where + "non-finite IMU sample");
}

Eigen::MatrixXd to_matrix(const std::vector<double>& v, Eigen::Index cols) {
  const Eigen::Index rows = static_cast<Eigen::Index>(v.size()) / cols;
  return Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      v.data(), rows, cols);
}

// the reference body whose arm kinematics the training uses (any subject gives the same
// rotational kinematics)
struct ReferenceArms {
  Humanoid humanoid = make_humanoid(Subject{});
  BodyModel body{humanoid};
};

void fill_input(const ArmAngles& q, const Eigen::Vector3d& accel, const Eigen::Vector3d& gyro,
                double* row) {
  for (int i = 0; i < kArmJoints; ++i) row[i] = q(i);
  for (int i = 0; i < 3; ++i) {
    row[kArmJoints + i] = accel(i);
    row[kArmJoints + 3 + i] = gyro(i);
  }
}

// the part of an arm correction that leaves the forearm direction (the IMU x axis, which the
// baseline observes) unchanged to first order: its projection onto the null space of the
// direction's Jacobian -[d]x Jr at q; pose carries the trunk and gets q
ArmAngles keep_pointing(const BodyModel& body, BodyData& data, Eigen::VectorXd& pose, int site,
                        const std::array<int, kArmJoints>& qi,
                        const std::array<int, kArmJoints>& di, const ArmAngles& q,
                        const ArmAngles& delta, Jacobian3& jacp, Jacobian3& jacr) {
  for (int j = 0; j < kArmJoints; ++j) pose(qi[j]) = q(j);
  set_state(body, data, pose);
  site_jacobian(body, data, site, jacp, &jacr);
  Eigen::Matrix<double, 3, kArmJoints> jr;
  for (int j = 0; j < kArmJoints; ++j) jr.col(j) = jacr.col(di[j]);
  const Eigen::Matrix<double, 3, kArmJoints> jd = -skew(site_x_axis(data, site)) * jr;
  // jd has rank 2 (no row along d): a tiny ridge makes the normal matrix invertible
  const Eigen::Matrix3d normal = jd * jd.transpose() + 1e-9 * Eigen::Matrix3d::Identity();
  return delta - jd.transpose() * normal.ldlt().solve(jd * delta);
}

void correct_by_net(const ArmModel& model, WiimoteState& state, const Eigen::VectorXd& body_pose,
                    int h) {
  const WiimoteArmNets& nets = *model.nets();
  std::array<double, kArmNetInputs> in{};
  std::array<double, kArmJoints> delta{};
  fill_input(state.base[h], state.accel[h], state.gyro[h], in.data());
  cascor_predict(nets.net[h], in.data(), delta.data(), state.scratch.data());
  state.work = body_pose;
  const ArmAngles c = keep_pointing(model.body(), state.data, state.work, model.imu_site(h),
                                    model.qpos_index(h), model.dof_index(h), state.base[h],
                                    nets.gain * Eigen::Map<const ArmAngles>(delta.data()), state.jacp,
                                    state.jacr);
  const double bound = nets.max_correction_rad;
  for (int j = 0; j < kArmJoints; ++j)
    state.angles[h](j) = std::clamp(state.base[h](j) + std::clamp(c(j), -bound, bound), model.lower(h)(j),
                               model.upper(h)(j));
}

void step_gyro_gravity(const ArmModel& model, WiimoteState& state,
                       const Eigen::VectorXd& body_pose, int h, ArmTargets& out) {
  const ArmOptions& opt = model.options();
  const double frame_dt = opt.frame_dt;
  // integrate the gyro (device frame) into the orientation
  Eigen::Matrix3d& r = state.orientation[h];
  const Eigen::Vector3d w = state.gyro[h] * frame_dt;
  if (w.norm() > 0) r = r * Eigen::AngleAxisd(w.norm(), w / w.norm()).toRotationMatrix();
  // pull the measured up direction toward world z while the hand is not accelerating
  const double a = state.accel[h].norm();
  if (a > 0 && std::abs(a - opt.g) < opt.tilt_accel_tolerance) {
    const Eigen::Vector3d up = r * (state.accel[h] / a);
    const Eigen::Vector3d axis = up.cross(Eigen::Vector3d::UnitZ());
    const double s = axis.norm();
    if (s > 1e-12) {
      const double angle = std::atan2(s, up.z()) * opt.tilt_gain;
      r = Eigen::AngleAxisd(angle, axis / s).toRotationMatrix() * r;
    }
  }
  r = Eigen::Quaterniond(r).normalized().toRotationMatrix();
  const Eigen::Vector3d target = r.col(0);
  out.pointing[h] = target;
  // damped Gauss-Newton on the forearm direction over the 4 arm joints
  state.work = body_pose;
  const std::array<int, kArmJoints>& qi = model.qpos_index(h);
  const std::array<int, kArmJoints>& di = model.dof_index(h);
  for (int it = 0; it < opt.pointing_iterations; ++it) {
    for (int j = 0; j < kArmJoints; ++j) state.work(qi[j]) = state.base[h](j);
    set_state(model.body(), state.data, state.work);
    const Eigen::Vector3d d = site_x_axis(state.data, model.imu_site(h));
    site_jacobian(model.body(), state.data, model.imu_site(h), state.jacp, &state.jacr);
    Eigen::Matrix<double, 3, kArmJoints> jr;
    for (int j = 0; j < kArmJoints; ++j) jr.col(j) = state.jacr.col(di[j]);
    // d moves as omega x d with omega = Jr dq
    const Eigen::Matrix<double, 3, kArmJoints> jd = -skew(d) * jr;
    const Eigen::Matrix<double, kArmJoints, kArmJoints> hess =
        jd.transpose() * jd +
        opt.pointing_damping * Eigen::Matrix<double, kArmJoints, kArmJoints>::Identity();
    const ArmAngles step = -hess.ldlt().solve(jd.transpose() * (d - target));
    state.base[h] = (state.base[h] + step).cwiseMax(model.lower(h)).cwiseMin(model.upper(h));
  }
}

}  // namespace

WiimoteState::WiimoteState(const ArmModel& model)
    : data(model.body()),
      work(Eigen::VectorXd::Zero(model.body().nq())),
      jacp(3, model.body().nv()),
      jacr(3, model.body().nv()),
      scratch(model.scratch_size()) {
  for (int h = 0; h < 2; ++h) {
    angles[h].setZero();
    base[h].setZero();
    orientation[h].setIdentity();
    accel[h].setZero();
    gyro[h].setZero();
  }
}

void wiimote_reset(const ArmModel& model, WiimoteState& state, const Eigen::VectorXd& qpos) {
  set_state(model.body(), state.data, qpos);
  for (int h = 0; h < 2; ++h) {
    for (int j = 0; j < kArmJoints; ++j) state.angles[h](j) = qpos(model.qpos_index(h)[j]);
    state.base[h] = state.angles[h];
    state.orientation[h] = site_rotation(state.data, model.imu_site(h));
    state.accel[h].setZero();
    state.gyro[h].setZero();
    state.have_imu[h] = false;
  }
}

void wiimote_step(const ArmModel& model, WiimoteState& state, const ImuSample* imu, int imu_count,
                  const Eigen::VectorXd& body_pose, ArmTargets& out) {
  const ArmOptions& opt = model.options();
  if (opt.wiimote == WiimoteMethod::kNone) {
    out.arm_angle_weight = {0, 0};
    return;
  }
  // average this frame's samples per hand
  std::array<Eigen::Vector3d, 2> sum_a{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  std::array<Eigen::Vector3d, 2> sum_g{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  std::array<int, 2> count{0, 0};
  for (int i = 0; i < imu_count; ++i) {
    const ImuSample& s = imu[i];
    if ((s.hand != 0 && s.hand != 1) || !finite3(s.accel) || !finite3(s.gyro)) continue;
    sum_a[s.hand] += s.accel;
    sum_g[s.hand] += s.gyro;
    ++count[s.hand];
  }
  for (int h = 0; h < 2; ++h) {
    if (count[h] > 0) {
      state.accel[h] = sum_a[h] / count[h];
      state.gyro[h] = sum_g[h] / count[h];
      state.have_imu[h] = true;
    } else {
      out.flags |= h == 0 ? kArmLeftImuMissing : kArmRightImuMissing;
    }
    if (state.have_imu[h]) {
      step_gyro_gravity(model, state, body_pose, h, out);
      state.angles[h] = state.base[h];
      if (opt.wiimote == WiimoteMethod::kNet) correct_by_net(model, state, body_pose, h);
    }
    // the angles' hand on the current trunk
    state.work = body_pose;
    for (int j = 0; j < kArmJoints; ++j) state.work(model.qpos_index(h)[j]) = state.angles[h](j);
    set_state(model.body(), state.data, state.work);
    out.wiimote_hand[h] = site_position(model.body(), state.data, model.move_site(h));
    out.arm_angles[h] = state.angles[h];
    out.arm_angle_weight[h] = state.have_imu[h] ? opt.wiimote_weight : 0.0;
  }
}

void average_imu_per_frame(const ArmSequence& seq, std::vector<Eigen::Vector3d>* accel,
                           std::vector<Eigen::Vector3d>* gyro) {
  const std::size_t n = seq.q.size();
  std::vector<Eigen::Vector3d> sa(n, Eigen::Vector3d::Zero()), sg(n, Eigen::Vector3d::Zero());
  std::vector<int> count(n, 0);
  for (const ImuSample& s : seq.imu) {
    if (s.hand != seq.hand) continue;
    // frame k holds (t_k - dt, t_k]; the small slack keeps a sample at t_k in frame k
    const double k = std::ceil((s.t - seq.t0) / seq.dt - 1e-9);
    if (k < 0 || k >= static_cast<double>(n)) continue;
    const std::size_t i = static_cast<std::size_t>(k);
    sa[i] += s.accel;
    sg[i] += s.gyro;
    ++count[i];
  }
  accel->assign(n, Eigen::Vector3d::Zero());
  gyro->assign(n, Eigen::Vector3d::Zero());
  for (std::size_t i = 0; i < n; ++i) {
    if (count[i] > 0) {
      (*accel)[i] = sa[i] / count[i];
      (*gyro)[i] = sg[i] / count[i];
    } else if (i > 0) {
      (*accel)[i] = (*accel)[i - 1];
      (*gyro)[i] = (*gyro)[i - 1];
    }
  }
}

std::vector<ArmAngles> baseline_arm_angles(const ArmSequence& seq) {
  check_sequence(seq, 0);
  const ReferenceArms reference;
  ArmOptions opt;
  opt.frame_dt = seq.dt;
  opt.wiimote = WiimoteMethod::kGyroGravity;
  const ArmModel model(reference.body, opt);
  ArmTracker tracker(model);
  // the trunk of frame k: the sequence's pose, or the canonical one with the true arm angles
  Eigen::VectorXd pose = Eigen::VectorXd::Zero(reference.body.nq());
  pose(reference.body.qpos_index("root") + 3) = 1.0;
  const auto trunk = [&](std::size_t k) {
    if (!seq.pose.empty()) {
      pose = seq.pose[k];
    } else {
      for (int j = 0; j < kArmJoints; ++j) pose(model.qpos_index(seq.hand)[j]) = seq.q[k](j);
    }
  };
  std::vector<ImuSample> imu;
  for (const ImuSample& s : seq.imu)
    if (s.hand == seq.hand) imu.push_back(s);
  std::stable_sort(imu.begin(), imu.end(),
                   [](const ImuSample& x, const ImuSample& y) { return x.t < y.t; });
  std::vector<ArmAngles> out(seq.q.size());
  std::size_t next = 0;
  for (std::size_t k = 0; k < seq.q.size(); ++k) {
    const double t = seq.t0 + static_cast<double>(k) * seq.dt;
    trunk(k);
    if (k == 0) {
      for (int j = 0; j < kArmJoints; ++j) pose(model.qpos_index(seq.hand)[j]) = seq.q[0](j);
      tracker.reset(model, pose);
    }
    // the samples up to this frame (the slack keeps a sample at t_k in frame k)
    const std::size_t first = next;
    while (next < imu.size() && imu[next].t <= t + 1e-9 * seq.dt) ++next;
    ArmFrameInput in;
    in.t = t;
    in.imu = imu.data() + first;
    in.imu_count = static_cast<int>(next - first);
    in.body_pose = &pose;
    out[k] = tracker.step(model, in).arm_angles[seq.hand];
  }
  return out;
}

void append_arm_rows(const ArmSequence& seq, const std::vector<ArmAngles>& baseline,
                     std::vector<double>* inputs, std::vector<double>* targets) {
  check_sequence(seq, 0);
  if (baseline.size() != seq.q.size())
    throw std::invalid_argument("append_arm_rows: baseline and sequence lengths differ");
  std::vector<Eigen::Vector3d> accel, gyro;
  average_imu_per_frame(seq, &accel, &gyro);
  std::array<double, kArmNetInputs> row{};
  for (std::size_t k = 0; k < seq.q.size(); ++k) {
    fill_input(baseline[k], accel[k], gyro[k], row.data());
    inputs->insert(inputs->end(), row.begin(), row.end());
    for (int j = 0; j < kArmJoints; ++j) targets->push_back(seq.q[k](j) - baseline[k](j));
  }
}

void build_arm_training(const std::vector<ArmSequence>& sequences, int hand,
                        Eigen::MatrixXd* inputs, Eigen::MatrixXd* targets) {
  std::vector<double> in, out;
  for (std::size_t i = 0; i < sequences.size(); ++i) {
    check_sequence(sequences[i], i);
    if (sequences[i].hand == hand)
      append_arm_rows(sequences[i], baseline_arm_angles(sequences[i]), &in, &out);
  }
  if (out.empty()) throw std::invalid_argument("build_arm_training: no sequence of that hand");
  *inputs = to_matrix(in, kArmNetInputs);
  *targets = to_matrix(out, kArmJoints);
}

CascorNet train_arm_net(const std::vector<ArmSequence>& sequences, int hand,
                        const ArmTrainOptions& options, CascorReport* report) {
  if (hand != 0 && hand != 1) throw std::invalid_argument("train_arm_net: hand must be 0 or 1");
  Eigen::MatrixXd inputs, targets;
  build_arm_training(sequences, hand, &inputs, &targets);
  return train_cascor(inputs, targets, options.cascor, report);
}

double arm_hand_error(const WiimoteArmNets& nets, double gain,
                      const std::vector<ArmSequence>& sequences) {
  const ReferenceArms reference;
  const BodyModel& body = reference.body;
  BodyData data(body);
  const int site[2] = {body.site("lhand_move"), body.site("rhand_move")};
  const int imu_site[2] = {body.site("lhand_imu"), body.site("rhand_imu")};
  Jacobian3 jacp(3, body.nv()), jacr(3, body.nv());
  std::array<int, kArmJoints> qi{}, di{};
  Eigen::VectorXd pose = Eigen::VectorXd::Zero(body.nq());
  pose(body.qpos_index("root") + 3) = 1.0;
  double sum = 0;
  long count = 0;
  for (std::size_t i = 0; i < sequences.size(); ++i) {
    const ArmSequence& seq = sequences[i];
    check_sequence(seq, i);
    const CascorNet& net = nets.net[static_cast<std::size_t>(seq.hand)];
    std::vector<double> scratch(cascor_scratch_size(net));
    for (std::size_t j = 0; j < kArmJoints; ++j) {
      qi[j] = body.qpos_index(arm_joint_names(seq.hand)[j]);
      di[j] = body.dof_index(arm_joint_names(seq.hand)[j]);
    }
    const std::vector<ArmAngles> base = baseline_arm_angles(seq);
    std::vector<Eigen::Vector3d> accel, gyro;
    average_imu_per_frame(seq, &accel, &gyro);
    std::array<double, kArmNetInputs> in{};
    std::array<double, kArmJoints> delta{};
    for (std::size_t k = 0; k < seq.q.size(); ++k) {
      if (!seq.pose.empty()) pose = seq.pose[k];
      // the true hand, then the corrected angles' hand on the same trunk
      for (int j = 0; j < kArmJoints; ++j) pose(qi[static_cast<std::size_t>(j)]) = seq.q[k](j);
      set_state(body, data, pose);
      const Eigen::Vector3d truth = site_position(body, data, site[seq.hand]);
      fill_input(base[k], accel[k], gyro[k], in.data());
      cascor_predict(net, in.data(), delta.data(), scratch.data());
      const ArmAngles c = keep_pointing(body, data, pose, imu_site[seq.hand], qi, di, base[k],
                                        gain * Eigen::Map<const ArmAngles>(delta.data()), jacp,
                                        jacr);
      for (int j = 0; j < kArmJoints; ++j)
        pose(qi[static_cast<std::size_t>(j)]) =
            base[k](j) + std::clamp(c(j), -nets.max_correction_rad, nets.max_correction_rad);
      set_state(body, data, pose);
      sum += (site_position(body, data, site[seq.hand]) - truth).norm();
      ++count;
    }
  }
  if (count == 0) throw std::invalid_argument("arm_hand_error: no frames");
  return sum / static_cast<double>(count);
}

WiimoteArmNets train_wiimote_arm_nets(const std::vector<ArmSequence>& sequences, double frame_dt,
                                      const ArmTrainOptions& options, ArmTrainReport* report) {
  if (options.validation_every < 2 || options.gains.empty() ||
      !(options.max_correction_rad >= 0) || !std::isfinite(options.max_correction_rad))
    throw std::invalid_argument("train_wiimote_arm_nets: validation_every must be >= 2, gains "
                                "non-empty, max_correction_rad finite and non-negative");
  for (const double g : options.gains)
    if (!(g >= 0) || !std::isfinite(g))
      throw std::invalid_argument("train_wiimote_arm_nets: gains must be finite and >= 0");
  // every validation_every-th sequence of each hand is held out, and a hand with fewer sequences
  // than that holds out its last one, so that every gain is measured on unseen data
  std::array<int, 2> count{0, 0};
  for (std::size_t i = 0; i < sequences.size(); ++i) {
    check_sequence(sequences[i], i);
    ++count[static_cast<std::size_t>(sequences[i].hand)];
  }
  if (count[0] < 2 || count[1] < 2)
    throw std::invalid_argument("train_wiimote_arm_nets: each hand needs 2 or more sequences");
  std::vector<ArmSequence> train, validation;
  std::array<int, 2> seen{0, 0};
  for (const ArmSequence& s : sequences) {
    const std::size_t h = static_cast<std::size_t>(s.hand);
    const int n = ++seen[h];
    const bool held = n % options.validation_every == 0 ||
                      (count[h] < options.validation_every && n == count[h]);
    (held ? validation : train).push_back(s);
  }
  WiimoteArmNets nets;
  nets.frame_dt = frame_dt;
  nets.max_correction_rad = options.max_correction_rad;
  for (int hand = 0; hand < 2; ++hand)
    nets.net[static_cast<std::size_t>(hand)] = train_arm_net(train, hand, options);
  // the gain with the smallest held-out hand error (the first of equals: 0 before any other)
  ArmTrainReport r;
  r.train_sequences = train.size();
  r.validation_sequences = validation.size();
  double best = std::numeric_limits<double>::infinity();
  for (const double g : options.gains) {
    const double e = arm_hand_error(nets, g, validation);
    r.validation_hand_error_m.push_back(e);
    if (e < best) {
      best = e;
      r.gain = g;
    }
  }
  nets.gain = r.gain;
  if (report != nullptr) *report = r;
  return nets;
}

void save_wiimote_arm_nets(const WiimoteArmNets& nets, const std::filesystem::path& file) {
  nlohmann::json j;
  j["format"] = "forcecap.wiimote_arm_nets";
  j["version"] = 3;
  j["frame_dt"] = nets.frame_dt;
  j["gain"] = nets.gain;
  j["max_correction_rad"] = nets.max_correction_rad;
  j["left"] = cascor_to_json(nets.net[0]);
  j["right"] = cascor_to_json(nets.net[1]);
  write_model_json(j, file);
}

WiimoteArmNets load_wiimote_arm_nets(const std::filesystem::path& file) {
  const nlohmann::json j = read_model_json(file);
  WiimoteArmNets nets;
  try {
    if (!j.is_object() || j.value("format", "") != "forcecap.wiimote_arm_nets")
      throw ModelFileError(file, "not a Wiimote arm nets file "
                                 "(format must be 'forcecap.wiimote_arm_nets')");
    const int version = j.at("version").get<int>();
    if (version == 1 || version == 2)
      throw ModelFileError(file, "version " + std::to_string(version) +
                                     " nets predict the next angles in closed loop, not a "
                                     "correction of the gyro-gravity baseline (version 3); "
                                     "retrain them with forcecap train");
    if (version != 3) throw ModelFileError(file, "unsupported version " + j.at("version").dump());
    nets.frame_dt = j.at("frame_dt").get<double>();
    nets.gain = j.at("gain").get<double>();
    nets.max_correction_rad = j.at("max_correction_rad").get<double>();
    nets.net[0] = cascor_from_json(j.at("left"), file);
    nets.net[1] = cascor_from_json(j.at("right"), file);
  } catch (const nlohmann::json::exception& e) {
    throw ModelFileError(file, std::string("malformed Wiimote arm nets: ") + e.what());
  }
  if (!(nets.frame_dt > 0) || !std::isfinite(nets.frame_dt))
    throw ModelFileError(file, "frame_dt must be a positive number of seconds");
  if (!(nets.gain >= 0) || !std::isfinite(nets.gain) || !(nets.max_correction_rad >= 0) ||
      !std::isfinite(nets.max_correction_rad))
    throw ModelFileError(file, "gain and max_correction_rad must be finite and non-negative");
  for (int h = 0; h < 2; ++h) {
    const CascorNet& n = nets.net[static_cast<std::size_t>(h)];
    if (n.n_in != kArmNetInputs || n.n_out != kArmJoints)
      throw ModelFileError(file, std::string("net '") + (h == 0 ? "left" : "right") + "' has " +
                                     std::to_string(n.n_in) + " inputs and " +
                                     std::to_string(n.n_out) + " outputs, expected " +
                                     std::to_string(kArmNetInputs) + " and " +
                                     std::to_string(kArmJoints));
  }
  return nets;
}

}  // namespace forcecap
