// Helpers shared by the tests of recon/contract: a fresh temporary directory, whole-file read and
// write, the SessionError a call throws, and a session with every stream filled with values that
// stress the number formatting, compared bit for bit.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "recon/contract/session.h"

namespace forcecap::contract_test {

namespace fs = std::filesystem;

inline fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(FORCECAP_TEST_TMP) / ("session_" + name);
  fs::remove_all(dir);
  return dir;
}

inline std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void spit(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

// Runs fn and returns the SessionError it throws; fails the test if it throws nothing.
template <typename Fn>
SessionError error_of(Fn&& fn) {
  try {
    fn();
  } catch (const SessionError& e) {
    return e;
  }
  ADD_FAILURE() << "no SessionError thrown";
  return SessionError("", -1, "");
}

// Random doubles over many magnitudes, with the awkward ones (-0, subnormals, huge) mixed in.
class Values {
 public:
  explicit Values(std::uint64_t seed) : rng_(seed) {}
  double operator()() {
    const int pick = static_cast<int>(rng_() % 16);
    if (pick == 0) return -0.0;
    if (pick == 1) return std::numeric_limits<double>::denorm_min() * static_cast<double>(rng_() % 1000 + 1);
    if (pick == 2) return std::numeric_limits<double>::max() / static_cast<double>(rng_() % 1000 + 1);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::uniform_int_distribution<int> e(-30, 30);
    return u(rng_) * std::pow(10.0, e(rng_));
  }
  Eigen::Vector3d vec() { return {(*this)(), (*this)(), (*this)()}; }
  bool flag() { return (rng_() & 1) != 0; }

 private:
  std::mt19937_64 rng_;
};

inline SessionMeta full_meta() {
  SessionMeta m;
  m.source = "live";
  m.subject = {1.8312345678901234, 81.25, Sex::kFemale};
  m.boards[0] = {0.1, 0.17, 0.001};
  m.boards[1] = {-0.1, -0.170000000000001, -3.0e-5};
  m.camera.position = {2.5, 0.25, 1.125};
  m.camera.look_at = {0.0, -0.0, 0.9};
  m.devices = {"boards", "hands", "imu", "skeleton"};
  m.board_rate_hz = 54.7;
  m.hand_rate_hz = 68.0;
  m.imu_rate_hz = 100.5;
  m.skeleton_rate_hz = 29.97;
  m.scenario = "sway_and_squat";
  m.seed = 18446744073709551615ull;
  m.qpos_names = {"root_x", "root_y", "root_z", "root_qw", "root_qx", "root_qy", "root_qz",
                  "q_lhip_x", "q_lknee"};
  m.physics = {0.4375, 1.0 / 3.0, true, false, "fell at t=3.2 s", 0.0005};
  m.calibration_json = nlohmann::ordered_json{{"weight_n", 686.7}, {"tare", {0.5, 1e-9, -2.0}}}.dump();
  m.calibration_start_s = 0.25;
  m.calibration_end_s = 1.5;
  m.stance = kStanceArmsDown;
  m.notes = "line one\nline \"two\"";
  m.warnings = {"subject mass 81.2 kg disagrees with the board's 75.0 kg"};
  return m;
}

// A session with every stream: interleaved boards with equal timestamps across boards, both
// IMU hands at the same times, and values chosen to stress the number formatting.
inline Session full_session(std::uint64_t seed) {
  Values v(seed);
  Session s;
  s.meta = full_meta();
  const std::size_t nq = s.meta.qpos_names.size();
  for (int i = 0; i < 40; ++i) {
    const double t = 0.0181 * i;
    for (int b = 0; b < kNumBoards; ++b) {
      BoardSample bs{t, b, {v(), v(), v(), v()}};
      s.boards.push_back(bs);
    }
    s.hands.push_back({t + 0.003, v.vec(), v.vec(), v.flag(), v.flag()});
    for (int h = 0; h < 2; ++h) s.imu.push_back({t, h, v.vec(), v.vec()});
    SkeletonSample sk;
    sk.t = t * 2 + 100.0;
    for (int j = 0; j < kNumSkeletonJoints; ++j) {
      sk.pos[static_cast<std::size_t>(j)] = v.vec();
      sk.confidence[static_cast<std::size_t>(j)] = v();
    }
    s.skeleton.push_back(sk);
    TruthRecord tr;
    tr.t = t;
    tr.qpos = Eigen::VectorXd::NullaryExpr(static_cast<Eigen::Index>(nq), [&] { return v(); });
    for (Eigen::Vector3d* x : {&tr.com, &tr.p, &tr.l, &tr.lhand, &tr.rhand, &tr.lfoot, &tr.rfoot,
                               &tr.lgrf, &tr.rgrf}) {
      *x = v.vec();
    }
    tr.lcontact = v.flag();
    tr.rcontact = v.flag();
    s.truth.push_back(tr);
    PoseRecord pr;
    pr.t = t;
    pr.qpos = Eigen::VectorXd::NullaryExpr(static_cast<Eigen::Index>(nq), [&] { return v(); });
    for (Eigen::Vector3d* x : {&pr.com, &pr.p, &pr.l, &pr.lfoot, &pr.rfoot}) *x = v.vec();
    pr.lcontact = v.flag();
    pr.rcontact = v.flag();
    pr.flags = i == 7 ? 0xffffffffu : static_cast<std::uint32_t>(i % 32);
    s.poses.push_back(pr);
  }
  return s;
}

// Bitwise equality of doubles (NaN equals NaN of the same bits; -0 differs from 0).
inline bool same(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }
inline bool same(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return same(a.x(), b.x()) && same(a.y(), b.y()) && same(a.z(), b.z());
}
inline bool same(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  if (a.size() != b.size()) return false;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    if (!same(a[i], b[i])) return false;
  }
  return true;
}

