// The seam between `forcecap live --view` (app/live.cc, in the command's objects) and the viewer
// (app/viewer/, linked into the command only): the viewer registers a runner at start-up; the
// live command hands it the live run, which the runner starts on a thread of its own while the
// window, on the main thread, shows each pose as the pipeline makes it, with the board samples the
// pipeline takes from its queues and the calibration once found (app/viewer/live_feed.h).
#pragma once

#include <atomic>
#include <functional>
#include <string>

#include "recon/contract/samples.h"
#include "recon/contract/session.h"
#include "recon/momenta/calibration.h"

namespace forcecap::app {

// What the live run calls on its consumer thread (LiveOptions::on_pose, on_board, on_calibration
// in hw/live/live_session.h); each returns at once.
struct LiveViewHooks {
  std::function<void(const PoseRecord&)> on_pose;
  std::function<void(const BoardSample&)> on_board;
  std::function<void(const Calibration&)> on_calibration;
};

// Runs `run` (the live session, called with the hooks to install) on a thread and shows what they
// deliver in a window until the window is closed (then sets *stop and waits for the run to end)
// or the run ends (the window stays until closed). Returns what the run returned; rethrows what
// it threw.
// `screenshot` with `frames` > 0: draw that many window frames, save the window as PNG, close it
// (the check under Xvfb, as forcecap view --screenshot). `markers` false hides the COM, COP and
// reaction markers (key M), `plots` false the plots (key P); `xray` starts with the body
// see-through (key X). The window is width x height px.
struct LiveViewOptions {
  std::string screenshot;
  int frames = 0;
  int width = 1280, height = 800;
  bool markers = true;
  bool plots = true;
  bool xray = false;
};
using LiveViewRunner =
    std::function<int(const SessionMeta& meta, std::atomic<bool>* stop, const LiveViewOptions& view,
                      const std::function<int(const LiveViewHooks&)>& run)>;

// The registered runner (empty when the viewer is not linked in).
LiveViewRunner& live_view_runner();

}  // namespace forcecap::app
