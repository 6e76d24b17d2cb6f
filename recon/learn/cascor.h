// Cascade-correlation network (Fahlman & Lebiere 1990): a linear output layer over the normalized
// inputs and a growing cascade of tanh hidden units, each of which sees the inputs and every
// earlier hidden unit, with input weights frozen once installed. Details: docs/learning.md.
//
// Model/Data split: CascorNet is constant after training; predict() writes into caller-owned
// scratch of cascor_scratch_size(net) doubles and allocates nothing.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace forcecap {

// A trained network. Feature vector of hidden unit k (0-based) and of the output layer:
//   f = [1, (x - in_mean) / in_std, h_0, ..., h_{k-1}]
// hidden unit k computes h_k = tanh(hidden[k] . f.head(1 + n_in + k)); the outputs are
//   y = out_mean + out_std .* (out_w * f)   with f of length 1 + n_in + n_hidden.
struct CascorNet {
  int n_in = 0;
  int n_out = 0;
  Eigen::VectorXd in_mean, in_std;    // n_in each
  Eigen::VectorXd out_mean, out_std;  // n_out each
  std::vector<Eigen::VectorXd> hidden;  // hidden[k] has 1 + n_in + k weights
  Eigen::MatrixXd out_w;              // n_out x (1 + n_in + hidden.size())
  std::string description;            // training set and options; no date, so files reproduce

  int n_hidden() const { return static_cast<int>(hidden.size()); }
};

// Training schedule. Every random choice (hold-out split, candidate initial weights) comes from a
// std::mt19937_64 seeded with `seed`.
struct CascorOptions {
  int max_hidden = 12;              // cascade depth limit
  int pool_size = 8;                // candidates trained per installed unit
  int candidate_epochs = 250;       // full-batch Adam steps per candidate pool
  double candidate_learning_rate = 0.05;
  double ridge = 1e-8;              // ridge weight on the output layer (bias not penalized)
  double validation_fraction = 0.2; // hold-out share of the rows
  int patience = 2;                 // stop after this many units without validation gain
  double min_relative_gain = 1e-3;  // a unit helps when it cuts validation MSE by this fraction
  std::uint64_t seed = 1;
  std::string description;          // copied into CascorNet::description
};

// What training did: validation MSE (in output units, averaged over outputs) after each cascade
// depth, index 0 being the linear model; the kept depth is the argmin.
struct CascorReport {
  std::vector<double> validation_mse;
  std::vector<double> training_mse;
  int kept_hidden = 0;
};

// Trains on rows of `inputs` (n_rows x n_in) against rows of `targets` (n_rows x n_out).
// Throws std::invalid_argument on mismatched or too small data or non-finite values.
CascorNet train_cascor(const Eigen::MatrixXd& inputs, const Eigen::MatrixXd& targets,
                       const CascorOptions& options, CascorReport* report = nullptr);

// Number of doubles predict() needs as scratch.
std::size_t cascor_scratch_size(const CascorNet& net);

// Evaluates the network on one input vector (n_in doubles) into out (n_out doubles), using
// scratch (cascor_scratch_size doubles). Allocates nothing.
void cascor_predict(const CascorNet& net, const double* in, double* out, double* scratch);

// Mean squared error over all rows and outputs of the network on a data set.
double cascor_mse(const CascorNet& net, const Eigen::MatrixXd& inputs,
                  const Eigen::MatrixXd& targets);

// 64-bit FNV-1a over the raw bytes (native little-endian IEEE 754 doubles, int64 integers) of the
// values fed to it, shown as 16 lowercase hex digits. Shared by the learned model files.
class WeightHasher {
 public:
  void add(double v);
  void add(std::int64_t v);
  void add(const Eigen::Ref<const Eigen::MatrixXd>& m);  // column-major order
  std::string hex() const;

 private:
  std::uint64_t state_ = 14695981039346656037ull;
};

// Error in a learned-model file: names the file and why.
class ModelFileError : public std::runtime_error {
 public:
  ModelFileError(const std::filesystem::path& file, const std::string& reason);
};

// Checksum of a network's sizes and weights (docs/learning.md gives the byte order).
std::string cascor_checksum(const CascorNet& net);

// JSON form of a network and back; from_json validates sizes and the checksum and throws
// ModelFileError naming `file`.
nlohmann::json cascor_to_json(const CascorNet& net);
CascorNet cascor_from_json(const nlohmann::json& j, const std::filesystem::path& file);

// Writes / reads a network file. load throws ModelFileError naming the file on I/O failure,
// malformed JSON, wrong sizes or a bad checksum.
void save_cascor(const CascorNet& net, const std::filesystem::path& file);
CascorNet load_cascor(const std::filesystem::path& file);

// Reads a JSON file, throwing ModelFileError naming it on I/O or parse failure.
nlohmann::json read_model_json(const std::filesystem::path& file);
// Writes a JSON file (pretty, 1-space indent), throwing ModelFileError on I/O failure.
void write_model_json(const nlohmann::json& j, const std::filesystem::path& file);

// A JSON array of numbers, and back: j[key] must hold exactly `size` finite numbers, else
// ModelFileError naming `file` and the key. Shared by the fixed-size model files (the height
// prior, the horizontal COM ridge).
nlohmann::json numbers_to_json(const double* v, std::size_t size);
void numbers_from_json(const nlohmann::json& j, const char* key, const std::filesystem::path& file,
                       double* out, std::size_t size);

}  // namespace forcecap
