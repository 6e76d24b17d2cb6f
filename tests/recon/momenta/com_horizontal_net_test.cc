#include "recon/momenta/com_horizontal_net.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <random>

#include <gtest/gtest.h>

#include "recon/contract/board_geometry.h"
#include "recon/contract/session.h"
#include "tests/recon/alloc_counter.h"

namespace forcecap {
namespace {

constexpr double kGNet = 9.81;
constexpr double kNetMass = 70.0;
constexpr double kNetDt = 0.01;

// a synthetic recording: the true COM and the COP it implies (world x, y) per frame
struct Sway {
  ComSequence seq;
  std::vector<Eigen::Vector2d> cop;
};

// sum of sinusoids with its first two derivatives
struct Wave {
  std::vector<double> amp, omega, phase;
  void eval(double t, double* v, double* dv, double* ddv) const {
    *v = *dv = *ddv = 0;
    for (std::size_t i = 0; i < amp.size(); ++i) {
      const double s = std::sin(omega[i] * t + phase[i]), c = std::cos(omega[i] * t + phase[i]);
      *v += amp[i] * s;
      *dv += amp[i] * omega[i] * c;
      *ddv -= amp[i] * omega[i] * omega[i] * s;
    }
  }
};

// inverted-pendulum standing sway on two boards: COM sway (random sinusoids under a smooth
// start-up envelope) -> COP by the ZMP relation p = c - z c'' / (g + z'') -> split between the
// feet on the two boards -> rigid-plate corner loads plus 0.4 N noise per corner
Sway make_sway(std::uint64_t seed, double duration) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> noise(0, 0.4);
  auto wave = [&](int n, double amp_lo, double amp_hi, double f_lo, double f_hi) {
    Wave w;
    for (int i = 0; i < n; ++i) {
      w.amp.push_back(amp_lo + (amp_hi - amp_lo) * u(rng));
      w.omega.push_back(2 * M_PI * (f_lo + (f_hi - f_lo) * u(rng)));
      w.phase.push_back(2 * M_PI * u(rng));
    }
    return w;
  };
  const Wave wx = wave(4, 0.003, 0.010, 0.1, 0.8), wy = wave(4, 0.003, 0.010, 0.1, 0.8);
  const Wave wz = wave(1, 0.002, 0.006, 0.2, 0.5);
  const BoardPose left{0.0, 0.27, 0.0}, right{0.0, -0.27, 0.0};
  const double z0 = 0.95, x0 = 0.02, ramp = 2.0;

  Sway s;
  s.seq.body_weight_n = kNetMass * kGNet;
  const int frames = static_cast<int>(duration / kNetDt);
  for (int k = 0; k < frames; ++k) {
    const double t = k * kNetDt;
    // quintic smoothstep envelope and its derivatives
    const double tau = std::min(t / ramp, 1.0);
    const double e = tau < 1 ? tau * tau * tau * (10 - 15 * tau + 6 * tau * tau) : 1.0;
    const double de = tau < 1 ? 30 * tau * tau * (1 - tau) * (1 - tau) / ramp : 0.0;
    const double dde = tau < 1 ? 60 * tau * (1 - tau) * (1 - 2 * tau) / (ramp * ramp) : 0.0;
    double c[3], ddc[3];
    const Wave* waves[3] = {&wx, &wy, &wz};
    for (int a = 0; a < 3; ++a) {
      double v, dv, ddv;
      waves[a]->eval(t, &v, &dv, &ddv);
      c[a] = e * v;
      ddc[a] = dde * v + 2 * de * dv + e * ddv;
    }
    c[0] += x0;
    c[2] += z0;
    // zmp on the board surface and the vertical force
    const double fz = kNetMass * (kGNet + ddc[2]);
    const Eigen::Vector2d p(c[0] - c[2] * ddc[0] / (kGNet + ddc[2]), c[1] - c[2] * ddc[1] / (kGNet + ddc[2]));
    const double alpha = (p.y() - right.y) / (left.y - right.y);
    FrameLoads loads{};
    const BoardPose* poses[2] = {&left, &right};
    const double share[2] = {alpha, 1 - alpha};
    for (int b = 0; b < 2; ++b) {
      const Eigen::Vector3d cop_b = world_to_board(*poses[b], Eigen::Vector3d(p.x(), poses[b]->y, 0));
      const auto corner = corner_loads_from_cop(share[b] * fz, cop_b.head<2>());
      for (int i = 0; i < kNumCorners; ++i) loads[static_cast<std::size_t>(4 * b + i)] = corner[static_cast<std::size_t>(i)] + noise(rng);
    }
    s.seq.loads.push_back(loads);
    s.seq.com.emplace_back(c[0], c[1], kBoardSurfaceHeight + c[2]);
    s.cop.push_back(p);
  }
  return s;
}

ComTrainOptions train_options(int feedback_passes) {
  ComTrainOptions o;
  o.cascor.max_hidden = 4;
  o.cascor.pool_size = 4;
  o.cascor.candidate_epochs = 150;
  o.cascor.patience = 1;
  o.cascor.seed = 17;
  o.cascor.description = "com_horizontal_net_test synthetic sway, seeds 1-3, 40 s each";
  o.feedback_passes = feedback_passes;
  return o;
}

std::vector<ComSequence> training_set() {
  std::vector<ComSequence> v;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) v.push_back(make_sway(seed, 40.0).seq);
  return v;
}

