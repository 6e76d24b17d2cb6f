#include "recon/arms/kinect_alone.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "recon/ik/lm_step.h"

namespace forcecap {

namespace {

// clamps every limited hinge or slide of q into its range
void clamp_to_limits(const BodyModel& body, Eigen::Ref<Eigen::VectorXd> q) {
  const mjModel* m = body.model();
  for (int j = 0; j < m->njnt; ++j) {
    const bool scalar = m->jnt_type[j] == mjJNT_HINGE || m->jnt_type[j] == mjJNT_SLIDE;
    if (!scalar || m->jnt_limited[j] == 0) continue;
    const int a = m->jnt_qposadr[j];
    q(a) = std::clamp(q(a), m->jnt_range[2 * j], m->jnt_range[2 * j + 1]);
  }
}

}  // namespace

SkeletonFitModel::SkeletonFitModel(const BodyModel& body, const SkeletonFitOptions& options)
    : body_(body), options_(options) {
  if (options.iterations < 1 || options.initial_iterations < 1 || options.max_retries < 0) {
    throw std::invalid_argument("SkeletonFit: iteration counts must be at least 1");
  }
  if (!(options.joint_weight >= 0) || !(options.previous_weight >= 0) ||
      !(options.initial_damping > 0)) {
    throw std::invalid_argument(
        "SkeletonFit: weights must be non-negative and the damping positive");
  }
  const auto& names = skeleton_joint_names();
  for (int j = 0; j < kNumSkeletonJoints; ++j) {
    sites_[j] = body.site((std::string("kin_") + names[j]).c_str());
  }
  lm_.max_retries = options.max_retries;
  lm_.min_damping = 1e-9;
  lm_.require_factorization = true;
}

SkeletonFit::SkeletonFit(const SkeletonFitModel& model) : data_(model.body()) {
  const BodyModel& body = model.body();
  for (int j = 0; j < kNumSkeletonJoints; ++j) targets_[j].setZero();
  weights_.fill(0.0);
  const int nq = body.nq();
  const int nv = body.nv();
  q_ = Eigen::VectorXd::Zero(nq);
  const int root = body.qpos_index("root");
  q_(root + 2) = body.humanoid().standing_root_height;
  q_(root + 3) = 1.0;
  q_prev_ = q_;
  trial_ = q_;
  difference_ = Eigen::VectorXd::Zero(nv);
  gradient_ = Eigen::VectorXd::Zero(nv);
  hessian_ = Eigen::MatrixXd::Zero(nv, nv);
  lm_.resize(nv);
  jacp_ = Jacobian3::Zero(3, nv);
}

void SkeletonFit::reset(const SkeletonFitModel& model,
                        const Eigen::Ref<const Eigen::VectorXd>& qpos) {
  if (qpos.size() != model.body().nq()) {
    throw std::invalid_argument("SkeletonFit::reset: qpos has size " +
                                std::to_string(qpos.size()) + ", the model has nq " +
                                std::to_string(model.body().nq()));
  }
  q_ = qpos;
  first_ = true;
}

double SkeletonFit::evaluate(const SkeletonFitModel& model,
                             const Eigen::Ref<const Eigen::VectorXd>& q) {
  const BodyModel& body = model.body();
  set_state(body, data_, q);
  double cost = 0;
  for (int j = 0; j < kNumSkeletonJoints; ++j) {
    if (weights_[j] == 0) continue;
    const Eigen::Vector3d error = site_position(body, data_, model.site(j)) - targets_[j];
    cost += weights_[j] * weights_[j] * error.squaredNorm();
  }
  qpos_difference(body, q, q_prev_, difference_);
  const double wp = model.options().previous_weight;
  return cost + wp * wp * difference_.squaredNorm();
}

double SkeletonFit::fit(const SkeletonFitModel& model, const SkeletonSample& sample) {
  const BodyModel& body = model.body();
  const SkeletonFitOptions& options = model.options();
  // per-joint weights: confidence scales the pull, a lost or non-finite joint pulls nothing
  double weight_sum = 0;
  for (int j = 0; j < kNumSkeletonJoints; ++j) {
    const double c = sample.confidence[j];
    const bool usable = std::isfinite(c) && c > 0 && sample.pos[j].allFinite();
    weights_[j] = usable ? options.joint_weight * std::min(c, 1.0) : 0.0;
    targets_[j] = usable ? sample.pos[j] : Eigen::Vector3d::Zero();
    weight_sum += usable ? std::min(c, 1.0) : 0.0;
  }
  q_prev_ = q_;
  const int iterations = first_ ? options.initial_iterations : options.iterations;
  first_ = false;
  const double wp2 = options.previous_weight * options.previous_weight;

  double damping = options.initial_damping;
  double cost = evaluate(model, q_);
  for (int iteration = 0; iteration < iterations; ++iteration) {
    // normal equations at q_ (evaluate left the state there)
    hessian_.setZero();
    gradient_.setZero();
    for (int j = 0; j < kNumSkeletonJoints; ++j) {
      if (weights_[j] == 0) continue;
      site_jacobian(body, data_, model.site(j), jacp_);
      const Eigen::Vector3d error = site_position(body, data_, model.site(j)) - targets_[j];
      const double w2 = weights_[j] * weights_[j];
      hessian_.noalias() += w2 * (jacp_.transpose() * jacp_);
      gradient_.noalias() += w2 * (jacp_.transpose() * error);
    }
    // regularizer toward the previous frame, identity Jacobian in the tangent space
    hessian_.diagonal().array() += wp2;
    gradient_.noalias() += wp2 * difference_;

    // marquardt-damped step, damping raised until the cost drops
    const bool accepted = lm_step(
        hessian_, gradient_, model.lm(), lm_, damping, cost,
        [&](const Eigen::VectorXd& step) {
          trial_ = q_;
          qpos_integrate(body, trial_, step);
          clamp_to_limits(body, trial_);
          return evaluate(model, trial_);
        },
        [&] { q_ = trial_; });
    // no step lowers the cost any more: leave the state at the best pose
    if (!accepted) {
      cost = evaluate(model, q_);
      break;
    }
  }

  // confidence-weighted rms joint distance at the final pose
  if (weight_sum == 0) return 0.0;
  double sum = 0;
  for (int j = 0; j < kNumSkeletonJoints; ++j) {
    if (weights_[j] == 0) continue;
    const double c = weights_[j] / options.joint_weight;
    sum += c * (site_position(body, data_, model.site(j)) - targets_[j]).squaredNorm();
  }
  return std::sqrt(sum / weight_sum);
}

KinectAlone::KinectAlone(const SkeletonFitModel& model, double rate_hz)
    : rate_hz_(rate_hz),
      fit_(model),
      data_(model.body()),
      lfoot_(model.body().site("lfoot")),
      rfoot_(model.body().site("rfoot")),
      standing_(fit_.qpos()),
      previous_(fit_.qpos()),
      qvel_(Eigen::VectorXd::Zero(model.body().nv())) {
  if (!(rate_hz > 0) || !std::isfinite(rate_hz)) {
    throw std::invalid_argument("KinectAlone: rate_hz must be positive, got " +
                                std::to_string(rate_hz));
  }
  out_.qpos = standing_;
}

void KinectAlone::reset(const SkeletonFitModel& model) {
  fit_.reset(model, standing_);
  previous_ = standing_;
  qvel_.setZero();
  first_ = true;
}

const PoseRecord& KinectAlone::step(const SkeletonFitModel& model, double t,
                                    const SkeletonSample& sample) {
  const BodyModel& body = model.body();
  fit_.fit(model, sample);
  const Eigen::VectorXd& q = fit_.qpos();
  if (!first_) {
    qpos_difference(body, q, previous_, qvel_);
    qvel_ *= rate_hz_;
  }
  first_ = false;
  set_state(body, data_, q, qvel_);
  out_.t = t;
  out_.qpos = q;
  out_.com = com(body, data_);
  out_.p = linear_momentum(body, data_);
  out_.l = angular_momentum(body, data_);
  out_.lfoot = site_position(body, data_, lfoot_);
  out_.rfoot = site_position(body, data_, rfoot_);
  const int lhand = static_cast<int>(SkeletonJoint::kLHand);
  const int rhand = static_cast<int>(SkeletonJoint::kRHand);
  const bool hands_lost = !(sample.confidence[lhand] > 0) && !(sample.confidence[rhand] > 0);
  out_.flags = hands_lost ? kPoseNoHands : kPoseOk;
  previous_ = q;
  return out_;
}

ReconstructResult reconstruct_kinect_alone(const Session& session, const Humanoid& humanoid,
                                           double rate_hz) {
  if (!(rate_hz > 0) || !std::isfinite(rate_hz)) {
    throw std::invalid_argument("reconstruct_kinect_alone: rate_hz must be positive, got " +
                                std::to_string(rate_hz));
  }
  if (session.skeleton.empty()) {
    throw ReconstructError("reconstruct_kinect_alone: session '" + session.meta.scenario +
                           "' has no skeleton samples");
  }
  const BodyModel model(humanoid);
  const SkeletonFitModel fit_model(model);
  KinectAlone stream(fit_model, rate_hz);
  const std::vector<SkeletonSample>& samples = session.skeleton;
  const double t0 = samples.front().t;
  const double t1 = samples.back().t;
  const double dt = 1.0 / rate_hz;
  // frame times t0 + k dt, the last within a microsecond tolerance of the last sample
  const long frames = static_cast<long>(std::floor((t1 - t0) * rate_hz + 1e-6)) + 1;

  ReconstructResult result;
  result.poses.reserve(static_cast<std::size_t>(frames));
  result.step_us.reserve(static_cast<std::size_t>(frames));
  std::size_t next = 0;
  for (long k = 0; k < frames; ++k) {
    const double t = t0 + static_cast<double>(k) * dt;
    const auto start = std::chrono::steady_clock::now();
    // latest sample at or before the frame time
    while (next + 1 < samples.size() && samples[next + 1].t <= t + 1e-9) ++next;
    const PoseRecord& pose = stream.step(fit_model, t, samples[next]);
    const auto end = std::chrono::steady_clock::now();
    result.step_us.push_back(
        static_cast<float>(std::chrono::duration<double, std::micro>(end - start).count()));
    result.poses.push_back(pose);
  }
  return result;
}

}  // namespace forcecap
