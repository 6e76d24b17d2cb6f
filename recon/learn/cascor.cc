#include "recon/learn/cascor.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include <Eigen/Cholesky>

namespace forcecap {

namespace {

constexpr const char* kCascorFormat = "forcecap.cascor";
constexpr int kCascorVersion = 1;

// mean and population standard deviation per column; a constant column keeps std 1
void column_stats(const Eigen::MatrixXd& m, Eigen::VectorXd* mean, Eigen::VectorXd* stdev) {
  const double n = static_cast<double>(m.rows());
  *mean = m.colwise().sum().transpose() / n;
  *stdev = Eigen::VectorXd(m.cols());
  for (Eigen::Index c = 0; c < m.cols(); ++c) {
    const double var = (m.col(c).array() - (*mean)(c)).square().sum() / n;
    const double s = std::sqrt(var);
    (*stdev)(c) = s > 1e-12 * std::max(1.0, std::abs((*mean)(c))) ? s : 1.0;
  }
}

// ridge least squares of the output layer: W (n_out x m) minimizing |Phi W^T - Y|^2 + r |W|^2,
// the bias column unpenalized; the penalty scales with the row count
Eigen::MatrixXd fit_output_layer(const Eigen::Ref<const Eigen::MatrixXd>& phi,
                                 const Eigen::MatrixXd& y, double ridge) {
  Eigen::MatrixXd a = phi.transpose() * phi;
  const double r = ridge * static_cast<double>(phi.rows());
  for (Eigen::Index i = 1; i < a.rows(); ++i) a(i, i) += r;
  const Eigen::MatrixXd b = phi.transpose() * y;
  return a.ldlt().solve(b).transpose();
}

// mean squared error per output, in normalized units
Eigen::VectorXd residual_mse(const Eigen::Ref<const Eigen::MatrixXd>& phi,
                             const Eigen::MatrixXd& y, const Eigen::MatrixXd& w) {
  const Eigen::MatrixXd e = y - phi * w.transpose();
  return e.colwise().squaredNorm().transpose() / static_cast<double>(phi.rows());
}

// mean over outputs of the normalized per-output MSE scaled back to output units
double output_units_mse(const Eigen::VectorXd& mse_norm, const Eigen::VectorXd& out_std) {
  return (mse_norm.array() * out_std.array().square()).mean();
}

// trains a pool of candidates by full-batch Adam ascent on S = sum_o |cov(V, E_o)| and returns
// the weights of the candidate with the largest S
Eigen::VectorXd train_candidates(const Eigen::Ref<const Eigen::MatrixXd>& phi,
                                 const Eigen::MatrixXd& residual, const CascorOptions& options,
                                 std::mt19937_64* rng) {
  const Eigen::Index n = phi.rows(), m = phi.cols();
  const int pool = options.pool_size;
  const double inv_n = 1.0 / static_cast<double>(n);
  const Eigen::MatrixXd ec = residual.rowwise() - residual.colwise().mean();

  // seeded uniform initial weights in [-1, 1] / sqrt(m)
  Eigen::MatrixXd w(m, pool);
  const double scale = 1.0 / std::sqrt(static_cast<double>(m));
  for (Eigen::Index c = 0; c < pool; ++c)
    for (Eigen::Index i = 0; i < m; ++i)
      w(i, c) = scale * (2.0 * (static_cast<double>((*rng)() >> 11) * 0x1.0p-53) - 1.0);

  Eigen::MatrixXd m1 = Eigen::MatrixXd::Zero(m, pool), m2 = Eigen::MatrixXd::Zero(m, pool);
  const double beta1 = 0.9, beta2 = 0.999, eps = 1e-12;
  double b1t = 1, b2t = 1;
  Eigen::MatrixXd v(n, pool), cov(ec.cols(), pool), d(n, pool), g(m, pool);
  auto score = [&]() {
    v.noalias() = phi * w;
    v = v.array().tanh().matrix();
    const Eigen::RowVectorXd vmean = v.colwise().mean();
    cov.noalias() = ec.transpose() * (v.rowwise() - vmean);
    cov *= inv_n;
  };
  for (int epoch = 0; epoch < options.candidate_epochs; ++epoch) {
    score();
    // gradient of S: sum_o sign(cov_o) sum_p ec_po (1 - v_p^2) f_p / n
    const Eigen::MatrixXd sign = cov.array().sign().matrix();
    d.noalias() = ec * sign;
    d.array() *= 1.0 - v.array().square();
    g.noalias() = phi.transpose() * d;
    g *= inv_n;
    // adam ascent step
    b1t *= beta1;
    b2t *= beta2;
    m1 = beta1 * m1 + (1 - beta1) * g;
    m2 = beta2 * m2 + (1 - beta2) * g.cwiseAbs2();
    w.array() += options.candidate_learning_rate * (m1.array() / (1 - b1t)) /
                 ((m2.array() / (1 - b2t)).sqrt() + eps);
  }
  score();
  const Eigen::RowVectorXd s = cov.cwiseAbs().colwise().sum();
  Eigen::Index best = 0;
  for (Eigen::Index c = 1; c < pool; ++c)
    if (s(c) > s(best)) best = c;
  return w.col(best);
}

void require(bool ok, const std::string& why) {
  if (!ok) throw std::invalid_argument("train_cascor: " + why);
}

}  // namespace

CascorNet train_cascor(const Eigen::MatrixXd& inputs, const Eigen::MatrixXd& targets,
                       const CascorOptions& options, CascorReport* report) {
  require(inputs.rows() == targets.rows(), "inputs and targets have different row counts");
  require(inputs.cols() > 0 && targets.cols() > 0, "no input or output columns");
  require(inputs.rows() >= 8, "fewer than 8 training rows");
  require(inputs.allFinite() && targets.allFinite(), "non-finite value in the data");
  require(options.max_hidden >= 0 && options.pool_size >= 1 && options.candidate_epochs >= 0,
          "bad cascade options");
  require(options.validation_fraction >= 0 && options.validation_fraction < 0.9,
          "validation_fraction must be in [0, 0.9)");

  CascorNet net;
  net.n_in = static_cast<int>(inputs.cols());
  net.n_out = static_cast<int>(targets.cols());
  net.description = options.description;
  column_stats(inputs, &net.in_mean, &net.in_std);
  column_stats(targets, &net.out_mean, &net.out_std);

  // seeded hold-out split (Fisher-Yates on the row indices)
  std::mt19937_64 rng(options.seed);
  const Eigen::Index n_rows = inputs.rows();
  std::vector<Eigen::Index> order(static_cast<std::size_t>(n_rows));
  for (Eigen::Index i = 0; i < n_rows; ++i) order[static_cast<std::size_t>(i)] = i;
  for (std::size_t i = order.size() - 1; i > 0; --i) std::swap(order[i], order[rng() % (i + 1)]);
  const auto n_val = static_cast<Eigen::Index>(options.validation_fraction * n_rows);
  const Eigen::Index n_tr = n_rows - n_val;
  const bool has_val = n_val > 0;

  // normalized feature matrices with room for every hidden unit
  const Eigen::Index width = 1 + net.n_in + options.max_hidden;
  Eigen::MatrixXd phi_tr(n_tr, width), phi_val(std::max<Eigen::Index>(n_val, 1), width);
  Eigen::MatrixXd y_tr(n_tr, net.n_out), y_val(std::max<Eigen::Index>(n_val, 1), net.n_out);
  for (Eigen::Index r = 0; r < n_rows; ++r) {
    const Eigen::Index src = order[static_cast<std::size_t>(r)];
    const bool val = r >= n_tr;
    Eigen::MatrixXd& phi = val ? phi_val : phi_tr;
    Eigen::MatrixXd& y = val ? y_val : y_tr;
    const Eigen::Index row = val ? r - n_tr : r;
    phi(row, 0) = 1.0;
    phi.row(row).segment(1, net.n_in) =
        (inputs.row(src) - net.in_mean.transpose()).cwiseQuotient(net.in_std.transpose());
    y.row(row) = (targets.row(src) - net.out_mean.transpose()).cwiseQuotient(net.out_std.transpose());
  }

  // the linear model
  Eigen::Index m = 1 + net.n_in;
  Eigen::MatrixXd w = fit_output_layer(phi_tr.leftCols(m), y_tr, options.ridge);
  auto val_mse = [&](const Eigen::MatrixXd& wm) {
    return has_val ? output_units_mse(residual_mse(phi_val.leftCols(m), y_val, wm), net.out_std)
                   : output_units_mse(residual_mse(phi_tr.leftCols(m), y_tr, wm), net.out_std);
  };
  CascorReport rep;
  rep.validation_mse.push_back(val_mse(w));
  rep.training_mse.push_back(
      output_units_mse(residual_mse(phi_tr.leftCols(m), y_tr, w), net.out_std));
  double best_val = rep.validation_mse.back();
  int best_k = 0, since_best = 0;
  Eigen::MatrixXd best_w = w;

  // grow the cascade while validation error keeps falling
  for (int k = 0; k < options.max_hidden && since_best < options.patience; ++k) {
    const Eigen::MatrixXd residual = y_tr - phi_tr.leftCols(m) * w.transpose();
    Eigen::VectorXd unit = train_candidates(phi_tr.leftCols(m), residual, options, &rng);
    phi_tr.col(m) = (phi_tr.leftCols(m) * unit).array().tanh().matrix();
    if (has_val) phi_val.col(m) = (phi_val.leftCols(m) * unit).array().tanh().matrix();
    net.hidden.push_back(std::move(unit));
    ++m;
    w = fit_output_layer(phi_tr.leftCols(m), y_tr, options.ridge);
    rep.validation_mse.push_back(val_mse(w));
    rep.training_mse.push_back(
        output_units_mse(residual_mse(phi_tr.leftCols(m), y_tr, w), net.out_std));
    if (rep.validation_mse.back() < best_val * (1.0 - options.min_relative_gain)) {
      best_val = rep.validation_mse.back();
      best_k = k + 1;
      best_w = w;
      since_best = 0;
    } else {
      ++since_best;
    }
  }

  // keep the depth with the best validation error
  net.hidden.resize(static_cast<std::size_t>(best_k));
  net.out_w = best_w;
  rep.kept_hidden = best_k;
  if (report) *report = std::move(rep);
  return net;
}

std::size_t cascor_scratch_size(const CascorNet& net) {
  return static_cast<std::size_t>(1 + net.n_in + net.n_hidden());
}

void cascor_predict(const CascorNet& net, const double* in, double* out, double* scratch) {
  // normalized features
  double* f = scratch;
  f[0] = 1.0;
  for (int i = 0; i < net.n_in; ++i) f[1 + i] = (in[i] - net.in_mean(i)) / net.in_std(i);
  // hidden cascade, each unit over the inputs and the earlier units
  for (int k = 0; k < net.n_hidden(); ++k) {
    const Eigen::VectorXd& wk = net.hidden[static_cast<std::size_t>(k)];
    double s = 0;
    for (Eigen::Index i = 0; i < wk.size(); ++i) s += wk(i) * f[i];
    f[1 + net.n_in + k] = std::tanh(s);
  }
  // linear output layer, back to output units
  const Eigen::Index m = net.out_w.cols();
  for (int o = 0; o < net.n_out; ++o) {
    double s = 0;
    for (Eigen::Index i = 0; i < m; ++i) s += net.out_w(o, i) * f[i];
    out[o] = net.out_mean(o) + net.out_std(o) * s;
  }
}

double cascor_mse(const CascorNet& net, const Eigen::MatrixXd& inputs,
                  const Eigen::MatrixXd& targets) {
  if (inputs.cols() != net.n_in || targets.cols() != net.n_out || inputs.rows() != targets.rows())
    throw std::invalid_argument("cascor_mse: data does not match the network's sizes");
  std::vector<double> scratch(cascor_scratch_size(net));
  Eigen::RowVectorXd x(net.n_in), y(net.n_out);
  double sum = 0;
  for (Eigen::Index r = 0; r < inputs.rows(); ++r) {
    x = inputs.row(r);
    cascor_predict(net, x.data(), y.data(), scratch.data());
    sum += (y - targets.row(r)).squaredNorm();
  }
  return sum / static_cast<double>(inputs.rows() * targets.cols());
}

void WeightHasher::add(double v) {
  unsigned char bytes[sizeof v];
  std::memcpy(bytes, &v, sizeof v);
  for (unsigned char b : bytes) {
    state_ ^= b;
    state_ *= 1099511628211ull;
  }
}

void WeightHasher::add(std::int64_t v) {
  unsigned char bytes[sizeof v];
  std::memcpy(bytes, &v, sizeof v);
  for (unsigned char b : bytes) {
    state_ ^= b;
    state_ *= 1099511628211ull;
  }
}

void WeightHasher::add(const Eigen::Ref<const Eigen::MatrixXd>& m) {
  for (Eigen::Index c = 0; c < m.cols(); ++c)
    for (Eigen::Index r = 0; r < m.rows(); ++r) add(m(r, c));
}

std::string WeightHasher::hex() const {
  static const char* digits = "0123456789abcdef";
  std::string s(16, '0');
  for (int i = 0; i < 16; ++i) s[15 - i] = digits[(state_ >> (4 * i)) & 0xf];
  return s;
}

ModelFileError::ModelFileError(const std::filesystem::path& file, const std::string& reason)
    : std::runtime_error(file.string() + ": " + reason) {}

std::string cascor_checksum(const CascorNet& net) {
  WeightHasher h;
  h.add(static_cast<std::int64_t>(net.n_in));
  h.add(static_cast<std::int64_t>(net.n_out));
  h.add(static_cast<std::int64_t>(net.n_hidden()));
  h.add(net.in_mean);
  h.add(net.in_std);
  h.add(net.out_mean);
  h.add(net.out_std);
  for (const Eigen::VectorXd& wk : net.hidden) h.add(wk);
  h.add(net.out_w);
  return h.hex();
}

namespace {

nlohmann::json vector_json(const Eigen::VectorXd& v) {
  return nlohmann::json(std::vector<double>(v.data(), v.data() + v.size()));
}

Eigen::VectorXd json_vector(const nlohmann::json& j, const char* key, Eigen::Index size,
                            const std::filesystem::path& file) {
  const auto values = j.get<std::vector<double>>();
  if (static_cast<Eigen::Index>(values.size()) != size)
    throw ModelFileError(file, std::string("'") + key + "' has " + std::to_string(values.size()) +
                                   " values, expected " + std::to_string(size));
  Eigen::VectorXd v(size);
  for (Eigen::Index i = 0; i < size; ++i) {
    v(i) = values[static_cast<std::size_t>(i)];
    if (!std::isfinite(v(i)))
      throw ModelFileError(file, std::string("'") + key + "' holds a non-finite value");
  }
  return v;
}

}  // namespace

nlohmann::json cascor_to_json(const CascorNet& net) {
  nlohmann::json j;
  j["format"] = kCascorFormat;
  j["version"] = kCascorVersion;
  j["description"] = net.description;
  j["n_in"] = net.n_in;
  j["n_out"] = net.n_out;
  j["in_mean"] = vector_json(net.in_mean);
  j["in_std"] = vector_json(net.in_std);
  j["out_mean"] = vector_json(net.out_mean);
  j["out_std"] = vector_json(net.out_std);
  j["hidden"] = nlohmann::json::array();
  for (const Eigen::VectorXd& wk : net.hidden) j["hidden"].push_back(vector_json(wk));
  j["out_w"] = nlohmann::json::array();
  for (Eigen::Index o = 0; o < net.out_w.rows(); ++o)
    j["out_w"].push_back(vector_json(net.out_w.row(o).transpose()));
  j["checksum"] = cascor_checksum(net);
  return j;
}

CascorNet cascor_from_json(const nlohmann::json& j, const std::filesystem::path& file) {
  CascorNet net;
  try {
    if (!j.is_object() || j.value("format", "") != kCascorFormat)
      throw ModelFileError(file, std::string("not a cascade network file (format must be '") +
                                     kCascorFormat + "')");
    if (j.at("version").get<int>() != kCascorVersion)
      throw ModelFileError(file, "unsupported version " + j.at("version").dump());
    net.description = j.at("description").get<std::string>();
    net.n_in = j.at("n_in").get<int>();
    net.n_out = j.at("n_out").get<int>();
    if (net.n_in < 1 || net.n_out < 1) throw ModelFileError(file, "n_in and n_out must be >= 1");
    net.in_mean = json_vector(j.at("in_mean"), "in_mean", net.n_in, file);
    net.in_std = json_vector(j.at("in_std"), "in_std", net.n_in, file);
    net.out_mean = json_vector(j.at("out_mean"), "out_mean", net.n_out, file);
    net.out_std = json_vector(j.at("out_std"), "out_std", net.n_out, file);
    const nlohmann::json& hidden = j.at("hidden");
    if (!hidden.is_array()) throw ModelFileError(file, "'hidden' is not an array");
    for (std::size_t k = 0; k < hidden.size(); ++k)
      net.hidden.push_back(json_vector(hidden[k], "hidden", 1 + net.n_in + static_cast<int>(k), file));
    const nlohmann::json& out_w = j.at("out_w");
    if (!out_w.is_array() || static_cast<int>(out_w.size()) != net.n_out)
      throw ModelFileError(file, "'out_w' must hold n_out rows");
    net.out_w.resize(net.n_out, 1 + net.n_in + net.n_hidden());
    for (int o = 0; o < net.n_out; ++o)
      net.out_w.row(o) = json_vector(out_w[static_cast<std::size_t>(o)], "out_w",
                                     net.out_w.cols(), file).transpose();
    const std::string stored = j.at("checksum").get<std::string>();
    const std::string computed = cascor_checksum(net);
    if (stored != computed)
      throw ModelFileError(file, "checksum mismatch: file says " + stored + ", weights give " + computed);
  } catch (const nlohmann::json::exception& e) {
    throw ModelFileError(file, std::string("malformed network: ") + e.what());
  }
  return net;
}

nlohmann::json read_model_json(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw ModelFileError(file, "cannot open for reading");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw ModelFileError(file, std::string("malformed JSON: ") + e.what());
  }
}

