// The reconstruction pipeline: resample -> vertical COM -> horizontal COM -> angular momentum ->
// feet -> arms -> IK, one frame at a time. The file only wires the stages.
#include "recon/pipeline.h"

#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "recon/contract/board_geometry.h"

namespace forcecap {

namespace {

struct MethodWord {
  const char* word;
  const char* meaning;
  void (*apply)(PipelineOptions*);
};

const std::array<MethodWord, 15>& method_words() {
  static const std::array<MethodWord, 15> words = {{
      {"paper",
       "ridge horizontal COM, height prior, Fibonacci IK, Move hands, angular momentum, footskate "
       "cleanup",
       [](PipelineOptions*) {}},
      {"nets_com", "horizontal COM by the paper's cascade-correlation nets instead of the ridge",
       [](PipelineOptions* o) { o->com = PipelineOptions::HorizontalCom::kNets; }},
      {"no_angmom", "drop the angular momentum term of Eq. 6",
       [](PipelineOptions* o) { o->angular_momentum = false; }},
      {"no_cleanup", "drop the footskate cleanup",
       [](PipelineOptions* o) { o->footskate_cleanup = false; }},
      {"physics_com", "horizontal COM by the ZMP Kalman filter instead of the ridge",
       [](PipelineOptions* o) { o->com = PipelineOptions::HorizontalCom::kPhysics; }},
      {"fusion_com", "horizontal COM as the blend of nets and ZMP filter",
       [](PipelineOptions* o) { o->com = PipelineOptions::HorizontalCom::kFusion; }},
      {"ridge_com", "horizontal COM by the ridge over the ZMP filter and the COP history (default)",
       [](PipelineOptions* o) { o->com = PipelineOptions::HorizontalCom::kRidge; }},
      {"gauss_newton", "Levenberg-Marquardt IK in the PCA space",
       [](PipelineOptions* o) { o->ik = PipelineOptions::Ik::kGaussNewton; }},
      {"nlopt_full", "nlopt IK over the full joint space",
       [](PipelineOptions* o) { o->ik = PipelineOptions::Ik::kNloptFull; }},
      {"wiimote", "Wiimote IMU arm nets instead of Move hands",
       [](PipelineOptions* o) {
         o->hands = PipelineOptions::Hands::kWiimote;
         o->arms.wiimote = WiimoteMethod::kNet;
       }},
      {"wiimote_gyro", "Wiimote IMU by the gyro-gravity baseline instead of Move hands",
       [](PipelineOptions* o) {
         o->hands = PipelineOptions::Hands::kWiimote;
         o->arms.wiimote = WiimoteMethod::kGyroGravity;
       }},
      {"kinect", "Kinect skeleton hands instead of Move hands",
       [](PipelineOptions* o) { o->hands = PipelineOptions::Hands::kKinect; }},
      {"no_hands", "no hand targets",
       [](PipelineOptions* o) { o->hands = PipelineOptions::Hands::kNone; }},
      {"no_height_prior", "vertical COM without the learned height prior from the Move hands",
       [](PipelineOptions* o) { o->height_prior = false; }},
      {"tpose_rest", "vertical COM leak toward the T-pose height instead of the arms' standing height",
       [](PipelineOptions* o) { o->arm_rest_height = false; }},
  }};
  return words;
}

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

IkOptions ik_options_of(const PipelineOptions& o) {
  IkOptions ik = o.ik_options;
  switch (o.ik) {
    case PipelineOptions::Ik::kFibonacci: ik.solver = IkOptions::kFibonacci; break;
    case PipelineOptions::Ik::kGaussNewton: ik.solver = IkOptions::kGaussNewton; break;
    case PipelineOptions::Ik::kNloptFull: ik.solver = IkOptions::kNloptFull; break;
  }
  ik.footskate_cleanup = o.footskate_cleanup;
  return ik;
}

// the options with every stage's frame step set from rate_hz
PipelineOptions with_rate(PipelineOptions o) {
  if (!(o.rate_hz > 0) || !std::isfinite(o.rate_hz)) {
    throw std::invalid_argument("PipelineOptions: rate_hz must be positive");
  }
  const double dt = 1.0 / o.rate_hz;
  o.resample.rate_hz = o.rate_hz;
  o.vertical.dt = dt;
  o.physics.dt = dt;
  o.ridge.dt = dt;
  o.angular.dt = dt;
  o.feet.dt = dt;
  o.arms.frame_dt = dt;
  if (o.hands != PipelineOptions::Hands::kWiimote) o.arms.wiimote = WiimoteMethod::kNone;
  return o;
}

double mass_of(const Calibration& cal, const Subject& subject) {
  return cal.mass_kg > 0 ? cal.mass_kg : subject.mass;
}

}  // namespace

PipelineOptions parse_method(const std::string& method) {
  PipelineOptions options;
  std::stringstream words(method);
  std::string word;
  int count = 0;
  while (std::getline(words, word, '+')) {
    const MethodWord* found = nullptr;
    for (const MethodWord& w : method_words())
      if (word == w.word) found = &w;
    if (found == nullptr) {
      throw std::invalid_argument("unknown method word '" + word + "' in '" + method +
                                  "'; known words:\n" + method_help());
    }
    found->apply(&options);
    ++count;
  }
  if (count == 0) throw std::invalid_argument("empty method string");
  options.method = method;
  return options;
}

const char* method_help() {
  static const std::string text = [] {
    std::string s;
    for (const MethodWord& w : method_words()) s += std::string("  ") + w.word + ": " + w.meaning + "\n";
    return s;
  }();
  return text.c_str();
}

bool method_needs_com_nets(const PipelineOptions& options) {
  return options.com == PipelineOptions::HorizontalCom::kNets ||
         options.com == PipelineOptions::HorizontalCom::kFusion;
}

bool method_needs_com_ridge(const PipelineOptions& options) {
  return options.com == PipelineOptions::HorizontalCom::kRidge;
}

bool method_needs_arm_nets(const PipelineOptions& options) {
  return options.hands == PipelineOptions::Hands::kWiimote &&
         options.arms.wiimote == WiimoteMethod::kNet;
}

PipelineModel::PipelineModel(const Subject& subject, const Calibration& calibration,
                             ComHorizontalNets com_nets, PoseSpace pose_space,
                             std::optional<WiimoteArmNets> arm_nets,
                             const PipelineOptions& options, std::optional<HeightPrior> height_prior,
                             std::optional<ComRidge> com_ridge)
    : humanoid_(make_humanoid(subject)),
      body_(humanoid_),
      calibration_(calibration),
      com_nets_(std::move(com_nets)),
      pose_space_(std::move(pose_space)),
      arm_nets_(std::move(arm_nets)),
      height_prior_(std::move(height_prior)),
      com_ridge_(std::move(com_ridge)),
      options_(with_rate(options)) {
  if (height_prior_ && height_prior_->empty()) height_prior_.reset();
  if (com_ridge_ && com_ridge_->empty()) com_ridge_.reset();
  if (method_needs_com_ridge(options_) && !com_ridge_) {
    throw std::invalid_argument("method '" + options_.method +
                                "' needs the trained horizontal COM ridge (com_ridge.json)");
  }
  if (method_needs_com_nets(options_) &&
      (com_nets_.net[0].n_in != kComNetInputs || com_nets_.net[1].n_in != kComNetInputs)) {
    throw std::invalid_argument("method '" + options_.method +
                                "' needs the trained horizontal COM nets (com_nets.json)");
  }
  if (method_needs_arm_nets(options_) && !arm_nets_) {
    throw std::invalid_argument("method '" + options_.method +
                                "' needs the trained Wiimote arm nets (arm_nets.json)");
  }
  if (!(options_.fusion_net_weight >= 0 && options_.fusion_net_weight <= 1) ||
      !(options_.velocity_tau_s > 0) || !(options_.board_gap_s > 0) ||
      !(options_.height_prior_leak_s > 0) || !(options_.height_prior_velocity_leak_s > 0) ||
      !(options_.height_prior_max_age_s > 0)) {
    throw std::invalid_argument(
        "PipelineOptions: fusion_net_weight in [0, 1], velocity_tau_s, board_gap_s, "
        "height_prior_leak_s, height_prior_velocity_leak_s and height_prior_max_age_s > 0");
  }

  // the T-pose standing on the calibrated feet
  initial_pose_ = Eigen::VectorXd::Zero(body_.nq());
  const int root = body_.qpos_index("root");
  Eigen::Vector2d mid(0, 0);
  if (calibrated()) {
    mid = calibration_.feet_midpoint();
  } else {
    mid = 0.5 * (Eigen::Vector2d(calibration_.boards[0].x, calibration_.boards[0].y) +
                 Eigen::Vector2d(calibration_.boards[1].x, calibration_.boards[1].y));
  }
  initial_pose_(root + 0) = mid.x();
  initial_pose_(root + 1) = mid.y();
  initial_pose_(root + 2) = humanoid_.standing_root_height + kBoardSurfaceHeight;
  initial_pose_(root + 3) = 1.0;
  initial_pose_(body_.qpos_index("lshoulder_x")) = M_PI / 2;
  initial_pose_(body_.qpos_index("rshoulder_x")) = -M_PI / 2;
  BodyData data(body_);
  set_state(body_, data, initial_pose_);
  initial_com_ = com(body_, data);
  initial_com_.z() += options_.stance_com_offset_m;
  const std::array<const char*, kNumBoards> sole = {"lfoot", "rfoot"};
  const std::array<const char*, kNumBoards> heel = {"lheel", "rheel"};
  const std::array<const char*, kNumBoards> toe = {"ltoe", "rtoe"};
  for (int b = 0; b < kNumBoards; ++b) {
    const Eigen::Vector3d centre = site_position(body_, data, body_.site(sole[b]));
    heel_offset_[b] = site_position(body_, data, body_.site(heel[b])) - centre;
    toe_offset_[b] = site_position(body_, data, body_.site(toe[b])) - centre;
  }
}

Pipeline::Pipeline(const PipelineModel& model)
    : model_(model),
      dt_(model.dt()),
      vertical_(model.options().vertical, mass_of(model.calibration(), model.humanoid().subject),
                model.initial_com().z()),
      physics_(model.options().physics, model.initial_com().head<2>()),
      ridge_features_(model.options().ridge),
      angular_(model.options().angular, mass_of(model.calibration(), model.humanoid().subject)),
      feet_(model.options().feet, model.calibration()),
      arm_model_(model.body(), model.options().arms, model.arm_nets()),
      arms_(arm_model_),
      ik_model_(model.body(), model.pose_space(), ik_options_of(model.options())),
      ik_(ik_model_),
      rest_pose_(model.initial_pose()),
      rest_data_(model.body()) {
  for (int hand = 0; hand < 2; ++hand) {
    for (int j = 0; j < kArmJoints; ++j) {
      arm_qpos_[static_cast<std::size_t>(kArmJoints * hand + j)] =
          model.body().qpos_index(arm_joint_names(hand)[static_cast<std::size_t>(j)]);
    }
  }
  set_state(model.body(), rest_data_, rest_pose_);
  tpose_com_z_ = com(model.body(), rest_data_).z();
  if (method_needs_com_nets(model.options())) {
    const double weight = model.calibrated() ? model.calibration().weight_n
                                             : model.humanoid().subject.mass * 9.81;
    nets_.emplace(model.com_nets(), weight);
  }
  out_.qpos = model.initial_pose();
  reset();
}

Pipeline::~Pipeline() = default;

void Pipeline::reset() {
  const PipelineModel& m = model_;
  resampler_.emplace(m.options().resample);
  // the COM starts above the calibrated centre of pressure of both boards
  Eigen::Vector2d c0 = m.initial_com().head<2>();
  const Calibration& cal = m.calibration();
  if (m.calibrated()) c0 = cal.standing_cop(c0);
  vertical_.reset(m.initial_com().z());
  physics_.reset(c0);
  ridge_features_.reset();
  angular_.reset();
  feet_.reset();
  arms_.reset(arm_model_, m.initial_pose());
  ik_.reset(ik_model_, m.initial_pose());
  com_physics_ << c0, m.initial_com().z();
  com_nets_ = com_physics_;
  com_xy_prev_ = c0;
  vel_xy_.setZero();
  nets_reanchored_ = 0;
  l_low_.setZero();
  fz_before_gap_ = 0;
  gap_frames_ = 0;
  was_silent_ = false;
  first_frame_ = true;
  have_hand_ = false;
  have_skeleton_ = false;
  out_.t = 0;
  out_.qpos = m.initial_pose();
  out_.com = com_physics_;
  out_.p.setZero();
  out_.l.setZero();
  out_.flags = kPoseOk;
  timing_count_ = 0;
  timing_next_ = 0;
}

const PoseRecord& Pipeline::step(const FrameInput& input) {
  if (!first_frame_ && !(input.t > last_t_)) {
    throw std::invalid_argument("Pipeline::step: frame time " + std::to_string(input.t) +
                                " s is not after the previous frame");
  }
  const auto start = std::chrono::steady_clock::now();
  compute(input);
  const auto end = std::chrono::steady_clock::now();
  record_time(std::chrono::duration<double, std::micro>(end - start).count());
  return out_;
}

void Pipeline::record_time(double us) {
  last_us_ = us;
  timing_[timing_next_] = static_cast<float>(us);
  timing_next_ = (timing_next_ + 1) % kPipelineTimingFrames;
  if (timing_count_ < kPipelineTimingFrames) ++timing_count_;
}

void Pipeline::compute(const FrameInput& in) {
  const PipelineModel& m = model_;
  const PipelineOptions& o = m.options();
  const Calibration& cal = m.calibration();
  last_t_ = in.t;
  std::uint32_t flags = kPoseOk;

  // resample the board stream onto this frame (the resampler drops NaN and negative loads)
  for (int i = 0; i < in.board_count; ++i) resampler_->add(in.boards[i]);
  resampler_->frame(in.t, &frame_);
  flags |= frame_.flags;

  // latest valid hand and skeleton samples, this frame's valid IMU samples
  for (int i = 0; i < in.hand_count; ++i) {
    const HandSample& h = in.hands[i];
    if (!std::isfinite(h.t) || !finite(h.left) || !finite(h.right)) {
      flags |= kPoseBadSample;
      continue;
    }
    hand_ = h;
    have_hand_ = true;
  }
  for (int i = 0; i < in.skeleton_count; ++i) {
    const SkeletonSample& s = in.skeleton[i];
    bool ok = std::isfinite(s.t);
    for (int j = 0; j < kNumSkeletonJoints; ++j)
      ok = ok && finite(s.pos[j]) && std::isfinite(s.confidence[j]);
    if (!ok) {
      flags |= kPoseBadSample;
      continue;
    }
    skeleton_ = s;
    have_skeleton_ = true;
  }
  int imu_count = 0;
  for (int i = 0; i < in.imu_count; ++i) {
    const ImuSample& s = in.imu[i];
    if (!std::isfinite(s.t) || !finite(s.accel) || !finite(s.gyro) || imu_count == kPipelineMaxImuPerFrame) {
      flags |= kPoseBadSample;
      continue;
    }
    imu_[imu_count++] = s;
  }

  out_.t = in.t;
  if (!m.calibrated()) {
    out_.qpos = m.initial_pose();
    out_.com = m.initial_com();
    out_.p.setZero();
    out_.l.setZero();
    out_.lcontact = out_.rcontact = true;
    out_.flags = flags | kPoseNotCalibrated;
    return;
  }

  // per-board load, tare removed, and centre of pressure
  const TaredFrame tared = tare_frame(cal, frame_);
  const FrameLoads& loads = tared.corners;
  const std::array<Eigen::Vector3d, kNumBoards>& cop = tared.cop;
  const std::array<double, kNumBoards>& fz = tared.fz;

  // vertical COM (Eq. 2), from the total before a reporting gap while a board is in one
  bool silent = false;
  for (int b = 0; b < kNumBoards; ++b) silent = silent || frame_.age[b] > o.board_gap_s;
  // the frame in which the board reports again still holds its stale load until the report
  const bool in_gap = silent || was_silent_;
  was_silent_ = silent;
  if (first_frame_ || !in_gap) {
    const double fz_after = fz[0] + fz[1];
    // a gap just ended: its frames took the total before it; blend them to the total after it
    const double mass = mass_of(cal, m.humanoid().subject);
    for (int j = 1; j <= gap_frames_; ++j) {
      const double delta = (fz_after - fz_before_gap_) * j / (gap_frames_ + 1) / mass;
      vertical_.correct(delta, gap_frames_ - j);
    }
    gap_frames_ = 0;
    fz_before_gap_ = fz_after;
  } else {
    ++gap_frames_;
  }
  // the height leak's target: the learned prior from the Move hands when they are fresh, else the
  // standing height with the last frame's arms, else the T-pose's standing height
  const HeightPrior* prior = m.height_prior();
  const bool hands_fresh = have_hand_ && hand_.left_valid && hand_.right_valid &&
                           in.t - hand_.t <= o.height_prior_max_age_s;
  if (prior != nullptr && o.height_prior && o.hands == PipelineOptions::Hands::kMove && hands_fresh) {
    const double height = m.humanoid().subject.height;
    const HeightFeatures f = height_prior_features(hand_.left, hand_.right, cal.foot_world[0].head<2>(),
                                                   cal.foot_world[1].head<2>(), height);
    vertical_.set_rest_height(prior->predict(f, height), o.height_prior_leak_s,
                              o.height_prior_velocity_leak_s);
  } else if (o.arm_rest_height) {
    const Eigen::VectorXd& last = ik_.pose();
    for (const int i : arm_qpos_) rest_pose_(i) = last(i);
    set_state(m.body(), rest_data_, rest_pose_);
    vertical_.set_rest_height(m.initial_com().z() + com(m.body(), rest_data_).z() - tpose_com_z_,
                              o.vertical.height_leak_s, o.vertical.velocity_leak_s);
  } else {
    vertical_.set_rest_height(m.initial_com().z(), o.vertical.height_leak_s, o.vertical.velocity_leak_s);
  }
  vertical_.step(fz_before_gap_, gap_frames_);
  const ComVerticalState& vz = vertical_.state();
  const double c_z = vz.c;
  if (vz.off_boards) flags |= kPoseOffBoards;

  // horizontal COM: the ZMP filter always runs (its acceleration feeds Eq. 3), the nets when used
  ComHorizontalPhysicsInput pin;
  pin.cop = cop;
  pin.fz = fz;
  pin.com_z = c_z - kBoardSurfaceHeight;
  pin.com_z_acc = vz.a;
  physics_.step(pin);
  const ComHorizontalPhysicsState& ps = physics_.state();
  com_physics_ << ps.c, c_z;
  if (nets_) {
    if (first_frame_) nets_->reset(ps.c, loads);
    com_nets_ << nets_->step(loads, c_z), c_z;
    if (!com_nets_.allFinite() || (com_nets_.head<2>() - ps.c).norm() > o.nets_max_gap_m) {
      nets_->reset(ps.c, loads);
      com_nets_ = com_physics_;
      ++nets_reanchored_;
    }
  } else {
    com_nets_ = com_physics_;
  }
  Eigen::Vector2d c_xy = ps.c;
  if (const ComRidge* ridge = m.com_ridge(); ridge != nullptr && o.com == PipelineOptions::HorizontalCom::kRidge) {
    const Eigen::Vector2d hands_mid = 0.5 * (hand_.left.head<2>() + hand_.right.head<2>());
    const bool move_hands = o.hands == PipelineOptions::Hands::kMove && hands_fresh;
    const Eigen::Vector2d feet_mid = cal.feet_midpoint();
    c_xy = ridge->predict(
        ridge_features_.step(ridge_input(ps, fz, cal.weight_n, feet_mid, move_hands ? &hands_mid : nullptr)),
        feet_mid);
  }
  switch (o.com) {
    case PipelineOptions::HorizontalCom::kNets: c_xy = com_nets_.head<2>(); break;
    case PipelineOptions::HorizontalCom::kPhysics: c_xy = ps.c; break;
    case PipelineOptions::HorizontalCom::kRidge: break;
    case PipelineOptions::HorizontalCom::kFusion:
      c_xy = o.fusion_net_weight * com_nets_.head<2>() + (1 - o.fusion_net_weight) * ps.c;
      break;
  }
  // horizontal velocity: the filter's own for the ZMP filter, else the low-passed difference
  if (o.com == PipelineOptions::HorizontalCom::kPhysics) {
    vel_xy_ = ps.v;
  } else if (!first_frame_) {
    const double alpha = dt_ / (o.velocity_tau_s + dt_);
    vel_xy_ += alpha * ((c_xy - com_xy_prev_) / dt_ - vel_xy_);
  }
  com_xy_prev_ = c_xy;
  const Eigen::Vector3d c(c_xy.x(), c_xy.y(), c_z);
  const double mass = cal.mass_kg;

  // angular momentum about the COM (Eq. 3)
  AngularMomentumInput ain;
  ain.cop = cop;
  ain.fz = fz;
  ain.com = c;
  ain.com_acc << ps.a, vz.a;
  angular_.step(ain);
  Eigen::Vector3d l = angular_.state().l;
  if (o.angular_momentum_highpass_s > 0) {
    l_low_ += dt_ / (o.angular_momentum_highpass_s + dt_) * (l - l_low_);
    l -= l_low_;
  }

  // feet
  FeetInput fin;
  fin.cop = cop;
  fin.fz = fz;
  feet_.step(fin);
  const FeetState& feet = feet_.state();

  // arms: only the selected source reaches the arm stage
  ArmFrameInput arm_in;
  arm_in.t = in.t;
  arm_in.body_pose = &ik_.pose();
  if (o.hands == PipelineOptions::Hands::kMove && have_hand_) arm_in.hands = &hand_;
  if (o.hands == PipelineOptions::Hands::kWiimote) {
    arm_in.imu = imu_.data();
    arm_in.imu_count = imu_count;
  }
  if (o.hands == PipelineOptions::Hands::kKinect && have_skeleton_) arm_in.skeleton = &skeleton_;
  const ArmTargets& arms = arms_.step(arm_model_, arm_in);

  // IK targets (Eq. 6)
  targets_.dt = dt_;
  targets_.com = c;
  targets_.linear_momentum << mass * vel_xy_, mass * vz.v;
  targets_.angular_momentum = l;
  targets_.angular_momentum_weight = o.angular_momentum ? 1.0 : 0.0;
  for (int b = 0; b < kNumBoards; ++b) {
    const FootState& f = feet.foot[b];
    const int heel = b == 0 ? kLeftHeel : kRightHeel;
    const int toe = b == 0 ? kLeftToe : kRightToe;
    targets_.sites[heel] = f.pos + m.heel_offset(b);
    targets_.sites[toe] = f.pos + m.toe_offset(b);
    targets_.foot_loaded[b] = f.contact;
  }
  if (o.hands == PipelineOptions::Hands::kNone) {
    targets_.site_weight[kLeftHand] = 0;
    targets_.site_weight[kRightHand] = 0;
  } else {
    apply_arm_targets(arms, &targets_);
  }
  if (targets_.site_weight[kLeftHand] <= 0 && targets_.site_weight[kRightHand] <= 0 &&
      o.hands != PipelineOptions::Hands::kNone) {
    flags |= kPoseNoHands;
  }

  const Eigen::VectorXd& q = ik_.solve(ik_model_, targets_);

  out_.qpos = q;
  out_.com = c;
  out_.p = targets_.linear_momentum;
  out_.l = l;
  out_.lfoot = feet.foot[0].pos;
  out_.rfoot = feet.foot[1].pos;
  out_.lcontact = feet.foot[0].contact;
  out_.rcontact = feet.foot[1].contact;
  out_.flags = flags;
  first_frame_ = false;
}

}  // namespace forcecap
