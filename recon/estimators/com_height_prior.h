// A learned prior on the COM height from the hand tracker: forcecap's addition to the paper's
// section 4.1 (docs/algorithms.md, "Vertical COM"). The boards measure the vertical force, whose
// double integral (Eq. 2) tracks fast height changes but loses the impulse of every board
// reporting gap; the slow height leak of the filter then needs a target, and the standing height is
// wrong whenever the subject holds a squat. The hands carry an absolute cue: in the motions of
// scenarios/train the hands move down with the trunk. The prior maps the Move sphere positions,
// relative to the calibrated feet and scaled by the subject's body height, to the COM height by
// ridge regression on a small fixed feature set, with every feature clamped to the range it had in
// training so that an unseen hand pose cannot extrapolate a quadratic term far off.
//
// It is a prior, not a measurement (its held-out error: docs/algorithms.md), so the filter blends
// it in through the slow height leak only, and HeightTargetModel holds it, and the filter, inside
// the bounds the body's kinematics gives (hands it has not seen, both overhead, put it 15 cm high).
#pragma once

#include <array>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "recon/arms/arm_model.h"
#include "recon/body/kinematics.h"

namespace forcecap {

// Seven base features and an intercept, expanded to every product of two base features.
inline constexpr int kHeightPriorBase = 7;
inline constexpr int kHeightPriorFeatures = 1 + kHeightPriorBase + kHeightPriorBase * (kHeightPriorBase + 1) / 2;
using HeightFeatures = std::array<double, kHeightPriorFeatures>;

// The arm's length from the shoulder to the Move sphere in the hand, and the shoulder's half
// width, as fractions of body height (anthropometric; the prior is insensitive to both,
// docs/learning.md).
inline constexpr double kHeightPriorArmLength = 0.38;
inline constexpr double kHeightPriorShoulderHalfWidth = 0.13;

// The features of one frame, with H = subject_height_m, z_lo / z_hi the lower / higher hand's
// height, m the feet's midpoint (world x, y), d_l, d_r each hand's horizontal distance from m,
// and s_l, s_r each hand's shoulder height if its arm were straight: the shoulder stands above m,
// kHeightPriorShoulderHalfWidth H toward its own foot, and s = z_hand + sqrt(max(0, L^2 - e^2))
// with L = kHeightPriorArmLength H and e the hand's horizontal distance from its shoulder. The
// base features b are
//   {z_lo / H, z_hi / H, (z_lo / H)^2, (d_l + d_r) / H, |left - right|_xy / H,
//    min(s_l, s_r) / H, max(s_l, s_r) / H},
// and the features {1, b_1 .. b_7, b_i b_j for i <= j in order (b_1 b_1, b_1 b_2, ..., b_7 b_7)}:
// a quadratic model in the base features, linear in its weights. The shoulder terms carry the
// trunk's height whatever the arms do while the arms stay straight, which is most of the squats
// and shifts (what the products and the shoulder terms gain: docs/learning.md). Nothing depends on where the subject faces, and mirroring the hands
// and feet left-right gives the same features. Feet closer than 1 mm (one board under both) put
// both shoulders above m. Throws std::invalid_argument for a non-positive or non-finite height.
HeightFeatures height_prior_features(const Eigen::Vector3d& left, const Eigen::Vector3d& right,
                                     const Eigen::Vector2d& left_foot, const Eigen::Vector2d& right_foot,
                                     double subject_height_m);

// The fitted prior. Constant after training.
struct HeightPrior {
  // COM height / H = weight . clamp(features, feature_min, feature_max)
  HeightFeatures weight{};
  HeightFeatures feature_min{};
  HeightFeatures feature_max{};
  // RMS residual on the training rows, as a fraction of H
  double residual_rms = 0;
  // ridge strength used, and the number of training rows (0: no prior)
  double ridge = 0;
  long rows = 0;
  std::string description;

