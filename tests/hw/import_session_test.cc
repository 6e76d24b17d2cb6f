// Calibration detection and the session an import builds (hw/import_session.h).
#include "hw/import_session.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "hw/board_units.h"
#include "tests/recon/small_session.h"

namespace forcecap {
namespace {

constexpr double kCalibrationS = 1.5;

// A rig session: a T-pose of kCalibrationS, then a weight shift (the COP moves, the total hardly).
const Session& import_rig_session() {
  static const Session s =
      testing::weight_shift_session("detect_rig", kCalibrationS, 3.0, 0.06, 0.5, 23);
  return s;
}

// The rig's samples after `empty_s` of empty boards (0..1 N of noise) and a `ramp_s` step-on
// that scales the first standing sample from 0 to 1, at the rig's 55 Hz spacing.
std::vector<BoardSample> with_step_on(const std::vector<BoardSample>& rig, double empty_s, double ramp_s) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> noise(0.0, 0.25);
  std::vector<BoardSample> out;
  const double dt = 1.0 / 55;
  std::array<BoardSample, kNumBoards> first{};
  for (int b = 0; b < kNumBoards; ++b)
    first[b] = *std::find_if(rig.begin(), rig.end(), [b](const BoardSample& s) { return s.board == b; });
  for (double t = 0; t < empty_s + ramp_s - 1e-9; t += dt) {
    const double a = t < empty_s ? 0.0 : (t - empty_s) / ramp_s;
    for (int b = 0; b < kNumBoards; ++b) {
      BoardSample s = first[b];
      s.t = t;
      for (double& l : s.load) l = a * l + noise(rng);
      out.push_back(s);
    }
  }
  for (BoardSample s : rig) {
    s.t += empty_s + ramp_s;
    out.push_back(s);
  }
  return out;
}

double true_weight_n() {
  const Session& s = import_rig_session();
  double total = 0;
  int n = 0;
  for (const BoardSample& b : s.boards) {
    if (b.t < 0.2 || b.t > kCalibrationS - 0.1) continue;
    for (double l : b.load) total += l;
    ++n;
  }
  return 2 * total / n;  // two boards' samples per time
}

// The step-on is found where the load rises, the still window inside the T-pose (not in the
// empty period, not in the ramp, not in the weight shift), and the board's mass is the rig's.
TEST(ImportSession, FindsTheStepOnAndTheStillWindow) {
  const double empty_s = 2.0, ramp_s = 0.6;
  const std::vector<BoardSample> samples = with_step_on(import_rig_session().boards, empty_s, ramp_s);
  const CalibrationWindow w = detect_calibration(samples, {true, true});
  EXPECT_TRUE(w.step_on_seen);
  EXPECT_GT(w.step_on_s, empty_s);
  EXPECT_LT(w.step_on_s, empty_s + ramp_s);
  // the last ramp sample (97 % of the weight) may open the window: one 50 Hz grid point
  EXPECT_GE(w.start_s, empty_s + ramp_s - 0.03);
  EXPECT_LE(w.end_s, empty_s + ramp_s + kCalibrationS);  // inside the T-pose
  EXPECT_NEAR(w.end_s - w.start_s, 1.02, 1e-9);  // 1 s and one 50 Hz grid step
  EXPECT_LT(w.sd_n, 10.0);
  EXPECT_LT(w.cop_sd_m, 0.01);
  EXPECT_NEAR(w.mean_n, true_weight_n(), 0.005 * true_weight_n());
  std::printf("step-on %.2f s, window %.2f .. %.2f s, total %.1f N (SD %.2f N, COP SD %.2f mm)\n",
              w.step_on_s, w.start_s, w.end_s, w.mean_n, w.sd_n, 1000 * w.cop_sd_m);
}

// Without the T-pose the weight shift is never still: no window, and the error says what to do.
TEST(ImportSession, NoStillWindowIsAnErrorThatSuggestsTheOption) {
  std::vector<BoardSample> moving;
  for (const BoardSample& s : import_rig_session().boards)
    if (s.t > kCalibrationS + 0.3) moving.push_back(s);
  try {
    detect_calibration(moving, {true, true});
    ADD_FAILURE() << "found a still window in a weight shift";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("--calibration START:END"), std::string::npos) << e.what();
  }
  std::vector<BoardSample> empty = with_step_on(import_rig_session().boards, 1.0, 0.1);
  empty.resize(40);
  EXPECT_THROW(detect_calibration(empty, {true, true}), std::runtime_error);
}