inline void expect_same_meta(const SessionMeta& a, const SessionMeta& b) {
  EXPECT_EQ(a.format_version, b.format_version);
  EXPECT_EQ(a.source, b.source);
  EXPECT_EQ(a.subject.height, b.subject.height);
  EXPECT_EQ(a.subject.mass, b.subject.mass);
  EXPECT_EQ(a.subject.sex, b.subject.sex);
  for (std::size_t i = 0; i < kNumBoards; ++i) {
    EXPECT_TRUE(same(a.boards[i].x, b.boards[i].x));
    EXPECT_TRUE(same(a.boards[i].y, b.boards[i].y));
    EXPECT_TRUE(same(a.boards[i].yaw, b.boards[i].yaw));
  }
  EXPECT_TRUE(same(a.camera.position, b.camera.position));
  EXPECT_TRUE(same(a.camera.look_at, b.camera.look_at));
  EXPECT_EQ(a.devices, b.devices);
  EXPECT_EQ(a.board_rate_hz, b.board_rate_hz);
  EXPECT_EQ(a.hand_rate_hz, b.hand_rate_hz);
  EXPECT_EQ(a.imu_rate_hz, b.imu_rate_hz);
  EXPECT_EQ(a.skeleton_rate_hz, b.skeleton_rate_hz);
  EXPECT_EQ(a.scenario, b.scenario);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.qpos_names, b.qpos_names);
  EXPECT_TRUE(same(a.physics.newton_residual_pct_bw, b.physics.newton_residual_pct_bw));
  EXPECT_TRUE(same(a.physics.euler_residual_pct, b.physics.euler_residual_pct));
  EXPECT_EQ(a.physics.fell, b.physics.fell);
  EXPECT_EQ(a.physics.foot_slid, b.physics.foot_slid);
  EXPECT_EQ(a.physics.failure, b.physics.failure);
  EXPECT_EQ(a.physics.timestep_s, b.physics.timestep_s);
  EXPECT_EQ(a.calibration_json, b.calibration_json);
  EXPECT_EQ(a.subject_mass_given, b.subject_mass_given);
  EXPECT_EQ(a.board_present, b.board_present);
  EXPECT_EQ(a.calibration_start_s, b.calibration_start_s);
  EXPECT_EQ(a.calibration_end_s, b.calibration_end_s);
  EXPECT_EQ(a.stance, b.stance);
  EXPECT_EQ(a.notes, b.notes);
  EXPECT_EQ(a.warnings, b.warnings);
  EXPECT_EQ(a.has_rig_fields, b.has_rig_fields);
}

