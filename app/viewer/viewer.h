// forcecap view: a GLFW window with MuJoCo's renderer on the window's GL context, showing a
// ViewerData frame by frame (app/viewer/viewer_scene.h) with time controls, a camera and live plots
// (MuJoCo's mjvFigure). docs/viewer.md lists the keys and the mouse.
#pragma once

#include <cmath>
#include <functional>
#include <string>

#include "app/viewer/viewer_scene.h"

namespace forcecap::app {

struct ViewerSettings {
  double start_s = NAN;   // first time shown (default the first frame)
  double speed = 1;       // session seconds per wall-clock second
  int width = 1280, height = 800;  // px, the window
  bool paused = false;
  bool follow = true;     // the camera's look-at point follows the COM
  bool plots = true;
  bool xray = false;      // the reconstructed body see-through (key X), to show the reaction arrows
  ViewerOptions scene;
  // Screenshot mode: draw `frames` window frames, each advancing time by speed / 60 s (not the wall
  // clock, so the result is repeatable), then write the window's pixels to screenshot and return.
  std::string screenshot;
  int frames = 0;  // 0: run until the window is closed
  std::string title = "forcecap view";
};

// What a run did, for the command's summary line and the checks.
struct ViewerStats {
  int window_frames = 0;       // frames drawn
  std::size_t first_index = 0, last_index = 0;  // session frames shown first and last
  double first_t = 0, last_t = 0;               // their times, s
  int ghost_geoms = 0;         // geoms of the truth's body in the last frame's scene
  int body_geoms = 0;          // geoms of the reconstructed body in the last frame's scene
  int marker_geoms = 0;        // markers added to the last frame's scene
  int cop_geoms = 0, reaction_geoms = 0;  // of them, board COPs and reaction arrows
  std::string ended_note;      // the feed's end note drawn in the last frame ("" when none)
};

// Called before every drawn frame with the data, to append what has arrived (a live session);
// returns false when the feed has ended (the viewer then keeps showing what it has). With a feed
// the viewer starts at, and while playing keeps to, the newest frame.
using ViewerFeed = std::function<bool(ViewerData&)>;

// Opens the window and runs until it is closed (Esc, Q or the window's close button) or, in
// screenshot mode, until the frames are drawn. Throws std::runtime_error when GLFW cannot open a
// window (no display), MuJoCo's renderer fails, the data has no frames and no feed, or the
// screenshot cannot be written.
ViewerStats run_viewer(ViewerData data, const ViewerSettings& settings, const ViewerFeed& feed = nullptr);

}  // namespace forcecap::app