// The session: times from 0, the detected period, the board's mass; a given mass off by more
// than 3 % is a warning kept in the session, one within 3 % is not; no height is a warning.
TEST(ImportSession, MassFromTheBoardAndDisagreementWarned) {
  std::vector<BoardSample> samples = with_step_on(import_rig_session().boards, 1.0, 0.5);
  for (BoardSample& s : samples) s.t += 1000.0;
  ImportSettings settings;
  settings.present = {true, true};
  settings.poses = {two_board_pose(0), two_board_pose(1)};
  ImportSummary summary;
  const Session a = assemble_import(samples, settings, &summary);
  EXPECT_EQ(a.boards.front().t, 0.0);
  EXPECT_TRUE(summary.window_found);
  EXPECT_NEAR(summary.board_mass_kg, true_weight_n() / kStandardGravity, 0.005 * true_weight_n() / kStandardGravity);
  EXPECT_EQ(a.meta.subject.mass, summary.board_mass_kg);
  EXPECT_EQ(*a.meta.calibration_start_s, summary.window.start_s);
  EXPECT_EQ(a.meta.stance, kStanceArmsDown);
  EXPECT_FALSE(a.meta.has_rig_fields);
  ASSERT_EQ(a.meta.warnings.size(), 1u);
  EXPECT_EQ(a.meta.warnings[0], "subject height not given: 1.75 m assumed (import with --height)");

  settings.height_m = 1.8;
  settings.mass_kg = summary.board_mass_kg * 1.029;
  EXPECT_TRUE(assemble_import(samples, settings, nullptr).meta.warnings.empty());
  settings.mass_kg = summary.board_mass_kg * 1.031;
  const Session c = assemble_import(samples, settings, nullptr);
  ASSERT_EQ(c.meta.warnings.size(), 1u);
  EXPECT_NE(c.meta.warnings[0].find("disagrees with the board's"), std::string::npos) << c.meta.warnings[0];
  EXPECT_EQ(c.meta.subject.mass, *settings.mass_kg);
  // a given period is measured, not searched
  settings.calibration = std::make_pair(0.2, 0.9);  // the empty boards
  settings.mass_kg.reset();
  EXPECT_THROW(assemble_import(samples, settings, nullptr), std::runtime_error);  // mass ~0 kg
}

// One stray time (two files on different clocks, or a 0 among epoch times that each parser let
// through per board) would size the 50 Hz detection grid by its span: refused with the reason
// before any allocation (the grid over 1e9 s would be 5e10 doubles: std::bad_alloc).
TEST(ImportSession, ASpanOverADayIsRefusedBeforeAllocating) {
  std::vector<BoardSample> samples = with_step_on(import_rig_session().boards, 1.0, 0.5);
  for (BoardSample& s : samples)
    if (s.board == 1) s.t += 1.7e9;  // the right board on an epoch clock
  ImportSettings settings;
  settings.present = {true, true};
  try {
    assemble_import(samples, settings, nullptr);
    ADD_FAILURE() << "a span of 54 years accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("the samples span 472222.", 0), 0u) << e.what();
    EXPECT_NE(std::string(e.what()).find("over the 24 h"), std::string::npos) << e.what();
  }
  // two hours is a recording: it goes on to the detection (and finds its window)
  for (BoardSample& s : samples)
    if (s.board == 1) s.t -= 1.7e9;
  samples.back().t = 2 * 3600.0;
  EXPECT_NO_THROW(assemble_import(samples, settings, nullptr));
}

}  // namespace
}  // namespace forcecap
