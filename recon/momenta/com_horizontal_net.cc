#include "recon/momenta/com_horizontal_net.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace forcecap {

namespace {

void check_sequence(const ComSequence& seq, std::size_t index) {
  const std::string where = "com sequence " + std::to_string(index) + ": ";
  if (!(seq.body_weight_n > 0)) throw std::invalid_argument(where + "body weight must be > 0");
  if (seq.loads.size() != seq.com.size())
    throw std::invalid_argument(where + "loads and com have different frame counts");
  if (seq.loads.size() < 4) throw std::invalid_argument(where + "fewer than 4 frames");
}

// one input row at frame t: loads / weight at t-1 and t, history c_a(t-2..t), and the other
// horizontal axis c_b(t) (the paper's c_z: its frame is Y-up)
void fill_input(const FrameLoads& prev, const FrameLoads& cur, double inv_weight, double c2,
                double c1, double c0, double c_other, double* row) {
  for (int i = 0; i < kComNetLoads; ++i) {
    row[i] = prev[static_cast<std::size_t>(i)] * inv_weight;
    row[kComNetLoads + i] = cur[static_cast<std::size_t>(i)] * inv_weight;
  }
  row[2 * kComNetLoads + 0] = c2;
  row[2 * kComNetLoads + 1] = c1;
  row[2 * kComNetLoads + 2] = c0;
  row[2 * kComNetLoads + 3] = c_other;
}

Eigen::MatrixXd to_matrix(const std::vector<double>& v, Eigen::Index cols) {
  const Eigen::Index rows = static_cast<Eigen::Index>(v.size()) / cols;
  return Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      v.data(), rows, cols);
}

// closed-loop run of the nets over a sequence from the true start at rest, re-anchored to the
// truth when it drifts beyond max_drift; returns the COM history the estimator held per frame
std::vector<Eigen::Vector3d> rollout(const ComHorizontalNets& nets, const ComSequence& seq,
                                     double max_drift) {
  std::vector<Eigen::Vector3d> held(seq.com.size());
  ComHorizontalEstimator est(nets, seq.body_weight_n);
  est.reset(seq.com[0].head<2>(), seq.loads[0]);
  for (std::size_t t = 0; t < seq.com.size(); ++t) {
    if ((est.com() - seq.com[t].head<2>()).cwiseAbs().maxCoeff() > max_drift)
      est.reset(seq.com[t].head<2>(), seq.loads[t]);
    held[t] << est.com(), seq.com[t].z();
    est.step(seq.loads[t]);
  }
  return held;
}

}  // namespace

void append_com_rows(const ComSequence& seq, int axis, const std::vector<Eigen::Vector3d>& history,
                     std::vector<double>* inputs, std::vector<double>* targets) {
  if (axis != 0 && axis != 1) throw std::invalid_argument("append_com_rows: axis must be 0 or 1");
  if (history.size() != seq.com.size())
    throw std::invalid_argument("append_com_rows: history and sequence lengths differ");
  const double inv_weight = 1.0 / seq.body_weight_n;
  std::array<double, kComNetInputs> row{};
  for (std::size_t t = 2; t + 1 < seq.com.size(); ++t) {
    fill_input(seq.loads[t - 1], seq.loads[t], inv_weight, history[t - 2](axis),
               history[t - 1](axis), history[t](axis), history[t](1 - axis), row.data());
    inputs->insert(inputs->end(), row.begin(), row.end());
    targets->push_back(seq.com[t + 1](axis) - history[t](axis));
  }
}

void build_com_training(const std::vector<ComSequence>& sequences, int axis,
                        Eigen::MatrixXd* inputs, Eigen::MatrixXd* targets) {
  std::vector<double> in, out;
  for (std::size_t i = 0; i < sequences.size(); ++i) {
    check_sequence(sequences[i], i);
    append_com_rows(sequences[i], axis, sequences[i].com, &in, &out);
  }
  if (out.empty()) throw std::invalid_argument("build_com_training: no sequences");
  *inputs = to_matrix(in, kComNetInputs);
  *targets = to_matrix(out, 1);
}

ComHorizontalNets train_com_horizontal(const std::vector<ComSequence>& sequences,
                                       const ComTrainOptions& options) {
  if (options.feedback_passes < 0 || !(options.max_drift_m > 0))
    throw std::invalid_argument("train_com_horizontal: bad feedback options");
  // teacher-forced rows, kept for every pass
  std::array<std::vector<double>, 2> in, out;
  for (int axis = 0; axis < 2; ++axis)
    for (std::size_t i = 0; i < sequences.size(); ++i) {
      check_sequence(sequences[i], i);
      append_com_rows(sequences[i], axis, sequences[i].com, &in[axis], &out[axis]);
    }
  if (out[0].empty()) throw std::invalid_argument("train_com_horizontal: no sequences");

  ComHorizontalNets nets;
  for (int pass = 0; pass <= options.feedback_passes; ++pass) {
    // rows of the previous nets' closed-loop rollouts
    if (pass > 0) {
      for (const ComSequence& seq : sequences) {
        const std::vector<Eigen::Vector3d> held = rollout(nets, seq, options.max_drift_m);
        for (int axis = 0; axis < 2; ++axis) append_com_rows(seq, axis, held, &in[axis], &out[axis]);
      }
    }
    // retrain both nets on every row gathered so far
    CascorOptions co = options.cascor;
    co.seed = options.cascor.seed + static_cast<std::uint64_t>(pass);
    for (int axis = 0; axis < 2; ++axis) {
      co.description = options.cascor.description + (axis == 0 ? " [axis x" : " [axis y") +
                       ", pass " + std::to_string(pass) + "]";
      nets.net[axis] = train_cascor(to_matrix(in[axis], kComNetInputs), to_matrix(out[axis], 1), co);
    }
  }
  return nets;
}

