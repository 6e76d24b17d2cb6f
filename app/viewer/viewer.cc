#include "app/viewer/viewer.h"

#include <GLFW/glfw3.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "app/render.h"
#include "sim/scene.h"

namespace forcecap::app {

namespace {

constexpr double kPlotWindowS = 6;   // s of history in the plots
constexpr int kPlotPoints = 300;     // samples per plotted line at most
constexpr double kScreenshotStepS = 1.0 / 60;  // session time per frame in screenshot mode, at speed 1

const char* kHelp =
    "Space\nRight / Left\nUp / Down\nHome / End\nF\nT\nM\nB\nX\nP\nH\nEsc, Q\n"
    "left drag\nright drag\nscroll\ntimeline click/drag";
const char* kHelpText =
    "play / pause\nstep one frame (pauses)\nspeed x2 / x0.5\nfirst / last frame\nfollow the COM\n"
    "ghost (truth)\nmarkers (COM, COP, forces)\nboard outlines\nsee-through body\nplots\nthis help\nquit\n"
    "orbit the camera\nmove the camera\nzoom\nscrub";

struct Window {
  ViewerData data;
  ViewerSettings s;
  ViewerFeed feed;
  bool feed_open = false;
  GLFWwindow* window = nullptr;
  bool glfw_started = false;
  ModelPtr model;
  mjData* d = nullptr;
  int body_nq = 0;
  double height = 1.75;
  mjvScene scn;
  mjvCamera cam;
  mjvOption opt;
  mjrContext con;
  bool have_scene = false, have_context = false;
  double t = 0;        // session time shown, s
  std::size_t k = 0;   // its frame
  bool paused = false, help = false, xray = false;
  bool left = false, right = false, scrubbing = false;
  double lastx = 0, lasty = 0;
  mjrRect timeline{0, 0, 0, 0};
  mjvFigure fig_com, fig_loads;

