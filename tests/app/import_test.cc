// forcecap import end to end: rig sessions written as a real board's files (evemu-record text,
// a WBB tool's CSV), imported, then reconstructed with the boards alone.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "hw/import_session.h"
#include "recon/contract/board_geometry.h"
#include "recon/contract/session.h"
#include "tests/hw/import_test_util.h"
#include "tests/recon/small_session.h"

namespace forcecap {
namespace {

namespace fs = std::filesystem;
using import_test::evemu_device;
using import_test::evemu_events;

constexpr double kCalibrationS = 1.5;

const Session& rig_session() {
  static const Session s = testing::weight_shift_session("import_rig", kCalibrationS, 4.0, 0.1, 0.4, 31);
  return s;
}

fs::path fresh(const std::string& name) {
  const fs::path dir = fs::path(FORCECAP_TEST_TMP) / "import" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write(const fs::path& file, const std::string& text) {
  std::ofstream(file, std::ios::binary) << text;
}

int run_import(const std::string& args, const fs::path& log) {
  return std::system((std::string(FORCECAP_BINARY) + " " + args + " > " + log.string() + " 2>&1").c_str());
}

std::string read_import(const fs::path& file) {
  std::ifstream in(file);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// RMS horizontal distance of the reconstructed COM from the truth's at the truth's times, and the
// same for the trivial answer (the COM held where it was over the calibration period).
std::pair<double, double> com_errors(const std::vector<PoseRecord>& poses, double shift) {
  const Session& rig = rig_session();
  double e = 0, trivial = 0;
  int n = 0;
  Eigen::Vector2d held = Eigen::Vector2d::Zero();
  int nh = 0;
  for (const TruthRecord& t : rig.truth)
    if (t.t > 0.3 && t.t < kCalibrationS) held += t.com.head<2>(), ++nh;
  held /= nh;
  std::size_t p = 0;
  for (const TruthRecord& t : rig.truth) {
    if (t.t < kCalibrationS) continue;
    while (p + 1 < poses.size() && poses[p].t + shift < t.t - 1e-9) ++p;
    if (std::abs(poses[p].t + shift - t.t) > 0.006) continue;
    e += (poses[p].com.head<2>() - t.com.head<2>()).squaredNorm();
    trivial += (held - t.com.head<2>()).squaredNorm();
    ++n;
  }
  EXPECT_GT(n, 300);
  return {std::sqrt(e / n), std::sqrt(trivial / n)};
}

std::vector<BoardSample> of_board(int board) {
  std::vector<BoardSample> out;
  for (const BoardSample& s : rig_session().boards)
    if (s.board == board) out.push_back(s);
  return out;
}

// Two boards as two evemu-record files: the session holds the rig's loads within the kernel's
// 10 g, the calibration period inside the T-pose, the given mass; reconstruct runs on it without
// hands and its COM follows the weight shift.
TEST(Import, TwoEvemuBoardsImportAndReconstruct) {
  const fs::path dir = fresh("evemu2");
  for (int b = 0; b < kNumBoards; ++b) {
    write(dir / (b == 0 ? "left.evemu" : "right.evemu"), evemu_device() + evemu_events(of_board(b), b));
  }
  const fs::path session_dir = dir / "session";
  const double mass = rig_session().meta.subject.mass;
  ASSERT_EQ(run_import("import --left " + (dir / "left.evemu").string() + " --right " + (dir / "right.evemu").string() +
                    " -o " + session_dir.string() + " --height 1.75 --mass " + std::to_string(mass),
                dir / "import.log"), 0) << read_import(dir / "import.log");
  const std::string log = read_import(dir / "import.log");
  EXPECT_NE(log.find("calibration "), std::string::npos) << log;
  std::printf("%s", log.c_str());
  const Session s = read_session(session_dir);
  EXPECT_EQ(s.meta.format_version, 2);
  EXPECT_EQ(s.meta.source, "import");
  EXPECT_EQ(s.meta.board_present, (std::array<bool, kNumBoards>{true, true}));
  EXPECT_EQ(s.meta.stance, kStanceArmsDown);
  ASSERT_EQ(s.boards.size(), rig_session().boards.size());
  const double shift = rig_session().boards.front().t;
  double worst = 0;
  for (int b = 0; b < kNumBoards; ++b) {
    const std::vector<BoardSample> rig = of_board(b);
    std::vector<BoardSample> got;
    for (const BoardSample& x : s.boards)
      if (x.board == b) got.push_back(x);
    ASSERT_EQ(got.size(), rig.size());
    for (std::size_t i = 0; i < rig.size(); ++i) {
      EXPECT_NEAR(got[i].t + shift, rig[i].t, 1e-6);
      for (int c = 0; c < kNumCorners; ++c) worst = std::max(worst, std::abs(got[i].load[c] - rig[i].load[c]));
    }
  }
  EXPECT_LE(worst, 0.5 * kKernelUnitKg * kStandardGravity + 1e-9);
  ASSERT_TRUE(s.meta.calibration_start_s.has_value());
  EXPECT_LE(*s.meta.calibration_end_s + shift, kCalibrationS);
  // the rig's mass agrees with its boards within 3 %: the one warning is the files' alignment
  ASSERT_EQ(s.meta.warnings.size(), 1u);
  EXPECT_NE(s.meta.warnings[0].find("each count time from their own first event"), std::string::npos)
      << s.meta.warnings[0];
  EXPECT_NE(log.find("warning: two recordings (" + (dir / "left.evemu").string()), std::string::npos) << log;

  ASSERT_EQ(run_import("reconstruct " + session_dir.string() + " --method forcecap+no_hands", dir / "recon.log"), 0)
      << read_import(dir / "recon.log");
  const std::vector<PoseRecord> poses = read_session(session_dir).poses;
  ASSERT_GT(poses.size(), 500u);
  const auto [error, trivial] = com_errors(poses, shift);
  std::printf("two boards: horizontal COM RMS %.2f cm, held COM %.2f cm\n", 100 * error, 100 * trivial);
  // measured 1.16 cm against 2.16 cm (0.53 of the trivial answer) with models/trained
  EXPECT_LT(error, 0.6 * trivial);
}

// evemu-record counts time from each file's first event: the right recording started 0.3 s after
// the left one has its own time line, and --right-start puts it back on the left one's.
TEST(Import, TwoEvemuFilesAreAlignedByTheirStartsAndWarned) {
  const fs::path dir = fresh("evemu_start");
  const std::vector<BoardSample> left = of_board(0);
  std::vector<BoardSample> right;
  for (const BoardSample& b : of_board(1))
    if (b.t >= left.front().t + 0.3) right.push_back(b);
  const double start = right.front().t - left.front().t;  // the right recording's start, s
  auto own_clock = [](std::vector<BoardSample> v) {
    const double t0 = v.front().t;
    for (BoardSample& b : v) b.t -= t0;
    return v;
  };
  write(dir / "l.evemu", evemu_device() + evemu_events(own_clock(left), 0));
  write(dir / "r.evemu", evemu_device() + evemu_events(own_clock(right), 1));
  const fs::path out = dir / "session";
  char offset[32];
  std::snprintf(offset, sizeof offset, "%.6f", start);
  ASSERT_EQ(run_import("import --left " + (dir / "l.evemu").string() + " --right " + (dir / "r.evemu").string() +
                    " --right-start " + offset + " --calibration 0.4:1.4 --height 1.75 -o " + out.string(),
                dir / "log"), 0) << read_import(dir / "log");
  const Session s = read_session(out);
  ASSERT_EQ(s.meta.warnings.size(), 1u);
  EXPECT_NE(s.meta.warnings[0].find("shifted by --right-start"), std::string::npos) << s.meta.warnings[0];
  EXPECT_NE(read_import(dir / "log").find("warning: two recordings"), std::string::npos) << read_import(dir / "log");
  // every right sample back at the rig's time (the session starts at the left file's first)
  std::size_t k = 0;
  for (const BoardSample& b : s.boards) {
    if (b.board != 1) continue;
    ASSERT_LT(k, right.size());
    EXPECT_NEAR(b.t + left.front().t, right[k].t, 2e-6);
    ++k;
  }
  EXPECT_EQ(k, right.size());
  // --right-start with one file is a usage error
  EXPECT_NE(run_import("import " + (dir / "l.evemu").string() + " --right-start 1 -o " + (dir / "x").string(), dir / "log"), 0);
  EXPECT_NE(read_import(dir / "log").find("--right-start needs --left and --right"), std::string::npos) << read_import(dir / "log");
}

// One board under both feet as a WBB tool's CSV (ms, kg, its own corner order): the rig's two
// boards' force and COP put on one board at the single-board placement. Import finds the
// calibration and the mass; reconstruct runs with one board and no hands.
TEST(Import, OneBoardCsvImportsAndReconstructs) {
  const fs::path dir = fresh("csv1");
  const BoardPose pose = single_board_pose();
  std::string csv = "Time (ms),BL,TR,TL,BR\n";
  const std::vector<BoardSample>& rig = rig_session().boards;
  // each rig sample with the other board's last one held (the boards report at their own times)
  std::array<const BoardSample*, kNumBoards> held{nullptr, nullptr};
  for (const BoardSample& sample : rig) {
    held[sample.board] = &sample;
    if (!held[0] || !held[1]) continue;
    double fz = 0;
    Eigen::Vector3d moment = Eigen::Vector3d::Zero();
    for (const BoardSample* b : held) {
      const BoardPose& bp = rig_session().meta.boards[b->board];
      Eigen::Vector2d cop;
      const double f = total_load(b->load);
      if (!board_cop(b->load, &cop)) continue;
      moment += f * board_to_world(bp, Eigen::Vector3d(cop.x(), cop.y(), 0));
      fz += f;
    }
    const Eigen::Vector3d cop_world = moment / fz;
    const Eigen::Vector3d cop = world_to_board(pose, cop_world);
    const auto load = corner_loads_from_cop(fz, cop.head<2>());
    char line[160];
    std::snprintf(line, sizeof line, "%.3f,%.3f,%.3f,%.3f,%.3f\n", 1000 * sample.t, load[kBL] / kStandardGravity,
                  load[kTR] / kStandardGravity, load[kTL] / kStandardGravity, load[kBR] / kStandardGravity);
    csv += line;
  }
  write(dir / "board.csv", csv);
  const fs::path session_dir = dir / "session";
  ASSERT_EQ(run_import("import " + (dir / "board.csv").string() + " --units kg -o " + session_dir.string(),
                dir / "import.log"), 0) << read_import(dir / "import.log");
  const std::string log = read_import(dir / "import.log");
  std::printf("%s", log.c_str());
  EXPECT_NE(log.find("warning: subject height not given"), std::string::npos) << log;
  const Session s = read_session(session_dir);
  EXPECT_EQ(s.meta.board_present, (std::array<bool, kNumBoards>{true, false}));
  EXPECT_NEAR(s.meta.subject.mass, rig_session().meta.subject.mass, 0.02 * rig_session().meta.subject.mass);
  const std::string json = read_import(session_dir / "session.json");
  EXPECT_EQ(json.find("physics"), std::string::npos);
  EXPECT_EQ(json.find("\"right\""), std::string::npos);

  // no --method: a session of boards alone runs forcecap+no_hands, and says so
  ASSERT_EQ(run_import("reconstruct " + session_dir.string(), dir / "recon.log"), 0) << read_import(dir / "recon.log");
  EXPECT_NE(read_import(dir / "recon.log").find("no Move hand samples in the session: method forcecap+no_hands"),
            std::string::npos)
      << read_import(dir / "recon.log");
  const std::vector<PoseRecord> poses = read_session(session_dir).poses;
  ASSERT_GT(poses.size(), 500u);
  const auto [error, trivial] = com_errors(poses, rig.front().t);
  std::printf("one board: horizontal COM RMS %.2f cm, held COM %.2f cm\n", 100 * error, 100 * trivial);
  // measured 1.37 cm against 2.16 cm (0.63 of the trivial answer) with models/trained
  EXPECT_LT(error, 0.7 * trivial);
}

// A failed import leaves no session and no temporary directory; an existing session is not
// replaced without --force, nor when the import fails with --force; DIR/ is DIR.
TEST(Import, FailedImportLeavesNothingAndExistingSessionIsKept) {
  const fs::path dir = fresh("fail");
  write(dir / "bad.csv", "t,tr,br,tl,bl\n0,1,2,3,4\n0.1,1,2,oops,4\n");
  const fs::path out = dir / "session";
  EXPECT_EQ(run_import("import " + (dir / "bad.csv").string() + " --units N -o " + out.string(), dir / "log"), 1 << 8);
  EXPECT_NE(read_import(dir / "log").find("bad.csv:3: column 'tl': not a number: 'oops'"), std::string::npos)
      << read_import(dir / "log");
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(dir / "session.tmp"));
  // never still: refused with the reason, nothing written
  std::string moving = "t,tr,br,tl,bl\n";
  for (int k = 0; k < 300; ++k) {
    const double a = 100 + 80 * std::sin(0.3 * k);
    moving += std::to_string(0.02 * k) + "," + std::to_string(a) + ",200,200," + std::to_string(300 - a) + "\n";
  }
  write(dir / "moving.csv", moving);
  EXPECT_EQ(run_import("import " + (dir / "moving.csv").string() + " --units N -o " + out.string(), dir / "log"), 1 << 8);
  EXPECT_NE(read_import(dir / "log").find("moving.csv: no still window"), std::string::npos) << read_import(dir / "log");
  EXPECT_FALSE(fs::exists(out));

  fs::create_directories(out);
  write(out / "keep.txt", "mine");
  write(dir / "left.evemu", evemu_device() + evemu_events(of_board(0), 0));
  EXPECT_EQ(run_import("import " + (dir / "left.evemu").string() + " -o " + out.string(), dir / "log"), 1 << 8);
  EXPECT_NE(read_import(dir / "log").find("exists and is not empty (pass --force to replace it)"), std::string::npos);
  EXPECT_EQ(read_import(out / "keep.txt"), "mine");
  // --force with a file that fails: the old session is kept as it was
  EXPECT_EQ(run_import("import " + (dir / "bad.csv").string() + " --units N --force -o " + out.string(), dir / "log"),
            1 << 8);
  EXPECT_EQ(read_import(out / "keep.txt"), "mine");
  // a directory of the user's named like the old temporary is never touched
  fs::create_directories(dir / "session.tmp");
  write(dir / "session.tmp" / "user.txt", "theirs");
  // --force with a trailing slash: DIR is replaced (not a place inside it)
  EXPECT_EQ(run_import("import " + (dir / "left.evemu").string() + " -o " + out.string() + "/ --force", dir / "log"), 0)
      << read_import(dir / "log");
  EXPECT_FALSE(fs::exists(out / "keep.txt"));
  EXPECT_TRUE(fs::exists(out / "session.json"));
  EXPECT_EQ(read_session(out).boards.size(), of_board(0).size());
  EXPECT_EQ(read_import(dir / "session.tmp" / "user.txt"), "theirs");
  // a new DIR with a trailing slash
  EXPECT_EQ(run_import("import " + (dir / "left.evemu").string() + " -o " + (dir / "new").string() + "/", dir / "log"), 0)
      << read_import(dir / "log");
  EXPECT_TRUE(fs::exists(dir / "new" / "session.json"));
  // no temporary or old session left beside them
  for (const fs::directory_entry& e : fs::directory_iterator(dir))
    EXPECT_NE(e.path().filename().string().front(), '.') << e.path();
}

}  // namespace
}  // namespace forcecap
