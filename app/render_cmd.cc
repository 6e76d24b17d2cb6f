// forcecap render: a still of a session's true and reconstructed bodies at one frame.
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/cli.h"
#include "app/commands.h"
#include "app/render.h"
#include "recon/contract/session.h"

namespace forcecap::app {

namespace {

void print_usage() {
  std::printf(
      "usage: forcecap render SESSION_DIR (--frame K | --time T) -o OUT.png\n\n"
      "Renders the session's true body (grey) and, when the session has poses, the reconstructed\n"
      "body (orange) and both overlaid, side by side, on the CPU (OSMesa). Frame K counts pose\n"
      "frames when there are poses (the truth nearest in time is shown with it), truth frames\n"
      "otherwise.\n\n"
      "options:\n"
      "  --frame K        frame index, from 0 (default 0)\n"
      "  --time T         the frame nearest to T seconds instead\n"
      "  --size WxH       size of one panel in pixels (default 400x520)\n"
      "  -o, --out FILE   output PNG (required)\n"
      "  -h, --help       this text\n");
}

template <typename Record>
std::size_t nearest(const std::vector<Record>& records, double t) {
  std::size_t best = 0;
  for (std::size_t i = 1; i < records.size(); ++i) {
    if (std::abs(records[i].t - t) < std::abs(records[best].t - t)) best = i;
  }
  return best;
}

int run_render(const std::vector<std::string>& args) {
  std::string session_dir, out;
  long frame = 0;
  double time = NAN;
  int width = 400, height = 520;
  std::vector<std::string> positional;
  if (const auto code = parse_cli(
          "render", args,
          {{{"-o", "--out"}, "a file", store_to(&out)},
           {{"--frame"}, "an index", store_number("--frame", &frame, +[](long v) { return v >= 0; }, ">= 0")},
           {{"--time"}, "seconds", store_number("--time", &time)},
           {{"--size"}, "WxH",
            [&](const std::string& v) {
              const auto x = v.find('x');
              if (x == std::string::npos) return std::string("--size must look like 400x520");
              std::string why = parse_number("--size", v.substr(0, x), &width);
              if (why.empty()) why = parse_number("--size", v.substr(x + 1), &height);
              if (why.empty() && !(width > 0 && height > 0 && width <= 8192 && height <= 8192))
                why = "--size: each side must be 1 to 8192 pixels";
              return why;
            }}},
          print_usage, &positional)) {
    return *code;
  }
  if (positional.size() > 1) return usage_error("render", "one session at a time");
  if (!positional.empty()) session_dir = positional[0];
  if (session_dir.empty()) return usage_error("render", "missing SESSION_DIR");
  if (out.empty()) return usage_error("render", "missing -o OUT.png");

  const Session session = read_session(session_dir);
  if (session.truth.empty()) return usage_error("render", session_dir + " has no truth.csv frames");
  const bool has_poses = !session.poses.empty();
  const std::size_t count = has_poses ? session.poses.size() : session.truth.size();
  std::size_t k = static_cast<std::size_t>(frame);
  if (!std::isnan(time)) k = has_poses ? nearest(session.poses, time) : nearest(session.truth, time);
  if (k >= count) {
    return usage_error("render", "frame " + std::to_string(k) + " is past the last frame " +
                                     std::to_string(count - 1));
  }
  const double t = has_poses ? session.poses[k].t : session.truth[k].t;
  const TruthRecord& truth = session.truth[nearest(session.truth, t)];

  PoseComparisonScene scene(session.meta.subject, session.meta.qpos_names, session.meta.boards);
  OffscreenRenderer renderer(width, height);
  char caption[96];
  std::snprintf(caption, sizeof caption, "%s  frame %zu  t = %.2f s", session.meta.scenario.c_str(), k, t);
  const cv::Mat image = scene.render(renderer, truth.qpos, has_poses ? &session.poses[k].qpos : nullptr,
                                     caption);
  write_png(out, image);
  std::printf("%s: frame %zu (t = %.3f s), %d x %d px, %s\n", out.c_str(), k, t, image.cols, image.rows,
              has_poses ? "truth | reconstructed | overlay" : "truth only (no poses)");
  return 0;
}

}  // namespace

static const bool registered =
    register_command({"render", "render a session's true and reconstructed bodies at one frame", &run_render});

}  // namespace forcecap::app
