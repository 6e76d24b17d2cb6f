// The reconstruction pipeline: resample -> vertical COM -> horizontal COM -> angular momentum ->
// feet -> arms -> IK, one frame at a time. The file only wires the stages.
#include "recon/pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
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

// paper_published: the paper's stages and parameters with every forcecap deviation of
// docs/architecture.md's table turned off; where the paper is silent forcecap's settings stay
// (docs/architecture.md, "The paper as published: paper_published", lists both)
void apply_paper_published(PipelineOptions* o) {
  constexpr double kNever = std::numeric_limits<double>::infinity();
  // horizontal COM: the nets alone, never re-anchored to the ZMP filter (the finite check stays)
  o->com = PipelineOptions::HorizontalCom::kNets;
  o->nets_max_gap_m = kNever;
  // vertical COM: Eq. 2's double integral with the zero-velocity decay and nothing else
  o->height_prior = false;
  o->height_bounds = false;
  o->arm_rest_height = false;
  o->stance_com_offset_m = 0;  // the calibrated T-pose COM is the start
  o->vertical.velocity_leak_s = 0;
  o->vertical.height_leak_s = 0;
  o->vertical.zero_velocity_gate = 0;
  o->vertical.off_boards_hold = false;
  o->vertical.weight_bias = false;
  // kept: the reporting-gap correction (vertical.board_gap_s) and the long-gap hold
  // (vertical.long_gap_s), the board stream's conditioning
  // (the rig's boards report on change; the paper's streamed)
  // angular momentum: Eq. 3 with m c'' of the reconstructed COM, the drift rule, no high-pass
  o->angular_momentum = true;
  o->angular.acc_from_com = true;
  o->angular.highpass_s = 0;
  // feet: the paper's 15 cm lift and a linear landing interpolation
  o->feet.lift_height_m = 0.15;
  o->feet.smoothstep_landing = false;
  // Move hands: the latest sample stays the target however old (no staleness rule)
  o->arms.stale_s = std::numeric_limits<double>::max();
  // IK: Eq. 6 as least squares (no Cauchy loss), no pose prior beyond the PCA, no previous-frame
  // term, one Fibonacci search per component in order of importance (one sweep), the cleanup on
  o->ik = PipelineOptions::Ik::kFibonacci;
  o->ik_options.weights.angular_momentum_saturation = kNever;
  o->ik_options.weights.mean = 0;
  o->ik_options.weights.previous = 0;
  o->ik_options.fibonacci.sweeps = 1;
  // the paper's pose is mean + components z: each frame starts from the previous pose's z
  o->ik_options.fibonacci.project_warm_start = true;
  o->footskate_cleanup = true;
}