// closed-loop RMSE (m) per axis of the estimator over a sway, from rest at the true start
Eigen::Vector2d closed_loop_rmse(const ComHorizontalNets& nets, const Sway& sway) {
  ComHorizontalEstimator est(nets, sway.seq.body_weight_n);
  est.reset(sway.seq.com[0].head<2>(), sway.seq.loads[0]);
  Eigen::Vector2d sq = Eigen::Vector2d::Zero();
  const std::size_t n = sway.seq.com.size();
  for (std::size_t t = 0; t + 1 < n; ++t) {
    const Eigen::Vector2d next = est.step(sway.seq.loads[t]);
    sq += (next - sway.seq.com[t + 1].head<2>()).cwiseAbs2();
  }
  return (sq / static_cast<double>(n - 1)).cwiseSqrt();
}

TEST(ComHorizontalNet, TrainingRowsFollowThePaperInputVector) {
  const Sway s = make_sway(5, 1.0);
  Eigen::MatrixXd in_x, out_x, in_y, out_y;
  build_com_training({s.seq}, 0, &in_x, &out_x);
  build_com_training({s.seq}, 1, &in_y, &out_y);
  const std::size_t n = s.seq.com.size();
  ASSERT_EQ(in_y.rows(), static_cast<Eigen::Index>(n - 3));
  ASSERT_EQ(in_y.cols(), kComNetInputs);
  // row r is frame t = r + 2
  const int r = 40;
  const std::size_t t = r + 2;
  const double w = s.seq.body_weight_n;
  EXPECT_DOUBLE_EQ(in_y(r, 0), s.seq.loads[t - 1][0] / w);
  EXPECT_DOUBLE_EQ(in_y(r, 15), s.seq.loads[t][7] / w);
  EXPECT_DOUBLE_EQ(in_y(r, 16), s.seq.com[t - 2].y());
  EXPECT_DOUBLE_EQ(in_y(r, 17), s.seq.com[t - 1].y());
  EXPECT_DOUBLE_EQ(in_y(r, 18), s.seq.com[t].y());
  EXPECT_DOUBLE_EQ(out_y(r, 0), s.seq.com[t + 1].y() - s.seq.com[t].y());
  // the last term is the other horizontal axis (the paper's Y-up c_z), read a second way: the
  // current-COM slot of the other axis's row of the same frame
  EXPECT_DOUBLE_EQ(in_y(r, 19), s.seq.com[t].x());
  EXPECT_DOUBLE_EQ(in_x(r, 19), s.seq.com[t].y());
  EXPECT_DOUBLE_EQ(in_y(r, 19), in_x(r, 18));
  EXPECT_DOUBLE_EQ(in_x(r, 19), in_y(r, 18));
  // never the height: the sway stands about a metre up, its horizontal COM within centimetres
  EXPECT_GT(s.seq.com[t].z() - std::abs(in_y(r, 19)), 0.5);
  // the loads of a frame sum to the body's vertical force (up to the corner noise)
  double sum = 0;
  for (int i = 0; i < kComNetLoads; ++i) sum += in_y(r, kComNetLoads + i);
  EXPECT_NEAR(sum, 1.0, 0.01);

  // with a fed-back history both COM terms come from the history, not the truth
  std::vector<Eigen::Vector3d> held = s.seq.com;
  for (Eigen::Vector3d& c : held) c += Eigen::Vector3d(0.03, -0.02, 0.0);
  std::vector<double> rows, targets;
  append_com_rows(s.seq, 0, held, &rows, &targets);
  const double* row = rows.data() + static_cast<std::size_t>(r) * kComNetInputs;
  EXPECT_DOUBLE_EQ(row[18], s.seq.com[t].x() + 0.03);
  EXPECT_DOUBLE_EQ(row[19], s.seq.com[t].y() - 0.02);
  EXPECT_DOUBLE_EQ(targets[static_cast<std::size_t>(r)], s.seq.com[t + 1].x() - (s.seq.com[t].x() + 0.03));
}