void save_com_horizontal_nets(const ComHorizontalNets& nets, const std::filesystem::path& file) {
  nlohmann::json j;
  j["format"] = "forcecap.com_horizontal_nets";
  j["version"] = 1;
  j["x"] = cascor_to_json(nets.net[0]);
  j["y"] = cascor_to_json(nets.net[1]);
  write_model_json(j, file);
}

ComHorizontalNets load_com_horizontal_nets(const std::filesystem::path& file) {
  const nlohmann::json j = read_model_json(file);
  ComHorizontalNets nets;
  try {
    if (!j.is_object() || j.value("format", "") != "forcecap.com_horizontal_nets")
      throw ModelFileError(file, "not a horizontal COM nets file "
                                 "(format must be 'forcecap.com_horizontal_nets')");
    if (j.at("version").get<int>() != 1)
      throw ModelFileError(file, "unsupported version " + j.at("version").dump());
    nets.net[0] = cascor_from_json(j.at("x"), file);
    nets.net[1] = cascor_from_json(j.at("y"), file);
  } catch (const nlohmann::json::exception& e) {
    throw ModelFileError(file, std::string("malformed horizontal COM nets: ") + e.what());
  }
  for (int a = 0; a < 2; ++a) {
    const CascorNet& n = nets.net[static_cast<std::size_t>(a)];
    if (n.n_in != kComNetInputs || n.n_out != 1)
      throw ModelFileError(file, std::string("net '") + (a == 0 ? "x" : "y") + "' has " +
                                     std::to_string(n.n_in) + " inputs and " +
                                     std::to_string(n.n_out) + " outputs, expected " +
                                     std::to_string(kComNetInputs) + " and 1");
  }
  return nets;
}

ComHorizontalNetModel::ComHorizontalNetModel(ComHorizontalNets nets, double body_weight_n, double max_gap_m)
    : nets_(std::move(nets)), inv_weight_(1.0 / body_weight_n), max_gap_m_(max_gap_m) {
  if (!(body_weight_n > 0))
    throw std::invalid_argument("ComHorizontalNetModel: body weight must be > 0");
  if (!(max_gap_m > 0)) throw std::invalid_argument("ComHorizontalNetModel: max_gap_m must be > 0");
  for (const CascorNet& n : nets_.net)
    if (n.n_in != kComNetInputs || n.n_out != 1)
      throw std::invalid_argument("ComHorizontalNetModel: a net has " + std::to_string(n.n_in) +
                                  " inputs and " + std::to_string(n.n_out) + " outputs, expected " +
                                  std::to_string(kComNetInputs) + " and 1");
}

void ComHorizontalNetModel::reset(ComHorizontalNetData& d, const Eigen::Vector2d& com_xy,
                                  const FrameLoads& loads) const {
  d.scratch.resize(std::max(cascor_scratch_size(nets_.net[0]), cascor_scratch_size(nets_.net[1])));
  d.prev_loads = loads;
  for (int a = 0; a < 2; ++a) d.c[a].fill(com_xy(a));
}

Eigen::Vector2d ComHorizontalNetModel::step(ComHorizontalNetData& d, const FrameLoads& loads) const {
  // each net's last input is the other axis's current estimate, taken before either shifts
  const Eigen::Vector2d current = d.com();
  Eigen::Vector2d next;
  for (int a = 0; a < 2; ++a) {
    // predict the increment over the current estimate
    std::array<double, 3>& c = d.c[static_cast<std::size_t>(a)];
    fill_input(d.prev_loads, loads, inv_weight_, c[0], c[1], c[2], current(1 - a), d.input.data());
    double delta = 0;
    cascor_predict(nets_.net[static_cast<std::size_t>(a)], d.input.data(), &delta, d.scratch.data());
    next(a) = c[2] + delta;
    // shift the history
    c[0] = c[1];
    c[1] = c[2];
    c[2] = next(a);
  }
  d.prev_loads = loads;
  return next;
}

Eigen::Vector2d ComHorizontalNetModel::step_anchored(ComHorizontalNetData& d, const FrameLoads& loads,
                                                     double com_z, const Eigen::Vector2d& zmp_xy,
                                                     bool first_frame) const {
  if (first_frame) reset(d, zmp_xy, loads);
  Eigen::Vector3d c;
  c << step(d, loads), com_z;
  if (!c.allFinite() || (c.head<2>() - zmp_xy).norm() > max_gap_m_) {
    reset(d, zmp_xy, loads);
    ++d.reanchored;
    return zmp_xy;
  }
  return c.head<2>();
}

}  // namespace forcecap
