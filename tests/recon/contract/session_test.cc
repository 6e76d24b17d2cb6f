#include "recon/contract/session.h"

#include <sys/wait.h>
#include <unistd.h>

#include <bit>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "tests/recon/contract/contract_test_util.h"

namespace forcecap {
namespace {

namespace fs = std::filesystem;
using contract_test::error_of;
using contract_test::expect_same_files;
using contract_test::expect_same_meta;
using contract_test::expect_same_streams;
using contract_test::fresh_dir;
using contract_test::full_session;
using contract_test::slurp;
using contract_test::spit;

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
  expect_same_files(dir, again);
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

// A write that fails part-way (here a temporary file's name taken by a directory, the way a full
// disk fails a later file) leaves every file of the earlier session as it was and no temporary.
TEST(Session, AFailedWriteChangesNoFile) {
  const fs::path dir = fresh_dir("failed_write");
  const Session first = full_session(1);
  write_session(dir, first);
  std::map<std::string, std::string> before;
  for (const auto& e : fs::directory_iterator(dir)) before[e.path().filename().string()] = slurp(e.path());
  fs::create_directory(dir / "poses.csv.tmp");  // poses.csv is the last file written
  Session second = full_session(2);
  EXPECT_THROW(write_session(dir, second), SessionError);
  fs::remove(dir / "poses.csv.tmp");
  std::map<std::string, std::string> after;
  for (const auto& e : fs::directory_iterator(dir)) after[e.path().filename().string()] = slurp(e.path());
  EXPECT_EQ(after, before);  // same names (no .tmp left) and same bytes
  // and the same write goes through once the obstacle is gone
  write_session(dir, second);
  expect_same_streams(second, read_session(dir));
}

TEST(Session, ReplaceFilesWritesAllOrNone) {
  const fs::path dir = fresh_dir("replace_files");
  fs::create_directories(dir);
  replace_files({{dir / "a.txt", "old a"}, {dir / "b.txt", "old b"}});
  fs::create_directory(dir / "c.txt.tmp");
  EXPECT_THROW(replace_files({{dir / "a.txt", "new a"}, {dir / "b.txt", "new b"}, {dir / "c.txt", "c"}}),
               SessionError);
  EXPECT_EQ(slurp(dir / "a.txt"), "old a");
  EXPECT_EQ(slurp(dir / "b.txt"), "old b");
  EXPECT_FALSE(fs::exists(dir / "a.txt.tmp"));
  EXPECT_FALSE(fs::exists(dir / "b.txt.tmp"));
  EXPECT_FALSE(fs::exists(dir / "c.txt"));
  fs::remove(dir / "c.txt.tmp");
  replace_files({{dir / "a.txt", "new a"}, {dir / "c.txt", "c"}});
  EXPECT_EQ(slurp(dir / "a.txt"), "new a");
  EXPECT_EQ(slurp(dir / "b.txt"), "old b");
  EXPECT_EQ(slurp(dir / "c.txt"), "c");
}

// ---------------------------------------------------------------------------------------------
// missing files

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
  expect_same_files(dir, written);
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
