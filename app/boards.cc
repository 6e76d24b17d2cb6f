// forcecap boards: the balance boards that are connected (address, side from the pairing config,
// battery, live total), the interactive left/right assignment, the tare and the calibration check
// (docs/live.md, "Balance boards"). Everything here talks to real boards through hw/xwiimote_board;
// the decisions are hw/board_pairing's and hw/board_calibration's pure state machines.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include <time.h>

#include "app/boards.h"
#include "app/cli.h"
#include "app/commands.h"
#include "hw/board_calibration.h"
#include "hw/board_pairing.h"
#include "hw/board_units.h"
#include "hw/xwiimote_board.h"
#include "recon/contract/csv.h"
#include "recon/contract/session.h"

namespace forcecap::app {

namespace {

namespace fs = std::filesystem;

void print_boards_usage() {
  std::printf(
      "usage: forcecap boards [--assign | --tare | --check-calibration] [options]\n\n"
      "Lists the connected balance boards (Bluetooth address, side from the pairing config,\n"
      "battery, the live total over --seconds). --assign asks you to step on the LEFT board and\n"
      "stores which is left and right; --tare averages each empty board and stores its corner\n"
      "offsets; --check-calibration reads each board's factory calibration block and compares the\n"
      "kernel's conversion with it. With no board connected it says so and exits 1.\n\n"
      "options:\n"
      "  --config FILE     the pairing config (default $XDG_CONFIG_HOME/forcecap/boards.json,\n"
      "                    else ~/.config/forcecap/boards.json)\n"
      "  --seconds S       how long to read boards for the list, the tare and the check (default 2;\n"
      "                    the tare needs at least 2)\n"
      "  --timeout S       --assign gives up after S s (default 60)\n"
      "  -h, --help        this text\n");
}

double total_n(const BoardSample& s) { return s.load[0] + s.load[1] + s.load[2] + s.load[3]; }

const char* side_text(const BoardPairing& p, const std::string& address) {
  const auto it = p.side_of.find(address);
  if (it == p.side_of.end()) return "unassigned";
  return it->second == static_cast<int>(BoardSide::kLeft) ? "left" : "right";
}

// Reads every board for `seconds`; samples per board index (board field = the index).
std::vector<std::vector<BoardSample>> read_boards(const std::vector<BoardInfo>& boards, double seconds) {
  std::vector<std::unique_ptr<XwiimoteBoardSource>> sources;
  for (std::size_t i = 0; i < boards.size(); ++i) {
    sources.push_back(std::make_unique<XwiimoteBoardSource>(boards[i].address, static_cast<int>(i), boards[i].address));
  }
  std::vector<std::vector<BoardSample>> out(boards.size());
  const double end = monotonic_now_s() + seconds;
  std::vector<LiveSample> got;
  while (monotonic_now_s() < end) {
    for (std::size_t i = 0; i < sources.size(); ++i) {
      got.clear();
      sources[i]->read(got, 0.01);
      for (const LiveSample& l : got)
        if (const auto* b = std::get_if<BoardSample>(&l)) out[i].push_back(*b);
    }
  }
  return out;
}

int list_boards(const std::vector<BoardInfo>& boards, const BoardPairing& pairing, double seconds) {
  const auto samples = read_boards(boards, seconds);
  std::printf("%-18s %-10s %-8s %s\n", "address", "side", "battery", "total");
  for (std::size_t i = 0; i < boards.size(); ++i) {
    const std::string battery = boards[i].battery_percent >= 0 ? std::to_string(boards[i].battery_percent) + " %" : "?";
    std::string total = "no samples in " + format_double(seconds) + " s (see docs/live.md: no events after pairing)";
    if (!samples[i].empty()) {
      double sum = 0;
      for (const BoardSample& s : samples[i]) sum += total_n(s);
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.2f kg (%zu samples)", sum / samples[i].size() / kStandardGravity, samples[i].size());
      total = buf;
    }
    std::printf("%-18s %-10s %-8s %s\n", boards[i].address.empty() ? "(no address)" : boards[i].address.c_str(),
                side_text(pairing, boards[i].address), battery.c_str(), total.c_str());
    for (const std::string& p : boards[i].nodes.problems) std::printf("  note: %s\n", p.c_str());
  }
  return 0;
}

}  // namespace

int assign_boards(const std::vector<BoardInfo>& boards, BoardPairing pairing, const fs::path& config, double timeout) {
  if (boards.size() != 2 || boards[0].address.empty() || boards[1].address.empty()) {
    std::fprintf(stderr, "forcecap boards: --assign needs two connected boards with addresses (%zu found)\n", boards.size());
    return 1;
  }
  XwiimoteBoardSource a(boards[0].address, 0, boards[0].address), b(boards[1].address, 1, boards[1].address);
  AssignmentConfig ac;
  ac.timeout_s = timeout;
  BoardAssignment assignment({boards[0].address, boards[1].address}, monotonic_now_s(), ac);
  std::string shown;
  std::vector<LiveSample> got;
  while (assignment.state() != AssignmentState::kDone && assignment.state() != AssignmentState::kTimedOut) {
    for (XwiimoteBoardSource* s : {&a, &b}) {
      got.clear();
      s->read(got, 0.01);
      for (const LiveSample& l : got)
        if (const auto* x = std::get_if<BoardSample>(&l)) assignment.feed(x->board, x->t, total_n(*x));
    }
    // the clock goes on without samples too (a board that sends nothing while nobody is on it)
    assignment.tick(monotonic_now_s());
    if (assignment.prompt() != shown) {
      shown = assignment.prompt();
      std::printf("%s\n", shown.c_str());
      std::fflush(stdout);
    }
  }
  if (assignment.state() == AssignmentState::kTimedOut) return 1;
  const BoardPairing result = assignment.result();
  pairing.side_of = result.side_of;
  write_board_pairing(config, pairing);
  std::printf("written %s\n", config.string().c_str());
  return 0;
}

namespace {

int tare_boards(const std::vector<BoardInfo>& boards, BoardPairing pairing, const fs::path& config, double seconds) {
  std::printf("keep the boards empty and still for %s s...\n", format_double(seconds).c_str());
  std::fflush(stdout);
  const auto samples = read_boards(boards, seconds);
  int refused = 0;
  for (std::size_t i = 0; i < boards.size(); ++i) {
    const TareResult r = tare_board(samples[i], static_cast<int>(i));
    if (!r.ok || boards[i].address.empty()) {
      std::printf("%s: tare refused: %s\n", boards[i].address.c_str(), r.ok ? "no address" : r.reason.c_str());
      ++refused;
      continue;
    }
    pairing.tare_n[boards[i].address] = r.offset_n;
    std::printf("%s: offsets TR %.3f BR %.3f TL %.3f BL %.3f kg (%d samples, sd %.3f kg)\n", boards[i].address.c_str(),
                r.offset_n[kTR] / kStandardGravity, r.offset_n[kBR] / kStandardGravity,
                r.offset_n[kTL] / kStandardGravity, r.offset_n[kBL] / kStandardGravity, r.samples,
                r.max_sd_n / kStandardGravity);
  }
  if (refused < static_cast<int>(boards.size())) {
    write_board_pairing(config, pairing);
    std::printf("written %s\n", config.string().c_str());
  }
  return refused == 0 ? 0 : 1;
}

int check_boards(const std::vector<BoardInfo>& boards, double seconds) {
  int failed = 0;
  for (const BoardInfo& b : boards) {
    try {
      BoardCalibrationBlock block;
      const CalibrationCheck c = check_board_calibration(b, seconds, &block);
      std::printf("%s: block 0 kg %04X %04X %04X %04X, 17 kg %04X %04X %04X %04X, 34 kg %04X %04X %04X %04X\n",
                  b.address.c_str(), block.counts[0][0], block.counts[0][1], block.counts[0][2], block.counts[0][3],
                  block.counts[1][0], block.counts[1][1], block.counts[1][2], block.counts[1][3], block.counts[2][0],
                  block.counts[2][1], block.counts[2][2], block.counts[2][3]);
      std::printf("%s: %s: %s\n", b.address.c_str(), c.ok ? "ok" : "FAILED", c.summary.c_str());
      failed += c.ok ? 0 : 1;
    } catch (const std::runtime_error& e) {
      std::printf("%s: cannot check: %s\n", b.address.c_str(), e.what());
      ++failed;
    }
  }
  return failed == 0 ? 0 : 1;
}

int run_boards(const std::vector<std::string>& args) {
  bool assign = false, tare = false, check = false;
  fs::path config = default_board_pairing_path();
  double seconds = 2.0, timeout = 60.0;
  std::vector<std::string> positional;
  const std::vector<CliOption> options = {
      {{"--assign"}, "", set_flag(&assign)},
      {{"--tare"}, "", set_flag(&tare)},
      {{"--check-calibration"}, "", set_flag(&check)},
      {{"--config"}, "a file", store_to(&config)},
      {{"--seconds"}, "seconds", store_number<double>("--seconds", &seconds, [](double v) { return v > 0 && v <= 600; }, "in (0, 600]")},
      {{"--timeout"}, "seconds", store_number<double>("--timeout", &timeout, [](double v) { return v > 0 && v <= 3600; }, "in (0, 3600]")},
  };
  if (auto code = parse_cli("boards", args, options, print_boards_usage, &positional)) return *code;
  if (!positional.empty()) return usage_error("boards", "unexpected argument '" + positional[0] + "'");
  if (int(assign) + int(tare) + int(check) > 1) return usage_error("boards", "--assign, --tare and --check-calibration are one at a time");
  if (config.empty()) return usage_error("boards", "neither XDG_CONFIG_HOME nor HOME is set: give --config FILE");
  try {
    const BoardPairing pairing = read_board_pairing(config);
    const std::vector<BoardInfo> boards = discover_boards();
    if (boards.empty()) {
      std::fprintf(stderr, "forcecap boards: no balance board found: pair it first, see docs/live.md\n");
      return 1;
    }
    if (assign) return assign_boards(boards, pairing, config, timeout);
    if (tare) return tare_boards(boards, pairing, config, seconds);
    if (check) return check_boards(boards, seconds);
    return list_boards(boards, pairing, seconds);
  } catch (const SessionError& e) {
    std::fprintf(stderr, "forcecap boards: %s:%d: %s\n", e.file().c_str(), e.line(), e.reason().c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "forcecap boards: %s\n", e.what());
  }
  return 1;
}

}  // namespace

static const bool registered_boards = register_command(
    {"boards", "list the connected balance boards; assign left/right, tare, check the calibration", &run_boards});

}  // namespace forcecap::app
