// Horizontal COM from the boards' corner loads by cascade-correlation nets (paper section 4.2):
//   X = {F(t-1), F(t), c_a(t-2), c_a(t-1), c_a(t), c_b(t)}  ->  c_a(t+1),  (a, b) = (x, y) or (y, x),
// F being the 8 corner loads divided by body weight. The paper writes the last term c_z: its frame
// is Y-up, so its z is the other horizontal axis ("the last two terms indicate the current
// horizontal position of the COM"), not forcecap's (Z-up) height. Details and the training
// schedule: docs/learning.md.
//
// Corner loads enter in the sensors' own order (left board TR BR TL BL, then right board TR BR TL
// BL), not re-expressed in the world: the nets learn the rig's board layout, which is fixed for a
// setup (the board poses belong in the training description). One net per axis, because the two
// axes are not symmetric on two side-by-side boards: sagittal COP moves within each board
// (toe-heel), lateral COP moves mostly between the boards, so no relabelling of the 8 loads turns
// one axis into the other.
//
// Each net predicts the increment c_a(t+1) - c_a(t) (the estimator adds c_a(t) back): the same
// function class as predicting c_a(t+1), with a target whose scale is the step, not the sway.
#pragma once

#include <array>
#include <filesystem>
#include <vector>

#include <Eigen/Core>

#include "recon/learn/cascor.h"

namespace forcecap {

inline constexpr int kComNetLoads = 8;
inline constexpr int kComNetInputs = 2 * kComNetLoads + 4;

// The 8 corner loads of one frame, N: left board TR BR TL BL, then right board TR BR TL BL.
using FrameLoads = std::array<double, kComNetLoads>;

// One training recording on a fixed frame clock: corner loads and true COM (world, m) per frame.
struct ComSequence {
  double body_weight_n = 0;
  std::vector<FrameLoads> loads;
  std::vector<Eigen::Vector3d> com;
};

// The two trained nets: net[0] for x, net[1] for y. Constant after training.
struct ComHorizontalNets {
  std::array<CascorNet, 2> net;
};

struct ComTrainOptions {
  CascorOptions cascor;       // the seed of pass p is cascor.seed + p
  // extra passes with the COM history taken from the nets' own closed-loop predictions
  // (teacher forcing alone trains on histories the running estimator never has)
  int feedback_passes = 1;
  // a closed-loop rollout is re-anchored to the truth when it strays farther than this, so that
  // the collected rows stay in the region a working estimator visits
  double max_drift_m = 0.05;
};

// Appends the rows of one sequence for axis a (0 = x, 1 = y), with the COM history from `history`
// (the truth for teacher forcing, or fed-back predictions): c_a(t-2..t) and the other axis's
// c_b(t), both from history. Rows are frames t = 2 .. n - 2; the target is truth c_a(t+1) minus
// history c_a(t). history must hold n entries.
void append_com_rows(const ComSequence& seq, int axis, const std::vector<Eigen::Vector3d>& history,
                     std::vector<double>* inputs, std::vector<double>* targets);

// Teacher-forced training matrices (true COM history) of every sequence for one axis:
// inputs rows x kComNetInputs, targets rows x 1. Throws std::invalid_argument on a bad sequence.
void build_com_training(const std::vector<ComSequence>& sequences, int axis,
                        Eigen::MatrixXd* inputs, Eigen::MatrixXd* targets);

// Trains both nets: one teacher-forced pass, then options.feedback_passes passes that add the
// rows of closed-loop rollouts and retrain. Throws std::invalid_argument on bad sequences.
ComHorizontalNets train_com_horizontal(const std::vector<ComSequence>& sequences,
                                       const ComTrainOptions& options);

// Writes both nets as one JSON file: {"format": "forcecap.com_horizontal_nets", "version": 1,
// "x": <network>, "y": <network>} with each network as in recon/learn/cascor.h (own checksum).
void save_com_horizontal_nets(const ComHorizontalNets& nets, const std::filesystem::path& file);
// Reads such a file; throws ModelFileError naming the file on I/O failure, malformed content, a
// bad checksum, or a net that does not take kComNetInputs inputs to 1 output.
ComHorizontalNets load_com_horizontal_nets(const std::filesystem::path& file);

// The mutable part of the streaming estimator: the COM and load history, and the nets' scratch
// (sized by ComHorizontalNetModel::reset).
struct ComHorizontalNetData {
  FrameLoads prev_loads{};
  std::array<std::array<double, 3>, 2> c{};  // per axis: c(t-2), c(t-1), c(t)
  std::array<double, kComNetInputs> input{};
  std::vector<double> scratch;
  long reanchored = 0;  // times step_anchored re-anchored since reset

  // The current estimate c_xy(t).
  Eigen::Vector2d com() const { return {c[0][2], c[1][2]}; }
};

// The constant part of the streaming estimator: the trained nets, the subject's weight and the
// re-anchoring distance.
class ComHorizontalNetModel {
 public:
  // body_weight_n is the subject's calibrated weight. max_gap_m is step_anchored's distance.
  // Throws std::invalid_argument for a non-positive weight or gap, or nets that do not take
  // kComNetInputs inputs to 1 output.
  ComHorizontalNetModel(ComHorizontalNets nets, double body_weight_n, double max_gap_m = 0.10);

  // Starts from rest: every history slot holds com_xy and the given loads. Sizes the scratch
  // (allocates only the first time).
  void reset(ComHorizontalNetData& d, const Eigen::Vector2d& com_xy, const FrameLoads& loads) const;

  // Takes frame t's loads, returns the estimate of c_xy(t+1) and shifts the history so that it
  // becomes the current COM of the next frame. The x net's last input is the current c_y(t), the
  // y net's the current c_x(t), both the estimator's own. Allocates nothing.
  Eigen::Vector2d step(ComHorizontalNetData& d, const FrameLoads& loads) const;

  // The pipeline's step: step(), then, when (estimate, com_z) is not finite or the estimate lies
  // farther than max_gap_m from the ZMP filter's zmp_xy, the nets are re-anchored there (reset)
  // and zmp_xy is returned: a net that runs away on loads unlike its training data (a board
  // lost, a jump) recovers instead of taking the pose with it. An infinite max_gap_m leaves only
  // the finite check (the paper's nets, paper_published). On the first frame the history starts
  // at zmp_xy. com_z, the vertical COM, only joins the finite check: the nets do not take it.
  Eigen::Vector2d step_anchored(ComHorizontalNetData& d, const FrameLoads& loads, double com_z,
                                const Eigen::Vector2d& zmp_xy, bool first_frame) const;

  const ComHorizontalNets& nets() const { return nets_; }

 private:
  ComHorizontalNets nets_;
  double inv_weight_;
  double max_gap_m_;
};

// A model with its own data, for tools and tests that run the nets alone.
class ComHorizontalEstimator {
 public:
  ComHorizontalEstimator(const ComHorizontalNets& nets, double body_weight_n) : model_(nets, body_weight_n) {
    model_.reset(data_, Eigen::Vector2d::Zero(), FrameLoads{});
  }
  void reset(const Eigen::Vector2d& com_xy, const FrameLoads& loads) { model_.reset(data_, com_xy, loads); }
  Eigen::Vector2d step(const FrameLoads& loads) { return model_.step(data_, loads); }
  Eigen::Vector2d com() const { return data_.com(); }

 private:
  ComHorizontalNetModel model_;
  ComHorizontalNetData data_;
};

}  // namespace forcecap
