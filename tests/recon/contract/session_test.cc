#include "recon/contract/session.h"

#include <sys/wait.h>
#include <unistd.h>

#include <bit>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace forcecap {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(FORCECAP_TEST_TMP) / ("session_" + name);
  fs::remove_all(dir);
  return dir;
}

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void spit(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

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

SessionMeta full_meta() {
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
  m.physics = {0.4375, 1.0 / 3.0, true, false, "fell at t=3.2 s"};
  m.calibration_json = nlohmann::ordered_json{{"weight_n", 686.7}, {"tare", {0.5, 1e-9, -2.0}}}.dump();
  return m;
}

// A session with every stream: interleaved boards with equal timestamps across boards, both
// IMU hands at the same times, and values chosen to stress the number formatting.
Session full_session(std::uint64_t seed) {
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
bool same(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }
bool same(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return same(a.x(), b.x()) && same(a.y(), b.y()) && same(a.z(), b.z());
}
bool same(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  if (a.size() != b.size()) return false;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    if (!same(a[i], b[i])) return false;
  }
  return true;
}

void expect_same_meta(const SessionMeta& a, const SessionMeta& b) {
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
  EXPECT_EQ(a.calibration_json, b.calibration_json);
}

void expect_same_streams(const Session& a, const Session& b) {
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

// ---------------------------------------------------------------------------------------------
// round trip

TEST(Session, EveryStreamRoundTripsBitExactly) {
  const fs::path dir = fresh_dir("roundtrip");
  const Session original = full_session(1);
  write_session(dir, original);
  const Session back = read_session(dir);
  expect_same_meta(original.meta, back.meta);
  expect_same_streams(original, back);
  EXPECT_TRUE(back.warnings.empty());
  // writing what was read gives the same bytes: the format has one spelling of each value
  const fs::path again = fresh_dir("roundtrip_again");
  write_session(again, back);
  for (const char* f : {"session.json", "boards.csv", "hands.csv", "imu.csv", "skeleton.csv",
                        "truth.csv", "poses.csv"}) {
    EXPECT_EQ(slurp(dir / f), slurp(again / f)) << f;
  }
}

TEST(Session, HeadersAreTheDocumentedColumns) {
  const fs::path dir = fresh_dir("headers");
  write_session(dir, full_session(2));
  auto header = [&](const char* f) {
    const std::string text = slurp(dir / f);
    return text.substr(0, text.find('\n'));
  };
  EXPECT_EQ(header("boards.csv"), "t,board,tr,br,tl,bl");
  EXPECT_EQ(header("hands.csv"),
            "t,lhand_x,lhand_y,lhand_z,rhand_x,rhand_y,rhand_z,lhand_valid,rhand_valid");
  EXPECT_EQ(header("imu.csv"), "t,hand,accel_x,accel_y,accel_z,gyro_x,gyro_y,gyro_z");
  const std::string sk = header("skeleton.csv");
  EXPECT_EQ(sk.rfind("t,head_x,head_y,head_z,head_conf,neck_x,neck_y,neck_z,neck_conf,torso_x,", 0), 0u);
  const std::string sk_end = ",rfoot_x,rfoot_y,rfoot_z,rfoot_conf";
  EXPECT_EQ(sk.substr(sk.size() - sk_end.size()), sk_end);
  EXPECT_EQ(session_columns("skeleton.csv", {}).size(), 1u + 4u * kNumSkeletonJoints);
  EXPECT_EQ(session_columns("skeleton.csv", {}).back(), "rfoot_conf");
  const std::string q = "root_x,root_y,root_z,root_qw,root_qx,root_qy,root_qz,q_lhip_x,q_lknee";
  EXPECT_EQ(header("truth.csv"),
            "t," + q +
                ",com_x,com_y,com_z,p_x,p_y,p_z,l_x,l_y,l_z,lhand_x,lhand_y,lhand_z,rhand_x,"
                "rhand_y,rhand_z,lfoot_x,lfoot_y,lfoot_z,rfoot_x,rfoot_y,rfoot_z,lgrf_x,lgrf_y,"
                "lgrf_z,rgrf_x,rgrf_y,rgrf_z,lcontact,rcontact");
  EXPECT_EQ(header("poses.csv"),
            "t," + q +
                ",com_x,com_y,com_z,p_x,p_y,p_z,l_x,l_y,l_z,lfoot_x,lfoot_y,lfoot_z,rfoot_x,"
                "rfoot_y,rfoot_z,lcontact,rcontact,flags");
  EXPECT_THROW(session_columns("other.csv", {}), std::invalid_argument);
}

TEST(Session, NonFiniteMetadataRoundTrips) {
  const fs::path dir = fresh_dir("meta_nonfinite");
  Session s;
  s.meta.physics.newton_residual_pct_bw = std::numeric_limits<double>::quiet_NaN();
  s.meta.physics.euler_residual_pct = std::numeric_limits<double>::infinity();
  s.meta.boards[1].yaw = -std::numeric_limits<double>::infinity();
  write_session(dir, s);
  const Session back = read_session(dir);
  EXPECT_TRUE(std::isnan(back.meta.physics.newton_residual_pct_bw));
  EXPECT_EQ(back.meta.physics.euler_residual_pct, std::numeric_limits<double>::infinity());
  EXPECT_EQ(back.meta.boards[1].yaw, -std::numeric_limits<double>::infinity());
}

TEST(Session, OnlyNonEmptyOrListedStreamsAreWritten) {
  const fs::path dir = fresh_dir("which_files");
  Session s = full_session(3);
  write_session(dir, s);  // every file exists now
  s.meta.devices = {"boards", "imu"};
  s.imu.clear();
  s.hands.clear();
  s.skeleton.clear();
  s.truth.clear();
  write_session(dir, s);
  EXPECT_TRUE(fs::exists(dir / "boards.csv"));
  EXPECT_TRUE(fs::exists(dir / "poses.csv"));
  // listed but empty: header only
  EXPECT_EQ(slurp(dir / "imu.csv"), "t,hand,accel_x,accel_y,accel_z,gyro_x,gyro_y,gyro_z\n");
  // neither listed nor non-empty: the stale file of the first write is gone
  EXPECT_FALSE(fs::exists(dir / "hands.csv"));
  EXPECT_FALSE(fs::exists(dir / "skeleton.csv"));
  EXPECT_FALSE(fs::exists(dir / "truth.csv"));
  const Session back = read_session(dir);
  EXPECT_TRUE(back.hands.empty() && back.imu.empty() && back.truth.empty());
  EXPECT_EQ(back.boards.size(), s.boards.size());
}

// ---------------------------------------------------------------------------------------------
// NaN in data values is kept; timestamps must be finite

TEST(Session, NanDataValuesAreKept) {
  const std::string boards = "t,board,tr,br,tl,bl\n0,0,nan,1,2,3\n0,1,1,inf,-inf,3\n";
  const std::vector<BoardSample> b = parse_boards_csv(boards, "boards.csv");
  ASSERT_EQ(b.size(), 2u);
  EXPECT_TRUE(std::isnan(b[0].load[kTR]));
  EXPECT_EQ(b[0].load[kBR], 1.0);
  EXPECT_EQ(b[1].load[kBR], std::numeric_limits<double>::infinity());
  const std::vector<HandSample> h = parse_hands_csv(
      "t,lhand_x,lhand_y,lhand_z,rhand_x,rhand_y,rhand_z,lhand_valid,rhand_valid\n"
      "0.5,nan,nan,nan,1,2,3,0,1\n",
      "hands.csv");
  ASSERT_EQ(h.size(), 1u);
  EXPECT_TRUE(std::isnan(h[0].left.y()));
  EXPECT_FALSE(h[0].left_valid);
  const std::vector<ImuSample> imu = parse_imu_csv(
      "t,hand,accel_x,accel_y,accel_z,gyro_x,gyro_y,gyro_z\n1,1,0,0,9.81,nan,0,0\n", "imu.csv");
  ASSERT_EQ(imu.size(), 1u);
  EXPECT_TRUE(std::isnan(imu[0].gyro.x()));
  EXPECT_EQ(imu[0].accel.z(), 9.81);

  // written NaN survives a write and read of the whole session
  const fs::path dir = fresh_dir("nan_data");
  Session s = full_session(4);
  s.skeleton[3].confidence[2] = std::numeric_limits<double>::quiet_NaN();
  s.skeleton[3].pos[5].y() = std::numeric_limits<double>::quiet_NaN();
  s.boards[5].load[kBL] = std::numeric_limits<double>::quiet_NaN();
  write_session(dir, s);
  const Session back = read_session(dir);
  EXPECT_TRUE(std::isnan(back.skeleton[3].confidence[2]));
  EXPECT_TRUE(std::isnan(back.skeleton[3].pos[5].y()));
  EXPECT_TRUE(std::isnan(back.boards[5].load[kBL]));
  EXPECT_EQ(back.skeleton.size(), s.skeleton.size());
}

// ---------------------------------------------------------------------------------------------
// malformed streams: file, line, reason

struct Bad {
  const char* file;
  std::string text;
  int line;
  std::string reason;
};

TEST(Session, MalformedStreamsNameFileLineAndReason) {
  const std::string bh = "t,board,tr,br,tl,bl\n";
  const std::string hh = "t,lhand_x,lhand_y,lhand_z,rhand_x,rhand_y,rhand_z,lhand_valid,rhand_valid\n";
  const std::string ih = "t,hand,accel_x,accel_y,accel_z,gyro_x,gyro_y,gyro_z\n";
  const std::vector<Bad> cases = {
      {"boards.csv", "t,board,tr,br,bl,tl\n", 1, "header: column 5 is 'bl', expected 'tl'"},
      {"boards.csv", "t,board,tr,br,tl\n", 1, "header: missing column 6 'bl'"},
      {"boards.csv", bh + "0,0,1,2,3,4\n0.1,0,1,2,3\n", 3, "expected 6 fields, found 5"},
      {"boards.csv", bh + "0,0,1,2,3,4,5\n", 2, "expected 6 fields, found 7"},
      {"boards.csv", bh + "0,0,1,2,abc,4\n", 2, "column 'tl': not a number: 'abc'"},
      {"boards.csv", bh + "0,2,1,2,3,4\n", 2, "column 'board': expected an integer in 0..1, found '2'"},
      {"boards.csv", bh + "nan,0,1,2,3,4\n", 2, "column 't': timestamp is not finite: 'nan'"},
      {"boards.csv", bh + "inf,0,1,2,3,4\n", 2, "column 't': timestamp is not finite: 'inf'"},
      {"boards.csv", bh + "1,0,1,2,3,4\n0.5,1,1,2,3,4\n0.9,0,1,2,3,4\n", 4,
       "time 0.9 is not after the previous time 1 of board 0 (line 2)"},
      {"boards.csv", bh + "1,1,1,2,3,4\n1,1,1,2,3,4\n", 3,
       "time 1 is not after the previous time 1 of board 1 (line 2)"},
      {"hands.csv", hh + "0,1,2,3,4,5,6,1,1\n0,1,2,3,4,5,6,1,1\n", 3,
       "time 0 is not after the previous time 0 (line 2)"},
      {"hands.csv", hh + "0,1,2,3,4,5,6,1,yes\n", 2,
       "column 'rhand_valid': expected an integer in 0..1, found 'yes'"},
      {"imu.csv", ih + "0,0,1,2,3,4,5,6\n0,1,1,2,3,4,5,6\n-1,1,1,2,3,4,5,6\n", 4,
       "time -1 is not after the previous time 0 of hand 1 (line 3)"},
      {"imu.csv", ih + "0,0,1,2,3,4,5,6\n\n", 3, "empty line"},
  };
  for (const Bad& c : cases) {
    const fs::path dir = fresh_dir("malformed");
    write_session(dir, Session{});
    spit(dir / c.file, c.text);
    const SessionError e = error_of([&] { read_session(dir); });
    EXPECT_EQ(e.file(), (dir / c.file).string()) << c.text;
    EXPECT_EQ(e.line(), c.line) << c.text;
    EXPECT_EQ(e.reason(), c.reason) << c.text;
    EXPECT_EQ(std::string(e.what()),
              (dir / c.file).string() + ":" + std::to_string(c.line) + ": " + c.reason);
  }
}

TEST(Session, MalformedTruthAndPosesNameTheirColumns) {
  const fs::path dir = fresh_dir("malformed_truth");
  Session s = full_session(5);
  write_session(dir, s);
  // a qpos column renamed in the header
  std::string truth = slurp(dir / "truth.csv");
  truth.replace(truth.find("q_lknee"), 7, "q_rknee");
  spit(dir / "truth.csv", truth);
  SessionError e = error_of([&] { read_session(dir); });
  EXPECT_EQ(e.line(), 1);
  EXPECT_EQ(e.reason(), "header: column 10 is 'q_rknee', expected 'q_lknee'");
  // the flags column out of range in poses
  write_session(dir, s);
  std::string poses = slurp(dir / "poses.csv");
  const std::size_t line3 = poses.find('\n', poses.find('\n') + 1);
  const std::size_t end3 = poses.find('\n', line3 + 1);
  const std::size_t last_comma = poses.rfind(',', end3);
  poses.replace(last_comma + 1, end3 - last_comma - 1, "4294967296");
  spit(dir / "poses.csv", poses);
  e = error_of([&] { read_session(dir); });
  EXPECT_EQ(e.file(), (dir / "poses.csv").string());
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.reason(), "column 'flags': expected an integer in 0..4294967295, found '4294967296'");
}

TEST(Session, TruncatedLastLineIsDroppedAndReported) {
  const fs::path dir = fresh_dir("truncated");
  const Session s = full_session(6);
  write_session(dir, s);
  std::string hands = slurp(dir / "hands.csv");
  hands.resize(hands.size() - 9);  // cut into the last row, no final newline
  spit(dir / "hands.csv", hands);
  const Session back = read_session(dir);
  EXPECT_EQ(back.hands.size(), s.hands.size() - 1);
  ASSERT_EQ(back.warnings.size(), 1u);
  EXPECT_EQ(back.warnings[0].file, (dir / "hands.csv").string());
  EXPECT_EQ(back.warnings[0].line, static_cast<int>(s.hands.size()) + 1);
  EXPECT_NE(back.warnings[0].reason.find("truncated last line dropped"), std::string::npos);
  EXPECT_EQ(back.boards.size(), s.boards.size());
}

// ---------------------------------------------------------------------------------------------
// missing files and bad metadata

TEST(Session, MissingDirectoryFilesAndDevices) {
  const fs::path none = fresh_dir("does_not_exist");
  SessionError e = error_of([&] { read_session(none); });
  EXPECT_EQ(e.file(), none.string());
  EXPECT_EQ(e.reason(), "session directory does not exist");

  const fs::path empty = fresh_dir("empty");
  fs::create_directories(empty);
  e = error_of([&] { read_session(empty); });
  EXPECT_EQ(e.file(), (empty / "session.json").string());
  EXPECT_EQ(e.line(), 0);
  EXPECT_EQ(e.reason(), "missing: every session directory has session.json");

  const fs::path dir = fresh_dir("missing_device");
  write_session(dir, full_session(7));
  fs::remove(dir / "imu.csv");
  e = error_of([&] { read_session(dir); });
  EXPECT_EQ(e.file(), (dir / "imu.csv").string());
  EXPECT_EQ(e.reason(), "missing: session.json lists device 'imu'");
  // an absent stream that is not listed is just empty
  fs::remove(dir / "truth.csv");
  std::string meta = slurp(dir / "session.json");
  spit(dir / "session.json", meta.replace(meta.find("\"imu\","), 6, ""));
  const Session back = read_session(dir);
  EXPECT_TRUE(back.imu.empty());
  EXPECT_TRUE(back.truth.empty());
  EXPECT_EQ(back.meta.devices, (std::vector<std::string>{"boards", "hands", "skeleton"}));
}

TEST(Session, BadSessionJsonNamesTheProblem) {
  const std::string good = format_session_json(full_meta());
  auto edit = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const std::size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  struct Case {
    std::string text;
    int line;
    std::string reason_start;
  };
  const std::vector<Case> cases = {
      {edit("\"source\": \"live\",", "\"source\": \"live\""), 4, "invalid JSON: "},
      {edit("\"format_version\": 1", "\"format_version\": 2"), 0, "unsupported format_version 2"},
      {edit("\"mass\"", "\"weight\""), 0, "missing field 'subject.mass'"},
      {edit("\"seed\": 18446744073709551615", "\"seed\": -1"), 0,
       "field 'seed': expected a non-negative integer"},
      {edit("\"female\"", "\"f\""), 0, "field 'subject.sex': expected \"male\" or \"female\""},
      {edit("\"skeleton\"\n", "\"kinect\"\n"), 0, "unknown device 'kinect'"},
      {edit("\"q_lknee\"", "\"q_lhip_x\""), 0, "qpos_names: 'q_lhip_x' appears twice"},
      {edit("\"q_lknee\"", "\"q,lknee\""), 0, "qpos_names: 'q,lknee' is not [A-Za-z0-9_]+"},
      {edit("\"height\": 1.8312345678901234", "\"height\": \"tall\""), 0,
       "field 'subject.height': expected a number"},
      // found by fuzzing: nlohmann throws out_of_range, not parse_error, for a huge number
      {edit("\"height\": 1.8312345678901234", "\"height\": 1.8e78901234"), 0,
       "invalid JSON: [json.exception.out_of_range.406] number overflow"},
      {"[1, 2]", 0, "top level is not a JSON object"},
      {"", 1, "invalid JSON: "},
      {std::string(100, '[') + std::string(100, ']'), 0, "JSON nests deeper than 64 levels"},
  };
  for (const Case& c : cases) {
    const SessionError e = error_of([&] { parse_session_json(c.text, "m.json"); });
    EXPECT_EQ(e.file(), "m.json");
    EXPECT_EQ(e.line(), c.line) << e.what();
    EXPECT_EQ(e.reason().substr(0, c.reason_start.size()), c.reason_start) << e.what();
  }
  // the writer refuses what the reader would refuse
  SessionMeta m = full_meta();
  m.devices.push_back("hands");
  EXPECT_EQ(error_of([&] { format_session_json(m); }).reason(), "device 'hands' listed twice");
  m = full_meta();
  m.calibration_json = "{not json";
  EXPECT_EQ(error_of([&] { format_session_json(m); }).reason().substr(0, 33),
            "calibration_json is not valid JSO");
}

TEST(Session, WriterRefusesRowsTheReaderWouldReject) {
  std::vector<BoardSample> b = {{0.0, 0, {}}, {0.0, 1, {}}, {0.0, 0, {}}};
  SessionError e = error_of([&] { format_boards_csv(b, "boards.csv"); });
  EXPECT_EQ(e.line(), 4);
  EXPECT_EQ(e.reason(), "time 0 is not after the previous time 0 of board 0 (line 2)");
  b = {{std::numeric_limits<double>::quiet_NaN(), 0, {}}};
  EXPECT_EQ(error_of([&] { format_boards_csv(b, "boards.csv"); }).reason(),
            "timestamp is not finite: nan");
  b = {{0.0, 3, {}}};
  EXPECT_EQ(error_of([&] { format_boards_csv(b, "boards.csv"); }).reason(),
            "board index 3 out of range 0..1");
  std::vector<TruthRecord> truth(1);
  truth[0].qpos = Eigen::VectorXd::Zero(2);
  e = error_of([&] { format_truth_csv(truth, {"root_x"}, "truth.csv"); });
  EXPECT_EQ(e.line(), 2);
  EXPECT_EQ(e.reason(), "qpos has 2 values but meta.qpos_names names 1");
}

// ---------------------------------------------------------------------------------------------
// recorder

BoardSample board_at(int i, int board) {
  const double t = 0.125 * i;  // exact in binary, so the flush instants are exact
  return {t, board, {1.0 * i, 2.0 * i, 3.0 * i, 4.0 * i + board}};
}

SessionMeta recorder_meta() {
  SessionMeta m;
  m.devices = {"boards", "hands"};
  m.qpos_names = {"root_x", "root_z"};
  return m;
}

TEST(SessionRecorder, KilledRecorderKeepsEverythingUpToTheLastFlush) {
  // the child records and dies without running any destructor; the parent reads what is on disk
  const fs::path dir = fresh_dir("recorder_killed");
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    SessionRecorder rec(dir, recorder_meta());
    for (int i = 0; i <= 20; ++i) {
      rec.add(board_at(i, 0));
      rec.add(board_at(i, 1));
      rec.add(HandSample{0.125 * i, {0.1 * i, 0, 1}, {0, 0, 1}, true, i % 2 == 0});
    }
    std::_Exit(0);
  }
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  const Session s = read_session(dir);
  // every stream flushes when its own sample time has moved 1 s since its last flush: boards at
  // board 0's row t = 1 (i = 8), then hands at t = 1.875 (i = 15), which takes both boards' rows
  // up to i = 15 along; rows 16..20 were still buffered when the child died
  ASSERT_EQ(s.boards.size(), 32u);
  EXPECT_EQ(s.boards.back().t, 1.875);
  EXPECT_EQ(s.boards.back().board, 1);
  EXPECT_EQ(s.boards[31].load[kBL], 4.0 * 15 + 1);
  ASSERT_EQ(s.hands.size(), 16u);
  EXPECT_EQ(s.hands.back().t, 0.125 * 15);
  EXPECT_FALSE(s.hands.back().right_valid);
  EXPECT_TRUE(s.warnings.empty());
}

