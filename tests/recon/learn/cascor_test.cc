#include "recon/learn/cascor.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "tests/recon/alloc_counter.h"

namespace forcecap {
namespace {

// seeded uniform samples on [lo, hi]
Eigen::MatrixXd uniform_rows(int rows, int cols, double lo, double hi, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(lo, hi);
  Eigen::MatrixXd m(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) m(r, c) = u(rng);
  return m;
}

Eigen::MatrixXd sin_targets(const Eigen::MatrixXd& x) { return x.array().sin().matrix(); }

Eigen::MatrixXd xor_targets(const Eigen::MatrixXd& x) {
  // smooth XOR: positive in the first and third quadrants, negative in the others
  Eigen::MatrixXd y(x.rows(), 1);
  for (Eigen::Index r = 0; r < x.rows(); ++r) y(r, 0) = std::tanh(3 * x(r, 0)) * std::tanh(3 * x(r, 1));
  return y;
}

CascorOptions quick_options(std::uint64_t seed) {
  CascorOptions o;
  o.max_hidden = 10;
  o.seed = seed;
  o.description = "cascor_test";
  return o;
}

// a copy of the network with the cascade cut away: the least-squares linear model alone
CascorNet linear_only(const Eigen::MatrixXd& x, const Eigen::MatrixXd& y) {
  CascorOptions o = quick_options(3);
  o.max_hidden = 0;
  return train_cascor(x, y, o);
}

TEST(Cascor, LearnsSineFarBetterThanLinear) {
  const Eigen::MatrixXd x = uniform_rows(600, 1, -M_PI, M_PI, 11);
  const Eigen::MatrixXd xt = uniform_rows(400, 1, -M_PI, M_PI, 12);
  CascorReport report;
  const CascorNet net = train_cascor(x, sin_targets(x), quick_options(5), &report);
  const double mse_net = cascor_mse(net, xt, sin_targets(xt));
  const double mse_lin = cascor_mse(linear_only(x, sin_targets(x)), xt, sin_targets(xt));
  std::printf("sin: linear test MSE %.3e, cascor test MSE %.3e with %d hidden units\n", mse_lin,
              mse_net, net.n_hidden());
  EXPECT_GT(mse_lin, 0.15);  // the best line leaves 1/2 - 3/pi^2 = 0.196
  EXPECT_LT(mse_net, 1e-3);
  EXPECT_LT(mse_net, 0.01 * mse_lin);
  EXPECT_GE(net.n_hidden(), 1);
}

TEST(Cascor, LearnsXorFarBetterThanLinear) {
  const Eigen::MatrixXd x = uniform_rows(800, 2, -1, 1, 21);
  const Eigen::MatrixXd xt = uniform_rows(400, 2, -1, 1, 22);
  const CascorNet net = train_cascor(x, xor_targets(x), quick_options(6));
  const double mse_net = cascor_mse(net, xt, xor_targets(xt));
  const double mse_lin = cascor_mse(linear_only(x, xor_targets(x)), xt, xor_targets(xt));
  std::printf("xor: linear test MSE %.3e, cascor test MSE %.3e with %d hidden units\n", mse_lin,
              mse_net, net.n_hidden());
  EXPECT_GT(mse_lin, 0.3);  // a line cannot do better than predicting the mean here
  EXPECT_LT(mse_net, 0.02 * mse_lin);
}

TEST(Cascor, LearnsSeveralOutputsAtOnce) {
  const Eigen::MatrixXd x = uniform_rows(600, 1, -M_PI, M_PI, 31);
  Eigen::MatrixXd y(x.rows(), 2);
  y.col(0) = x.col(0).array().sin().matrix();
  y.col(1) = 3.0 * x.col(0).array().cos().matrix();
  const CascorNet net = train_cascor(x, y, quick_options(7));
  ASSERT_EQ(net.n_out, 2);
  const Eigen::MatrixXd xt = uniform_rows(200, 1, -M_PI, M_PI, 32);
  Eigen::MatrixXd yt(xt.rows(), 2);
  yt.col(0) = xt.col(0).array().sin().matrix();
  yt.col(1) = 3.0 * xt.col(0).array().cos().matrix();
  const double mse = cascor_mse(net, xt, yt);
  // the trivial answer, each output's mean: its MSE is the outputs' mean variance (1/2 + 9/2) / 2
  const double mean_mse =
      (yt.rowwise() - yt.colwise().mean()).squaredNorm() / static_cast<double>(yt.size());
  std::printf("sin, 3 cos: cascor test MSE %.3e with %d hidden units; the outputs' means %.3e\n", mse,
              net.n_hidden(), mean_mse);
  EXPECT_LT(mse, 0.01);
  EXPECT_NEAR(mean_mse, 2.5, 0.3);
  EXPECT_LT(mse, 0.01 * mean_mse);
}

TEST(Cascor, AddsUnitsOnlyWhileTheyHelp) {
  // a linear target with noise: no hidden unit can beat the linear model on held-out rows
  const Eigen::MatrixXd x = uniform_rows(500, 2, -1, 1, 41);
  const Eigen::MatrixXd noise = uniform_rows(500, 1, -0.1, 0.1, 42);
  const Eigen::MatrixXd y = 2 * x.col(0) - x.col(1) + noise;
  CascorReport report;
  const CascorNet lin = train_cascor(x, y, quick_options(8), &report);
  EXPECT_EQ(lin.n_hidden(), 0);
  EXPECT_EQ(report.kept_hidden, 0);

  // on a noisy sine the kept depth has the best validation error seen, the first units helped,
  // and the cascade stopped once the noise floor was reached
  const Eigen::MatrixXd xs = uniform_rows(600, 1, -M_PI, M_PI, 43);
  const Eigen::MatrixXd ys = sin_targets(xs) + uniform_rows(600, 1, -0.2, 0.2, 44);
  CascorOptions o = quick_options(9);
  o.max_hidden = 30;
  const CascorNet net = train_cascor(xs, ys, o, &report);
  std::printf("noisy sine: %d hidden units kept, %zu tried, validation MSE linear %.3e, kept %.3e\n",
              net.n_hidden(), report.validation_mse.size() - 1, report.validation_mse[0],
              report.validation_mse[report.kept_hidden]);
  EXPECT_GE(net.n_hidden(), 1);
  EXPECT_LT(report.validation_mse[1], 0.5 * report.validation_mse[0]);
  ASSERT_EQ(report.kept_hidden, net.n_hidden());
  for (double v : report.validation_mse) EXPECT_GE(v, report.validation_mse[report.kept_hidden]);
  EXPECT_LT(static_cast<int>(report.validation_mse.size()), o.max_hidden + 1);
  EXPECT_LE(static_cast<int>(report.validation_mse.size()) - 1, report.kept_hidden + o.patience);
}

TEST(Cascor, SameSeedGivesIdenticalWeights) {
  const Eigen::MatrixXd x = uniform_rows(400, 2, -1, 1, 51);
  const CascorNet a = train_cascor(x, xor_targets(x), quick_options(10));
  const CascorNet b = train_cascor(x, xor_targets(x), quick_options(10));
  const CascorNet c = train_cascor(x, xor_targets(x), quick_options(11));
  ASSERT_EQ(a.n_hidden(), b.n_hidden());
  for (int k = 0; k < a.n_hidden(); ++k)
    EXPECT_TRUE((a.hidden[k].array() == b.hidden[k].array()).all());
  EXPECT_TRUE((a.out_w.array() == b.out_w.array()).all());
  EXPECT_EQ(cascor_checksum(a), cascor_checksum(b));
  EXPECT_NE(cascor_checksum(a), cascor_checksum(c));
}

TEST(Cascor, SaveLoadRoundTripIsExact) {
  const Eigen::MatrixXd x = uniform_rows(400, 2, -1, 1, 61);
  const CascorNet net = train_cascor(x, xor_targets(x), quick_options(12));
  const std::filesystem::path file = std::filesystem::path(FORCECAP_TEST_TMP) / "cascor_rt.json";
  save_cascor(net, file);
  const CascorNet back = load_cascor(file);
  EXPECT_EQ(back.description, net.description);
  ASSERT_EQ(back.n_hidden(), net.n_hidden());
  EXPECT_TRUE((back.in_mean.array() == net.in_mean.array()).all());
  EXPECT_TRUE((back.in_std.array() == net.in_std.array()).all());
  EXPECT_TRUE((back.out_mean.array() == net.out_mean.array()).all());
  EXPECT_TRUE((back.out_std.array() == net.out_std.array()).all());
  for (int k = 0; k < net.n_hidden(); ++k)
    EXPECT_TRUE((back.hidden[k].array() == net.hidden[k].array()).all());
  EXPECT_TRUE((back.out_w.array() == net.out_w.array()).all());
  EXPECT_EQ(cascor_checksum(back), cascor_checksum(net));
  EXPECT_EQ(cascor_mse(back, x, xor_targets(x)), cascor_mse(net, x, xor_targets(x)));
}

TEST(Cascor, LoadRejectsBadChecksumAndMalformedFiles) {
  const Eigen::MatrixXd x = uniform_rows(200, 1, -M_PI, M_PI, 71);
  const CascorNet net = train_cascor(x, sin_targets(x), quick_options(13));
  const std::filesystem::path dir = std::filesystem::path(FORCECAP_TEST_TMP);

  // one weight changed: checksum mismatch
  nlohmann::json j = cascor_to_json(net);
  j["out_w"][0][0] = j["out_w"][0][0].get<double>() + 1e-9;
  const std::filesystem::path tampered = dir / "cascor_tampered.json";
  write_model_json(j, tampered);
  try {
    load_cascor(tampered);
    FAIL() << "tampered file loaded";
  } catch (const ModelFileError& e) {
    EXPECT_NE(std::string(e.what()).find("cascor_tampered.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("checksum"), std::string::npos);
  }

  // truncated JSON
  const std::string text = cascor_to_json(net).dump();
  const std::filesystem::path truncated = dir / "cascor_truncated.json";
  std::ofstream(truncated) << text.substr(0, text.size() / 2);
  try {
    load_cascor(truncated);
    FAIL() << "truncated file loaded";
  } catch (const ModelFileError& e) {
    EXPECT_NE(std::string(e.what()).find("cascor_truncated.json"), std::string::npos);
  }

  // wrong size of a weight vector
  nlohmann::json k = cascor_to_json(net);
  k["in_mean"].push_back(0.0);
  const std::filesystem::path sized = dir / "cascor_badsize.json";
  write_model_json(k, sized);
  EXPECT_THROW(load_cascor(sized), ModelFileError);

  // missing file
  EXPECT_THROW(load_cascor(dir / "no_such_net.json"), ModelFileError);
}

TEST(Cascor, PredictAllocatesNothing) {
  const Eigen::MatrixXd x = uniform_rows(400, 2, -1, 1, 81);
  const CascorNet net = train_cascor(x, xor_targets(x), quick_options(14));
  ASSERT_GE(net.n_hidden(), 1);
  std::vector<double> scratch(cascor_scratch_size(net));
  double in[2] = {0.3, -0.4};
  double out[1] = {0};
  double sum = 0;
  const long before = testing::allocation_count();
  for (int i = 0; i < 1000; ++i) {
    in[0] = -1 + 0.002 * i;
    cascor_predict(net, in, out, scratch.data());
    sum += out[0];
  }
  EXPECT_EQ(testing::allocation_count(), before);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(Cascor, RejectsBadTrainingData) {
  Eigen::MatrixXd x = uniform_rows(50, 1, -1, 1, 91);
  const Eigen::MatrixXd y = x;
  EXPECT_THROW(train_cascor(x, y.topRows(40), quick_options(1)), std::invalid_argument);
  x(3, 0) = std::nan("");
  EXPECT_THROW(train_cascor(x, y, quick_options(1)), std::invalid_argument);
}

}  // namespace
}  // namespace forcecap
