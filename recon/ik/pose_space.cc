#include "recon/ik/pose_space.h"

#include <cmath>
#include <stdexcept>

#include <Eigen/SVD>

#include "recon/learn/cascor.h"

namespace forcecap {

namespace {

constexpr const char* kPoseSpaceFormat = "forcecap.pose_space";
constexpr int kPoseSpaceVersion = 1;

nlohmann::json vector_json(const Eigen::VectorXd& v) {
  return nlohmann::json(std::vector<double>(v.data(), v.data() + v.size()));
}

Eigen::VectorXd json_vector(const nlohmann::json& j, const std::string& key, Eigen::Index size,
                            const std::filesystem::path& file) {
  const auto values = j.get<std::vector<double>>();
  if (static_cast<Eigen::Index>(values.size()) != size)
    throw ModelFileError(file, "'" + key + "' has " + std::to_string(values.size()) +
                                   " values, expected " + std::to_string(size));
  Eigen::VectorXd v(size);
  for (Eigen::Index i = 0; i < size; ++i) {
    v(i) = values[static_cast<std::size_t>(i)];
    if (!std::isfinite(v(i))) throw ModelFileError(file, "'" + key + "' holds a non-finite value");
  }
  return v;
}

}  // namespace

PoseSpace fit_pose_space(const Eigen::MatrixXd& poses, const std::vector<std::string>& joint_names,
                         const PoseSpaceOptions& options) {
  if (poses.rows() < 2) throw std::invalid_argument("fit_pose_space: fewer than 2 example poses");
  if (poses.cols() < 1 || static_cast<Eigen::Index>(joint_names.size()) != poses.cols())
    throw std::invalid_argument("fit_pose_space: joint_names must name every column");
  if (!poses.allFinite()) throw std::invalid_argument("fit_pose_space: non-finite example pose");
  if (!(options.variance_fraction > 0 && options.variance_fraction <= 1) ||
      options.max_components < 0)
    throw std::invalid_argument("fit_pose_space: variance_fraction must be in (0, 1], "
                                "max_components >= 0");

  PoseSpace space;
  space.joint_names = joint_names;
  space.description = options.description;
  space.mean = poses.colwise().mean().transpose();

  // principal axes: right singular vectors of the centred examples
  const Eigen::MatrixXd centred = poses.rowwise() - space.mean.transpose();
  const Eigen::BDCSVD<Eigen::MatrixXd> svd(centred, Eigen::ComputeThinV);
  const Eigen::VectorXd sv2 = svd.singularValues().cwiseAbs2();
  const double total = sv2.sum();
  space.explained = total > 0 ? Eigen::VectorXd(sv2 / total)
                              : Eigen::VectorXd(Eigen::VectorXd::Zero(sv2.size()));
  if (total <= 0) space.explained(0) = 1.0;

  // fewest components reaching the fraction, then the cap
  int kept = 0;
  double reached = 0;
  while (kept < space.explained.size() && reached < options.variance_fraction * (1 - 1e-12)) {
    reached += space.explained(kept);
    ++kept;
  }
  kept = std::max(kept, 1);
  if (options.max_components > 0) kept = std::min(kept, options.max_components);

  // components with a deterministic sign: the largest-magnitude entry is positive
  space.components = svd.matrixV().leftCols(kept);
  for (int c = 0; c < kept; ++c) {
    Eigen::Index arg = 0;
    space.components.col(c).cwiseAbs().maxCoeff(&arg);
    if (space.components(arg, c) < 0) space.components.col(c) *= -1;
  }
  space.variance = sv2.head(kept) / static_cast<double>(poses.rows() - 1);
  return space;
}

void pose_project(const PoseSpace& space, const Eigen::Ref<const Eigen::VectorXd>& q,
                  Eigen::Ref<Eigen::VectorXd> z) {
  for (int c = 0; c < space.n_kept(); ++c) {
    double s = 0;
    for (int i = 0; i < space.n_dof(); ++i) s += space.components(i, c) * (q(i) - space.mean(i));
    z(c) = s;
  }
}

void pose_reconstruct(const PoseSpace& space, const Eigen::Ref<const Eigen::VectorXd>& z,
                      Eigen::Ref<Eigen::VectorXd> q) {
  q = space.mean;
  q.noalias() += space.components * z;
}

void project_pose_onto_space(const PoseSpace& space, const std::vector<int>& qpos, Eigen::Ref<Eigen::VectorXd> q,
                             Eigen::Ref<Eigen::VectorXd> hinges, Eigen::Ref<Eigen::VectorXd> z) {
  for (std::size_t j = 0; j < qpos.size(); ++j) hinges(static_cast<Eigen::Index>(j)) = q(qpos[j]);
  pose_project(space, hinges, z);
  pose_reconstruct(space, z, hinges);
  for (std::size_t j = 0; j < qpos.size(); ++j) q(qpos[j]) = hinges(static_cast<Eigen::Index>(j));
}

std::string pose_space_checksum(const PoseSpace& space) {
  WeightHasher h;
  h.add(static_cast<std::int64_t>(space.n_dof()));
  h.add(static_cast<std::int64_t>(space.n_kept()));
  h.add(space.mean);
  h.add(space.components);
  h.add(space.variance);
  h.add(space.explained);
  return h.hex();
}

nlohmann::json pose_space_to_json(const PoseSpace& space) {
  nlohmann::json j;
  j["format"] = kPoseSpaceFormat;
  j["version"] = kPoseSpaceVersion;
  j["description"] = space.description;
  j["joint_names"] = space.joint_names;
  j["mean"] = vector_json(space.mean);
  j["components"] = nlohmann::json::array();
  for (int c = 0; c < space.n_kept(); ++c) j["components"].push_back(vector_json(space.components.col(c)));
  j["variance"] = vector_json(space.variance);
  j["explained"] = vector_json(space.explained);
  j["checksum"] = pose_space_checksum(space);
  return j;
}

PoseSpace pose_space_from_json(const nlohmann::json& j, const std::filesystem::path& file) {
  PoseSpace space;
  try {
    if (!j.is_object() || j.value("format", "") != kPoseSpaceFormat)
      throw ModelFileError(file, std::string("not a pose space file (format must be '") +
                                     kPoseSpaceFormat + "')");
    if (j.at("version").get<int>() != kPoseSpaceVersion)
      throw ModelFileError(file, "unsupported version " + j.at("version").dump());
    space.description = j.at("description").get<std::string>();
    space.joint_names = j.at("joint_names").get<std::vector<std::string>>();
    const auto n_dof = static_cast<Eigen::Index>(space.joint_names.size());
    if (n_dof < 1) throw ModelFileError(file, "no joint names");
    space.mean = json_vector(j.at("mean"), "mean", n_dof, file);
    const nlohmann::json& comps = j.at("components");
    if (!comps.is_array() || comps.empty() || static_cast<Eigen::Index>(comps.size()) > n_dof)
      throw ModelFileError(file, "'components' must hold 1 to n_dof vectors");
    space.components.resize(n_dof, static_cast<Eigen::Index>(comps.size()));
    for (std::size_t c = 0; c < comps.size(); ++c)
      space.components.col(static_cast<Eigen::Index>(c)) =
          json_vector(comps[c], "components", n_dof, file);
    space.variance = json_vector(j.at("variance"), "variance", space.n_kept(), file);
    const auto n_explained = static_cast<Eigen::Index>(j.at("explained").size());
    if (n_explained < space.n_kept()) throw ModelFileError(file, "'explained' is too short");
    space.explained = json_vector(j.at("explained"), "explained", n_explained, file);
    const std::string stored = j.at("checksum").get<std::string>();
    const std::string computed = pose_space_checksum(space);
    if (stored != computed)
      throw ModelFileError(file, "checksum mismatch: file says " + stored + ", numbers give " + computed);
  } catch (const nlohmann::json::exception& e) {
    throw ModelFileError(file, std::string("malformed pose space: ") + e.what());
  }
  return space;
}

void save_pose_space(const PoseSpace& space, const std::filesystem::path& file) {
  write_model_json(pose_space_to_json(space), file);
}

PoseSpace load_pose_space(const std::filesystem::path& file) {
  return pose_space_from_json(read_model_json(file), file);
}

}  // namespace forcecap