const std::array<MethodWord, 22>& method_words() {
  static const std::array<MethodWord, 22> words = {{
      {"paper_ik",
       "the paper's Fibonacci IK over the PCA pose space with forcecap's COM estimators (ridge "
       "horizontal COM, height prior and bounds, weight bias, arms' rest height); Move hands, "
       "angular momentum, footskate cleanup",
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
      {"ridge_as_fitted", "the ridge's weights as fitted, without making its static gain 1",
       [](PipelineOptions* o) { o->ridge.unit_static_gain = false; }},
      {"gauss_newton", "Levenberg-Marquardt IK in the PCA space",
       [](PipelineOptions* o) { o->ik = PipelineOptions::Ik::kGaussNewton; }},
      {"nlopt_full", "nlopt IK over the full joint space",
       [](PipelineOptions* o) { o->ik = PipelineOptions::Ik::kNloptFull; }},
      {"forcecap",
       "the default: as paper_ik, but forcecap's IK, Levenberg-Marquardt over every joint with the PCA "
       "as a Gaussian prior and the joint limits",
       [](PipelineOptions* o) { o->ik = PipelineOptions::Ik::kJointLm; }},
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
      {"no_hands",
       "no hand source: forcecap's board-only pose (a stance prior: the arms hang, the trunk "
       "stays upright)",
       [](PipelineOptions* o) { o->hands = PipelineOptions::Hands::kNone; }},
      {"no_board_pose", "with no_hands: no board-only pose, the arms and trunk follow Eq. 6 alone",
       [](PipelineOptions* o) { o->board_only.enabled = false; }},
      {"no_ankle_lean", "with no_hands: the board-only pose without its ankle lean (the ankles free of the stance prior)",
       [](PipelineOptions* o) { o->board_only.ankle_weight = 0; }},
      {"no_height_prior", "vertical COM without the learned height prior from the Move hands",
       [](PipelineOptions* o) { o->height_prior = false; }},
      {"no_height_bounds", "vertical COM without forcecap's kinematic bounds on the height",
       [](PipelineOptions* o) { o->height_bounds = false; }},
      {"no_weight_bias", "vertical COM without forcecap's weight bias state (the calibrated weight trusted)",
       [](PipelineOptions* o) { o->vertical.weight_bias = false; }},
      {"tpose_rest", "vertical COM leak toward the T-pose height instead of the arms' standing height",
       [](PipelineOptions* o) { o->arm_rest_height = false; }},
      {"paper_published",
       "the paper as published: nets horizontal COM with its input, Eq. 2 with the zero-velocity "
       "decay alone, Eq. 3 from the reconstructed COM, 15 cm lift, quadratic Eq. 6 over the PCA",
       apply_paper_published},
  }};
  return words;
}

// paper_ik's name before session 17: it claimed the paper for a hybrid of the paper's IK and
// forcecap's COM estimators, so it is refused with the two names that say what each is
constexpr const char* kRenamedPaperWord = "paper";

IkOptions ik_options_of(const PipelineOptions& o, const BodyModel& body) {
  IkOptions ik = o.ik_options;
  // the board-only pose: a stance prior when no hand source says where the arms are
  if (o.hands == PipelineOptions::Hands::kNone && o.board_only.enabled) {
    ik.weights.stance = board_only_stance(body, o.board_only);
  }
  switch (o.ik) {
    case PipelineOptions::Ik::kFibonacci: ik.solver = IkOptions::kFibonacci; break;
    case PipelineOptions::Ik::kGaussNewton: ik.solver = IkOptions::kGaussNewton; break;
    case PipelineOptions::Ik::kNloptFull: ik.solver = IkOptions::kNloptFull; break;
    case PipelineOptions::Ik::kJointLm: ik.solver = IkOptions::kJointLm; break;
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

// the options with every stage's frame step set from rate_hz, checked against the models given
PipelineOptions checked_options(const PipelineOptions& options, const ComHorizontalNets& com_nets,
                                const std::optional<WiimoteArmNets>& arm_nets,
                                const std::optional<ComRidge>& com_ridge) {
  PipelineOptions o = with_rate(options);
  if (method_needs_com_ridge(o) && !(com_ridge && !com_ridge->empty())) {
    throw std::invalid_argument("method '" + o.method +
                                "' needs the trained horizontal COM ridge (com_ridge.json)");
  }
  if (method_needs_com_nets(o) &&
      (com_nets.net[0].n_in != kComNetInputs || com_nets.net[1].n_in != kComNetInputs)) {
    throw std::invalid_argument("method '" + o.method +
                                "' needs the trained horizontal COM nets (com_nets.json)");
  }
  if (method_needs_arm_nets(o) && !arm_nets) {
    throw std::invalid_argument("method '" + o.method +
                                "' needs the trained Wiimote arm nets (arm_nets.json)");
  }
  if (!(o.fusion_net_weight >= 0 && o.fusion_net_weight <= 1) || !(o.velocity_tau_s > 0) ||
      !(o.vertical.board_gap_s > 0) || !(o.height_prior_leak_s > 0) ||
      !(o.height_prior_velocity_leak_s > 0) || !(o.height_prior_max_age_s > 0) ||
      !(o.height_upper_margin_m >= 0) || !(o.height_lower_margin_m >= 0) || !(o.gap_return_s > 0) ||
      !std::isfinite(o.height_upper_margin_m) || !std::isfinite(o.height_lower_margin_m)) {
    throw std::invalid_argument(
        "PipelineOptions: fusion_net_weight in [0, 1], velocity_tau_s, vertical.board_gap_s, "
        "height_prior_leak_s, height_prior_velocity_leak_s, height_prior_max_age_s and gap_return_s > 0; "
        "height_upper_margin_m and height_lower_margin_m finite and >= 0");
  }
  return o;
}

// the calibration stance standing on the calibrated feet
Eigen::VectorXd initial_pose_of(const BodyModel& body, const Humanoid& humanoid, const Calibration& cal,
                                const PipelineOptions& o) {
  Eigen::VectorXd pose = Eigen::VectorXd::Zero(body.nq());
  const int root = body.qpos_index("root");
  Eigen::Vector2d mid(0, 0);
  if (cal.weight_n > 0) {
    mid = cal.feet_midpoint();
  } else {
    mid = 0.5 * (Eigen::Vector2d(cal.boards[0].x, cal.boards[0].y) +
                 Eigen::Vector2d(cal.boards[1].x, cal.boards[1].y));
  }
  pose(root + 0) = mid.x();
  pose(root + 1) = mid.y();
  pose(root + 2) = humanoid.standing_root_height + kBoardSurfaceHeight;
  pose(root + 3) = 1.0;
  if (o.calibration_stance == PipelineOptions::CalibrationStance::kArmsDown) {
    set_hanging_arms(body, o.board_only.shoulder_abduction_rad, 0.0, pose);
  } else {
    pose(body.qpos_index("lshoulder_x")) = M_PI / 2;
    pose(body.qpos_index("rshoulder_x")) = -M_PI / 2;
  }
  return pose;
}

// the horizontal COM stage's model: the nets when the method uses them, the ridge when given
ComHorizontalModel horizontal_model(const PipelineOptions& o, ComHorizontalNets com_nets,
                                    std::optional<ComRidge> com_ridge, const Calibration& cal,
                                    const Subject& subject) {
  std::optional<ComHorizontalNetModel> nets;
  if (method_needs_com_nets(o)) {
    const double weight = cal.weight_n > 0 ? cal.weight_n : subject.mass * 9.81;
    nets.emplace(std::move(com_nets), weight, o.nets_max_gap_m);
  }
  if (com_ridge && com_ridge->empty()) com_ridge.reset();
  return ComHorizontalModel(o.com, 1.0 / o.rate_hz, o.physics, o.ridge, std::move(nets),
                            std::move(com_ridge), o.fusion_net_weight, o.velocity_tau_s,
                            cal.feet_midpoint(), cal.weight_n);
}

// COM of the pose, world, m, vertically raised by stance_offset_m (the standing height)
Eigen::Vector3d standing_com(const BodyModel& body, const Eigen::VectorXd& pose, double stance_offset_m) {
  BodyData data(body);
  set_state(body, data, pose);
  Eigen::Vector3d c = com(body, data);
  c.z() += stance_offset_m;
  return c;
}

// the height leak's targets (the prior only from the Move hands)
HeightTargetOptions height_target_options(const PipelineOptions& o) {
  HeightTargetOptions h;
  h.use_prior = o.height_prior && o.hands == PipelineOptions::Hands::kMove;
  h.prior_leak_s = o.height_prior_leak_s;
  h.prior_velocity_leak_s = o.height_prior_velocity_leak_s;
  h.arm_rest_height = o.arm_rest_height;
  h.leak_s = o.vertical.height_leak_s;
  h.velocity_leak_s = o.vertical.velocity_leak_s;
  h.bounds = o.height_bounds;
  h.upper_margin_m = o.height_upper_margin_m;
  h.lower_margin_m = o.height_lower_margin_m;
  return h;
}

// the resampler's settings with the per-board load limit of the calibrated weight
ResampleParams resample_params(ResampleParams p, const Calibration& cal) {
  if (cal.weight_n > 0) {
    p.max_board_load_n = std::min(p.max_board_load_n, kMaxBoardLoadWeights * cal.weight_n);
  }
  return p;
}

// every coordinate finite and within kMaxTrackerPositionM of the origin
bool position_ok(const Eigen::Vector3d& v) {
  return v.allFinite() && v.cwiseAbs().maxCoeff() <= kMaxTrackerPositionM;
}

// the calibrated feet, world x y
std::array<Eigen::Vector2d, kNumBoards> feet_xy(const Calibration& cal) {
  std::array<Eigen::Vector2d, kNumBoards> feet{};
  for (int b = 0; b < kNumBoards; ++b) feet[static_cast<std::size_t>(b)] = cal.foot_world[b].head<2>();
  return feet;
}

}  // namespace

PipelineOptions parse_method(const std::string& method) {
  PipelineOptions options;
  std::stringstream words(method);
  std::string word;
  int count = 0;
  while (std::getline(words, word, '+')) {
    if (word == kRenamedPaperWord) {
      throw std::invalid_argument(
          "method word 'paper' in '" + method +
          "' is renamed: 'paper_ik' is that method (the paper's Fibonacci IK over the PCA pose "
          "space with forcecap's COM estimators), 'paper_published' is the paper as published");
    }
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
    : options_(checked_options(options, com_nets, arm_nets, com_ridge)),
      humanoid_(make_humanoid(subject)),
      shared_(new Shared{BodyModel(humanoid_), std::move(pose_space), std::move(arm_nets)}),
      calibration_(calibration),
      initial_pose_(initial_pose_of(shared_->body, humanoid_, calibration_, options_)),
      initial_com_(standing_com(shared_->body, initial_pose_, options_.stance_com_offset_m)),
      resample_(resample_params(options_.resample, calibration_)),
      vertical_(options_.vertical, mass_of(calibration_, subject)),
      height_target_(shared_->body, initial_pose_, height_target_options(options_), std::move(height_prior),
                     initial_com_.z(), humanoid_.subject.height, feet_xy(calibration_)),
      horizontal_(horizontal_model(options_, std::move(com_nets), std::move(com_ridge), calibration_, subject)),
      angular_(options_.angular, mass_of(calibration_, subject)),
      feet_(options_.feet, calibration_),
      arms_(shared_->body, options_.arms, shared_->arm_nets ? &*shared_->arm_nets : nullptr),
      ik_(shared_->body, shared_->pose_space, ik_options_of(options_, shared_->body)),
      ankle_lean_(shared_->body) {
  const BodyModel& body = shared_->body;
  BodyData data(body);
  set_state(body, data, initial_pose_);
  const std::array<const char*, kNumBoards> sole = {"lfoot", "rfoot"};
  const std::array<const char*, kNumBoards> heel = {"lheel", "rheel"};
  const std::array<const char*, kNumBoards> toe = {"ltoe", "rtoe"};
  for (int b = 0; b < kNumBoards; ++b) {
    const Eigen::Vector3d centre = site_position(body, data, body.site(sole[b]));
    heel_offset_[b] = site_position(body, data, body.site(heel[b])) - centre;
    toe_offset_[b] = site_position(body, data, body.site(toe[b])) - centre;
  }
}

bool PipelineModel::ankle_lean_on() const {
  const PipelineOptions& o = options_;
  return o.hands == PipelineOptions::Hands::kNone && o.board_only.enabled && o.board_only.ankle_weight > 0;
}

Pipeline::Pipeline(const PipelineModel& model)
    : model_(model),
      dt_(model.dt()),
      arms_(model.arms()),
      ik_(model.ik()),
      height_target_(model.body(), model.initial_pose()),
      lean_data_(model.body()) {
  if (model.ankle_lean_on()) stance_rest_ = board_only_stance(model.body(), model.options().board_only).rest;
  out_.qpos = model.initial_pose();
  reset();
}

Pipeline::~Pipeline() = default;

void Pipeline::reset() {
  const PipelineModel& m = model_;
  ResampleModel::reset(resample_);
  // the COM starts above the calibrated centre of pressure of both boards
  Eigen::Vector2d c0 = m.initial_com().head<2>();
  const Calibration& cal = m.calibration();
  if (m.calibrated()) c0 = cal.standing_cop(c0);
  m.vertical().reset(vertical_, m.initial_com().z());
  m.horizontal().reset(horizontal_, c0, m.initial_com().z());
  m.angular().reset(angular_);
  m.feet().reset(feet_);
  arms_.reset(m.arms(), m.initial_pose());
  ik_.reset(m.ik(), m.initial_pose());
  first_frame_ = true;
  in_long_gap_ = false;
  gap_return_left_s_ = 0;
  have_hand_ = false;
  have_skeleton_ = false;
  out_.t = 0;
  out_.qpos = m.initial_pose();
  out_.com = horizontal_.com_physics;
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

// One frame: the paper's steps, one stage each (docs/algorithms.md, "Pipeline").
void Pipeline::compute(const FrameInput& in) {
  last_t_ = in.t;
  std::uint32_t flags = resample(in);
  flags |= validate_samples(in);
  out_.t = in.t;
  if (!model_.calibrated()) {
    output_uncalibrated(flags);
    return;
  }
  const TaredFrame tared = tare_frame(model_.calibration(), frame_);
  step_vertical(tared);
  if (vertical_.state.off_boards) flags |= kPoseOffBoards;
  step_horizontal(tared);
  const Eigen::Vector3d live(horizontal_.c.x(), horizontal_.c.y(), vertical_.state.c);
  const Eigen::Vector3d c = through_gap(live, flags);
  const Eigen::Vector3d& l = step_angular(tared, c);
  model_.feet().step(feet_, FeetInput{tared.cop, tared.fz});
  const ArmTargets& arms = step_arms(in);
  flags |= set_ik_targets(c, l, arms);
  output(ik_.solve(model_.ik(), targets_), flags);
}

// resample the board stream onto this frame (the resampler drops NaN and out-of-range loads)
std::uint32_t Pipeline::resample(const FrameInput& in) {
  const ResampleModel& r = model_.resample();
  for (int i = 0; i < in.board_count; ++i) r.add(resample_, in.boards[i]);
  r.frame(resample_, in.t, &frame_);
  std::uint32_t flags = frame_.flags;
  const Calibration& cal = model_.calibration();
  if (model_.calibrated() && cal.single_board) {
    // one board under both feet: the other board is not part of the set-up, its silence is no
    // fault and no reporting gap
    for (int b = 0; b < kNumBoards; ++b) {
      if (cal.board_used[b]) continue;
      flags &= ~static_cast<std::uint32_t>(b == 0 ? kPoseNoLeftBoard : kPoseNoRightBoard);
      frame_.age[b] = 0;
    }
  }
  const double longest = std::max(frame_.age[0], frame_.age[1]);
  if (longest > model_.options().vertical.long_gap_s) flags |= kPoseBoardGap;
  return flags;
}

// latest valid hand and skeleton samples, this frame's valid IMU samples, and whether both Move
// hands are fresh
std::uint32_t Pipeline::validate_samples(const FrameInput& in) {
  std::uint32_t flags = kPoseOk;
  for (int i = 0; i < in.hand_count; ++i) {
    const HandSample& h = in.hands[i];
    if (!std::isfinite(h.t) || !position_ok(h.left) || !position_ok(h.right)) {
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
      ok = ok && position_ok(s.pos[j]) && s.confidence[j] >= 0 && s.confidence[j] <= 1;
    if (!ok) {
      flags |= kPoseBadSample;
      continue;
    }
    skeleton_ = s;
    have_skeleton_ = true;
  }
  imu_count_ = 0;
  for (int i = 0; i < in.imu_count; ++i) {
    const ImuSample& s = in.imu[i];
    const bool in_range = s.accel.allFinite() && s.gyro.allFinite() &&
                          s.accel.cwiseAbs().maxCoeff() <= kMaxImuAccelMps2 &&
                          s.gyro.cwiseAbs().maxCoeff() <= kMaxImuGyroRadps;
    if (!std::isfinite(s.t) || !in_range || imu_count_ == kPipelineMaxImuPerFrame) {
      flags |= kPoseBadSample;
      continue;
    }
    imu_[imu_count_++] = s;
  }
  const PipelineOptions& o = model_.options();
  move_hands_fresh_ = o.hands == PipelineOptions::Hands::kMove && have_hand_ && hand_.left_valid &&
                      hand_.right_valid && in.t - hand_.t <= o.height_prior_max_age_s;
  if (move_hands_fresh_) hands_mid_ = 0.5 * (hand_.left.head<2>() + hand_.right.head<2>());
  return flags;
}

void Pipeline::output_uncalibrated(std::uint32_t flags) {
  out_.qpos = model_.initial_pose();
  out_.com = model_.initial_com();
  out_.p.setZero();
  out_.l.setZero();
  out_.lcontact = out_.rcontact = true;
  out_.flags = flags | kPoseNotCalibrated;
}

// vertical COM (Eq. 2) with the height leak's target of this frame
void Pipeline::step_vertical(const TaredFrame& tared) {
  const bool prior_hands = move_hands_fresh_;
  const HeightTarget target = model_.height_target().step(
      model_.body(), height_target_, prior_hands ? &hand_.left : nullptr,
      prior_hands ? &hand_.right : nullptr, ik_.pose());
  ComVerticalModel::set_rest_height(vertical_, target.height_m, target.height_leak_s, target.velocity_leak_s);
  ComVerticalModel::set_height_bounds(vertical_, target.lower_m, target.upper_m);
  model_.vertical().step_boards(vertical_, tared.fz, frame_.age, first_frame_);
}

// the COM held through a long reporting gap (kPoseBoardGap) and blended back to the live estimate
// over gap_return_s after it
Eigen::Vector3d Pipeline::through_gap(const Eigen::Vector3d& live, std::uint32_t flags) {
  const double ret = model_.options().gap_return_s;
  if (flags & kPoseBoardGap) {
    if (!in_long_gap_) gap_com_ = first_frame_ ? live : out_.com;
    in_long_gap_ = true;
    gap_return_left_s_ = ret;
    return gap_com_;
  }
  in_long_gap_ = false;
  if (gap_return_left_s_ <= 0) return live;
  gap_return_left_s_ -= dt_;
  const double held = std::max(0.0, gap_return_left_s_) / ret;
  return live + held * (gap_com_ - live);
}

void Pipeline::step_horizontal(const TaredFrame& tared) {
  ComHorizontalInput in;
  in.loads = &tared.corners;
  in.cop = tared.cop;
  in.fz = tared.fz;
  in.com_z = vertical_.state.c;
  in.com_z_acc = vertical_.state.a;
  in.hands_mid = move_hands_fresh_ ? &hands_mid_ : nullptr;
  in.first_frame = first_frame_;
  model_.horizontal().step(horizontal_, in);
}

// angular momentum about the COM (Eq. 3), high-passed
const Eigen::Vector3d& Pipeline::step_angular(const TaredFrame& tared, const Eigen::Vector3d& c) {
  AngularMomentumInput ain;
  ain.cop = tared.cop;
  ain.fz = tared.fz;
  ain.com = c;
  ain.com_acc << horizontal_.physics.a, vertical_.state.a;
  model_.angular().step(angular_, ain);
  return angular_.l_out;
}

// arms: only the selected source reaches the arm stage
const ArmTargets& Pipeline::step_arms(const FrameInput& in) {
  const PipelineOptions& o = model_.options();
  ArmFrameInput arm_in;
  arm_in.t = in.t;
  arm_in.body_pose = &ik_.pose();
  if (o.hands == PipelineOptions::Hands::kMove && have_hand_) arm_in.hands = &hand_;
  if (o.hands == PipelineOptions::Hands::kWiimote) {
    arm_in.imu = imu_.data();
    arm_in.imu_count = imu_count_;
  }
  if (o.hands == PipelineOptions::Hands::kKinect && have_skeleton_) arm_in.skeleton = &skeleton_;
  return arms_.step(model_.arms(), arm_in);
}

// IK targets (Eq. 6); returns kPoseNoHands when a hand source tracks neither hand
std::uint32_t Pipeline::set_ik_targets(const Eigen::Vector3d& c, const Eigen::Vector3d& l,
                                       const ArmTargets& arms) {
  const PipelineModel& m = model_;
  const PipelineOptions& o = m.options();
  const double mass = m.calibration().mass_kg;
  targets_.dt = dt_;
  targets_.com = c;
  targets_.linear_momentum << mass * horizontal_.v, mass * vertical_.state.v;
  targets_.angular_momentum = l;
  targets_.angular_momentum_weight = o.angular_momentum ? 1.0 : 0.0;
  for (int b = 0; b < kNumBoards; ++b) {
    const FootState& f = feet_.foot[b];
    const int heel = b == 0 ? kLeftHeel : kRightHeel;
    const int toe = b == 0 ? kLeftToe : kRightToe;
    targets_.sites[heel] = f.pos + m.heel_offset(b);
    targets_.sites[toe] = f.pos + m.toe_offset(b);
    targets_.foot_loaded[b] = f.contact;
  }
  if (o.hands == PipelineOptions::Hands::kNone) {
    targets_.site_weight[kLeftHand] = 0;
    targets_.site_weight[kRightHand] = 0;
    // the ankle lean: the last pose turned about its ankles toward this frame's COM target
    if (m.ankle_lean_on() && c.allFinite()) {
      m.ankle_lean().set_rest(m.body(), lean_data_, ik_.pose(), c, stance_rest_);
      targets_.stance_rest = &stance_rest_;
    } else {
      targets_.stance_rest = nullptr;
    }
  } else {
    apply_arm_targets(arms, &targets_);
  }
  if (targets_.site_weight[kLeftHand] <= 0 && targets_.site_weight[kRightHand] <= 0 &&
      o.hands != PipelineOptions::Hands::kNone) {
    return kPoseNoHands;
  }
  return kPoseOk;
}

void Pipeline::output(const Eigen::VectorXd& q, std::uint32_t flags) {
  out_.qpos = q;
  out_.com = targets_.com;
  out_.p = targets_.linear_momentum;
  out_.l = targets_.angular_momentum;
  out_.lfoot = feet_.foot[0].pos;
  out_.rfoot = feet_.foot[1].pos;
  out_.lcontact = feet_.foot[0].contact;
  out_.rcontact = feet_.foot[1].contact;
  out_.flags = flags;
  first_frame_ = false;
}

}  // namespace forcecap
