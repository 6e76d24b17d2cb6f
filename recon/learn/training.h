// Training of the pipeline's learned parts from simulated (or mocap) sessions with truth: the
// horizontal COM nets (recon/momenta/com_horizontal_net.h), the PCA pose space from 90 s of example poses
// (recon/ik/pose_space.h) and the Wiimote arm nets (recon/arms/arms.h). The board loads are resampled and
// tared exactly as the pipeline does it, on the same frame clock. Deterministic: the same sessions
// and options give the same bytes in every file, on machines whose maths library takes the same
// code paths (pin_eigen_blocking below; docs/learning.md).
#pragma once

#include <array>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "recon/arms/arms.h"
#include "recon/momenta/com_horizontal_net.h"
#include "recon/estimators/com_horizontal_ridge.h"
#include "recon/ik/pose_space.h"
#include "recon/reconstruct.h"
#include "recon/contract/session.h"

namespace forcecap {

struct TrainingOptions {
  // The frame clock and calibration window the pipeline will use.
  ReconstructOptions reconstruct;
  // Total duration of example poses for the pose space, s (the paper's 90 s), taken evenly
  // spaced over the truth frames of all sessions.
  double pose_examples_s = 90;
  PoseSpaceOptions pose_space;
  ComTrainOptions com;
  // the arm correction nets stop at 8 hidden units (docs/arms.md)
  ArmTrainOptions arms = [] {
    ArmTrainOptions o;
    o.cascor.max_hidden = 8;
    return o;
  }();
  // Train the Wiimote arm nets when some session has IMU samples.
  bool train_arm_nets = true;
  // The COM height prior (recon/estimators/com_height_prior.h): ridge strength, and the oldest Move sample
  // a frame takes, s (the pipeline's PipelineOptions::height_prior_max_age_s).
  double height_prior_ridge = 1e-4;
  double height_prior_max_age_s = 0.1;
  // The horizontal COM ridge (recon/estimators/com_horizontal_ridge.h): ridge strength relative to the
  // mean diagonal of the normal equations, chosen by leave-one-session-out (docs/learning.md).
  double com_ridge_ridge = 1e-3;
  // Fit it with its static gain held at 1 (fit_com_ridge's unit_static_gain; docs/algorithms.md).
  // Off: the shipped ridge is fitted as it comes and the estimator makes its static gain 1 at run
  // time (ComRidgeParams::unit_static_gain), which measured better on scenarios/ci's one-leg
  // stance (linear momentum 5.6 against 7.4 kg m/s) with the same slow-lean excursions.
  bool com_ridge_unit_static_gain = false;
};

// The training data of one suite, built from sessions with truth.
struct TrainingSet {
  std::vector<std::string> names;     // scenario name of each session
  std::vector<std::uint64_t> seeds;   // its seed
  std::vector<ComSequence> com;       // one per session
  Eigen::MatrixXd poses;              // example hinge angles, rows = frames
  std::vector<std::string> joint_names;
  std::vector<ArmSequence> arms;      // one per session and hand with IMU samples, with poses
  // COM height prior rows per session: the features of each frame with both Move hands fresh,
  // and the true COM height over the subject's height
  std::vector<std::vector<HeightFeatures>> height_features;
  std::vector<std::vector<double>> height_targets;
  // Horizontal COM ridge rows per session: every frame's features and the true COM relative to
  // the calibrated feet's midpoint
  std::vector<ComRidgeData> com_ridge;
};

// Builds the training set. The COM sequence of a session holds, at frame k of the pipeline clock,
// the resampled tared corner loads of frame k and the true COM of frame k - 1, so that the nets'
// "c(t+1)" is the COM of the frame whose loads they have just seen: the streaming estimator then
// returns the current frame's COM, neither one frame late nor one early. Throws ReconstructError
// for a session without boards or calibration, std::invalid_argument for a session without truth.
TrainingSet build_training_set(const std::vector<Session>& sessions, const TrainingOptions& options);

// Everything training produces, with the manifest describing it.
struct TrainedSet {
  ComHorizontalNets com_nets;
  PoseSpace pose_space;
  std::optional<WiimoteArmNets> arm_nets;
  std::optional<HeightPrior> height_prior;  // when some session has Move hands
  ComRidge com_ridge;
  // {"format": "forcecap.trained_models", "version": 1, "training_set": [{"scenario", "seed",
  // "frames"}], "files": {name: checksum}, "options": {...}}
  nlohmann::json manifest;
};

// Eigen's matrix products split their sums into blocks sized from the processor's cache sizes,
// which it reads at run time, so the same training on a processor with other caches adds in
// another order and gives other bits (found in session 22: a 48 KiB level-1 cache trained nets
// that differed in the last digits from those of a 32 KiB one). This fixes the sizes Eigen plans
// with to kEigenBlockingCaches for the whole process (a global setting, as Eigen's own is), so that
// the products, and the models, do not depend on the caches. The maths library's own functions
// (tanh, exp, ...) still differ between processors with and without FMA (docs/learning.md).
// train_models calls it; the forcecap command calls it before any command. Not thread-safe (it
// writes Eigen's process-wide settings): call it while no other thread computes Eigen products.
inline constexpr std::array<std::ptrdiff_t, 3> kEigenBlockingCaches = {32 * 1024, 1024 * 1024,
                                                                        32 * 1024 * 1024};
void pin_eigen_blocking();

// Trains every part. progress (may be empty) gets one line per stage. Calls pin_eigen_blocking, so
// it must not run while another thread computes Eigen products.
TrainedSet train_models(const TrainingSet& set, const TrainingOptions& options,
                        const std::function<void(const std::string&)>& progress = {});

// Writes com_nets.json, com_ridge.json, pose_space.json, arm_nets.json and com_height_prior.json
// (when trained) and manifest.json into dir (created when needed). Throws ModelFileError on I/O failure.
void write_trained_models(const TrainedSet& trained, const std::filesystem::path& dir);

}  // namespace forcecap
