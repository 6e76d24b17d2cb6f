// PCA pose space (paper section 6): the mean and principal components of example poses, so that
// the IK searches a few coordinates z instead of every joint angle. Details: docs/learning.md.
//
// Rows of the example matrix are frames, columns the humanoid's hinge-joint angles (rad), in the
// order of joint_names. The root (free joint: position and orientation) is excluded: it is set by
// the COM and the feet, not by the pose's style, and a quaternion is not a vector space.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace forcecap {

// The fitted space; constant once built. q = mean + components * z.
struct PoseSpace {
  std::vector<std::string> joint_names;  // one per column of the examples
  Eigen::VectorXd mean;                  // n_dof
  Eigen::MatrixXd components;            // n_dof x n_kept, orthonormal columns, by variance
  Eigen::VectorXd variance;              // n_kept: sample variance (1/(n-1)) along each component
  Eigen::VectorXd explained;             // every component's share of the total variance; sums to 1
  std::string description;               // example set and options; no date

  int n_dof() const { return static_cast<int>(mean.size()); }
  int n_kept() const { return static_cast<int>(components.cols()); }
};

struct PoseSpaceOptions {
  double variance_fraction = 0.99;  // keep the fewest components whose shares reach this
  int max_components = 0;           // cap on the kept count; 0 means no cap
  std::string description;
};

// Fits the space to example poses (rows = frames) by a singular value decomposition of the centred
// matrix. Throws std::invalid_argument on fewer than 2 rows, a names/columns mismatch, non-finite
// values or a bad option.
PoseSpace fit_pose_space(const Eigen::MatrixXd& poses, const std::vector<std::string>& joint_names,
                         const PoseSpaceOptions& options = {});

// z = components^T (q - mean). z has n_kept entries. Allocates nothing.
void pose_project(const PoseSpace& space, const Eigen::Ref<const Eigen::VectorXd>& q,
                  Eigen::Ref<Eigen::VectorXd> z);
// q = mean + components z. q has n_dof entries. Allocates nothing.
void pose_reconstruct(const PoseSpace& space, const Eigen::Ref<const Eigen::VectorXd>& z,
                      Eigen::Ref<Eigen::VectorXd> q);

// Replaces the pose-space hinges of the full pose q (their qpos addresses in the space's column
// order) by their projection mean + C C^T (theta - mean) onto the space. hinges (n_dof) and z
// (n_kept) are scratch. Allocates nothing.
void project_pose_onto_space(const PoseSpace& space, const std::vector<int>& qpos, Eigen::Ref<Eigen::VectorXd> q,
                             Eigen::Ref<Eigen::VectorXd> hinges, Eigen::Ref<Eigen::VectorXd> z);

// Checksum of the space's sizes and numbers (docs/learning.md).
std::string pose_space_checksum(const PoseSpace& space);

// JSON form and files; loading throws ModelFileError (recon/learn/cascor.h) naming the file on I/O
// failure, malformed content, wrong sizes or a bad checksum.
nlohmann::json pose_space_to_json(const PoseSpace& space);
PoseSpace pose_space_from_json(const nlohmann::json& j, const std::filesystem::path& file);
void save_pose_space(const PoseSpace& space, const std::filesystem::path& file);
PoseSpace load_pose_space(const std::filesystem::path& file);

}  // namespace forcecap