  ~Window() {
    if (have_scene) mjv_freeScene(&scn);
    if (have_context) mjr_freeContext(&con);
    if (d) mj_deleteData(d);
    if (window) glfwDestroyWindow(window);
    if (glfw_started) glfwTerminate();
  }
  double first_t() const { return data.frame_count() ? data.frame_time(0) : 0; }
  double last_t() const { return data.frame_count() ? data.frame_time(data.frame_count() - 1) : 0; }
  void seek(double to) {
    t = std::clamp(to, first_t(), last_t());
    k = viewer_frame_at(data, t);
  }
  void step(int frames) {
    if (data.frame_count() == 0) return;
    const long next = std::clamp(static_cast<long>(k) + frames, 0L, static_cast<long>(data.frame_count()) - 1);
    k = static_cast<std::size_t>(next);
    t = data.frame_time(k);
  }
  void scrub(double x) {
    if (timeline.width <= 0) return;
    const double u = std::clamp((x - timeline.left) / timeline.width, 0.0, 1.0);
    seek(first_t() + u * (last_t() - first_t()));
  }
};

Window* of(GLFWwindow* w) { return static_cast<Window*>(glfwGetWindowUserPointer(w)); }

void on_key(GLFWwindow* w, int key, int, int action, int) {
  if (action == GLFW_RELEASE) return;
  Window& v = *of(w);
  switch (key) {
    case GLFW_KEY_SPACE: v.paused = !v.paused; break;
    case GLFW_KEY_RIGHT: v.paused = true; v.step(1); break;
    case GLFW_KEY_LEFT: v.paused = true; v.step(-1); break;
    case GLFW_KEY_UP: v.s.speed = std::min(v.s.speed * 2, 16.0); break;
    case GLFW_KEY_DOWN: v.s.speed = std::max(v.s.speed / 2, 1.0 / 16); break;
    case GLFW_KEY_HOME: v.seek(v.first_t()); break;
    case GLFW_KEY_END: v.seek(v.last_t()); break;
    case GLFW_KEY_F: v.s.follow = !v.s.follow; break;
    case GLFW_KEY_T: v.s.scene.show_truth = !v.s.scene.show_truth; break;
    case GLFW_KEY_M: v.s.scene.show_markers = !v.s.scene.show_markers; break;
    case GLFW_KEY_B: v.s.scene.show_boards = !v.s.scene.show_boards; break;
    case GLFW_KEY_P: v.s.plots = !v.s.plots; break;
    case GLFW_KEY_H: v.help = !v.help; break;
    case GLFW_KEY_X: v.xray = !v.xray; break;
    case GLFW_KEY_ESCAPE:
    case GLFW_KEY_Q: glfwSetWindowShouldClose(w, GLFW_TRUE); break;
    default: break;
  }
}

// window coordinates to framebuffer pixels, bottom-up (the GL convention of mjrRect)
void cursor_pixels(GLFWwindow* w, double* x, double* y) {
  int ww, wh, fw, fh;
  glfwGetWindowSize(w, &ww, &wh);
  glfwGetFramebufferSize(w, &fw, &fh);
  double cx, cy;
  glfwGetCursorPos(w, &cx, &cy);
  *x = ww > 0 ? cx * fw / ww : cx;
  *y = wh > 0 ? fh - cy * fh / wh : cy;
}

void on_button(GLFWwindow* w, int button, int action, int) {
  Window& v = *of(w);
  const bool down = action == GLFW_PRESS;
  if (button == GLFW_MOUSE_BUTTON_LEFT) v.left = down;
  if (button == GLFW_MOUSE_BUTTON_RIGHT) v.right = down;
  double x, y;
  cursor_pixels(w, &x, &y);
  v.scrubbing = false;
  if (down && button == GLFW_MOUSE_BUTTON_LEFT && x >= v.timeline.left &&
      x <= v.timeline.left + v.timeline.width && y >= v.timeline.bottom &&
      y <= v.timeline.bottom + v.timeline.height + 6) {
    v.scrubbing = true;
    v.scrub(x);
  }
  glfwGetCursorPos(w, &v.lastx, &v.lasty);
}

void on_move(GLFWwindow* w, double x, double y) {
  Window& v = *of(w);
  const double dx = x - v.lastx, dy = y - v.lasty;
  v.lastx = x;
  v.lasty = y;
  if (v.scrubbing && v.left) {
    double px, py;
    cursor_pixels(w, &px, &py);
    v.scrub(px);
    return;
  }
  if (!v.left && !v.right) return;
  int width, height;
  glfwGetWindowSize(w, &width, &height);
  if (height <= 0) return;
  const int action = v.left ? mjMOUSE_ROTATE_V : mjMOUSE_MOVE_V;
  if (action == mjMOUSE_MOVE_V) v.s.follow = false;  // a moved camera stays where it was put
  mjv_moveCamera(v.model.get(), action, dx / height, dy / height, &v.scn, &v.cam);
}

void on_scroll(GLFWwindow* w, double, double yoffset) {
  Window& v = *of(w);
  mjv_moveCamera(v.model.get(), mjMOUSE_ZOOM, 0, -0.05 * yoffset, &v.scn, &v.cam);
}

void init_figure(mjvFigure& f, const char* title, const std::vector<std::pair<const char*, std::array<float, 3>>>& lines) {
  mjv_defaultFigure(&f);
  std::snprintf(f.title, sizeof f.title, "%s", title);
  std::snprintf(f.xlabel, sizeof f.xlabel, "time (s)");
  std::snprintf(f.xformat, sizeof f.xformat, "%%.1f");
  std::snprintf(f.yformat, sizeof f.yformat, "%%.2f");
  f.flg_legend = 1;
  f.flg_extend = 1;
  f.gridsize[0] = 4;
  f.gridsize[1] = 4;
  f.figurergba[3] = 0.85f;
  f.range[1][0] = f.range[1][1] = 0;  // y: fitted to the data
  for (std::size_t i = 0; i < lines.size(); ++i) {
    std::snprintf(f.linename[i], sizeof f.linename[i], "%s", lines[i].first);
    for (int c = 0; c < 3; ++c) f.linergb[i][c] = lines[i].second[c];
  }
}

// the plots' lines over the last kPlotWindowS seconds up to the shown time
void fill_figures(Window& v) {
  const double t1 = v.t, t0 = t1 - kPlotWindowS;
  const std::size_t k0 = viewer_frame_at(v.data, t0);
  const std::size_t k1 = v.k;
  const std::size_t step = std::max<std::size_t>(1, (k1 - std::min(k0, k1) + 1) / kPlotPoints);
  for (int i = 0; i < mjMAXLINE; ++i) v.fig_com.linepnt[i] = v.fig_loads.linepnt[i] = 0;
  ViewerOptions quiet = v.s.scene;
  quiet.show_markers = quiet.show_boards = false;
  for (std::size_t k = std::min(k0, k1); k <= k1; k += step) {
    const ViewerFrame f = build_viewer_frame(v.data, k, quiet);
    const float x = static_cast<float>(f.t);
    auto add = [x](mjvFigure& fig, int line, double y) {
      const int n = fig.linepnt[line];
      if (n >= mjMAXLINEPNT) return;
      fig.linedata[line][2 * n] = x;
      fig.linedata[line][2 * n + 1] = static_cast<float>(y);
      fig.linepnt[line] = n + 1;
    };
    if (f.com_pose) {
      add(v.fig_com, 0, 100 * f.com_pose->x());
      add(v.fig_com, 1, 100 * f.com_pose->y());
    }
    if (f.com_truth) {
      add(v.fig_com, 2, 100 * f.com_truth->x());
      add(v.fig_com, 3, 100 * f.com_truth->y());
    }
    for (int c = 0; c < kNumBoards * kNumCorners; ++c) add(v.fig_loads, c, f.corner_loads[c]);
  }
  v.fig_com.range[0][0] = v.fig_loads.range[0][0] = static_cast<float>(t0);
  v.fig_com.range[0][1] = v.fig_loads.range[0][1] = static_cast<float>(t1);
}

void open_window(Window& v) {
  if (!glfwInit()) throw std::runtime_error("view: GLFW could not start (is there a display? try xvfb-run)");
  v.glfw_started = true;
  glfwWindowHint(GLFW_SAMPLES, 4);
  glfwWindowHint(GLFW_VISIBLE, GLFW_TRUE);
  v.window = glfwCreateWindow(v.s.width, v.s.height, v.s.title.c_str(), nullptr, nullptr);
  if (!v.window) throw std::runtime_error("view: GLFW could not open a window with an OpenGL context");
  glfwMakeContextCurrent(v.window);
  glfwSwapInterval(v.s.screenshot.empty() ? 1 : 0);
  glfwSetWindowUserPointer(v.window, &v);
  glfwSetKeyCallback(v.window, on_key);
  glfwSetMouseButtonCallback(v.window, on_button);
  glfwSetCursorPosCallback(v.window, on_move);
  glfwSetScrollCallback(v.window, on_scroll);
}

void make_model(Window& v) {
  const Humanoid humanoid = make_humanoid(v.data.meta.subject);
  const std::vector<std::string> names = qpos_names(humanoid);
  if (!v.data.meta.qpos_names.empty() && v.data.meta.qpos_names != names) {
    throw std::runtime_error("view: the session's qpos columns do not match its subject's humanoid");
  }
  std::array<BoardPose, kNumBoards> boards = v.data.meta.boards;
  for (int b = 0; b < kNumBoards; ++b) {
    if (!v.data.meta.board_present[b]) boards[b] = BoardPose{};
  }
  v.model = compile_mjcf(comparison_mjcf(humanoid, boards, kGhostTint));
  v.body_nq = static_cast<int>(names.size());
  v.height = v.data.meta.subject.height;
  v.d = mj_makeData(v.model.get());
  mjv_defaultCamera(&v.cam);
  v.cam.type = mjCAMERA_FREE;
  v.cam.distance = 1.9 * v.height;
  v.cam.azimuth = 150;
  v.cam.elevation = -12;
  v.cam.lookat[2] = 0.5 * v.height;
  mjv_defaultOption(&v.opt);
  for (int g = 0; g < mjNGROUP; ++g) v.opt.sitegroup[g] = 0;
  mjv_defaultScene(&v.scn);
  mjv_makeScene(v.model.get(), &v.scn, 4 * v.model->ngeom + 200);
  v.have_scene = true;
  mjr_defaultContext(&v.con);
  mjr_makeContext(v.model.get(), &v.con, mjFONTSCALE_150);
  v.have_context = true;
  init_figure(v.fig_com, "COM x, y (cm)",
              {{"recon x", {0.95f, 0.45f, 0.1f}}, {"recon y", {0.95f, 0.8f, 0.2f}},
               {"true x", {0.3f, 0.45f, 1.0f}}, {"true y", {0.4f, 0.85f, 1.0f}}});
  init_figure(v.fig_loads, "corner loads (N), L warm, R cool",
              {{"L TR", {1, 0.3f, 0.3f}}, {"L BR", {1, 0.6f, 0.2f}}, {"L TL", {0.9f, 0.9f, 0.2f}},
               {"L BL", {0.8f, 0.4f, 0.8f}}, {"R TR", {0.3f, 0.8f, 1}}, {"R BR", {0.3f, 1, 0.5f}},
               {"R TL", {0.6f, 0.6f, 1}}, {"R BL", {0.8f, 0.8f, 0.8f}}});
  std::snprintf(v.fig_loads.yformat, sizeof v.fig_loads.yformat, "%%.0f");
  std::snprintf(v.fig_com.yformat, sizeof v.fig_com.yformat, "%%.1f");
  // the legends would hide the lines in figures this small: the titles say which is which
  v.fig_loads.flg_legend = 0;
  v.fig_com.flg_legend = 0;
}

// the frame's bodies and markers into the scene; returns the number of markers added
int update_scene(Window& v, const ViewerFrame& f) {
  mjModel* m = v.model.get();
  // truth first, then the reconstruction; a body not given stays on the other (and hidden)
  const Eigen::VectorXd* first = f.truth ? f.truth : f.pose;
  const Eigen::VectorXd* second = f.pose ? f.pose : f.truth;
  if (first && first->size() == v.body_nq && second->size() == v.body_nq) {
    for (int i = 0; i < v.body_nq; ++i) {
      v.d->qpos[i] = (*first)(i);
      v.d->qpos[v.body_nq + i] = (*second)(i);
    }
  }
  mj_kinematics(m, v.d);
  mj_comPos(m, v.d);
  mj_camlight(m, v.d);
  v.opt.geomgroup[kTruthGroup] = f.truth != nullptr;
  v.opt.geomgroup[kPoseGroup] = f.pose != nullptr;
  if (v.s.follow) {
    const std::optional<Eigen::Vector3d>& com = f.com_pose ? f.com_pose : f.com_truth;
    if (com) {
      v.cam.lookat[0] = com->x();
      v.cam.lookat[1] = com->y();
    }
  }
  mjv_updateScene(m, v.d, &v.opt, nullptr, &v.cam, mjCAT_ALL, &v.scn);
  if (v.xray) {
    // the reaction arrows run up from the COP inside the legs: a see-through body shows them
    for (int i = 0; i < v.scn.ngeom; ++i) {
      mjvGeom& g = v.scn.geoms[i];
      if (g.objtype == mjOBJ_GEOM && g.objid >= 0 && m->geom_group[g.objid] == kPoseGroup) g.rgba[3] = 0.35f;
    }
  }
  int added = 0;
  for (const ViewerMarker& mk : f.markers) {
    if (v.scn.ngeom >= v.scn.maxgeom) break;
    mjvGeom* g = &v.scn.geoms[v.scn.ngeom++];
    const mjtNum size[3] = {mk.size, mk.size, mk.size};
    const mjtNum pos[3] = {mk.from.x(), mk.from.y(), mk.from.z()};
    mjv_initGeom(g, mk.type, size, pos, nullptr, mk.rgba.data());
    if (mk.type != mjGEOM_SPHERE) {
      mjv_makeConnector(g, mk.type, mk.size, mk.from.x(), mk.from.y(), mk.from.z(), mk.to.x(), mk.to.y(),
                        mk.to.z());
    }
    g->category = mjCAT_DECOR;
    ++added;
  }
  return added;
}

// geoms of the scene from the model geoms of one group
int count_group(const Window& v, int group) {
  int n = 0;
  for (int i = 0; i < v.scn.ngeom; ++i) {
    const mjvGeom& g = v.scn.geoms[i];
    if (g.objtype == mjOBJ_GEOM && g.objid >= 0 && v.model->geom_group[g.objid] == group) ++n;
  }
  return n;
}

// text broken at spaces into lines of at most `width` characters (a longer word stays whole)
std::string wrapped(const std::string& text, std::size_t width) {
  std::string out, line;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find(' ', start);
    if (end == std::string::npos) end = text.size();
    const std::string word = text.substr(start, end - start);
    if (!line.empty() && line.size() + 1 + word.size() > width) {
      out += line + "\n";
      line.clear();
    }
    line += (line.empty() ? "" : " ") + word;
    start = end + 1;
  }
  return out + line;
}

void draw_overlays(Window& v, const ViewerFrame& f, const mjrRect& viewport) {
  char status[300];
  // four lines, beside the left column's four blank ones ("live" on the third: a line more would
  // put the bodies and the flags beside the wrong labels)
  std::snprintf(status, sizeof status, "t = %.2f s  (%.2f .. %.2f)\nframe %zu / %zu\n%s  x%g%s\n%s", v.t,
                v.first_t(), v.last_t(), f.index, v.data.frame_count() - 1, v.paused ? "paused" : "playing",
                v.s.speed, v.feed_open ? "  live" : v.data.ended_note.empty() ? "" : "  live: ended", v.s.follow ? "follow COM" : "free camera");
  const char* bodies = f.pose && f.truth ? "recon (orange), truth (ghost)"
                       : f.pose          ? "recon (orange); no truth"
                                         : "truth (ghost); no poses";
  char left[200];
  std::snprintf(left, sizeof left, "%s\n\n\n\nbodies\nflags\nH: help", v.data.meta.scenario.c_str());
  std::string right = std::string(status) + "\n" + bodies + "\n";
  right += f.flag_names.empty() ? "ok" : "";
  for (std::size_t i = 0; i < f.flag_names.size(); ++i) right += (i ? " " : "") + f.flag_names[i];
  right += "\n";
  mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, viewport, left, right.c_str(), &v.con);
  if (v.help) mjr_overlay(mjFONT_NORMAL, mjGRID_BOTTOMLEFT, viewport, kHelp, kHelpText, &v.con);
  if (!v.feed_open && !v.data.ended_note.empty() && !v.help) {
    // a live session's end, bottom left above the timeline (where the help goes when asked for),
    // wrapped to half the window: why nothing moves any more
    const mjrRect note = {viewport.left, viewport.bottom + 20, viewport.width / 2, viewport.height / 2};
    const std::size_t chars = static_cast<std::size_t>(std::max(16, note.width / 12));
    mjr_overlay(mjFONT_NORMAL, mjGRID_BOTTOMLEFT, note, wrapped(v.data.ended_note, chars).c_str(), "", &v.con);
  }