  bool empty() const { return rows == 0; }
  // The COM height of one frame, m.
  double predict(const HeightFeatures& f, double subject_height_m) const;
};

// Fits by ridge regression: minimises sum (w . x_i - y_i)^2 + ridge * n * |w without the
// intercept|^2, with y the COM height over H. Deterministic (normal equations, one LDLT solve).
// Throws std::invalid_argument for mismatched sizes, fewer rows than features, a negative ridge or
// non-finite values.
HeightPrior fit_height_prior(const std::vector<HeightFeatures>& features,
                             const std::vector<double>& targets, double ridge);

// Checksum of the numbers (FNV-1a over their bytes, as the other model files).
std::string height_prior_checksum(const HeightPrior& prior);

// Writes {"format": "forcecap.com_height_prior", "version": 3, "description", "weight",
// "feature_min", "feature_max", "residual_rms", "ridge", "rows", "checksum"}.
void save_height_prior(const HeightPrior& prior, const std::filesystem::path& file);
// Reads such a file; throws ModelFileError naming the file on I/O failure, malformed content,
// wrong sizes, a min above a max, a bad checksum, or an older version (1: the six features of
// session 3; 2: the linear eight of session 4's first version), which the error says to retrain.
HeightPrior load_height_prior(const std::filesystem::path& file);

// Where the vertical COM's height leak pulls, the leaks' time constants, s, and the bounds the
// body's kinematics puts on the COM height this frame, m (infinite: none).
struct HeightTarget {
  double height_m = 0;
  double height_leak_s = 0;
  double velocity_leak_s = 0;
  double lower_m = -std::numeric_limits<double>::infinity();
  double upper_m = std::numeric_limits<double>::infinity();
};

// The height-target stage's options (PipelineOptions' values).
struct HeightTargetOptions {
  bool use_prior = true;               // false: the prior is not used (switched off, no Move hands)
  double prior_leak_s = 0.1;           // the leaks while the prior sets the target
  double prior_velocity_leak_s = 3.0;
  bool arm_rest_height = true;         // false: the T-pose's standing height
  double leak_s = 2.0;                 // the leaks otherwise (the vertical filter's own)
  double velocity_leak_s = 1.0;
  // forcecap's kinematic bounds (docs/algorithms.md, "Vertical COM", item 8): the COM no higher
  // than the standing height with the IK's arms plus upper_margin_m, and, from fresh Move hands,
  // no lower than the arm's reach allows minus lower_margin_m.
  bool bounds = true;
  double upper_margin_m = 0.005;
  double lower_margin_m = 0.01;
};

// The height-target stage's state: the standing pose with the IK's arms and its kinematics.
struct HeightTargetData {
  // The initial pose (size nq) with its kinematics; the body must outlive this object.
  HeightTargetData(const BodyModel& body, const Eigen::VectorXd& initial_pose);
  Eigen::VectorXd rest_pose;
  BodyData rest_data;
};

// The choice of the height leak's target, frame by frame (docs/algorithms.md, "Vertical COM",
// items 5, 6 and 8): the prior's height from fresh Move hands when there is a prior, else the
// standing height with the body's current arms (arm_rest_height), else the T-pose's standing
// height; then, with bounds, the target clamped between the lower and upper bounds it returns. Keeps no reference to the body (step takes it), so it moves with its owner.
class HeightTargetModel {
 public:
  // body and initial_pose: the T-pose whose COM height the arms' standing height is relative to
  // and the arm joints; standing_height_m: the T-pose's standing COM height, m; subject_height_m:
  // H of height_prior_features, m; feet: the calibrated feet, world x y. An empty prior counts as
  // none.
  HeightTargetModel(const BodyModel& body, const Eigen::VectorXd& initial_pose,
                    const HeightTargetOptions& options, std::optional<HeightPrior> prior,
                    double standing_height_m, double subject_height_m,
                    const std::array<Eigen::Vector2d, 2>& feet);

  // The target of one frame. hands: both Move hands when fresh (null otherwise); last_pose: the
  // IK's last pose (size nq), whose arms set the standing height (the fallback target and the
  // upper bound; data is touched when either is used). No heap allocation.
  HeightTarget step(const BodyModel& body, HeightTargetData& data, const Eigen::Vector3d* left_hand,
                    const Eigen::Vector3d* right_hand, const Eigen::VectorXd& last_pose) const;

  // The prior, or null when there is none.
  const HeightPrior* prior() const { return prior_ ? &*prior_ : nullptr; }
  const HeightTargetOptions& options() const { return options_; }
  double standing_height_m() const { return standing_height_m_; }
  double subject_height_m() const { return subject_height_m_; }
  const std::array<Eigen::Vector2d, 2>& feet() const { return feet_; }
  // COM height of the initial pose, body model, m.
  double tpose_com_z() const { return tpose_com_z_; }

 private:
  // the standing COM height with last_pose's arms, m
  double arms_standing_height(const BodyModel& body, HeightTargetData& data,
                              const Eigen::VectorXd& last_pose) const;
  // the lowest COM height from which both hands are within the arms' reach, m, for a body whose
  // standing COM height with its arms is rest_m
  double reach_lower_bound(const Eigen::Vector3d& left, const Eigen::Vector3d& right, double rest_m) const;

  HeightTargetOptions options_;
  std::optional<HeightPrior> prior_;  // none trained
  double standing_height_m_ = 0;
  double subject_height_m_ = 0;
  std::array<Eigen::Vector2d, 2> feet_{Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  std::array<int, 2 * kArmJoints> arm_qpos_{};  // the arm joints' qpos indices, left arm first
  double tpose_com_z_ = 0;
  // the shoulder's height over the T-pose's COM, and each arm's reach from the shoulder to the
  // Move sphere, straight (T-pose), m
  double shoulder_over_com_ = 0;
  std::array<double, 2> reach_{};
};

}  // namespace forcecap