inline void expect_same_streams(const Session& a, const Session& b) {
  ASSERT_EQ(a.boards.size(), b.boards.size());
  for (std::size_t i = 0; i < a.boards.size(); ++i) {
    EXPECT_EQ(a.boards[i].t, b.boards[i].t);
    EXPECT_EQ(a.boards[i].board, b.boards[i].board);
    for (std::size_t c = 0; c < kNumCorners; ++c) {
      EXPECT_TRUE(same(a.boards[i].load[c], b.boards[i].load[c])) << i << " " << c;
    }
  }
  ASSERT_EQ(a.hands.size(), b.hands.size());
  for (std::size_t i = 0; i < a.hands.size(); ++i) {
    EXPECT_EQ(a.hands[i].t, b.hands[i].t);
    EXPECT_TRUE(same(a.hands[i].left, b.hands[i].left));
    EXPECT_TRUE(same(a.hands[i].right, b.hands[i].right));
    EXPECT_EQ(a.hands[i].left_valid, b.hands[i].left_valid);
    EXPECT_EQ(a.hands[i].right_valid, b.hands[i].right_valid);
  }
  ASSERT_EQ(a.imu.size(), b.imu.size());
  for (std::size_t i = 0; i < a.imu.size(); ++i) {
    EXPECT_EQ(a.imu[i].t, b.imu[i].t);
    EXPECT_EQ(a.imu[i].hand, b.imu[i].hand);
    EXPECT_TRUE(same(a.imu[i].accel, b.imu[i].accel));
    EXPECT_TRUE(same(a.imu[i].gyro, b.imu[i].gyro));
  }
  ASSERT_EQ(a.skeleton.size(), b.skeleton.size());
  for (std::size_t i = 0; i < a.skeleton.size(); ++i) {
    EXPECT_EQ(a.skeleton[i].t, b.skeleton[i].t);
    for (std::size_t j = 0; j < kNumSkeletonJoints; ++j) {
      EXPECT_TRUE(same(a.skeleton[i].pos[j], b.skeleton[i].pos[j]));
      EXPECT_TRUE(same(a.skeleton[i].confidence[j], b.skeleton[i].confidence[j]));
    }
  }
  ASSERT_EQ(a.truth.size(), b.truth.size());
  for (std::size_t i = 0; i < a.truth.size(); ++i) {
    const TruthRecord &x = a.truth[i], &y = b.truth[i];
    EXPECT_EQ(x.t, y.t);
    EXPECT_TRUE(same(x.qpos, y.qpos));
    EXPECT_TRUE(same(x.com, y.com) && same(x.p, y.p) && same(x.l, y.l) && same(x.lhand, y.lhand) &&
                same(x.rhand, y.rhand) && same(x.lfoot, y.lfoot) && same(x.rfoot, y.rfoot) &&
                same(x.lgrf, y.lgrf) && same(x.rgrf, y.rgrf));
    EXPECT_EQ(x.lcontact, y.lcontact);
    EXPECT_EQ(x.rcontact, y.rcontact);
  }
  ASSERT_EQ(a.poses.size(), b.poses.size());
  for (std::size_t i = 0; i < a.poses.size(); ++i) {
    const PoseRecord &x = a.poses[i], &y = b.poses[i];
    EXPECT_EQ(x.t, y.t);
    EXPECT_TRUE(same(x.qpos, y.qpos));
    EXPECT_TRUE(same(x.com, y.com) && same(x.p, y.p) && same(x.l, y.l) && same(x.lfoot, y.lfoot) &&
                same(x.rfoot, y.rfoot));
    EXPECT_EQ(x.lcontact, y.lcontact);
    EXPECT_EQ(x.rcontact, y.rcontact);
    EXPECT_EQ(x.flags, y.flags);
  }
}

// every file of a full session directory is byte-identical in both
inline void expect_same_files(const fs::path& a, const fs::path& b) {
  for (const char* f : {"session.json", "boards.csv", "hands.csv", "imu.csv", "skeleton.csv",
                        "truth.csv", "poses.csv"}) {
    EXPECT_EQ(slurp(a / f), slurp(b / f)) << f;
  }
}

}  // namespace forcecap::contract_test
