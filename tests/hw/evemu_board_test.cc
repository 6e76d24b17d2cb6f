// evemu-record text of the kernel's balance-board device read through libevemu (hw/evemu_board.h).
#include "hw/evemu_board.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "tests/hw/import_test_util.h"
#include "tests/recon/small_session.h"

namespace forcecap {
namespace {

using import_test::evemu_device;
using import_test::evemu_event;
using import_test::evemu_events;

const Session& rig_session() {
  static const Session s = testing::weight_shift_session("evemu_rig", 1.0, 2.0, 0.05, 0.5, 21);
  return s;
}

std::vector<BoardSample> of_board(const std::vector<BoardSample>& all, int board) {
  std::vector<BoardSample> out;
  for (const BoardSample& s : all)
    if (s.board == board) out.push_back(s);
  return out;
}

// The rig's loads written as the kernel reports them (10 g units, only the changed axes per
// frame) read back within half a unit of the rig's newtons, every sample, at the rig's times.
TEST(EvemuBoard, RigLoadsReadBackWithinTheKernelQuantisation) {
  for (int board = 0; board < kNumBoards; ++board) {
    const std::vector<BoardSample> rig = of_board(rig_session().boards, board);
    ASSERT_GT(rig.size(), 100u);
    const EvemuImport e = parse_evemu_board(evemu_device() + evemu_events(rig, board), "b.evemu", 1 - board);
    EXPECT_EQ(e.device_name, kBoardDeviceName);
    EXPECT_EQ(e.frames, static_cast<int>(rig.size()));
    EXPECT_EQ(e.dropped_frames, 0);
    EXPECT_TRUE(e.warnings.empty());
    ASSERT_EQ(e.samples.size(), rig.size());
    const double half_unit_n = 0.5 * kKernelUnitKg * kStandardGravity + 1e-9;
    double worst = 0;
    for (std::size_t i = 0; i < rig.size(); ++i) {
      EXPECT_NEAR(e.samples[i].t, rig[i].t, 0.6e-6);
      EXPECT_EQ(e.samples[i].board, 1 - board);
      for (int c = 0; c < kNumCorners; ++c) worst = std::max(worst, std::abs(e.samples[i].load[c] - rig[i].load[c]));
    }
    // the rig already reports in whole 10 g units (docs/sensors.md: the kernel's quantum), so
    // kernel units -> newtons gives its values back to rounding
    EXPECT_LE(worst, half_unit_n);
    EXPECT_LE(worst, 1e-9);
  }
}

// Axes keep their last value: a frame that changes one corner leaves the other three as they were.
TEST(EvemuBoard, AFrameKeepsTheAxesItDoesNotCarry) {
  std::string text = evemu_device();
  text += evemu_event(0.01, 3, 0x10, 1000) + evemu_event(0.01, 3, 0x11, 2000) +
          evemu_event(0.01, 3, 0x12, 3000) + evemu_event(0.01, 3, 0x13, 4000) + evemu_event(0.01, 0, 0, 0);
  text += evemu_event(0.02, 3, 0x12, 3100) + evemu_event(0.02, 0, 0, 0);
  const EvemuImport e = parse_evemu_board(text, "b.evemu", 0);
  ASSERT_EQ(e.samples.size(), 2u);
  EXPECT_DOUBLE_EQ(e.samples[1].load[kTR], kernel_units_to_newtons(1000));
  EXPECT_DOUBLE_EQ(e.samples[1].load[kBR], kernel_units_to_newtons(2000));
  EXPECT_DOUBLE_EQ(e.samples[1].load[kTL], kernel_units_to_newtons(3100));
  EXPECT_DOUBLE_EQ(e.samples[1].load[kBL], kernel_units_to_newtons(4000));
  // a frame before every axis was seen gives no sample
  const EvemuImport partial = parse_evemu_board(
      evemu_device() + evemu_event(0.01, 3, 0x10, 5) + evemu_event(0.01, 0, 0, 0), "p.evemu", 0);
  EXPECT_EQ(partial.frames, 1);
  EXPECT_TRUE(partial.samples.empty());
}

// SYN_DROPPED: the events up to and including the next SYN_REPORT are discarded, then reading goes
// on from the last full state; time going back drops the frame. Both are counted and warned.
TEST(EvemuBoard, SynDroppedAndTimeGoingBackAreDroppedAndWarned) {
  std::string text = evemu_device();
  auto full = [](double t, int v) {
    std::string f;
    for (int c = 0; c < kNumCorners; ++c) f += evemu_event(t, 3, 0x10 + c, v + c);
    return f + evemu_event(t, 0, 0, 0);
  };
  text += full(0.01, 100);
  text += evemu_event(0.02, 3, 0x10, 999) + evemu_event(0.02, 0, 3, 0);  // the kernel dropped events
  text += evemu_event(0.03, 3, 0x11, 888) + evemu_event(0.03, 0, 0, 0);  // discarded: resync
  text += evemu_event(0.04, 3, 0x12, 777) + evemu_event(0.04, 0, 0, 0);  // kept
  text += full(0.035, 200);                                             // time went back
  text += full(0.05, 300);
  const EvemuImport e = parse_evemu_board(text, "d.evemu", 0);
  EXPECT_EQ(e.frames, 5);
  EXPECT_EQ(e.dropped_frames, 2);
  ASSERT_EQ(e.warnings.size(), 2u);
  EXPECT_NE(e.warnings[0].reason.find("SYN_DROPPED"), std::string::npos);
  EXPECT_NE(e.warnings[1].reason.find("is before the previous"), std::string::npos);
  // each names the line of the frame's SYN_REPORT: the device text is 11 lines, then one line
  // per event (the resync ends at the 9th event, the frame back in time at the 16th)
  EXPECT_EQ(e.warnings[0].file, "d.evemu");
  EXPECT_EQ(e.warnings[0].line, 11 + 9);
  EXPECT_EQ(e.warnings[1].line, 11 + 16);
  ASSERT_EQ(e.samples.size(), 3u);
  EXPECT_DOUBLE_EQ(e.samples[1].t, 0.04);
  // neither the 999 before the drop nor the 888 of the discarded frame reached the state
  EXPECT_DOUBLE_EQ(e.samples[1].load[kTR], kernel_units_to_newtons(100));
  EXPECT_DOUBLE_EQ(e.samples[1].load[kBR], kernel_units_to_newtons(101));
  EXPECT_DOUBLE_EQ(e.samples[1].load[kTL], kernel_units_to_newtons(777));
  EXPECT_DOUBLE_EQ(e.samples[2].t, 0.05);
  EXPECT_DOUBLE_EQ(e.samples[2].load[kBL], kernel_units_to_newtons(303));
}

// evemu-record stopped by Ctrl-C can leave a last event line cut short, with no newline: it is
// dropped with a warning naming the file and line, as the session reader drops a cut last line;
// a whole last line without its newline is kept.
TEST(EvemuBoard, CutLastLineIsDroppedAndWarned) {
  std::string text = evemu_device();
  for (int k = 0; k < 3; ++k) {
    for (int c = 0; c < kNumCorners; ++c) text += evemu_event(0.01 * k, 3, 0x10 + c, 100 * k + c);
    text += evemu_event(0.01 * k, 0, 0, 0);
  }
  // 11 device lines and 15 event lines: the cut one is line 27
  for (const std::string cut : {"E: 0.030000 0003 00", "E: 0.0300", "E:"}) {
    const EvemuImport e = parse_evemu_board(text + cut, "cut.evemu", 0);
    ASSERT_EQ(e.samples.size(), 3u) << cut;
    ASSERT_EQ(e.warnings.size(), 1u) << cut;
    EXPECT_EQ(e.warnings[0].file, "cut.evemu");
    EXPECT_EQ(e.warnings[0].line, 27);
    EXPECT_NE(e.warnings[0].reason.find("truncated last line dropped"), std::string::npos) << e.warnings[0].reason;
  }
  std::string whole = evemu_event(0.03, 3, 0x10, 7) + evemu_event(0.03, 0, 0, 0);
  whole.pop_back();  // the last newline
  const EvemuImport e = parse_evemu_board(text + whole, "whole.evemu", 0);
  EXPECT_TRUE(e.warnings.empty());
  ASSERT_EQ(e.samples.size(), 4u);
  EXPECT_DOUBLE_EQ(e.samples[3].load[kTR], kernel_units_to_newtons(7));
  // a cut line in the middle is still an error
  EXPECT_THROW(parse_evemu_board(text + "E: 0.0300\n" + evemu_event(0.04, 0, 0, 0), "mid.evemu", 0), SessionError);
}

TEST(EvemuBoard, BadInputNamesFileAndReason) {
  auto reason = [](const std::string& text) {
    try {
      parse_evemu_board(text, "x.evemu", 0);
    } catch (const SessionError& e) {
      EXPECT_EQ(e.file(), "x.evemu");
      return std::to_string(e.line()) + ": " + e.reason();
    }
    return std::string("no error");
  };
  EXPECT_EQ(reason(""), "0: empty file: expected evemu-record output");
  EXPECT_EQ(reason("t,tr,br,tl,bl\n0,1,2,3,4\n").substr(0, 39), "0: not an evemu-record device descripti");
  EXPECT_EQ(reason(evemu_device("Nintendo Wii Remote") + evemu_event(0, 0, 0, 0)),
            "0: device 'Nintendo Wii Remote' is not a balance board ('Nintendo Wii Remote Balance Board')");
  // the seventh line after the header's 11 lines: an event line libevemu cannot read
  const std::string bad = evemu_device() + evemu_event(0.01, 3, 0x10, 1) + evemu_event(0.01, 0, 0, 0) +
                          "E: not an event\n" + evemu_event(0.03, 0, 0, 0);
  EXPECT_EQ(reason(bad), "14: libevemu cannot read this event line");
  // a stray time a day after the first frame: refused on its SYN_REPORT's line (12..16, 17..21)
  std::string stray = evemu_device();
  for (double t : {0.0, 86400.5}) {
    for (int c = 0; c < kNumCorners; ++c) stray += evemu_event(t, 3, 0x10 + c, 100 + c);
    stray += evemu_event(t, 0, 0, 0);
  }
  EXPECT_EQ(reason(stray), "21: time 86400.5 s is 24.0 h after the first frame's (line 16): over 24 h, a stray time");
}

}  // namespace
}  // namespace forcecap
