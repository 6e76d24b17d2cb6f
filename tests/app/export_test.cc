// forcecap export as a person runs it: every format from a session directory, and the bad input
// (no poses, a poses.csv of the wrong width, a missing output directory, no format) refused with
// a clear message and nothing written; a session whose boards are absent or give no calibration
// still gives the formats of the poses alone (BVH, TRC, C3D without force plates).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "app/commands.h"
#include "recon/contract/session.h"
#include "recon/export/c3d.h"
#include "sim/bvh.h"
#include "tests/recon/export/export_fixture.h"

namespace forcecap {
namespace {

namespace fs = std::filesystem;

int run_export(const std::vector<std::string>& args, std::string* err) {
  for (const app::Command& c : app::commands()) {
    if (std::string(c.name) != "export") continue;
    ::testing::internal::CaptureStderr();
    const int code = c.run(args);
    *err = ::testing::internal::GetCapturedStderr();
    return code;
  }
  ADD_FAILURE() << "no export command";
  return -1;
}

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(FORCECAP_TEST_TMP) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(ExportCommand, WritesEveryFormat) {
  const fs::path dir = fresh_dir("export_cmd_all");
  write_session(dir / "s", testing::exported_session().session);
  std::string err;
  const fs::path out = dir / "out";
  fs::create_directories(out);
  ASSERT_EQ(run_export({(dir / "s").string(), "--bvh", (out / "m.bvh").string(), "--csv", (out / "m.csv").string(),
                        "--mot", (out / "m.mot").string(), "--trc", (out / "m.trc").string(), "--c3d",
                        (out / "m.c3d").string()},
                       &err),
            0)
      << err;
  const std::size_t frames = testing::exported_session().session.poses.size();
  EXPECT_EQ(load_bvh(out / "m.bvh").num_frames(), static_cast<int>(frames));
  EXPECT_EQ(read_c3d(read_all(out / "m.c3d"), "m.c3d").num_frames(), static_cast<int>(frames));
  EXPECT_EQ(read_all(out / "m.mot").substr(0, 16), "m.mot\nversion=1\n");
  EXPECT_EQ(read_all(out / "m.trc").substr(0, 12), "PathFileType");
  EXPECT_EQ(read_all(out / "m.csv").substr(0, 10), "t,com_x,co");
  for (const auto& entry : fs::directory_iterator(out))  // replace_file leaves no temporary file
    EXPECT_EQ(entry.path().extension().string().find("tmp"), std::string::npos) << entry.path();
}

// A write that fails on the last format (its temporary file's name taken by a directory, as a
// full disk would fail it) leaves the files of an earlier export as they were, and no temporary.
TEST(ExportCommand, AFailedWriteChangesNoOutput) {
  const fs::path dir = fresh_dir("export_cmd_failed_write");
  write_session(dir / "s", testing::exported_session().session);
  const fs::path out = dir / "out";
  fs::create_directories(out);
  std::ofstream(out / "m.bvh") << "an older export";
  fs::create_directory(out / "m.c3d.tmp");
  std::string err;
  EXPECT_EQ(run_export({(dir / "s").string(), "--bvh", (out / "m.bvh").string(), "--trc", (out / "m.trc").string(),
                        "--c3d", (out / "m.c3d").string()},
                       &err),
            1);
  EXPECT_NE(err.find("m.c3d.tmp"), std::string::npos) << err;
  EXPECT_EQ(read_all(out / "m.bvh"), "an older export");
  EXPECT_FALSE(fs::exists(out / "m.trc"));
  EXPECT_FALSE(fs::exists(out / "m.c3d"));
  EXPECT_FALSE(fs::exists(out / "m.bvh.tmp"));
  EXPECT_FALSE(fs::exists(out / "m.trc.tmp"));
}

TEST(ExportCommand, SessionWithoutPosesSaysToReconstruct) {
  const fs::path dir = fresh_dir("export_cmd_no_poses");
  Session s = testing::exported_session().session;
  s.poses.clear();
  write_session(dir / "s", s);
  fs::remove(dir / "s" / "poses.csv");
  std::string err;
  EXPECT_EQ(run_export({(dir / "s").string(), "--bvh", (dir / "m.bvh").string()}, &err), 1);
  EXPECT_NE(err.find("poses.csv:0: the session has no reconstructed poses: run forcecap reconstruct first"),
            std::string::npos)
      << err;
  EXPECT_FALSE(fs::exists(dir / "m.bvh"));
}

TEST(ExportCommand, PosesOfTheWrongJointCountNameTheFileAndLine) {
  const fs::path dir = fresh_dir("export_cmd_width");
  write_session(dir / "s", testing::exported_session().session);
  // drop the last qpos column of every row: a poses.csv written for another skeleton
  std::ifstream in(dir / "s" / "poses.csv");
  std::ostringstream cut;
  int line = 0;
  for (std::string row; std::getline(in, row); ++line) {
    if (line == 0) {
      cut << row << "\n";
      continue;
    }
    const std::size_t comma = row.find(',', row.find(',') + 1);
    cut << row.substr(0, comma) << row.substr(row.find(',', comma + 1)) << "\n";
  }
  in.close();
  std::ofstream(dir / "s" / "poses.csv") << cut.str();
  std::string err;
  EXPECT_EQ(run_export({(dir / "s").string(), "--csv", (dir / "m.csv").string()}, &err), 1);
  EXPECT_NE(err.find("poses.csv:2:"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "m.csv"));
}

TEST(ExportCommand, MissingOutputDirectoryIsAUsageError) {
  const fs::path dir = fresh_dir("export_cmd_missing_dir");
  write_session(dir / "s", testing::exported_session().session);
  std::string err;
  EXPECT_EQ(run_export({(dir / "s").string(), "--csv", (dir / "m.csv").string(), "--trc",
                        (dir / "nowhere" / "m.trc").string()},
                       &err),
            2);
  EXPECT_NE(err.find("--trc: no such directory: " + (dir / "nowhere").string()), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "m.csv"));  // nothing written when one output cannot be
  EXPECT_EQ(run_export({(dir / "s").string()}, &err), 2);
  EXPECT_NE(err.find("nothing to write"), std::string::npos) << err;
}

TEST(ExportCommand, TwoFormatsIntoOneFileAreRefused) {
  const fs::path dir = fresh_dir("export_cmd_same_file");
  write_session(dir / "s", testing::exported_session().session);
  std::string err;
  // the same file by two spellings: only the last format would have been left
  EXPECT_EQ(run_export({(dir / "s").string(), "--bvh", (dir / "m.txt").string(), "--trc",
                        (dir / "." / "m.txt").string()},
                       &err),
            2);
  EXPECT_NE(err.find("--bvh and --trc name the same file"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "m.txt"));
}

// the formats of a session without usable boards against the same session's with them
void expect_pose_formats_without_boards(const Session& session, const std::string& name, const std::string& reason) {
  const fs::path dir = fresh_dir(name);
  write_session(dir / "full", testing::exported_session().session);
  write_session(dir / "s", session);
  fs::create_directories(dir / "a");
  fs::create_directories(dir / "b");
  std::string err;
  ASSERT_EQ(run_export({(dir / "full").string(), "--bvh", (dir / "a" / "m.bvh").string(), "--trc",
                        (dir / "a" / "m.trc").string(), "--c3d", (dir / "a" / "m.c3d").string()},
                       &err),
            0)
      << err;
  ASSERT_EQ(run_export({(dir / "s").string(), "--bvh", (dir / "b" / "m.bvh").string(), "--trc",
                        (dir / "b" / "m.trc").string(), "--c3d", (dir / "b" / "m.c3d").string()},
                       &err),
            0)
      << err;
  // the C3D says it has no plates and why
  EXPECT_NE(err.find("m.c3d: markers and COM only, no force plates: " + (dir / "s" / "boards.csv").string()),
            std::string::npos)
      << err;
  EXPECT_NE(err.find(reason), std::string::npos) << err;
  // the poses' formats do not depend on the boards: byte for byte the full session's
  EXPECT_EQ(read_all(dir / "b" / "m.bvh"), read_all(dir / "a" / "m.bvh"));
  EXPECT_EQ(read_all(dir / "b" / "m.trc"), read_all(dir / "a" / "m.trc"));
  const C3dFile full = read_c3d(read_all(dir / "a" / "m.c3d"), "a/m.c3d");
  const C3dFile bare = read_c3d(read_all(dir / "b" / "m.c3d"), "b/m.c3d");
  EXPECT_EQ(full.plates.size(), 2u);
  EXPECT_TRUE(bare.plates.empty());
  EXPECT_TRUE(bare.analog_labels.empty());
  // USED 0 and no per-plate or per-channel array: no parameter has a dimension of 0
  ASSERT_NE(bare.find("FORCE_PLATFORM", "USED"), nullptr);
  EXPECT_EQ(bare.find("FORCE_PLATFORM", "USED")->ints(), std::vector<int>{0});
  EXPECT_EQ(bare.find("FORCE_PLATFORM", "CORNERS"), nullptr);
  EXPECT_EQ(bare.find("ANALOG", "LABELS"), nullptr);
  ASSERT_NE(full.find("FORCE_PLATFORM", "CORNERS"), nullptr);
  for (const C3dParameter& p : bare.parameters)
    for (const int d : p.dims) EXPECT_GT(d, 0) << p.group << ":" << p.name;
  EXPECT_EQ(bare.point_labels, full.point_labels);
  ASSERT_EQ(bare.num_frames(), full.num_frames());
  for (int f = 0; f < full.num_frames(); ++f)
    for (std::size_t p = 0; p < full.point_labels.size(); ++p)
      ASSERT_EQ(bare.points[static_cast<std::size_t>(f)][p], full.points[static_cast<std::size_t>(f)][p]);
  // the formats of the forces refuse, naming boards.csv and the reason, and write nothing
  for (const char* option : {"--csv", "--mot"}) {
    const fs::path out = dir / "b" / (std::string("m.") + (option + 2));
    EXPECT_EQ(run_export({(dir / "s").string(), option, out.string(), "--bvh", (dir / "b" / "n.bvh").string()}, &err), 1);
    EXPECT_NE(err.find((dir / "s" / "boards.csv").string() + ":0: the " +
                       (std::string(option) == "--csv" ? "motion CSV" : "OpenSim .mot") + " needs the boards' forces"),
              std::string::npos)
        << err;
    EXPECT_NE(err.find(reason), std::string::npos) << err;
    EXPECT_FALSE(fs::exists(out));
    EXPECT_FALSE(fs::exists(dir / "b" / "n.bvh"));
  }
}

TEST(ExportCommand, NoBoardsStillGivesThePosesFormats) {
  Session s = testing::exported_session().session;
  s.boards.clear();  // no boards.csv
  expect_pose_formats_without_boards(s, "export_cmd_no_boards", "no balance-board samples (boards.csv is empty or missing)");
}

TEST(ExportCommand, BoardsWithoutACalibrationStillGiveThePosesFormats) {
  Session s = testing::exported_session().session;
  for (BoardSample& b : s.boards) b.load.fill(0);  // nobody stood on them
  expect_pose_formats_without_boards(s, "export_cmd_zero_boards", "no board carried more than 50 N");
}

}  // namespace
}  // namespace forcecap
