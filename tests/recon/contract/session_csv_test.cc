// The stream CSV files of a session (recon/contract/session_csv.cc), through the public
// parse_*_csv / format_*_csv and through read_session / write_session.
#include "recon/contract/session.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/recon/contract/contract_test_util.h"

namespace forcecap {
namespace {

namespace fs = std::filesystem;
using contract_test::error_of;
using contract_test::fresh_dir;
using contract_test::full_session;
using contract_test::slurp;
using contract_test::spit;

TEST(SessionCsv, HeadersAreTheDocumentedColumns) {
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

// ---------------------------------------------------------------------------------------------
// NaN in data values is kept; timestamps must be finite

TEST(SessionCsv, NanDataValuesAreKept) {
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

TEST(SessionCsv, MalformedStreamsNameFileLineAndReason) {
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
       "time 0.9 is before the previous time 1 of board 0 (line 2)"},
      {"hands.csv", hh + "1,1,2,3,4,5,6,1,1\n0,1,2,3,4,5,6,1,1\n", 3,
       "time 0 is before the previous time 1 (line 2)"},
      {"hands.csv", hh + "0,1,2,3,4,5,6,1,yes\n", 2,
       "column 'rhand_valid': expected an integer in 0..1, found 'yes'"},
      {"imu.csv", ih + "0,0,1,2,3,4,5,6\n0,1,1,2,3,4,5,6\n-1,1,1,2,3,4,5,6\n", 4,
       "time -1 is before the previous time 0 of hand 1 (line 3)"},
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

TEST(SessionCsv, MalformedTruthAndPosesNameTheirColumns) {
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

// A device may report twice with one timestamp: the device streams keep both rows (nothing
// recorded is lost) and write them back byte for byte; truth and poses, on the program's own
// clock, still refuse a repeated time.
TEST(SessionCsv, DeviceStreamsKeepARepeatedTimeTruthAndPosesDoNot) {
  const std::string bh = "t,board,tr,br,tl,bl\n";
  const std::string boards = bh + "1,0,1,2,3,4\n1,0,5,6,7,8\n1,1,1,2,3,4\n";
  const std::vector<BoardSample> b = parse_boards_csv(boards, "boards.csv", nullptr);
  ASSERT_EQ(b.size(), 3u);
  EXPECT_EQ(b[1].t, 1.0);
  EXPECT_EQ(b[1].load[kTR], 5.0);
  EXPECT_EQ(format_boards_csv(b, "boards.csv"), boards);

  const fs::path dir = fresh_dir("repeated_time");
  write_session(dir, full_session(5));
  std::string poses = slurp(dir / "poses.csv");
  const std::size_t line2 = poses.find('\n') + 1;
  const std::size_t end2 = poses.find('\n', line2) + 1;
  poses.insert(end2, poses.substr(line2, end2 - line2));
  spit(dir / "poses.csv", poses);
  const SessionError e = error_of([&] { read_session(dir); });
  EXPECT_EQ(e.file(), (dir / "poses.csv").string());
  EXPECT_EQ(e.line(), 3);
  EXPECT_NE(e.reason().find("is not after the previous time"), std::string::npos) << e.reason();
}

TEST(SessionCsv, TruncatedLastLineIsDroppedAndReported) {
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
// the writer

TEST(SessionCsv, WriterRefusesRowsTheReaderWouldReject) {
  std::vector<BoardSample> b = {{1.0, 0, {}}, {0.0, 1, {}}, {0.5, 0, {}}};
  SessionError e = error_of([&] { format_boards_csv(b, "boards.csv"); });
  EXPECT_EQ(e.line(), 4);
  EXPECT_EQ(e.reason(), "time 0.5 is before the previous time 1 of board 0 (line 2)");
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

}  // namespace
}  // namespace forcecap