void write_model_json(const nlohmann::json& j, const std::filesystem::path& file) {
  std::ofstream out(file);
  if (!out) throw ModelFileError(file, "cannot open for writing");
  out << j.dump(1) << '\n';
  out.flush();
  if (!out) throw ModelFileError(file, "write failed");
}

void save_cascor(const CascorNet& net, const std::filesystem::path& file) {
  write_model_json(cascor_to_json(net), file);
}

CascorNet load_cascor(const std::filesystem::path& file) {
  return cascor_from_json(read_model_json(file), file);
}

nlohmann::json numbers_to_json(const double* v, std::size_t size) {
  nlohmann::json j = nlohmann::json::array();
  for (std::size_t i = 0; i < size; ++i) j.push_back(v[i]);
  return j;
}

void numbers_from_json(const nlohmann::json& j, const char* key, const std::filesystem::path& file,
                       double* out, std::size_t size) {
  const nlohmann::json& a = j.at(key);
  if (!a.is_array() || a.size() != size) {
    throw ModelFileError(file, std::string("'") + key + "' must hold " + std::to_string(size) + " numbers");
  }
  for (std::size_t i = 0; i < size; ++i) {
    out[i] = a[i].get<double>();
    if (!std::isfinite(out[i])) throw ModelFileError(file, std::string("'") + key + "' holds a non-finite number");
  }
}

}  // namespace forcecap
