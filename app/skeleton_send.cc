// forcecap skeleton-send: replays a session's skeleton.csv as skeleton-stream packets over UDP on
// localhost (hw/skeleton_udp.h), at the recorded speed or as fast as possible: a test sender for
// the live skeleton receiver, and an example of the stream for a tracker's adapter.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "app/cli.h"
#include "app/commands.h"
#include "hw/skeleton_udp.h"
#include "recon/contract/session.h"

namespace forcecap::app {
namespace {

namespace fs = std::filesystem;

void print_skeleton_send_usage() {
  std::printf(
      "usage: forcecap skeleton-send SESSION_DIR|skeleton.csv [--port N] [--speed X | --fast]\n"
      "  Sends every row of the session's skeleton.csv as one JSON packet (docs/live_hands.md)\n"
      "  to udp 127.0.0.1:N (default 7001), time = the row's time, paced at the recorded speed\n"
      "  times X (default 1), or without pauses with --fast.\n");
}

bool positive(double v) { return v > 0; }
bool valid_port(int v) { return v >= 1 && v <= 65535; }

int run_skeleton_send(const std::vector<std::string>& args) {
  int port = 7001;
  double speed = 1.0;
  bool fast = false;
  std::vector<std::string> positional;
  const std::vector<CliOption> options = {
      {{"--port"}, "a port number", store_number<int>("--port", &port, &valid_port, "1..65535")},
      {{"--speed"}, "a factor", store_number<double>("--speed", &speed, &positive, "positive")},
      {{"--fast"}, "", set_flag(&fast)},
  };
  if (auto code = parse_cli("skeleton-send", args, options, &print_skeleton_send_usage, &positional)) return *code;
  if (positional.size() != 1) return usage_error("skeleton-send", "give one SESSION_DIR or skeleton.csv");
  fs::path file = positional[0];
  if (fs::is_directory(file)) file /= "skeleton.csv";
  try {
    std::ifstream in(file, std::ios::binary);
    if (!in) {
      std::fprintf(stderr, "forcecap skeleton-send: %s: cannot open\n", file.string().c_str());
      return 1;
    }
    std::ostringstream text;
    text << in.rdbuf();
    std::vector<SessionWarning> warnings;
    const std::vector<SkeletonSample> samples = parse_skeleton_csv(text.str(), file.string(), &warnings);
    for (const SessionWarning& w : warnings) {
      std::fprintf(stderr, "forcecap skeleton-send: %s:%d: %s\n", w.file.c_str(), w.line, w.reason.c_str());
    }
    SkeletonUdpSender sender(port);
    const auto start = std::chrono::steady_clock::now();
    for (const SkeletonSample& s : samples) {
      if (!fast) {
        const double due_s = (s.t - samples.front().t) / speed;
        std::this_thread::sleep_until(start + std::chrono::duration<double>(due_s));
      }
      sender.send(s);
    }
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("sent %zu skeleton packets to udp 127.0.0.1:%d in %.3f s\n", samples.size(), port, took);
    return 0;
  } catch (const SessionError& e) {
    std::fprintf(stderr, "forcecap skeleton-send: %s:%d: %s\n", e.file().c_str(), e.line(), e.reason().c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "forcecap skeleton-send: %s\n", e.what());
  }
  return 1;
}

}  // namespace

static const bool registered_skeleton_send = register_command(
    {"skeleton-send", "replay a session's skeleton.csv as skeleton-stream packets over UDP (localhost)",
     &run_skeleton_send});

}  // namespace forcecap::app
