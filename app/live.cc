// forcecap live: the live session from devices, or from recordings with --replay
// (hw/live/live_session.h, docs/live_session.md).
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/boards.h"
#include "app/cli.h"
#include "app/commands.h"
#include "app/live_devices.h"
#include "app/live_view.h"
#include "hw/board_pairing.h"
#include "hw/import_session.h"
#include "hw/live/live_session.h"
#include "hw/live/replay_source.h"
#include "hw/xwiimote_board.h"
#include "recon/body/humanoid.h"
#include "recon/contract/data_paths.h"
#include "recon/reconstruct.h"

namespace forcecap::app {

namespace {

namespace fs = std::filesystem;

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

void print_live_usage() {
  std::printf(
      "usage: forcecap live [-o SESSION_DIR] [--udp PORT] [--method M] [options]\n"
      "       forcecap live --replay SESSION_DIR | EVEMU [EVEMU] [--right EVEMU] [--fast | --speed X] ...\n\n"
      "Runs the live session: a thread per device, the reconstruction pipeline on every frame\n"
      "(100 Hz) once the calibration is found, the session recorded as it goes (-o), poses sent\n"
      "as JSON lines over UDP to 127.0.0.1:PORT (--udp), a status line on stderr. Ends at the end\n"
      "of a replay or on Ctrl-C. With --replay it reads recordings instead of devices: a session\n"
      "directory (its own calibration period), or evemu-record files of the boards (the first the\n"
      "left board, the second the right; --right names a right board alone; the calibration is\n"
      "found in the loads as forcecap import does).\n\n"
      "options:\n"
      "  -o, --out DIR     record the session into DIR (format 2; flushed every second)\n"
      "  --udp PORT        send poses to 127.0.0.1:PORT\n"
      "  --method M        stage variants (default: by the streams, as forcecap reconstruct);\n"
      "                    words, joined by '+':\n%s"
      "  --models DIR      trained models (default models/trained of the data directory)\n"
      "  --replay          read the positional arguments as recordings\n"
      "  --right EVEMU     a right board's evemu recording\n"
      "  --fast            replay as fast as possible (default: at the recorded speed)\n"
      "  --speed X         replay at X times the recorded speed\n"
      "  --mass KG, --height M   the subject (default: the boards' weight, 1.75 m)\n"
      "  --stance tpose|arms_down   the calibration stance (default: the T-pose with a hand\n"
      "                    tracker, arms down with boards alone)\n\n"
      "devices (without --replay; docs/live.md):\n"
      "  --pairing FILE    the boards' and Wiimotes' sides and tares (default\n"
      "                    ~/.config/forcecap/boards.json; forcecap boards --assign / --tare)\n"
      "  --single-board    one board of a known pair, under both feet\n"
      "  --wiimote left|right|both   Wiimote + MotionPlus hands\n"
      "  --wiimote-cal-left FILE, --wiimote-cal-right FILE   their calibrations\n"
      "                    (forcecap wiimote-calibrate)\n"
      "  --camera /dev/videoN --intrinsics FILE --world FILE   webcam sphere tracking\n"
      "                    (forcecap camera calibrate / camera world)\n"
      "  --skeleton PORT   a body tracker's skeleton as JSON lines on udp 127.0.0.1:PORT\n"
      "  --queue N         items per queue (default 4096)\n"
      "  --quiet           no status line\n"
      "  --view            show the session in a window as it comes: the poses, each board's\n"
      "                    loads, COP and reaction, the flags, the plots (docs/viewer.md)\n"
      "  --screenshot FILE --frames N   with --view: draw N frames, save the window, stop\n"
      "  --no-markers, --no-plots, --xray   with --view: start without the markers or the\n"
      "                    plots, or with the body see-through (keys M, P, X)\n"
      "  --size WxH        with --view: the window's size in pixels (default 1280x800)\n"
      "  -h, --help        this text\n",
      method_help());
}

struct LiveArgs {
  std::string out, method, models, right;
  int udp = 0;
  bool replay = false, fast = false, quiet = false, view = false;
  LiveViewOptions view_options;
  double speed = 1, mass = 0, height = 0;
  long queue = 4096;
  std::string stance;  // empty: by the devices (arms down for recordings of boards)
  std::vector<std::string> inputs;
  LiveDeviceArgs devices;
  std::string wiimote;
};

// The device readers the options ask for (app/live_devices.h): the boards found, their sides from
// the pairing file (asked for interactively when unknown and stdin is a terminal), the hand
// trackers; the recording's metadata and the default method follow from them.
std::vector<std::unique_ptr<SampleSource>> open_devices(const LiveArgs& a, LiveOptions* o, std::string* why) {
  const fs::path pairing_file = a.devices.pairing.empty() ? default_board_pairing_path() : fs::path(a.devices.pairing);
  BoardPairing pairing;
  if (fs::exists(pairing_file)) pairing = read_board_pairing(pairing_file);
  const std::vector<BoardInfo> found = discover_boards();
  std::vector<std::string> addresses;
  for (const BoardInfo& b : found) addresses.push_back(b.address);
  LiveDevicePlan plan = plan_live_devices(addresses, pairing, a.devices);
  if (plan.needs_assignment && isatty(STDIN_FILENO)) {
    if (assign_boards(found, pairing, pairing_file, a.devices.assign_timeout_s) != 0) {
      *why = "the left/right assignment did not finish";
      return {};
    }
    pairing = read_board_pairing(pairing_file);
    plan = plan_live_devices(addresses, pairing, a.devices);
  }
  if (!plan.ok) {
    *why = plan.why;
    return {};
  }
  for (const std::string& w : plan.warnings) std::fprintf(stderr, "forcecap live: warning: %s\n", w.c_str());
  SessionMeta& m = o->meta;
  apply_plan(plan, pairing, &m);
  m.qpos_names = qpos_names(make_humanoid(Subject{}));
  m.subject_mass_given = a.mass > 0;
  if (a.mass > 0) m.subject.mass = a.mass;
  m.subject.height = a.height > 0 ? a.height : 1.75;
  if (!(a.height > 0)) m.warnings.push_back("subject height not given: 1.75 m assumed (live with --height)");
  o->calibrate = LiveOptions::Calibrate::kDetect;
  if (a.method.empty()) o->reconstruct.pipeline = parse_method(plan.method);
  // hours of capture: the poses go to the UDP stream and the recording, not into memory
  o->keep_poses = false;
  return open_live_devices(plan, pairing, a.devices);
}

// a replayed session or evemu files: the recordings and the recording's metadata
std::vector<Recording> replay_inputs(const LiveArgs& a, LiveOptions* o) {
  SessionMeta& m = o->meta;
  m.source = "live";
  m.has_rig_fields = false;
  if (a.inputs.size() == 1 && a.right.empty() && fs::is_directory(a.inputs[0])) {
    const Session session = read_session(a.inputs[0]);
    for (const SessionWarning& w : session.warnings)
      std::fprintf(stderr, "%s:%d: warning: %s\n", w.file.c_str(), w.line, w.reason.c_str());
    m = session.meta;
    m.source = "live";
    m.has_rig_fields = false;
    m.devices.clear();
    if (!session.boards.empty()) m.devices.push_back("boards");
    if (!session.hands.empty()) m.devices.push_back("hands");
    if (!session.imu.empty()) m.devices.push_back("imu");
    if (!session.skeleton.empty()) m.devices.push_back("skeleton");
    o->calibrate = LiveOptions::Calibrate::kSessionPeriod;
    if (a.method.empty()) o->reconstruct.pipeline = parse_method(default_method(session));
    return session_recordings(session);
  }
  // evemu files: the first is the left board unless --right names the only one
  std::vector<std::pair<std::string, int>> files;
  for (const std::string& f : a.inputs) files.push_back({f, files.empty() && a.right.empty() ? 0 : 1});
  if (!a.right.empty()) files.push_back({a.right, 1});
  if (files.empty() || files.size() > 2 || (files.size() == 2 && files[0].second == files[1].second)) {
    throw std::invalid_argument("--replay takes one session directory, or one or two evemu files (left, right)");
  }
  std::vector<Recording> recs;
  std::vector<SessionWarning> warnings;
  m.board_present = {false, false};
  for (const auto& [file, board] : files) {
    recs.push_back(evemu_recording(file, board, &warnings));
    m.board_present[board] = true;
  }
  for (const SessionWarning& w : warnings)
    std::fprintf(stderr, "%s:%d: warning: %s\n", w.file.c_str(), w.line, w.reason.c_str());
  const bool two = files.size() == 2;
  for (int b = 0; b < kNumBoards; ++b) m.boards[b] = two ? two_board_pose(b) : single_board_pose();
  m.devices = {"boards"};
  m.qpos_names = qpos_names(make_humanoid(Subject{}));
  m.stance = a.stance.empty() ? kStanceArmsDown : a.stance;
  m.subject_mass_given = a.mass > 0;
  if (a.mass > 0) m.subject.mass = a.mass;
  m.subject.height = a.height > 0 ? a.height : 1.75;
  if (!(a.height > 0)) m.warnings.push_back("subject height not given: 1.75 m assumed (live with --height)");
  o->calibrate = LiveOptions::Calibrate::kDetect;
  if (a.method.empty()) o->reconstruct.pipeline = parse_method("forcecap+no_hands");
  return recs;
}

int report(const LiveArgs& a, const LiveResult& r) {
  std::printf("live: %ld frames (%ld flagged)", r.frames, r.flagged);
  if (!a.out.empty()) std::printf(", %ld samples recorded", r.recorded);
  if (!r.latency_ms.empty()) {
    std::printf(", latency p50 %.1f ms, p99 %.1f ms", percentile(r.latency_ms, 50), percentile(r.latency_ms, 99));
  }
  if (a.udp > 0) std::printf(", %ld poses sent to udp 127.0.0.1:%d", r.udp_sent, a.udp);
  std::printf("%s%s\n", a.out.empty() ? "" : " -> ", a.out.c_str());
  for (const LiveSourceReport& s : r.sources) {
    if (s.queue_dropped > 0) {
      std::fprintf(stderr, "live: %s: %ld of %ld samples found the pipeline's queue full (all recorded)\n",
                   s.name.c_str(), s.queue_dropped, s.emitted);
    }
  }
  for (const std::string& n : r.notes) std::fprintf(stderr, "live: note: %s\n", n.c_str());
  return 0;
}

// --size WxH of the live view's window, as forcecap view's
std::string parse_window_size(const std::string& v, LiveViewOptions* view) {
  const auto x = v.find('x');
  if (x == std::string::npos) return "--size must look like 1280x800";
  std::string why = parse_number("--size", v.substr(0, x), &view->width);
  if (why.empty()) why = parse_number("--size", v.substr(x + 1), &view->height);
  if (why.empty() && !(view->width >= 64 && view->height >= 64 && view->width <= 8192 && view->height <= 8192))
    why = "--size: each side must be 64 to 8192 pixels";
  return why;
}

int run_live_command(const std::vector<std::string>& args) {
  LiveArgs a;
  if (const auto code = parse_cli(
          "live", args,
          {{{"-o", "--out"}, "a directory", store_to(&a.out)},
           {{"--method"}, "a method string", store_to(&a.method)},
           {{"--models"}, "a directory", store_to(&a.models)},
           {{"--right"}, "an evemu file", store_to(&a.right)},
           {{"--udp"}, "a port", [&](const std::string& v) { return parse_number("--udp", v, &a.udp); }},
           {{"--speed"}, "a factor", [&](const std::string& v) { return parse_number("--speed", v, &a.speed); }},
           {{"--mass"}, "kg", [&](const std::string& v) { return parse_number("--mass", v, &a.mass); }},
           {{"--height"}, "m", [&](const std::string& v) { return parse_number("--height", v, &a.height); }},
           {{"--queue"}, "a count", [&](const std::string& v) { return parse_number("--queue", v, &a.queue); }},
           {{"--stance"}, "tpose or arms_down", store_to(&a.stance)},
           {{"--pairing"}, "a file", store_to(&a.devices.pairing)},
           {{"--single-board"}, "", [&](const std::string&) { return a.devices.single_board = true, std::string(); }},
           {{"--wiimote"}, "left, right or both", store_to(&a.wiimote)},
           {{"--wiimote-cal-left"}, "a file", store_to(&a.devices.wiimote_calibration[0])},
           {{"--wiimote-cal-right"}, "a file", store_to(&a.devices.wiimote_calibration[1])},
           {{"--camera"}, "a video device", store_to(&a.devices.camera)},
           {{"--intrinsics"}, "a file", store_to(&a.devices.intrinsics)},
           {{"--world"}, "a file", store_to(&a.devices.world)},
           {{"--skeleton"}, "a port",
            [&](const std::string& v) { return parse_number("--skeleton", v, &a.devices.skeleton_port); }},
           {{"--replay"}, "", [&](const std::string&) { return a.replay = true, std::string(); }},
           {{"--fast"}, "", [&](const std::string&) { return a.fast = true, std::string(); }},
           {{"--quiet"}, "", [&](const std::string&) { return a.quiet = true, std::string(); }},
           {{"--view"}, "", [&](const std::string&) { return a.view = true, std::string(); }},
           {{"--screenshot"}, "a file", store_to(&a.view_options.screenshot)},
           {{"--frames"}, "a count", [&](const std::string& v) { return parse_number("--frames", v, &a.view_options.frames); }},
           {{"--no-markers"}, "", [&](const std::string&) { return a.view_options.markers = false, std::string(); }},
           {{"--no-plots"}, "", [&](const std::string&) { return a.view_options.plots = false, std::string(); }},
           {{"--xray"}, "", [&](const std::string&) { return a.view_options.xray = true, std::string(); }},
           {{"--size"}, "WxH", [&](const std::string& v) { return parse_window_size(v, &a.view_options); }}},
          print_live_usage, &a.inputs)) {
    return *code;
  }
  if (a.udp < 0 || a.udp > 65535) return usage_error("live", "--udp: not a port: " + std::to_string(a.udp));
  if (!(a.speed > 0)) return usage_error("live", "--speed must be positive");
  if (a.queue < 1) return usage_error("live", "--queue must be at least 1");
  if (!a.view && (!a.view_options.screenshot.empty() || a.view_options.frames != 0 || !a.view_options.markers ||
                  !a.view_options.plots || a.view_options.xray || a.view_options.width != LiveViewOptions{}.width ||
                  a.view_options.height != LiveViewOptions{}.height)) {
    return usage_error("live", "--screenshot, --frames, --size, --no-markers, --no-plots and --xray go with --view");
  }
  if (!a.view_options.screenshot.empty() && a.view_options.frames < 1) {
    return usage_error("live", "--screenshot needs --frames N (N >= 1)");
  }
  if (!a.stance.empty() && a.stance != kStanceArmsDown && a.stance != kStanceTpose) {
    return usage_error("live", "--stance: tpose or arms_down");
  }
  a.devices.stance = a.stance;
  if (a.wiimote == "left" || a.wiimote == "both") a.devices.wiimote[0] = true;
  if (a.wiimote == "right" || a.wiimote == "both") a.devices.wiimote[1] = true;
  if (!a.wiimote.empty() && !a.devices.wiimote[0] && !a.devices.wiimote[1]) {
    return usage_error("live", "--wiimote: left, right or both");
  }
  if (a.devices.skeleton_port < 0 || a.devices.skeleton_port > 65535) {
    return usage_error("live", "--skeleton: not a port: " + std::to_string(a.devices.skeleton_port));
  }
  if (!a.replay && (!a.inputs.empty() || !a.right.empty())) return usage_error("live", "recordings need --replay");
  LiveOptions o;
  o.record_dir = a.out;
  o.udp_port = a.udp;
  o.queue_capacity = static_cast<std::size_t>(a.queue);
  o.status_line = !a.quiet;
  o.stop = &g_stop;
  try {
    if (!a.method.empty()) o.reconstruct.pipeline = parse_method(a.method);
    const TrainedModels trained = load_trained_models(a.models.empty() ? model_path("trained") : fs::path(a.models));
    std::vector<Recording> recs;
    std::vector<std::unique_ptr<SampleSource>> sources;
    std::optional<LiveClock> clock;
    if (a.replay) {
      recs = replay_inputs(a, &o);
      clock = a.fast ? LiveClock::fast_replay() : LiveClock::replay(first_time(recs), a.speed);
      sources = replay_sources(std::move(recs), &*clock);
    } else {
      std::string why;
      o.meta.source = "live";
      o.meta.has_rig_fields = false;
      sources = open_devices(a, &o, &why);
      if (sources.empty()) {
        std::fprintf(stderr, "forcecap live: no devices: %s\n", why.c_str());
        return 1;
      }
      clock = LiveClock::device();
    }
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    if (!a.view) return report(a, run_live(std::move(sources), trained, o, *clock));
    if (!live_view_runner()) throw std::runtime_error("--view: this build of forcecap has no viewer");
    return live_view_runner()(o.meta, &g_stop, a.view_options, [&](const LiveViewHooks& hooks) {
      o.on_pose = hooks.on_pose;
      o.on_board = hooks.on_board;
      o.on_calibration = hooks.on_calibration;
      return report(a, run_live(std::move(sources), trained, o, *clock));
    });
  } catch (const SessionError& e) {
    std::fprintf(stderr, "forcecap live: %s:%d: %s\n", e.file().c_str(), e.line(), e.reason().c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "forcecap live: %s\n", e.what());
  }
  return 1;
}

}  // namespace

LiveViewRunner& live_view_runner() {
  static LiveViewRunner runner;
  return runner;
}

static const bool registered_live = register_command(
    {"live", "the live session from devices, or from recordings (--replay): reconstruct, record, stream poses",
     &run_live_command});

}  // namespace forcecap::app
