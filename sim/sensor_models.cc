#include "sim/sensor_models.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

namespace forcecap {

namespace {

constexpr double kGravity = 9.80665;  // standard gravity, N/kg: the kernel's kg -> N
constexpr double kStandingWindowS = 0.1;
constexpr double kOverlapConfidence = 0.5;
constexpr int kAccelMinCount = -512;  // 10-bit raw minus 0x200
constexpr int kAccelMaxCount = 511;
constexpr int kGyroHalfCounts = 8192;  // 14-bit raw minus 8192

// random streams inside one device
enum Stream : std::uint64_t { kTimingStream = 1, kNoiseStream, kDropoutStream, kCalibrationStream };
// devices inside one run
enum DeviceStream : std::uint64_t { kBoardStream0 = 101, kMoveStream = 201, kImuStream, kKinectStream };

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("sensor config: " + what);
}

double pareto_mean(double lo, double hi, double a) {
  const double r = lo / hi;
  return a * lo * (1 - std::pow(r, a - 1)) / ((a - 1) * (1 - std::pow(r, a)));
}

double gaussian(std::mt19937_64& rng, double sd) {
  return std::normal_distribution<double>(0.0, 1.0)(rng) * sd;
}

Eigen::Vector3d gaussian3(std::mt19937_64& rng, double sd) {
  const double x = gaussian(rng, sd);
  const double y = gaussian(rng, sd);
  const double z = gaussian(rng, sd);
  return {x, y, z};
}

// index of the last step at or before t (the first step when t precedes it) and the fraction
// toward the next one
template <typename Step>
void bracket(const std::deque<Step>& h, double t, std::size_t* i, double* w) {
  std::size_t k = 0;
  while (k + 1 < h.size() && h[k + 1].t <= t) ++k;
  *i = k;
  *w = 0;
  if (k + 1 < h.size() && t > h[k].t) *w = (t - h[k].t) / (h[k + 1].t - h[k].t);
}

template <typename Step>
void trim(std::deque<Step>* h, double t_oldest_needed) {
  while (h->size() >= 2 && (*h)[1].t <= t_oldest_needed) h->pop_front();
}

// closest point parameter on the 2D segment a-b to p
double closest_on_segment(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                          const Eigen::Vector2d& p) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 <= 0) return 0;
  return std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
}

}  // namespace

std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream) {
  return splitmix64(seed ^ splitmix64(stream));
}

double BoardTimingModel::median() const {
  const double p = 0.5 / (1 - gap_prob);
  return tick_center_s - jitter_s + 2 * jitter_s * p;
}

double BoardTimingModel::mean() const {
  return (1 - gap_prob) * tick_center_s + gap_prob * pareto_mean(gap_min_s, gap_max_s, gap_exponent);
}

BoardTimingModel solve_board_timing(const BoardNoiseConfig& cfg) {
  require(cfg.median_interval_s > 0, "boards.median_interval_s must be > 0");
  require(cfg.base_jitter_s >= 0 && cfg.base_jitter_s < cfg.median_interval_s / 2,
          "boards.base_jitter_s must be in [0, median_interval_s / 2)");
  require(cfg.mean_interval_s >= cfg.median_interval_s,
          "boards.mean_interval_s must be at least median_interval_s");
  require(cfg.gap_tail_exponent > 1, "boards.gap_tail_exponent must be > 1");
  BoardTimingModel m;
  m.jitter_s = cfg.base_jitter_s;
  m.tick_center_s = cfg.median_interval_s;
  m.gap_min_s = 2 * cfg.median_interval_s;
  m.gap_max_s = cfg.max_gap_s;
  m.gap_exponent = cfg.gap_tail_exponent;
  // equal median and mean: a plain tick, no gaps
  if (cfg.mean_interval_s == cfg.median_interval_s) return m;
  require(cfg.max_gap_s > 2 * cfg.median_interval_s,
          "boards.max_gap_s must exceed twice median_interval_s");
  const double gap_mean = pareto_mean(m.gap_min_s, m.gap_max_s, m.gap_exponent);
  require(gap_mean > cfg.mean_interval_s,
          "boards.mean_interval_s is beyond what gaps up to max_gap_s can produce");
  // the median sits in the tick part, at its quantile 0.5 / (1 - gap_prob); the mean sets
  // gap_prob; both depend on each other, so iterate (a contraction: gap_prob moves by < 1e-3 per
  // jitter ms)
  for (int it = 0; it < 100; ++it) {
    m.gap_prob = (cfg.mean_interval_s - m.tick_center_s) / (gap_mean - m.tick_center_s);
    require(m.gap_prob < 0.5, "boards.mean_interval_s needs gaps in over half the intervals");
    const double p = 0.5 / (1 - m.gap_prob);
    m.tick_center_s = cfg.median_interval_s + m.jitter_s - 2 * m.jitter_s * p;
  }
  return m;
}

