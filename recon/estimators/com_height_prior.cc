#include "recon/estimators/com_height_prior.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include <Eigen/Cholesky>
#include <nlohmann/json.hpp>

#include "recon/learn/cascor.h"

namespace forcecap {

namespace {

constexpr const char* kHeightPriorFormat = "forcecap.com_height_prior";
constexpr int kHeightPriorVersion = 3;

nlohmann::json array_json(const HeightFeatures& a) { return numbers_to_json(a.data(), a.size()); }

HeightFeatures json_array(const nlohmann::json& j, const char* key, const std::filesystem::path& file) {
  HeightFeatures out{};
  numbers_from_json(j, key, file, out.data(), out.size());
  return out;
}

}  // namespace

HeightFeatures height_prior_features(const Eigen::Vector3d& left, const Eigen::Vector3d& right,
                                     const Eigen::Vector2d& left_foot, const Eigen::Vector2d& right_foot,
                                     double subject_height_m) {
  if (!(subject_height_m > 0) || !std::isfinite(subject_height_m)) {
    throw std::invalid_argument("height_prior_features: the subject's height must be positive");
  }
  const double h = subject_height_m;
  const double inv = 1.0 / h;
  const Eigen::Vector2d feet_mid = 0.5 * (left_foot + right_foot);
  const Eigen::Vector2d across = left_foot - right_foot;
  const Eigen::Vector2d lateral = across.norm() > 1e-3 ? Eigen::Vector2d(across.normalized()) : Eigen::Vector2d::Zero();
  const double arm = kHeightPriorArmLength * h;
  const auto shoulder_height = [&](const Eigen::Vector3d& hand, double side) {
    const Eigen::Vector2d shoulder = feet_mid + side * kHeightPriorShoulderHalfWidth * h * lateral;
    const double e = (hand.head<2>() - shoulder).norm();
    return hand.z() + std::sqrt(std::max(0.0, arm * arm - e * e));
  };
  const double s_l = shoulder_height(left, 1.0) * inv;
  const double s_r = shoulder_height(right, -1.0) * inv;
  const double lo = std::min(left.z(), right.z()) * inv;
  const double hi = std::max(left.z(), right.z()) * inv;
  const double reach = ((left.head<2>() - feet_mid).norm() + (right.head<2>() - feet_mid).norm()) * inv;
  const double spread = (left.head<2>() - right.head<2>()).norm() * inv;
  const std::array<double, kHeightPriorBase> b = {lo, hi, lo * lo, reach, spread, std::min(s_l, s_r),
                                                  std::max(s_l, s_r)};
  HeightFeatures f{};
  std::size_t k = 0;
  f[k++] = 1.0;
  for (const double v : b) f[k++] = v;
  for (std::size_t i = 0; i < b.size(); ++i)
    for (std::size_t j = i; j < b.size(); ++j) f[k++] = b[i] * b[j];
  return f;
}

double HeightPrior::predict(const HeightFeatures& f, double subject_height_m) const {
  double y = 0;
  for (std::size_t i = 0; i < f.size(); ++i) y += weight[i] * std::clamp(f[i], feature_min[i], feature_max[i]);
  return y * subject_height_m;
}

HeightPrior fit_height_prior(const std::vector<HeightFeatures>& features,
                             const std::vector<double>& targets, double ridge) {
  if (features.size() != targets.size()) {
    throw std::invalid_argument("fit_height_prior: " + std::to_string(features.size()) + " feature rows but " +
                                std::to_string(targets.size()) + " targets");
  }
  if (features.size() < static_cast<std::size_t>(kHeightPriorFeatures)) {
    throw std::invalid_argument("fit_height_prior: " + std::to_string(features.size()) +
                                " rows, fewer than the " + std::to_string(kHeightPriorFeatures) + " features");
  }
  if (!(ridge >= 0) || !std::isfinite(ridge)) throw std::invalid_argument("fit_height_prior: ridge must be >= 0");
  constexpr int k = kHeightPriorFeatures;
  HeightPrior prior;
  prior.feature_min.fill(std::numeric_limits<double>::infinity());
  prior.feature_max.fill(-std::numeric_limits<double>::infinity());
  Eigen::Matrix<double, k, k> a = Eigen::Matrix<double, k, k>::Zero();
  Eigen::Matrix<double, k, 1> b = Eigen::Matrix<double, k, 1>::Zero();
  for (std::size_t r = 0; r < features.size(); ++r) {
    Eigen::Matrix<double, k, 1> x;
    for (int i = 0; i < k; ++i) x(i) = features[r][static_cast<std::size_t>(i)];
    if (!x.allFinite() || !std::isfinite(targets[r])) {
      throw std::invalid_argument("fit_height_prior: row " + std::to_string(r) + " is not finite");
    }
    for (int i = 0; i < k; ++i) {
      prior.feature_min[static_cast<std::size_t>(i)] = std::min(prior.feature_min[static_cast<std::size_t>(i)], x(i));
      prior.feature_max[static_cast<std::size_t>(i)] = std::max(prior.feature_max[static_cast<std::size_t>(i)], x(i));
    }
    a += x * x.transpose();
    b += x * targets[r];
  }
  const double n = static_cast<double>(features.size());
  // the intercept (feature 0) is not shrunk; a tiny floor keeps a constant feature solvable
  for (int i = 1; i < k; ++i) a(i, i) += ridge * n + 1e-12 * n;
  const Eigen::Matrix<double, k, 1> w = a.ldlt().solve(b);
  if (!w.allFinite()) throw std::invalid_argument("fit_height_prior: the normal equations are singular");
  for (int i = 0; i < k; ++i) prior.weight[static_cast<std::size_t>(i)] = w(i);
  double sq = 0;
  for (std::size_t r = 0; r < features.size(); ++r) {
    double y = 0;
    for (int i = 0; i < k; ++i) y += w(i) * features[r][static_cast<std::size_t>(i)];
    sq += (y - targets[r]) * (y - targets[r]);
  }
  prior.residual_rms = std::sqrt(sq / n);
  prior.ridge = ridge;
  prior.rows = static_cast<long>(features.size());
  return prior;
}

std::string height_prior_checksum(const HeightPrior& prior) {
  WeightHasher h;
  h.add(static_cast<std::int64_t>(kHeightPriorFeatures));
  for (const double v : prior.weight) h.add(v);
  for (const double v : prior.feature_min) h.add(v);
  for (const double v : prior.feature_max) h.add(v);
  h.add(prior.residual_rms);
  h.add(prior.ridge);
  h.add(static_cast<std::int64_t>(prior.rows));
  return h.hex();
}

void save_height_prior(const HeightPrior& prior, const std::filesystem::path& file) {
  nlohmann::json j;
  j["format"] = kHeightPriorFormat;
  j["version"] = kHeightPriorVersion;
  j["description"] = prior.description;
  j["weight"] = array_json(prior.weight);
  j["feature_min"] = array_json(prior.feature_min);
  j["feature_max"] = array_json(prior.feature_max);
  j["residual_rms"] = prior.residual_rms;
  j["ridge"] = prior.ridge;
  j["rows"] = prior.rows;
  j["checksum"] = height_prior_checksum(prior);
  write_model_json(j, file);
}

HeightPrior load_height_prior(const std::filesystem::path& file) {
  const nlohmann::json j = read_model_json(file);
  HeightPrior prior;
  try {
    if (!j.is_object() || j.value("format", "") != kHeightPriorFormat) {
      throw ModelFileError(file, std::string("not a COM height prior file (format must be '") +
                                     kHeightPriorFormat + "')");
    }
    const int version = j.at("version").get<int>();
    if (version == 1) {
      throw ModelFileError(file, "version 1 holds the six-feature prior of session 3; the pipeline now takes " +
                                     std::to_string(kHeightPriorFeatures) + " features: retrain with forcecap train");
    }
    if (version == 2) {
      throw ModelFileError(file, "version 2 holds the linear eight-feature prior of session 4's first version; the "
                                 "pipeline now takes " + std::to_string(kHeightPriorFeatures) +
                                     " (quadratic) features: retrain with forcecap train");
    }
    if (version != kHeightPriorVersion) throw ModelFileError(file, "unsupported version " + j.at("version").dump());
    prior.description = j.at("description").get<std::string>();
    prior.weight = json_array(j, "weight", file);
    prior.feature_min = json_array(j, "feature_min", file);
    prior.feature_max = json_array(j, "feature_max", file);
    prior.residual_rms = j.at("residual_rms").get<double>();
    prior.ridge = j.at("ridge").get<double>();
    prior.rows = j.at("rows").get<long>();
    if (prior.rows < kHeightPriorFeatures) throw ModelFileError(file, "'rows' must be at least the feature count");
    for (int i = 0; i < kHeightPriorFeatures; ++i) {
      if (prior.feature_min[static_cast<std::size_t>(i)] > prior.feature_max[static_cast<std::size_t>(i)])
        throw ModelFileError(file, "feature " + std::to_string(i) + ": 'feature_min' above 'feature_max'");
    }
    if (j.at("checksum").get<std::string>() != height_prior_checksum(prior))
      throw ModelFileError(file, "checksum mismatch (the file was edited or truncated)");
  } catch (const nlohmann::json::exception& e) {
    throw ModelFileError(file, std::string("malformed COM height prior: ") + e.what());
  }
  return prior;
}

HeightTargetData::HeightTargetData(const BodyModel& body, const Eigen::VectorXd& initial_pose)
    : rest_pose(initial_pose), rest_data(body) {
  set_state(body, rest_data, rest_pose);
}

HeightTargetModel::HeightTargetModel(const BodyModel& body, const Eigen::VectorXd& initial_pose,
                                     const HeightTargetOptions& options, std::optional<HeightPrior> prior,
                                     double standing_height_m, double subject_height_m,
                                     const std::array<Eigen::Vector2d, 2>& feet)
    : options_(options),
      standing_height_m_(standing_height_m),
      subject_height_m_(subject_height_m),
      feet_(feet) {
  if (prior && !prior->empty()) prior_ = std::move(prior);
  for (int hand = 0; hand < 2; ++hand) {
    for (int j = 0; j < kArmJoints; ++j) {
      arm_qpos_[static_cast<std::size_t>(kArmJoints * hand + j)] =
          body.qpos_index(arm_joint_names(hand)[static_cast<std::size_t>(j)]);
    }
  }
  BodyData data(body);
  set_state(body, data, initial_pose);
  tpose_com_z_ = com(body, data).z();
  const std::array<const char*, 2> shoulder = {"kin_lshoulder", "kin_rshoulder"};
  const std::array<const char*, 2> sphere = {"lhand_move", "rhand_move"};
  double shoulder_z = 0;
  for (std::size_t h = 0; h < 2; ++h) {
    const Eigen::Vector3d s = site_position(body, data, body.site(shoulder[h]));
    reach_[h] = (site_position(body, data, body.site(sphere[h])) - s).norm();
    shoulder_z += 0.5 * s.z();
  }
  shoulder_over_com_ = shoulder_z - tpose_com_z_;
}

HeightTarget HeightTargetModel::step(const BodyModel& body, HeightTargetData& data,
                                     const Eigen::Vector3d* left_hand, const Eigen::Vector3d* right_hand,
                                     const Eigen::VectorXd& last_pose) const {
  const HeightTargetOptions& o = options_;
  const bool hands = left_hand != nullptr && right_hand != nullptr;
  const bool use_prior = o.use_prior && prior_ && hands;
  // the standing height with the IK's arms: the target without the prior, and the upper bound
  const bool need_arms = o.bounds || (!use_prior && o.arm_rest_height);
  const double arms = need_arms ? arms_standing_height(body, data, last_pose) : standing_height_m_;
  HeightTarget t;
  if (use_prior) {
    const HeightFeatures f = height_prior_features(*left_hand, *right_hand, feet_[0], feet_[1], subject_height_m_);
    t = {prior_->predict(f, subject_height_m_), o.prior_leak_s, o.prior_velocity_leak_s};
  } else {
    t = {o.arm_rest_height ? arms : standing_height_m_, o.leak_s, o.velocity_leak_s};
  }
  if (o.bounds) {
    t.upper_m = arms + o.upper_margin_m;
    if (hands) t.lower_m = std::min(reach_lower_bound(*left_hand, *right_hand, arms) - o.lower_margin_m, t.upper_m);
    t.height_m = std::clamp(t.height_m, t.lower_m, t.upper_m);
  }
  return t;
}

double HeightTargetModel::reach_lower_bound(const Eigen::Vector3d& left, const Eigen::Vector3d& right,
                                            double rest_m) const {
  // each shoulder is at least as high as its hand minus the straight arm; the COM drops at most as
  // far as the shoulders below their standing height (a squat or a bow lowers the trunk more than
  // the legs), so it stands at least rest_m minus the shoulders' drop
  const double shoulder_min = std::max(left.z() - reach_[0], right.z() - reach_[1]);
  const double shoulder_standing = standing_height_m_ + shoulder_over_com_;
  return rest_m - (shoulder_standing - shoulder_min);
}

double HeightTargetModel::arms_standing_height(const BodyModel& body, HeightTargetData& data,
                                               const Eigen::VectorXd& last_pose) const {
  for (const int i : arm_qpos_) data.rest_pose(i) = last_pose(i);
  set_state(body, data.rest_data, data.rest_pose);
  return standing_height_m_ + com(body, data.rest_data).z() - tpose_com_z_;
}

}  // namespace forcecap