  // the timeline along the bottom: played part, the rest
  const int margin = 12;
  v.timeline = {viewport.left + margin, viewport.bottom + 6, viewport.width - 2 * margin, 10};
  const double span = std::max(v.last_t() - v.first_t(), 1e-9);
  const double u = std::clamp((v.t - v.first_t()) / span, 0.0, 1.0);
  mjr_rectangle(v.timeline, 0.25f, 0.25f, 0.25f, 0.8f);
  mjrRect played = v.timeline;
  played.width = static_cast<int>(u * v.timeline.width);
  mjr_rectangle(played, 0.95f, 0.55f, 0.15f, 0.95f);

  if (v.s.plots) {
    fill_figures(v);
    const int w = viewport.width / 3, h = viewport.height / 3;
    const mjrRect com = {viewport.left + viewport.width - w, viewport.bottom + 24 + h, w, h};
    const mjrRect loads = {viewport.left + viewport.width - w, viewport.bottom + 24, w, h};
    mjr_figure(com, &v.fig_com, &v.con);
    mjr_figure(loads, &v.fig_loads, &v.con);
  }
}

void save_screenshot(const Window& v, const mjrRect& viewport) {
  cv::Mat rgb(viewport.height, viewport.width, CV_8UC3);
  mjr_readPixels(rgb.data, nullptr, viewport, &v.con);
  cv::Mat bgr;
  cv::flip(rgb, rgb, 0);
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  write_png(v.s.screenshot, bgr);
}

}  // namespace