BoardSampler::BoardSampler(const BoardNoiseConfig& cfg, int board, std::uint64_t seed)
    : cfg_(cfg),
      board_(board),
      timing_(solve_board_timing(cfg)),
      quantum_n_(cfg.quantum_kg * kGravity),
      corner_noise_sd_(cfg.noise_scale * cfg.sample_noise_n / 2),
      timing_rng_(derive_seed(seed, kTimingStream)),
      noise_rng_(derive_seed(seed, kNoiseStream)),
      dropout_rng_(derive_seed(seed, kDropoutStream)) {
  require(cfg.quantum_kg >= 0, "boards.quantum_kg must be >= 0");
  require(cfg.sample_noise_n >= 0 && cfg.gain_error_sd >= 0 && cfg.offset_error_sd_n >= 0,
          "boards noise SDs must be >= 0");
  require(cfg.noise_scale >= 0, "boards.noise_scale must be >= 0");
  require(cfg.dropout_prob >= 0 && cfg.dropout_prob < 1, "boards.dropout_prob must be in [0, 1)");
  // per-run calibration errors of the four load cells
  std::mt19937_64 cal(derive_seed(seed, kCalibrationStream));
  for (int c = 0; c < kNumCorners; ++c) {
    gain_[c] = 1 + gaussian(cal, cfg.noise_scale * cfg.gain_error_sd);
    offset_[c] = gaussian(cal, cfg.noise_scale * cfg.offset_error_sd_n);
  }
}

double BoardSampler::draw_interval() {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double pick = u01(timing_rng_);
  const double u = u01(timing_rng_);
  if (pick >= timing_.gap_prob) return timing_.tick_center_s + timing_.jitter_s * (2 * u - 1);
  // inverse CDF of the truncated Pareto
  const double a = timing_.gap_exponent;
  const double ra = std::pow(timing_.gap_min_s / timing_.gap_max_s, a);
  return timing_.gap_min_s * std::pow(1 - u * (1 - ra), -1 / a);
}

void BoardSampler::report(double t, const std::array<double, kNumCorners>& ideal_load,
                          std::vector<BoardSample>* out) {
  // load cells with their per-run errors, white noise, kernel 10 g counts (none when the
  // quantum is 0), clamped at zero
  std::array<double, kNumCorners> value{};
  for (int c = 0; c < kNumCorners; ++c) {
    const double v = ideal_load[c] * gain_[c] + offset_[c] + gaussian(noise_rng_, corner_noise_sd_);
    value[c] = std::max(0.0, quantum_n_ > 0 ? static_cast<double>(std::llround(v / quantum_n_)) * quantum_n_ : v);
  }
  const bool lost = std::uniform_real_distribution<double>(0.0, 1.0)(dropout_rng_) < cfg_.dropout_prob;
  // non-continuous mode: the board sends only when a value changed
  if (cfg_.suppress_unchanged && have_sent_ && value == last_value_) return;
  have_sent_ = true;
  last_value_ = value;
  if (lost) return;
  BoardSample s;
  s.t = t;
  s.board = board_;
  s.load = value;
  out->push_back(s);
}

void BoardSampler::observe(double t, const std::array<double, kNumCorners>& ideal_load,
                           std::vector<BoardSample>* out) {
  if (!started_) {
    started_ = true;
    next_t_ = t;
  } else {
    if (t < last_t_) throw std::invalid_argument("BoardSampler::observe: time went backwards");
    // reports between the previous step and this one carry the previous step's load
    while (next_t_ < t) {
      report(next_t_, last_load_, out);
      next_t_ += draw_interval();
    }
  }
  last_t_ = t;
  last_load_ = ideal_load;
}

void BoardSampler::finish(std::vector<BoardSample>* out) {
  if (!started_) return;
  while (next_t_ <= last_t_) {
    report(next_t_, last_load_, out);
    next_t_ += draw_interval();
  }
}

MoveSampler::MoveSampler(const MoveConfig& cfg, std::uint64_t seed)
    : cfg_(cfg), rng_(derive_seed(seed, kNoiseStream)) {
  require(cfg.rate_hz > 0, "move.rate_hz must be > 0");
  require(cfg.noise_m >= 0, "move.noise_m must be >= 0");
  require(cfg.latency_s >= 0, "move.latency_s must be >= 0");
}

