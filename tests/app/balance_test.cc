#include "app/balance.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "app/evaluation.h"
#include "app/plot_svg.h"
#include "app/report.h"
#include "recon/contract/board_geometry.h"
#include "recon/reconstruct.h"

namespace forcecap::app {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::path(FORCECAP_TEST_TMP) / "app_balance" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::size_t count(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (auto p = text.find(needle); p != std::string::npos; p = text.find(needle, p + needle.size())) ++n;
  return n;
}

// A recorded-like session: one board under both feet at 55 Hz with jittered timing, 8 s of quiet
// sway (1 cm at 0.3 Hz), a 3 s lean of 12 cm forward (4 cm/s), 9 s of quiet sway; 700 N, no
// calibration.
Session one_board_session() {
  Session s;
  s.meta.source = "import";
  s.meta.devices = {"boards"};
  // turned 90 degrees: AP along the board's long side (the sensors span +-21.6 cm there)
  s.meta.boards[0] = BoardPose{0.0, 0.0, M_PI / 2};
  s.meta.boards[1] = BoardPose{0.0, -0.5, 0.0};
  double t = 0;
  unsigned state = 12345;
  while (t < 20.0) {
    const double lean = t < 8 ? 0 : t < 11 ? 0.12 * (t - 8) / 3 : 0.12;
    const double sway = 0.01 * std::sin(2 * M_PI * 0.3 * t);
    const Eigen::Vector3d p = world_to_board(s.meta.boards[0], Eigen::Vector3d(lean + sway, 0.4 * sway, 0));
    s.boards.push_back(BoardSample{t, 0, corner_loads_from_cop(700, p.head<2>())});
    state = state * 1103515245u + 12345u;
    t += (1.0 / 55) * (0.7 + 0.6 * ((state >> 16) & 0x7fff) / 32767.0);
  }
  return s;
}

// An import (format 2): one board, reports every 1/256 s, the COP resampled at 32 Hz (every time
// and window edge exact in binary, so a shorter session cuts the same windows). The board is empty
// (0 .. 1.5 N a corner) until 2.984375 s, the person (700 N) stands from 3 s to 27 s swaying 1 cm
// at 0.3 Hz, the board is empty again from 27.015625 s to 30 s. The calibration period is
// 4.0 .. 5.02 s, calibration_json empty. `standing_only` keeps the standing reports alone.
Session stepping_session(bool standing_only) {
  Session s;
  s.meta.source = "import";
  s.meta.devices = {"boards"};
  s.meta.board_present = {true, false};
  s.meta.boards[0] = BoardPose{0.0, 0.0, M_PI / 2};
  s.meta.calibration_start_s = 4.0;
  s.meta.calibration_end_s = 5.02;
  s.meta.stance = kStanceArmsDown;
  unsigned state = 777;
  for (int i = 0; i < 30 * 256; ++i) {
    const double t = i / 256.0;
    const bool standing = t >= 3.0 && t < 27.0;
    if (!standing && (standing_only || (t >= 2.984375 && t < 27.015625))) continue;
    BoardSample b{t, 0, {}};
    if (standing) {
      const double sway = 0.01 * std::sin(2 * M_PI * 0.3 * t);
      const Eigen::Vector3d p = world_to_board(s.meta.boards[0], Eigen::Vector3d(sway, 0.4 * sway, 0));
      b.load = corner_loads_from_cop(700, p.head<2>());
    } else {
      for (double& v : b.load) {
        state = state * 1103515245u + 12345u;
        v = 1.5 * ((state >> 16) & 0x7fff) / 32767.0;
      }
    }
    s.boards.push_back(b);
  }
  return s;
}

CopResampleParams at_32_hz() {
  CopResampleParams p;
  p.rate_hz = 32;
  return p;
}

void expect_same_measures(const PosturographyMeasures& a, const PosturographyMeasures& b) {
  EXPECT_EQ(a.samples, b.samples);
  EXPECT_EQ(a.missing, b.missing);
  EXPECT_NEAR(a.t_start, b.t_start, 1e-9);
  EXPECT_NEAR(a.t_end, b.t_end, 1e-9);
  EXPECT_NEAR(a.path_length, b.path_length, 1e-12);
  EXPECT_NEAR(a.mean_velocity, b.mean_velocity, 1e-12);
  EXPECT_NEAR(a.range_ap, b.range_ap, 1e-12);
  EXPECT_NEAR(a.range_ml, b.range_ml, 1e-12);
  EXPECT_NEAR(a.rms_ap, b.rms_ap, 1e-12);
  EXPECT_NEAR(a.rms_ml, b.rms_ml, 1e-12);
  EXPECT_NEAR(a.mean_ap, b.mean_ap, 1e-12);
  EXPECT_NEAR(a.ellipse_area, b.ellipse_area, 1e-14);
  EXPECT_NEAR(a.mean_frequency, b.mean_frequency, 1e-9);
}

TEST(Balance, AnImportIsCalibratedOverItsPeriodAndMeasuredOnTheBoardsOnly) {
  const Session s = stepping_session(false);
  const BalanceAnalysis a = analyze_balance("stepping", s, at_32_hz());
  // the weight is the reconstruction's calibration over the session's period, not a median
  EXPECT_TRUE(a.calibrated);
  EXPECT_EQ(a.calibration, "calibration period 4.00 .. 5.02 s");
  EXPECT_EQ(a.weight_source, "calibration");
  EXPECT_EQ(a.weight_n, calibrate_session(s, ReconstructOptions{}).weight_n);
  EXPECT_NEAR(a.weight_n, 700, 0.05);
  // windows 0..95 and 865..960 hold the empty board: 192 samples, 6 s, left out and said so
  EXPECT_EQ(a.series.off_boards, 192);
  ASSERT_TRUE(a.whole.has_value());
  EXPECT_EQ(a.whole->off_boards, 192);
  bool said = false;
  for (const std::string& n : a.notes) said = said || n.find("192 sample(s) (6.00 s)") != std::string::npos;
  EXPECT_TRUE(said);
  // the whole session's measures are those of the standing part alone
  const BalanceAnalysis standing = analyze_balance("standing", stepping_session(true), at_32_hz());
  ASSERT_TRUE(standing.whole.has_value());
  EXPECT_EQ(standing.series.off_boards, 0);
  expect_same_measures(*a.whole, *standing.whole);
  // 24 s of sway: the range is the sway's 2 cm, not the empty board's noise across it
  EXPECT_NEAR(a.whole->range_ap, 0.02, 2e-4);
  EXPECT_NEAR(a.whole->duration_s, 24.0, 0.05);
  // the still period is the same too
  ASSERT_EQ(a.periods.size(), 1u);
  ASSERT_EQ(standing.periods.size(), 1u);
  EXPECT_NEAR(a.periods[0].t_start, standing.periods[0].t_start, 1e-9);
  EXPECT_NEAR(a.periods[0].t_end, standing.periods[0].t_end, 1e-9);
}

TEST(Balance, ReportsOutOfTheBoardsRangeAreRefused) {
  // between good reports: a 1e12 N corner, a corner over the 16-bit range of 10 g counts, and
  // 2400 N on the board (each corner in range) under a 700 N person: all three refused, the
  // measures those of the clean session
  const Session clean = stepping_session(false);
  Session bad = clean;
  bad.boards.push_back({10.0 + 1 / 512.0, 0, {1e12, 100, 100, 100}});
  bad.boards.push_back({15.0 + 1 / 512.0, 0, {7000, 0, 0, 0}});
  bad.boards.push_back({20.0 + 1 / 512.0, 0, {600, 600, 600, 600}});
  std::stable_sort(bad.boards.begin(), bad.boards.end(),
                   [](const BoardSample& x, const BoardSample& y) { return x.t < y.t; });
  const BalanceAnalysis c = analyze_balance("clean", clean, at_32_hz());
  const BalanceAnalysis a = analyze_balance("bad", bad, at_32_hz());
  EXPECT_EQ(c.series.dropped, 0);
  EXPECT_EQ(a.series.dropped, 3);
  EXPECT_NEAR(a.resample.max_board_load_n, kMaxBoardLoadWeights * a.weight_n, 1e-9);
  ASSERT_TRUE(a.whole && c.whole);
  expect_same_measures(*a.whole, *c.whole);

  // without a calibration the limit comes from the standing load (700 N here)
  Session uncal = one_board_session();
  const BalanceAnalysis u0 = analyze_balance("lean", uncal);
  uncal.boards.insert(uncal.boards.begin() + 300, BoardSample{uncal.boards[300].t, 0, {600, 600, 600, 600}});
  const BalanceAnalysis u = analyze_balance("lean", uncal);
  EXPECT_FALSE(u.calibrated);
  EXPECT_EQ(u.series.dropped, 1);
  EXPECT_NEAR(u.resample.max_board_load_n, 3 * 700, 1e-6);
  ASSERT_TRUE(u.whole && u0.whole);
  expect_same_measures(*u.whole, *u0.whole);
}

TEST(Balance, AFailedWriteNamesTheFileAndLeavesNoTemporary) {
  const fs::path dir = scratch("failed_write");
  // index.html is a directory with a file in it: the rename over it fails
  fs::create_directories(dir / "out" / "index.html");
  std::ofstream(dir / "out" / "index.html" / "keep") << "x";
  const BalanceAnalysis a = analyze_balance("lean", one_board_session());
  try {
    write_balance_report(dir / "out", a, "t");
    ADD_FAILURE() << "the write succeeded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("index.html"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "out" / "index.html.tmp"));
  EXPECT_TRUE(fs::exists(dir / "out" / "index.html" / "keep"));
}

TEST(PlotSvg, EqualAspectGivesOneScaleToBothAxes) {
  // a circle of radius 1 in a wide plot: its polyline spans as many pixels across as up
  PlotSeries circle{"c", {}, {}, "#000", false};
  for (int k = 0; k <= 360; ++k) {
    circle.x.push_back(std::cos(k * M_PI / 180));
    circle.y.push_back(3 + std::sin(k * M_PI / 180));
  }
  PlotOptions o;
  o.width = 500;
  o.height = 260;
  o.equal_aspect = true;
  const std::string svg = plot_svg({circle}, o);
  const auto begin = svg.find("points=\"") + 8;
  std::istringstream points(svg.substr(begin, svg.find('"', begin) - begin));
  double xlo = 1e9, xhi = -1e9, ylo = 1e9, yhi = -1e9, x = 0, y = 0;
  char comma = 0;
  while (points >> x >> comma >> y) {
    xlo = std::min(xlo, x);
    xhi = std::max(xhi, x);
    ylo = std::min(ylo, y);
    yhi = std::max(yhi, y);
  }
  EXPECT_GT(xhi - xlo, 50);
  EXPECT_NEAR(xhi - xlo, yhi - ylo, 0.5);
  o.equal_aspect = false;  // without it the circle fills the wide plot
  const std::string wide = plot_svg({circle}, o);
  EXPECT_NE(wide, svg);
}

TEST(Balance, AnalysisOfAOneBoardSessionWithoutCalibration) {
  const Session s = one_board_session();
  const BalanceAnalysis a = analyze_balance("lean", s);
  EXPECT_FALSE(a.calibrated);
  EXPECT_EQ(a.calibration, "none");
  EXPECT_EQ(a.series.off_boards, 0);
  EXPECT_EQ(a.weight_source, "median standing load");
  EXPECT_NEAR(a.weight_n, 700, 1e-6);
  EXPECT_EQ(a.series.boards_used, 1);
  EXPECT_EQ(a.series.dropped, 0);
  ASSERT_TRUE(a.whole.has_value());
  // the quiet phases before and after the lean, not the lean
  ASSERT_EQ(a.periods.size(), 2u);
  EXPECT_LT(a.periods[0].t_end, 8.6);
  EXPECT_GT(a.periods[1].t_start, 10.4);
  // the whole session's AP range holds the lean and both sways: 12 cm + 2 x 1 cm
  EXPECT_NEAR(a.whole->range_ap, 0.14, 0.003);
  // a quiet phase's ML sway is 0.4 cm peak: RMS about 0.4 / sqrt(2) cm
  EXPECT_NEAR(a.period_measures[0].rms_ml, 0.004 / std::sqrt(2.0), 0.0006);
}

TEST(Balance, ReportCommandWritesPageJsonAndSvg) {
  const fs::path dir = scratch("cmd");
  write_session(dir / "session", one_board_session());
  const std::string cmd = std::string(FORCECAP_BINARY) + " report " + (dir / "session").string() + " -o " +
                          (dir / "out").string() + " > " + (dir / "stdout.txt").string() + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(dir / "stdout.txt");
  const std::string html = slurp(dir / "out" / "index.html");
  // the whole session's statokinesigram, one per still period, the COP over time
  EXPECT_EQ(count(html, "<svg"), 4u);
  EXPECT_EQ(count(html, "</svg>"), 4u);
  EXPECT_NE(html.find("95% ellipse"), std::string::npos);
  const std::string svg = slurp(dir / "out" / "statokinesigram.svg");
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);

  // the JSON's numbers are those of the analysis of the same session read back
  const nlohmann::json j = nlohmann::json::parse(slurp(dir / "out" / "balance.json"));
  const BalanceAnalysis a = analyze_balance("session", read_session(dir / "session"));
  ASSERT_TRUE(a.whole.has_value());
  EXPECT_NEAR(j.at("whole_session").at("path_length_m").get<double>(), a.whole->path_length, 1e-9);
  EXPECT_NEAR(j.at("whole_session").at("ellipse95_area_m2").get<double>(), a.whole->ellipse_area, 1e-12);
  EXPECT_EQ(j.at("still_periods").size(), 2u);
  EXPECT_EQ(j.at("resampling").at("rate_hz").get<double>(), 25.0);
  EXPECT_FALSE(fs::exists(dir / "out" / "balance.json.tmp"));

  // a session mixed with evaluation files is refused
  const std::string mixed = std::string(FORCECAP_BINARY) + " report " + (dir / "session").string() + " " +
                            (dir / "out").string() + " -o " + (dir / "o2").string() + " > /dev/null 2>&1";
  EXPECT_EQ(WEXITSTATUS(std::system(mixed.c_str())), 2);
}

TEST(Balance, EvaluationReportListsTheBoardCopOfEachScenario) {
  ScenarioEvaluation e;
  e.name = "lean";
  e.method = "forcecap";
  e.board_samples = one_board_session().boards;
  e.boards = one_board_session().meta.boards;
  ScenarioEvaluation other = e;
  other.method = "paper_ik";
  const fs::path dir = scratch("evaluation");
  ReportOptions options;
  options.stills = 0;
  const ReportResult r = write_report(dir, {e, other}, options);
  EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
  const std::string html = slurp(dir / "index.html");
  EXPECT_NE(html.find("Posturography of the board COP"), std::string::npos);
  // one statokinesigram for the scenario, not one per method
  EXPECT_EQ(count(html, "Statokinesigram of the board COP"), 1u);
  EXPECT_EQ(r.plots, 1);
}

}  // namespace
}  // namespace forcecap::app