TEST(ComHorizontalNet, StreamingStepFeedsEachNetTheOtherAxis) {
  // linear nets (no hidden unit) fitted to "increment = the last input": the step must then move
  // x by the current y and y by the current x, both taken before either is updated
  Eigen::MatrixXd x(400, kComNetInputs);
  for (int r = 0; r < x.rows(); ++r)
    for (int c = 0; c < kComNetInputs; ++c) x(r, c) = std::sin(0.37 * r * (c + 1) + 0.11 * c);
  const Eigen::MatrixXd y = x.col(kComNetInputs - 1);
  CascorOptions co;
  co.max_hidden = 0;
  ComHorizontalNets nets;
  nets.net[0] = nets.net[1] = train_cascor(x, y, co);
  ComHorizontalEstimator est(nets, kNetMass * kGNet);
  FrameLoads loads{};
  loads.fill(kNetMass * kGNet / kComNetLoads);
  est.reset(Eigen::Vector2d(0.10, 0.30), loads);
  const Eigen::Vector2d next = est.step(loads);
  EXPECT_NEAR(next.x(), 0.10 + 0.30, 1e-6);
  EXPECT_NEAR(next.y(), 0.30 + 0.10, 1e-6);
  // the history has shifted: the second step adds the new other axis
  const Eigen::Vector2d after = est.step(loads);
  EXPECT_NEAR(after.x(), 0.40 + 0.40, 1e-6);
}

TEST(ComHorizontalNet, TracksAnUnseenSwayInClosedLoop) {
  const std::vector<ComSequence> train = training_set();
  const ComHorizontalNets forced = train_com_horizontal(train, train_options(0));
  const ComHorizontalNets fed = train_com_horizontal(train, train_options(1));
  const Sway test = make_sway(100, 40.0);

  // baselines: the COM taken as the COP, and the COM held at its start
  Eigen::Vector2d cop_sq = Eigen::Vector2d::Zero(), still_sq = Eigen::Vector2d::Zero();
  for (std::size_t t = 0; t < test.cop.size(); ++t) {
    const Eigen::Vector2d c = test.seq.com[t].head<2>();
    cop_sq += (test.cop[t] - c).cwiseAbs2();
    still_sq += (test.seq.com[0].head<2>() - c).cwiseAbs2();
  }
  const double n = static_cast<double>(test.cop.size());
  const Eigen::Vector2d cop_rmse = (cop_sq / n).cwiseSqrt(), still_rmse = (still_sq / n).cwiseSqrt();
  const Eigen::Vector2d forced_rmse = closed_loop_rmse(forced, test);
  const Eigen::Vector2d fed_rmse = closed_loop_rmse(fed, test);
  std::printf("unseen sway, closed loop RMSE (cm) x / y:\n"
              "  COM held still     %.3f / %.3f\n  COM = COP          %.3f / %.3f\n"
              "  teacher forced     %.3g / %.3g (hidden %d / %d)\n"
              "  + feedback pass    %.3f / %.3f (hidden %d / %d)\n",
              100 * still_rmse.x(), 100 * still_rmse.y(), 100 * cop_rmse.x(), 100 * cop_rmse.y(),
              100 * forced_rmse.x(), 100 * forced_rmse.y(), forced.net[0].n_hidden(),
              forced.net[1].n_hidden(), 100 * fed_rmse.x(), 100 * fed_rmse.y(),
              fed.net[0].n_hidden(), fed.net[1].n_hidden());
  // measured 0.53 / 0.51 cm with one feedback pass and the paper's input (0.55 / 0.49 with the
  // height as the last input, before issue 12)
  EXPECT_LT(fed_rmse.x(), 0.007);
  EXPECT_LT(fed_rmse.y(), 0.007);
  EXPECT_LT(fed_rmse.x(), 0.6 * std::min(still_rmse.x(), cop_rmse.x()));
  EXPECT_LT(fed_rmse.y(), 0.6 * std::min(still_rmse.y(), cop_rmse.y()));
  // exposure bias: the teacher-forced nets alone run away in closed loop
  EXPECT_FALSE(forced_rmse.maxCoeff() < 0.02);
}

