// Left/right board pairing by Bluetooth address, the interactive assignment and the tare
// (hw/board_pairing.h).
#include "hw/board_pairing.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "recon/contract/session.h"
#include "tests/scoped_env.h"

namespace forcecap {
namespace {

constexpr const char* kA = "00:1E:35:AA:BB:01";
constexpr const char* kB = "00:1E:35:AA:BB:02";

std::string parse_error(const std::string& text) {
  try {
    parse_board_pairing(text, "boards.json");
  } catch (const SessionError& e) {
    EXPECT_EQ(e.file(), "boards.json");
    return std::to_string(e.line()) + ": " + e.reason();
  }
  return "no error";
}

TEST(BoardPairing, AddressesAreCanonicalUpperCase) {
  EXPECT_EQ(canonical_bt_address("00:1e:35:aa:bb:0c"), "00:1E:35:AA:BB:0C");
  EXPECT_FALSE(canonical_bt_address("00:1e:35:aa:bb"));
  EXPECT_FALSE(canonical_bt_address("00-1e-35-aa-bb-0c"));
  EXPECT_FALSE(canonical_bt_address("00:1e:35:aa:bb:0g"));
}

TEST(BoardPairing, FormatsAndParsesBackAndNamesWhatIsWrong) {
  BoardPairing p;
  p.side_of[kA] = 1;
  p.side_of[kB] = 0;
  p.tare_n[kA] = {0.25, -1.5, 3.0, 0.125};
  const BoardPairing back = parse_board_pairing(format_board_pairing(p), "b.json");
  EXPECT_EQ(back.side_of, p.side_of);
  EXPECT_EQ(back.tare_n, p.tare_n);
  EXPECT_EQ(back.address_of(0), kB);
  EXPECT_EQ(back.address_of(1), kA);
  // lower case addresses in a hand-written file are accepted as the same board
  EXPECT_EQ(parse_board_pairing(R"({"boards": {"00:1e:35:aa:bb:01": "left"}})", "b.json").address_of(0), kA);
  // a JSON syntax error names its line: the fourth, where the object is closed after a comma
  EXPECT_EQ(parse_error("{\n \"boards\": {\n  \"x\": \"left\",\n}").substr(0, 13), "4: not JSON: ");
  EXPECT_EQ(parse_error(R"({"boards": {}, "tare": {"00:1E:35:AA:BB:01": [1, 2, 3]}})"),
            "0: tare of 00:1E:35:AA:BB:01: expected four finite numbers (N, TR BR TL BL)");
  EXPECT_EQ(parse_error("[]"), "0: expected {\"boards\": {\"ADDRESS\": \"left\" or \"right\", ...}}");
  EXPECT_EQ(parse_error(R"({"boards": {"board1": "left"}})"),
            "0: 'board1' is not a Bluetooth address (00:1E:35:AB:CD:EF)");
  EXPECT_EQ(parse_error(R"({"boards": {"00:1E:35:AA:BB:01": "middle"}})"),
            "0: board 00:1E:35:AA:BB:01: side '\"middle\"' is not \"left\" or \"right\"");
  EXPECT_EQ(parse_error(R"({"boards": {"00:1E:35:AA:BB:01": "left", "00:1E:35:AA:BB:02": "left"}})"),
            "0: boards 00:1E:35:AA:BB:01 and 00:1E:35:AA:BB:02 are both left");
  EXPECT_EQ(parse_error(R"({"boards": {"00:1E:35:AA:BB:01": "left", "00:1e:35:aa:bb:01": "right"}})"),
            "0: board 00:1E:35:AA:BB:01 is listed twice");
}

TEST(BoardPairing, FileIsWrittenAtomicallyAndAnAbsentFileIsEmpty) {
  const auto dir = std::filesystem::temp_directory_path() / ("forcecap_pairing_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const auto path = dir / "forcecap" / "boards.json";
  EXPECT_TRUE(read_board_pairing(path).side_of.empty());
  BoardPairing p;
  p.side_of[kA] = 0;
  write_board_pairing(path, p);
  p.side_of[kB] = 1;
  write_board_pairing(path, p);  // replaces the first
  EXPECT_EQ(read_board_pairing(path).side_of, p.side_of);
  EXPECT_FALSE(std::filesystem::exists(path.string() + ".tmp"));
  std::ofstream(path) << "{\"boards\": 3}";
  try {
    read_board_pairing(path);
    ADD_FAILURE() << "no error";
  } catch (const SessionError& e) {
    EXPECT_EQ(e.file(), path.string());
  }
  // the default follows XDG_CONFIG_HOME, else HOME
  {
    const ScopedEnv xdg("XDG_CONFIG_HOME", dir.string());
    EXPECT_EQ(default_board_pairing_path(), path);
  }
  {
    const ScopedEnv no_xdg("XDG_CONFIG_HOME", std::nullopt);
    EXPECT_EQ(default_board_pairing_path().filename(), "boards.json");
    EXPECT_EQ(default_board_pairing_path().parent_path().filename(), "forcecap");
  }
  std::filesystem::remove_all(dir);
}

// The file is shared with the Wiimotes' hands (hw/wiimote_imu.h): a file with only their section
// is an empty board pairing, and writing the boards keeps that section as it was.
TEST(BoardPairing, TheWiimotesSectionIsReadAroundAndKept) {
  const auto dir = std::filesystem::temp_directory_path() / ("forcecap_pairing_w_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto path = dir / "boards.json";
  const std::string wiimotes = R"({"wiimotes": {"left": "00:1F:32:00:00:01", "right": "00:1F:32:00:00:02"}})";
  std::ofstream(path) << wiimotes;
  EXPECT_TRUE(read_board_pairing(path).side_of.empty());
  BoardPairing p;
  p.side_of[kA] = 0;
  p.side_of[kB] = 1;
  p.tare_n[kA] = {1, 2, 3, 4};
  write_board_pairing(path, p);
  const BoardPairing back = read_board_pairing(path);
  EXPECT_EQ(back.side_of, p.side_of);
  EXPECT_EQ(back.tare_n, p.tare_n);
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  const nlohmann::json j = nlohmann::json::parse(text.str());
  EXPECT_EQ(j["wiimotes"], nlohmann::json::parse(wiimotes)["wiimotes"]);
  std::filesystem::remove_all(dir);
}

// Both boards sampled at 100 Hz; load(which, t) gives each board's total.
template <class Load>
BoardAssignment run_assignment(Load load, double until_s, AssignmentConfig config = {}) {
  BoardAssignment a({kA, kB}, 0.0, config);
  for (int k = 0; k * 0.01 <= until_s; ++k) {
    const double t = k * 0.01;
    for (int b = 0; b < 2; ++b) a.feed(b, t, load(b, t));
  }
  return a;
}

TEST(BoardAssignment, TheBoardSteppedOnFirstAndHeldBecomesLeft) {
  const double kg = kStandardGravity;
  // nobody for 3 s, then 70 kg on board B (index 1): it is left after the hold of 1.5 s
  BoardAssignment a = run_assignment([&](int b, double t) { return b == 1 && t >= 3.0 ? 70 * kg : 2 * kg; }, 10);
  ASSERT_EQ(a.state(), AssignmentState::kDone);
  EXPECT_EQ(a.result().address_of(0), kB);
  EXPECT_EQ(a.result().address_of(1), kA);
  EXPECT_NE(a.prompt().find("left board 00:1E:35:AA:BB:02"), std::string::npos);
  // stepping on for less than the hold, off, then on the other one: the other one is left
  a = run_assignment([&](int b, double t) {
    if (b == 1) return t >= 1 && t < 2 ? 70 * kg : 0.0;
    return t >= 4 ? 70 * kg : 0.0;
  }, 10);
  ASSERT_EQ(a.state(), AssignmentState::kDone);
  EXPECT_EQ(a.result().address_of(0), kA);
  // below the 20 kg threshold (a bag of 15 kg) nothing is decided: timed out at 60 s
  a = run_assignment([&](int b, double) { return b == 0 ? 15 * kg : 0.0; }, 61);
  EXPECT_EQ(a.state(), AssignmentState::kTimedOut);
  EXPECT_TRUE(a.result().side_of.empty());
}

TEST(BoardAssignment, BothLoadedAtOnceAsksAgain) {
  const double kg = kStandardGravity;
  // standing across both boards from 1 s to 5 s, then only on board A from 5 s: A is left, and
  // only 1.5 s after 5 s (the time on both boards does not count towards the hold)
  BoardAssignment a({kA, kB}, 0.0);
  double done_at = -1;
  for (int k = 0; k <= 1000; ++k) {
    const double t = k * 0.01;
    const double la = t >= 1 ? 40 * kg : 0.0, lb = t >= 1 && t < 5 ? 35 * kg : 0.0;
    a.feed(0, t, la);
    if (a.state() == AssignmentState::kBothLoaded) {
      EXPECT_NE(a.prompt().find("both boards are loaded"), std::string::npos);
    }
    a.feed(1, t, lb);
    if (a.state() == AssignmentState::kDone && done_at < 0) done_at = t;
  }
  ASSERT_EQ(a.state(), AssignmentState::kDone);
  EXPECT_EQ(a.asked_again(), 1);
  EXPECT_EQ(a.result().address_of(0), kA);
  EXPECT_NEAR(done_at, 6.5, 0.011);
}

// A board reports only when its values change: someone standing still on it may send nothing for
// a while, and the hold and the time-out still run on the clock.
TEST(BoardAssignment, TheClockAloneCompletesAHoldOrTimesOut) {
  BoardAssignment a({kA, kB}, 10.0);
  a.feed(1, 10.5, 60 * kStandardGravity);  // one report, then silence
  EXPECT_EQ(a.tick(11.9), AssignmentState::kHolding);
  EXPECT_EQ(a.tick(12.0), AssignmentState::kDone);
  EXPECT_EQ(a.result().address_of(0), kB);
  BoardAssignment idle({kA, kB}, 10.0);
  EXPECT_EQ(idle.tick(69.9), AssignmentState::kWaiting);
  EXPECT_EQ(idle.tick(70.1), AssignmentState::kTimedOut);
  EXPECT_NE(idle.prompt().find("nothing assigned"), std::string::npos);
}

// An empty board: a per-corner zero offset plus the kernel's 10 g quantisation and noise.
std::vector<BoardSample> empty_board(double seconds, double noise_kg, std::array<double, 4> offset_kg, int seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, noise_kg);
  std::vector<BoardSample> out;
  for (int k = 0; k * 0.01 <= seconds; ++k) {
    BoardSample s;
    s.t = 100 + k * 0.01;
    s.board = 1;
    for (int c = 0; c < kNumCorners; ++c) s.load[c] = kilograms_to_newtons(std::round((offset_kg[c] + noise(rng)) * 100) / 100);
    out.push_back(s);
  }
  return out;
}

TEST(BoardTare, AveragesAnEmptyStillBoardToItsOffsets) {
  const std::array<double, 4> offset = {0.31, -0.12, 0.05, 0.44};
  const std::vector<BoardSample> s = empty_board(5, 0.03, offset, 7);
  const TareResult r = tare_board(s, 1);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_EQ(r.samples, 201);  // the last 2 s at 100 Hz, both ends
  // the standard error of 201 samples of 0.03 kg noise is 2 g; the quantisation adds under 3 g
  for (int c = 0; c < kNumCorners; ++c) EXPECT_NEAR(r.offset_n[c], kilograms_to_newtons(offset[c]), kilograms_to_newtons(0.01));
  const BoardSample zeroed = apply_tare(s.back(), r.offset_n);
  for (int c = 0; c < kNumCorners; ++c) EXPECT_NEAR(zeroed.load[c], s.back().load[c] - r.offset_n[c], 1e-12);
  // samples of another board are not averaged: none of board 0
  EXPECT_FALSE(tare_board(s, 0).ok);
}

TEST(BoardTare, RefusesALoadedAMovingOrABrieflyHeardBoard) {
  TareResult r = tare_board(empty_board(5, 0.03, {2.0, 2.0, 1.5, 1.0}, 8), 1);  // 6.5 kg on it
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("the board is loaded"), std::string::npos) << r.reason;
  r = tare_board(empty_board(5, 0.5, {0, 0, 0, 0}, 9), 1);  // touched / rocking: 0.5 kg noise
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("not still"), std::string::npos) << r.reason;
  r = tare_board(empty_board(1.0, 0.03, {0, 0, 0, 0}, 10), 1);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("only 1 s of samples"), std::string::npos) << r.reason;
  // 2 s spanned by too few samples (a board heard at 10 Hz)
  std::vector<BoardSample> sparse = empty_board(5, 0.03, {0, 0, 0, 0}, 11);
  std::vector<BoardSample> every10;
  for (std::size_t i = 0; i < sparse.size(); i += 10) every10.push_back(sparse[i]);
  r = tare_board(every10, 1);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("the tare needs 50"), std::string::npos) << r.reason;
}

}  // namespace
}  // namespace forcecap
