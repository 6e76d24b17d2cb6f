// CSV logs of corner loads (hw/import_csv.h).
#include "hw/import_csv.h"

#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "hw/board_units.h"
#include "tests/recon/small_session.h"

namespace forcecap {
namespace {

const Session& csv_rig_session() {
  static const Session s = testing::weight_shift_session("csv_rig", 1.0, 2.0, 0.05, 0.5, 22);
  return s;
}

// The rig's boards as a WBB tool might log them: time in ms, one board column, loads in kg with
// 10 g resolution, the corners in the file order `order` (names not given in the header).
std::string tool_csv(const std::vector<BoardSample>& samples, const std::array<int, kNumCorners>& order) {
  std::string out = "# exported by some tool\nTime (ms);board;c1;c2;c3;c4\n";
  char line[160];
  for (const BoardSample& s : samples) {
    std::snprintf(line, sizeof line, "%.3f;%s", s.t * 1000, s.board == 0 ? "left" : "right");
    out += line;
    for (int k = 0; k < kNumCorners; ++k) {
      std::snprintf(line, sizeof line, ";%.2f", s.load[order[k]] / kStandardGravity);
      out += line;
    }
    out += "\r\n";
  }
  return out;
}

// Loads through kg with two decimals, ms and a permuted corner order come back as the rig's
// newtons within half of the 10 g step, at the rig's times within the 1 us of the ms text.
TEST(ImportCsv, RigLoadsReadBackWithinTheLogsResolution) {
  const std::array<int, kNumCorners> order = {kBL, kTL, kTR, kBR};
  CsvImportOptions o;
  o.units = LoadUnit::kKilograms;
  o.corners = parse_corner_order("BL,tl,TR,br");
  EXPECT_EQ(*o.corners, order);
  const std::vector<BoardSample>& rig = csv_rig_session().boards;
  const CsvImport c = parse_board_csv(tool_csv(rig, order), "tool.csv", o);
  EXPECT_TRUE(c.warnings.empty());
  ASSERT_EQ(c.samples.size(), rig.size());
  double worst = 0;
  for (std::size_t i = 0; i < rig.size(); ++i) {
    EXPECT_NEAR(c.samples[i].t, rig[i].t, 1e-6);
    EXPECT_EQ(c.samples[i].board, rig[i].board);
    for (int k = 0; k < kNumCorners; ++k) worst = std::max(worst, std::abs(c.samples[i].load[k] - rig[i].load[k]));
  }
  const double half_step_n = 0.005 * kStandardGravity + 1e-9;
  EXPECT_LE(worst, half_step_n);  // the rig's loads are whole 10 g: measured 1.4e-14 N
  // the same file read with the wrong order puts the loads on the wrong corners
  o.corners = parse_corner_order("TR,BR,TL,BL");
  const CsvImport wrong = parse_board_csv(tool_csv(rig, order), "tool.csv", o);
  double moved = 0;
  for (std::size_t i = 0; i < rig.size(); ++i) moved = std::max(moved, std::abs(wrong.samples[i].load[kTR] - rig[i].load[kTR]));
  EXPECT_GT(moved, 1.0);  // measured 5.5 N, a hundred times the 10 g step
}

// Named columns state the corners and the units; a one-board file takes the board it is given.
TEST(ImportCsv, HeaderStatesCornersAndUnits) {
  const std::string text = "t_s,BL_N,TR_N,TL_N,BR_N,total\n0.5,1,2,3,4,10\n0.52,5,6,7,8,26\n";
  CsvImportOptions o;
  o.board = 1;
  const CsvImport c = parse_board_csv(text, "named.csv", o);
  ASSERT_EQ(c.samples.size(), 2u);
  EXPECT_EQ(c.samples[1].t, 0.52);
  EXPECT_EQ(c.samples[1].board, 1);
  EXPECT_EQ(c.samples[1].load, (std::array<double, kNumCorners>{6, 8, 7, 5}));
  const CsvImport kg = parse_board_csv("time,top_left_kg,top_right_kg,bottom_left_kg,bottom_right_kg\n0,1,0,0,0\n",
                                       "kg.csv", {});
  EXPECT_DOUBLE_EQ(kg.samples[0].load[kTL], kStandardGravity);
}

// NaN, inf and absurd loads are kept as read (the pipeline flags them); a row repeating its board's
// previous time is kept (a device may report twice in one clock tick), a row whose time is before
// it is dropped and warned with its line.
TEST(ImportCsv, GlitchesAreKeptAndTimeGoingBackIsDropped) {
  const std::string text = "t,board,tr,br,tl,bl\n0,0,1,1,1,1\n0.1,0,nan,1,inf,1e12\n0.1,0,2,2,2,2\n"
                           "0.05,1,3,3,3,3\n0.05,0,4,4,4,4\n0.2,0,5,5,5,5\n";
  CsvImportOptions o;
  o.units = LoadUnit::kNewtons;
  const CsvImport c = parse_board_csv(text, "g.csv", o);
  ASSERT_EQ(c.samples.size(), 5u);
  EXPECT_TRUE(std::isnan(c.samples[1].load[kTR]));
  EXPECT_TRUE(std::isinf(c.samples[1].load[kTL]));
  EXPECT_EQ(c.samples[1].load[kBL], 1e12);
  EXPECT_EQ(c.samples[2].t, 0.1);
  EXPECT_EQ(c.samples[2].load[kTR], 2.0);
  EXPECT_EQ(c.samples[3].board, 1);
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_EQ(c.warnings[0].line, 6);
  EXPECT_EQ(c.warnings[0].reason, "time 0.05 s is before the previous row of board 0: row dropped");
}

// A logger killed mid-row leaves a last row without its newline: cut short (too few fields, the
// last one empty or not a number) it is dropped with a warning naming file and line; whole, kept.
TEST(ImportCsv, CutLastRowIsDroppedAndWarned) {
  CsvImportOptions o;
  o.units = LoadUnit::kNewtons;
  const std::string head = "t,tr,br,tl,bl\n0,1,2,3,4\n0.01,1,2,3,4\n";
  for (const std::string cut : {"0.02,1,2", "0.02,1,2,3,", "0.02,1,2,3,4e", "0"}) {
    const CsvImport c = parse_board_csv(head + cut, "cut.csv", o);
    EXPECT_EQ(c.samples.size(), 2u) << cut;
    ASSERT_EQ(c.warnings.size(), 1u) << cut;
    EXPECT_EQ(c.warnings[0].file, "cut.csv");
    EXPECT_EQ(c.warnings[0].line, 4);
    EXPECT_EQ(c.warnings[0].reason.rfind("truncated last line dropped (no final newline, ", 0), 0u)
        << c.warnings[0].reason;
  }
  const CsvImport whole = parse_board_csv(head + "0.02,1,2,3,4", "whole.csv", o);
  EXPECT_TRUE(whole.warnings.empty());
  ASSERT_EQ(whole.samples.size(), 3u);
  EXPECT_EQ(whole.samples[2].load[kBL], 4.0);
  // with its newline a short row is still an error
  EXPECT_THROW(parse_board_csv(head + "0.02,1,2\n", "mid.csv", o), SessionError);
}

// With no unit stated, times are seconds unless the rows' median step says otherwise: a board
// reports every 10-20 ms, so steps of 10 "s" are milliseconds and refused with the fix to apply.
TEST(ImportCsv, UnstatedTimeUnitIsCheckedAgainstTheBoardsRate) {
  CsvImportOptions o;
  o.units = LoadUnit::kNewtons;
  std::string ms = "t,tr,br,tl,bl\n", s = ms;
  for (int k = 0; k < 50; ++k) {
    // a pause of a second in each: the median step is the rate's, not the pause's
    ms += std::to_string(1000 + 12 * k + (k >= 20 ? 1000 : 0)) + ",1,2,3,4\n";
    s += std::to_string(0.012 * k + (k >= 20 ? 1.0 : 0.0)) + ",1,2,3,4\n";
  }
  try {
    parse_board_csv(ms, "ms.csv", o);
    ADD_FAILURE() << "a ms file read as seconds";
  } catch (const SessionError& e) {
    EXPECT_EQ(e.file(), "ms.csv");
    EXPECT_EQ(e.line(), 1);
    EXPECT_NE(e.reason().find("median step between rows is 12 as seconds"), std::string::npos) << e.what();
    EXPECT_NE(e.reason().find("pass --time-unit ms"), std::string::npos) << e.what();
  }
  EXPECT_EQ(parse_board_csv(s, "s.csv", o).samples.size(), 50u);
  o.time_unit = TimeUnit::kMilliseconds;
  const CsvImport c = parse_board_csv(ms, "ms.csv", o);
  ASSERT_EQ(c.samples.size(), 50u);
  EXPECT_NEAR(c.samples[1].t - c.samples[0].t, 0.012, 1e-12);
  o.time_unit = TimeUnit::kSeconds;  // stated: taken as given
  EXPECT_EQ(parse_board_csv(ms, "ms.csv", o).samples.size(), 50u);
}

// --corners maps exactly four columns: a fifth (a total before the corners) is refused rather
// than guessed; with named corners the other columns are ignored with a warning.
TEST(ImportCsv, CornerColumnsAreNeverGuessed) {
  CsvImportOptions o;
  o.units = LoadUnit::kKilograms;
  o.corners = parse_corner_order("TL,TR,BL,BR");
  try {
    parse_board_csv("t,total,c1,c2,c3,c4\n0,10,1,2,3,4\n", "five.csv", o);
    ADD_FAILURE() << "five load columns accepted";
  } catch (const SessionError& e) {
    EXPECT_EQ(e.line(), 1);
    EXPECT_EQ(e.reason(), "header: 5 columns besides time and board ('total', 'c1', 'c2', 'c3', 'c4'), --corners "
                          "maps exactly 4: name the corner columns tr, br, tl, bl (then the others are ignored)");
  }
  const CsvImport four = parse_board_csv("t,c1,c2,c3,c4\n0,1,2,3,4\n", "four.csv", o);
  ASSERT_EQ(four.samples.size(), 1u);
  EXPECT_DOUBLE_EQ(four.samples[0].load[kBR], kilograms_to_newtons(4));
  o.corners.reset();
  const CsvImport named = parse_board_csv("t,total_kg,tr_kg,br_kg,tl_kg,bl_kg\n0,10,1,2,3,4\n", "n.csv", o);
  ASSERT_EQ(named.samples.size(), 1u);
  EXPECT_DOUBLE_EQ(named.samples[0].load[kTR], kilograms_to_newtons(1));
  ASSERT_EQ(named.warnings.size(), 1u);
  EXPECT_EQ(named.warnings[0].line, 1);
  EXPECT_EQ(named.warnings[0].reason, "column 'total_kg' is not a corner: ignored");
}

TEST(ImportCsv, BadInputNamesFileLineAndReason) {
  CsvImportOptions n;
  n.units = LoadUnit::kNewtons;
  struct Case {
    std::string text;
    CsvImportOptions options;
    int line;
    std::string reason;
  };
  const std::vector<Case> cases = {
      {"", n, 0, "empty file: expected a header row"},
      {"tr,br,tl,bl\n", n, 1, "header: no time column (t, time or timestamp, optionally _s or _ms)"},
      {"t,a,b,c,d\n", n, 1, "header: the corner columns are not named tr, br, tl, bl: give their order with --corners"},
      {"t,tr,br,tl,bl\n", {}, 1, "header: the load unit is not stated (name columns tr_kg or tr_n, or pass --units kg|N)"},
      {"t,tr_kg,br,tl,bl\n", n, 1, "header: the load columns' unit disagrees with --units"},
      {"t,tr,br,tl,bl\n0,1,2,3,4\n0.1,1,2,3\n", n, 3, "expected 5 fields, found 4"},
      {"t,tr,br,tl,bl\n\n# note\n0,1,x2,3,4\n", n, 4, "column 'br': not a number: 'x2'"},
      {"t,tr,br,tl,bl\n0,1,,3,4\n", n, 2, "column 'br': empty field"},
      {"t,tr,br,tl,bl\nnan,1,2,3,4\n", n, 2, "time is not finite: 'nan'"},
      {"t,board,tr,br,tl,bl\n0,2,1,2,3,4\n", n, 2, "column 'board': expected 0, 1, left or right, found '2'"},
      {"t,tr,br,tl,bl\n0,1e999,2,3,4\n", n, 2, "column 'tr': number out of range '1e999'"},
      // a 0 among epoch milliseconds: refused before the span sizes anything
      {"t_ms,tr,br,tl,bl\n0,1,2,3,4\n1700000000000,1,2,3,4\n", n, 3,
       "time 1.7e+09 s is 472222.2 h after the first row's of board 0 (line 2): over 24 h, a stray time"},
  };
  for (const Case& c : cases) {
    try {
      parse_board_csv(c.text, "bad.csv", c.options);
      ADD_FAILURE() << "no error for " << c.text;
    } catch (const SessionError& e) {
      EXPECT_EQ(e.file(), "bad.csv");
      EXPECT_EQ(e.line(), c.line) << e.what();
      EXPECT_EQ(e.reason(), c.reason) << e.what();
    }
  }
  EXPECT_THROW(parse_corner_order("TR,BR,TL"), std::invalid_argument);
  EXPECT_THROW(parse_corner_order("TR,BR,TL,TR"), std::invalid_argument);
  EXPECT_THROW(parse_corner_order("TR,BR,TL,XX"), std::invalid_argument);
}

}  // namespace
}  // namespace forcecap