TEST(ComHorizontalNet, StepAllocatesNothing) {
  const ComHorizontalNets nets = train_com_horizontal({make_sway(7, 10.0).seq}, train_options(0));
  const Sway s = make_sway(8, 2.0);
  ComHorizontalEstimator est(nets, s.seq.body_weight_n);
  est.reset(s.seq.com[0].head<2>(), s.seq.loads[0]);
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  const long before = testing::allocation_count();
  for (std::size_t t = 0; t < s.seq.com.size(); ++t) sum += est.step(s.seq.loads[t]);
  EXPECT_EQ(testing::allocation_count(), before);
  EXPECT_TRUE(sum.allFinite());
}

TEST(ComHorizontalNet, SaveLoadRoundTripGivesTheSameEstimates) {
  const ComHorizontalNets nets = train_com_horizontal({make_sway(10, 10.0).seq}, train_options(0));
  const std::filesystem::path dir(FORCECAP_TEST_TMP);
  save_com_horizontal_nets(nets, dir / "com_nets_rt.json");
  const ComHorizontalNets back = load_com_horizontal_nets(dir / "com_nets_rt.json");
  for (int a = 0; a < 2; ++a) EXPECT_EQ(cascor_checksum(back.net[a]), cascor_checksum(nets.net[a]));
  const Sway s = make_sway(11, 2.0);
  ComHorizontalEstimator e1(nets, s.seq.body_weight_n), e2(back, s.seq.body_weight_n);
  e1.reset(s.seq.com[0].head<2>(), s.seq.loads[0]);
  e2.reset(s.seq.com[0].head<2>(), s.seq.loads[0]);
  for (std::size_t t = 0; t < s.seq.com.size(); ++t) {
    const Eigen::Vector2d a = e1.step(s.seq.loads[t]);
    const Eigen::Vector2d b = e2.step(s.seq.loads[t]);
    ASSERT_TRUE((a.array() == b.array()).all()) << "frame " << t;
  }

  // a net of the wrong shape is refused, naming the file
  Eigen::MatrixXd x(50, 3);
  for (int r = 0; r < 50; ++r)
    for (int c = 0; c < 3; ++c) x(r, c) = std::sin(1.7 * r + 0.9 * c);
  const Eigen::MatrixXd y = x.col(0);
  ComHorizontalNets wrong = nets;
  CascorOptions co;
  co.max_hidden = 0;
  wrong.net[1] = train_cascor(x, y, co);
  save_com_horizontal_nets(wrong, dir / "com_nets_wrong.json");
  try {
    load_com_horizontal_nets(dir / "com_nets_wrong.json");
    FAIL() << "wrong-shaped net loaded";
  } catch (const ModelFileError& e) {
    EXPECT_NE(std::string(e.what()).find("com_nets_wrong.json"), std::string::npos);
  }
}

TEST(ComHorizontalNet, RejectsMismatchedNetsAndSequences) {
  ComHorizontalNets wrong;
  wrong.net[0].n_in = 3;
  wrong.net[0].n_out = 1;
  wrong.net[1] = wrong.net[0];
  EXPECT_THROW(ComHorizontalEstimator(wrong, 700.0), std::invalid_argument);
  ComSequence bad = make_sway(9, 1.0).seq;
  bad.com.pop_back();
  Eigen::MatrixXd in, out;
  EXPECT_THROW(build_com_training({bad}, 0, &in, &out), std::invalid_argument);
}

}  // namespace
}  // namespace forcecap