void MoveSampler::observe(double t, const std::array<Eigen::Vector3d, 2>& pos,
                          std::vector<HandSample>* out) {
  if (!history_.empty() && t < history_.back().t)
    throw std::invalid_argument("MoveSampler::observe: time went backwards");
  history_.push_back({t, pos});
  if (!started_) {
    started_ = true;
    t0_ = t;
  }
  // every sample due by now reports the delayed, interpolated position
  for (double ts = t0_ + tick_ / cfg_.rate_hz; ts <= t; ts = t0_ + (++tick_) / cfg_.rate_hz) {
    std::size_t i = 0;
    double w = 0;
    bracket(history_, ts - cfg_.latency_s, &i, &w);
    std::array<Eigen::Vector3d, 2> p = history_[i].pos;
    if (w > 0)
      for (int h = 0; h < 2; ++h) p[h] += w * (history_[i + 1].pos[h] - p[h]);
    HandSample s;
    s.t = ts;
    s.left = p[0] + gaussian3(rng_, cfg_.noise_m);
    s.right = p[1] + gaussian3(rng_, cfg_.noise_m);
    out->push_back(s);
  }
  trim(&history_, t0_ + tick_ / cfg_.rate_hz - cfg_.latency_s);
}

ImuSampler::ImuSampler(const ImuConfig& cfg, std::uint64_t seed)
    : cfg_(cfg), rng_(derive_seed(seed, kNoiseStream)) {
  require(cfg.rate_hz > 0, "imu.rate_hz must be > 0");
  require(cfg.accel_noise >= 0 && cfg.gyro_noise >= 0 && cfg.accel_bias_sd >= 0 &&
              cfg.gyro_bias_sd >= 0,
          "imu noise SDs must be >= 0");
  require(cfg.accel_counts_per_g > 0, "imu.accel_counts_per_g must be > 0");
  require(cfg.gyro_slow_range_dps > 0 && cfg.gyro_fast_range_dps >= cfg.gyro_slow_range_dps,
          "imu gyro ranges must satisfy 0 < slow <= fast");
  // per-run biases of both devices
  std::mt19937_64 cal(derive_seed(seed, kCalibrationStream));
  for (int h = 0; h < 2; ++h) {
    accel_bias_[h] = gaussian3(cal, cfg.accel_bias_sd);
    gyro_bias_[h] = gaussian3(cal, cfg.gyro_bias_sd);
  }
}

double ImuSampler::accel_quantum() const { return kGravity / cfg_.accel_counts_per_g; }

double ImuSampler::gyro_quantum(bool fast) const {
  const double range = fast ? cfg_.gyro_fast_range_dps : cfg_.gyro_slow_range_dps;
  return range / kGyroHalfCounts * M_PI / 180;
}

void ImuSampler::emit(double t, std::vector<ImuSample>* out) {
  const double qa = accel_quantum();
  const double slow_limit = cfg_.gyro_slow_range_dps * M_PI / 180;
  const double fast_limit = cfg_.gyro_fast_range_dps * M_PI / 180;
  for (int h = 0; h < 2; ++h) {
    const Eigen::Vector3d a = last_accel_[h] + accel_bias_[h] + gaussian3(rng_, cfg_.accel_noise);
    const Eigen::Vector3d g = last_gyro_[h] + gyro_bias_[h] + gaussian3(rng_, cfg_.gyro_noise);
    ImuSample s;
    s.t = t;
    s.hand = h;
    for (int k = 0; k < 3; ++k) {
      // accel: 10-bit counts around 0x200
      const double ca = std::clamp(std::round(a[k] / qa), double(kAccelMinCount), double(kAccelMaxCount));
      s.accel[k] = ca * qa;
      // gyro: slow range unless the rate exceeds it, then the coarser fast range, saturating
      const double gk = std::clamp(g[k], -fast_limit, fast_limit);
      const double qg = gyro_quantum(std::abs(gk) > slow_limit);
      s.gyro[k] = std::round(gk / qg) * qg;
    }
    out->push_back(s);
  }
}

void ImuSampler::observe(double t, const std::array<Eigen::Vector3d, 2>& accel,
                         const std::array<Eigen::Vector3d, 2>& gyro, std::vector<ImuSample>* out) {
  if (!started_) {
    started_ = true;
    t0_ = t;
  } else {
    if (t < last_t_) throw std::invalid_argument("ImuSampler::observe: time went backwards");
    // ticks between the previous step and this one read the previous step
    for (double ts = t0_ + tick_ / cfg_.rate_hz; ts < t; ts = t0_ + (++tick_) / cfg_.rate_hz)
      emit(ts, out);
  }
  last_t_ = t;
  last_accel_ = accel;
  last_gyro_ = gyro;
}