TEST(SessionRecorder, WallClockFlushesASlowStream) {
  // sample time advances far less than a second, but a second of wall time passes
  const fs::path dir = fresh_dir("recorder_wall");
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    SessionRecorder rec(dir, recorder_meta());
    rec.add(board_at(0, 0));
    rec.add(board_at(1, 0));
    std::this_thread::sleep_for(std::chrono::milliseconds(1100));
    rec.add(board_at(2, 0));
    rec.add(board_at(3, 0));
    std::_Exit(0);
  }
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  const Session s = read_session(dir);
  EXPECT_EQ(s.boards.size(), 3u);
  EXPECT_TRUE(s.hands.empty());
}

TEST(SessionRecorder, DestroyedWithoutFinishLeavesEveryRow) {
  const fs::path dir = fresh_dir("recorder_destroyed");
  {
    SessionRecorder rec(dir, recorder_meta());
    for (int i = 0; i < 5; ++i) rec.add(board_at(i, 1));
    // the header and session.json are on disk before any flush of rows
    EXPECT_EQ(read_session(dir).boards.size(), 0u);
  }
  const Session s = read_session(dir);
  ASSERT_EQ(s.boards.size(), 5u);
  EXPECT_EQ(s.boards[4].load[kBL], 17.0);
}

TEST(SessionRecorder, MatchesWriteSessionAndFinishRewritesMeta) {
  const Session original = full_session(8);
  const fs::path dir = fresh_dir("recorder_full");
  {
    SessionMeta first = original.meta;
    first.physics = {};
    SessionRecorder rec(dir, first);
    for (const auto& x : original.boards) rec.add(x);
    for (const auto& x : original.hands) rec.add(x);
    for (const auto& x : original.imu) rec.add(x);
    for (const auto& x : original.skeleton) rec.add(x);
    for (const auto& x : original.truth) rec.add(x);
    for (const auto& x : original.poses) rec.add(x);
    EXPECT_FALSE(read_session(dir).meta.physics.fell);
    rec.finish(original.meta);
    // rows that break the reader's rules are refused before they reach the file
    EXPECT_THROW(rec.add(original.boards.front()), SessionError);
  }
  const Session back = read_session(dir);
  expect_same_meta(original.meta, back.meta);
  expect_same_streams(original, back);
  // the recorder's files are byte-identical to write_session's
  const fs::path written = fresh_dir("recorder_full_written");
  write_session(written, original);
  for (const char* f : {"session.json", "boards.csv", "hands.csv", "imu.csv", "skeleton.csv",
                        "truth.csv", "poses.csv"}) {
    EXPECT_EQ(slurp(dir / f), slurp(written / f)) << f;
  }
}

TEST(SessionRecorder, FinishRefusesChangedQposColumns) {
  const fs::path dir = fresh_dir("recorder_qpos");
  SessionRecorder rec(dir, recorder_meta());
  TruthRecord tr;
  tr.qpos = Eigen::VectorXd::Zero(2);
  rec.add(tr);
  SessionMeta changed = recorder_meta();
  changed.qpos_names = {"root_x"};
  EXPECT_EQ(error_of([&] { rec.finish(changed); }).reason(),
            "finish: qpos_names differ from the columns already written");
}

}  // namespace
}  // namespace forcecap