ViewerStats run_viewer(ViewerData data, const ViewerSettings& settings, const ViewerFeed& feed) {
  Window v;
  v.data = std::move(data);
  v.s = settings;
  v.feed = feed;
  v.feed_open = static_cast<bool>(feed);
  v.paused = settings.paused;
  v.xray = settings.xray;
  if (v.data.frame_count() == 0 && !feed) throw std::runtime_error("view: the session has no pose or truth frames");
  open_window(v);
  make_model(v);
  v.seek(std::isnan(settings.start_s) ? v.first_t() : settings.start_s);
  ViewerStats stats;
  double wall = glfwGetTime();
  bool first = true;
  while (!glfwWindowShouldClose(v.window)) {
    if (v.feed_open) {
      const bool at_end = v.data.frame_count() == 0 || v.k + 1 >= v.data.frame_count();
      v.feed_open = v.feed(v.data);
      if (at_end && !v.paused) v.seek(v.last_t());  // live: keep to the newest frame
    }
    const double now = glfwGetTime();
    const double dt = v.s.screenshot.empty() ? now - wall : kScreenshotStepS;
    wall = now;
    if (v.data.frame_count() == 0) {
      if (!v.feed_open) throw std::runtime_error("view: the live session ended without a pose");
      // a live feed that has sent nothing yet (before the calibration): say so in the window
      mjrRect blank = {0, 0, 0, 0};
      glfwGetFramebufferSize(v.window, &blank.width, &blank.height);
      mjr_setBuffer(mjFB_WINDOW, &v.con);
      mjr_rectangle(blank, 0.15f, 0.15f, 0.18f, 1.0f);
      mjr_overlay(mjFONT_BIG, mjGRID_TOPLEFT, blank, "calibrating",
                  "stand still on the boards (arms down, or in the T-pose with hand trackers)", &v.con);
      glfwSwapBuffers(v.window);
      glfwWaitEventsTimeout(0.05);
      continue;
    }
    if (!v.paused && !first) {
      v.seek(v.t + dt * v.s.speed);
      if (v.t >= v.last_t() && !v.feed_open) v.paused = v.s.screenshot.empty() ? true : v.paused;
    }
    first = false;
    const ViewerFrame f = build_viewer_frame(v.data, v.k, v.s.scene);
    mjrRect viewport = {0, 0, 0, 0};
    glfwGetFramebufferSize(v.window, &viewport.width, &viewport.height);
    stats.marker_geoms = update_scene(v, f);
    stats.cop_geoms = stats.reaction_geoms = 0;
    for (int i = 0; i < std::min(stats.marker_geoms, static_cast<int>(f.markers.size())); ++i) {
      stats.cop_geoms += f.markers[i].kind == ViewerMarker::Kind::kCop;
      stats.reaction_geoms += f.markers[i].kind == ViewerMarker::Kind::kReaction;
    }
    stats.ghost_geoms = f.truth ? count_group(v, kTruthGroup) : 0;
    stats.body_geoms = f.pose ? count_group(v, kPoseGroup) : 0;
    mjr_setBuffer(mjFB_WINDOW, &v.con);
    mjr_render(viewport, &v.scn, &v.con);
    draw_overlays(v, f, viewport);
    stats.ended_note = v.feed_open ? "" : v.data.ended_note;
    if (stats.window_frames == 0) {
      stats.first_index = f.index;
      stats.first_t = f.t;
    }
    stats.last_index = f.index;
    stats.last_t = f.t;
    ++stats.window_frames;
    if (!v.s.screenshot.empty() && stats.window_frames >= std::max(1, v.s.frames)) {
      save_screenshot(v, viewport);
      break;
    }
    glfwSwapBuffers(v.window);
    glfwPollEvents();
    if (v.s.screenshot.empty() && v.s.frames > 0 && stats.window_frames >= v.s.frames) break;
  }
  return stats;
}

}  // namespace forcecap::app