void ImuSampler::finish(std::vector<ImuSample>* out) {
  if (!started_) return;
  for (double ts = t0_ + tick_ / cfg_.rate_hz; ts <= last_t_; ts = t0_ + (++tick_) / cfg_.rate_hz)
    emit(ts, out);
}

KinectSampler::KinectSampler(const KinectConfig& cfg, const CameraPose& camera, std::uint64_t seed)
    : cfg_(cfg), rng_(derive_seed(seed, kNoiseStream)) {
  require(cfg.rate_hz > 0, "kinect.rate_hz must be > 0");
  require(cfg.noise_m >= 0 && cfg.latency_s >= 0, "kinect noise and latency must be >= 0");
  require(cfg.crouch_drop_fraction > 0 && cfg.crouch_drop_fraction < 1,
          "kinect.crouch_drop_fraction must be in (0, 1)");
  require(cfg.focal_px > 0 && cfg.torso_radius_m > 0 && cfg.limb_radius_m > 0,
          "kinect camera focal length and occluder radii must be > 0");
  const Eigen::Vector3d view = camera.look_at - camera.position;
  require(view.norm() > 1e-9, "camera position and look_at coincide");
  // camera frame: x right, y down, z forward (optical axis)
  cam_pos_ = camera.position;
  cam_forward_ = view.normalized();
  Eigen::Vector3d right = cam_forward_.cross(Eigen::Vector3d::UnitZ());
  if (right.norm() < 1e-6) right = cam_forward_.cross(Eigen::Vector3d::UnitX());
  cam_right_ = right.normalized();
  cam_down_ = cam_forward_.cross(cam_right_);
}

Eigen::Vector3d KinectSampler::project(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d d = p - cam_pos_;
  const double z = d.dot(cam_forward_);
  return {cfg_.focal_px * d.dot(cam_right_) / z, cfg_.focal_px * d.dot(cam_down_) / z, z};
}

void KinectSampler::apply_crouch(const Joints& ideal, SkeletonSample* s) const {
  using J = SkeletonJoint;
  const int kHipL = static_cast<int>(J::kLHip), kHipR = static_cast<int>(J::kRHip);
  const double hip = 0.5 * (ideal[kHipL].z() + ideal[kHipR].z());
  if (hip >= (1 - cfg_.crouch_drop_fraction) * standing_hip_height()) return;
  // the tracker loses the legs and folds them toward the torso
  const Eigen::Vector3d torso = ideal[static_cast<int>(J::kTorso)];
  for (J j : {J::kLHip, J::kRHip, J::kLKnee, J::kRKnee, J::kLFoot, J::kRFoot}) {
    const int k = static_cast<int>(j);
    s->pos[k] = ideal[k] + cfg_.crouch_pull * (torso - ideal[k]);
    s->confidence[k] = 0;
  }
}

void KinectSampler::apply_overlap(const Joints& ideal, SkeletonSample* s) const {
  using J = SkeletonJoint;
  auto at = [&](J j) { return ideal[static_cast<int>(j)]; };
  const Eigen::Vector3d mid_hip = 0.5 * (at(J::kLHip) + at(J::kRHip));
  struct Segment {
    Eigen::Vector3d a, b;
    double radius;
  };
  const Segment torso_upper{at(J::kNeck), at(J::kTorso), cfg_.torso_radius_m};
  const Segment torso_lower{at(J::kTorso), mid_hip, cfg_.torso_radius_m};
  const std::array<Segment, 2> left_arm{{{at(J::kLShoulder), at(J::kLElbow), cfg_.limb_radius_m},
                                         {at(J::kLElbow), at(J::kLHand), cfg_.limb_radius_m}}};
  const std::array<Segment, 2> right_arm{{{at(J::kRShoulder), at(J::kRElbow), cfg_.limb_radius_m},
                                          {at(J::kRElbow), at(J::kRHand), cfg_.limb_radius_m}}};
  struct Check {
    J joint;
    const std::array<Segment, 2>* other_arm;
  };
  for (const Check& c : {Check{J::kLElbow, &right_arm}, Check{J::kLHand, &right_arm},
                         Check{J::kRElbow, &left_arm}, Check{J::kRHand, &left_arm}}) {
    const int k = static_cast<int>(c.joint);
    const Eigen::Vector3d pj = project(ideal[k]);
    if (pj.z() <= 0) continue;
    // the nearest occluder that covers the joint in the image
    double occluder_depth = 0;
    bool hit = false;
    for (const Segment* seg : {&torso_upper, &torso_lower, &(*c.other_arm)[0], &(*c.other_arm)[1]}) {
      const Eigen::Vector3d pa = project(seg->a), pb = project(seg->b);
      if (pa.z() <= 0 || pb.z() <= 0) continue;
      const double u = closest_on_segment(pa.head<2>(), pb.head<2>(), pj.head<2>());
      const Eigen::Vector3d po = pa + u * (pb - pa);
      const double image_dist = (pj.head<2>() - po.head<2>()).norm();
      if (image_dist >= cfg_.focal_px * seg->radius / po.z()) continue;
      // hidden behind the occluder, or too close in front of it to be told apart in depth
      if (pj.z() < po.z() - cfg_.overlap_merge_depth_m) continue;
      if (!hit || po.z() < occluder_depth) occluder_depth = po.z();
      hit = true;
    }
    if (!hit) continue;
    // the depth camera sees the occluder's surface along the joint's ray
    s->pos[k] = cam_pos_ + (ideal[k] - cam_pos_) * (occluder_depth / pj.z());
    s->confidence[k] = std::min(s->confidence[k], kOverlapConfidence);
  }
}

