// forcecap view: the session in a window (app/viewer/viewer.h).
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>
#include <thread>
#include <vector>

#include "app/cli.h"
#include "app/commands.h"
#include "app/live_view.h"
#include "app/viewer/live_feed.h"
#include "app/viewer/viewer.h"
#include "recon/contract/session.h"

namespace forcecap::app {

namespace {

void print_usage() {
  std::printf(
      "usage: forcecap view SESSION_DIR [--time T] [--speed S] [--screenshot OUT.png --frames N]\n\n"
      "Opens a window (GLFW, MuJoCo's renderer) that plays the session: the reconstructed body\n"
      "(orange), the true body as a translucent ghost where the session has truth, the COM and its\n"
      "ground projection, each board's COP and vertical reaction, the board outlines, the frame's\n"
      "flags, and plots of the COM (reconstructed and true) and the eight corner loads.\n"
      "Keys: Space play/pause, Right/Left step, Up/Down speed, Home/End, F follow, T ghost,\n"
      "M markers, B boards, X see-through, P plots, H help, Esc/Q quit. Mouse: left drag orbit, right drag move,\n"
      "scroll zoom, click or drag the timeline to scrub (docs/viewer.md).\n\n"
      "options:\n"
      "  --time T            start at T seconds (default the first frame)\n"
      "  --speed S           playback speed, session seconds per second (default 1)\n"
      "  --paused            start paused\n"
      "  --size WxH          window size in pixels (default 1280x800)\n"
      "  --no-truth          hide the ghost\n"
      "  --no-plots          hide the plots\n"
      "  --xray              start with the reconstructed body see-through (key X)\n"
      "  --screenshot FILE   draw --frames frames (time advancing S/60 s each), save the window's\n"
      "                      pixels as PNG and exit\n"
      "  --frames N          frames to draw (default 1 with --screenshot; else run until closed)\n"
      "  -h, --help          this text\n");
}

int run_view(const std::vector<std::string>& args) {
  ViewerSettings s;
  bool no_truth = false, no_plots = false;
  std::vector<std::string> positional;
  if (const auto code = parse_cli(
          "view", args,
          {{{"--time"}, "seconds", store_number("--time", &s.start_s)},
           {{"--speed"}, "a factor",
            store_number("--speed", &s.speed, +[](double v) { return v > 0 && v <= 16; }, "in (0, 16]")},
           {{"--paused"}, "", set_flag(&s.paused)},
           {{"--no-truth"}, "", set_flag(&no_truth)},
           {{"--no-plots"}, "", set_flag(&no_plots)},
           {{"--xray"}, "", set_flag(&s.xray)},
           {{"--screenshot"}, "a file", store_to(&s.screenshot)},
           {{"--frames"}, "a count", store_number("--frames", &s.frames, +[](int v) { return v >= 1; }, ">= 1")},
           {{"--size"}, "WxH",
            [&](const std::string& v) {
              const auto x = v.find('x');
              if (x == std::string::npos) return std::string("--size must look like 1280x800");
              std::string why = parse_number("--size", v.substr(0, x), &s.width);
              if (why.empty()) why = parse_number("--size", v.substr(x + 1), &s.height);
              if (why.empty() && !(s.width >= 64 && s.height >= 64 && s.width <= 8192 && s.height <= 8192))
                why = "--size: each side must be 64 to 8192 pixels";
              return why;
            }}},
          print_usage, &positional)) {
    return *code;
  }
  if (positional.size() != 1) return usage_error("view", positional.empty() ? "missing SESSION_DIR" : "one session at a time");
  s.scene.show_truth = !no_truth;
  s.plots = !no_plots;
  const Session session = read_session(positional[0]);
  if (session.poses.empty() && session.truth.empty()) {
    return usage_error("view", positional[0] + " has neither poses.csv nor truth.csv frames: nothing to show "
                                               "(run forcecap reconstruct first)");
  }
  s.title = "forcecap view: " + positional[0];
  const ViewerStats st = run_viewer(viewer_data(session), s);
  std::printf("view: %d window frames, session frame %zu -> %zu (t %.3f -> %.3f s); bodies: reconstructed %d "
              "geoms, ghost %d geoms; markers %d%s%s\n",
              st.window_frames, st.first_index, st.last_index, st.first_t, st.last_t, st.body_geoms,
              st.ghost_geoms, st.marker_geoms, s.screenshot.empty() ? "" : "; screenshot ",
              s.screenshot.c_str());
  return 0;
}

// forcecap live --view: the live run on a thread, its poses, board samples and calibration handed
// to the window through a LiveViewFeed; closing the window stops the session (the recording is
// finished normally)
int run_live_view(const SessionMeta& meta, std::atomic<bool>* stop, const LiveViewOptions& view,
                  const std::function<int(const LiveViewHooks&)>& run) {
  LiveViewFeed feed;
  std::exception_ptr error;
  int code = 1;
  std::thread live([&] {
    try {
      LiveViewHooks hooks;
      hooks.on_pose = [&](const PoseRecord& p) { feed.add_pose(p); };
      hooks.on_board = [&](const BoardSample& b) { feed.add_board(b); };
      hooks.on_calibration = [&](const Calibration& c) { feed.set_calibration(c); };
      code = run(hooks);
    } catch (...) {
      error = std::current_exception();
    }
    // the window says why the run stopped at once (the command prints it when the window closes)
    std::string why;
    if (error) {
      try {
        std::rethrow_exception(error);
      } catch (const std::exception& e) {
        why = e.what();
      } catch (...) {
        why = "an unknown error";
      }
    }
    feed.finish(why);
  });
  ViewerData data;
  data.meta = meta;
  ViewerSettings s;
  s.title = "forcecap live";
  s.screenshot = view.screenshot;
  s.frames = view.frames;
  s.scene.show_markers = view.markers;
  s.plots = view.plots;
  s.xray = view.xray;
  s.width = view.width;
  s.height = view.height;
  std::exception_ptr viewer_error;
  ViewerStats st;
  try {
    st = run_viewer(std::move(data), s, [&](ViewerData& d) { return feed.drain(d); });
  } catch (...) {
    viewer_error = std::current_exception();
  }
  stop->store(true);
  live.join();
  if (error) std::rethrow_exception(error);
  if (viewer_error) std::rethrow_exception(viewer_error);
  std::printf("live view: %d window frames, pose frame %zu -> %zu (t %.3f -> %.3f s); body geoms %d; markers %d "
              "(COP %d, reaction arrows %d)%s%s\n",
              st.window_frames, st.first_index, st.last_index, st.first_t, st.last_t, st.body_geoms, st.marker_geoms,
              st.cop_geoms, st.reaction_geoms, s.screenshot.empty() ? "" : "; screenshot ", s.screenshot.c_str());
  return code;
}

}  // namespace

static const bool registered_view_cmd =
    register_command({"view", "play a session in a window: bodies, COM, COP, forces, plots", &run_view});
static const bool live_view_registered = (live_view_runner() = run_live_view, true);

}  // namespace forcecap::app