void KinectSampler::observe(double t, const Joints& joints, std::vector<SkeletonSample>* out) {
  if (!history_.empty() && t < history_.back().t)
    throw std::invalid_argument("KinectSampler::observe: time went backwards");
  history_.push_back({t, joints});
  if (!started_) {
    started_ = true;
    t0_ = t;
  }
  // standing hip height from the first steps
  if (t <= t0_ + kStandingWindowS) {
    stand_sum_ += 0.5 * (joints[static_cast<int>(SkeletonJoint::kLHip)].z() +
                         joints[static_cast<int>(SkeletonJoint::kRHip)].z());
    ++stand_count_;
  }
  for (double ts = t0_ + tick_ / cfg_.rate_hz; ts <= t; ts = t0_ + (++tick_) / cfg_.rate_hz) {
    // delayed, interpolated ideal skeleton
    std::size_t i = 0;
    double w = 0;
    bracket(history_, ts - cfg_.latency_s, &i, &w);
    Joints ideal = history_[i].joints;
    if (w > 0)
      for (int k = 0; k < kNumSkeletonJoints; ++k)
        ideal[k] += w * (history_[i + 1].joints[k] - ideal[k]);
    SkeletonSample s;
    s.t = ts;
    s.pos = ideal;
    s.confidence.fill(1.0);
    if (cfg_.crouch_failure) apply_crouch(ideal, &s);
    if (cfg_.overlap_failure) apply_overlap(ideal, &s);
    for (int k = 0; k < kNumSkeletonJoints; ++k) s.pos[k] += gaussian3(rng_, cfg_.noise_m);
    out->push_back(s);
  }
  trim(&history_, t0_ + tick_ / cfg_.rate_hz - cfg_.latency_s);
}

SensorRig::SensorRig(const SensorConfig& cfg, const CameraPose& camera, std::uint64_t seed)
    : boards_{BoardSampler(cfg.boards, 0, derive_seed(seed, kBoardStream0)),
              BoardSampler(cfg.boards, 1, derive_seed(seed, kBoardStream0 + 1))} {
  if (cfg.move.enabled) move_.emplace(cfg.move, derive_seed(seed, kMoveStream));
  if (cfg.imu.enabled) imu_.emplace(cfg.imu, derive_seed(seed, kImuStream));
  if (cfg.kinect.enabled) kinect_.emplace(cfg.kinect, camera, derive_seed(seed, kKinectStream));
  board_scratch_.reserve(16);
}

void SensorRig::append_boards(Session* out) {
  // both boards' reports of this step, merged in time order after everything before
  std::stable_sort(board_scratch_.begin(), board_scratch_.end(),
                   [](const BoardSample& a, const BoardSample& b) { return a.t < b.t; });
  out->boards.insert(out->boards.end(), board_scratch_.begin(), board_scratch_.end());
  board_scratch_.clear();
}

void SensorRig::observe(const IdealSensorFrame& f, Session* out) {
  for (int b = 0; b < kNumBoards; ++b) boards_[b].observe(f.t, f.corner_load[b], &board_scratch_);
  append_boards(out);
  if (move_) move_->observe(f.t, f.move_pos, &out->hands);
  if (imu_) imu_->observe(f.t, f.imu_accel, f.imu_gyro, &out->imu);
  if (kinect_) kinect_->observe(f.t, f.skeleton, &out->skeleton);
}

void SensorRig::finish(Session* out) {
  for (int b = 0; b < kNumBoards; ++b) boards_[b].finish(&board_scratch_);
  append_boards(out);
  if (imu_) imu_->finish(&out->imu);
}

}  // namespace forcecap
