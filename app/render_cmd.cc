// forcecap render: a still or a video of a session's true and/or reconstructed bodies.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/cli.h"
#include "app/commands.h"
#include "app/render.h"
#include "app/video.h"
#include "recon/contract/session.h"

namespace forcecap::app {

namespace {

void print_render_cmd_usage() {
  std::printf(
      "usage: forcecap render SESSION_DIR -o OUT.png [--frame K | --time T]\n"
      "       forcecap render SESSION_DIR -o OUT.mp4|OUT.webm|OUT.avi [--start T] [--end T] [--fps F]\n\n"
      "Renders the session's bodies on the CPU (OSMesa) with MuJoCo's renderer: the true body\n"
      "(grey), the reconstructed body (orange) and both overlaid, side by side, when the session has\n"
      "both; the one it has otherwise (a recorded session has no truth; one not yet reconstructed\n"
      "has no poses). A .png is one frame; a video has one frame per 1/F s of session time, each\n"
      "showing the records nearest in time, and progress is printed on stderr. Frame K counts pose\n"
      "frames when there are poses, truth frames otherwise.\n\n"
      "options:\n"
      "  --frame K        still: frame index, from 0 (default 0)\n"
      "  --time T         still: the frame nearest to T seconds instead\n"
      "  --start T        video: first time, s (default the first frame)\n"
      "  --end T          video: last time, s (default the last frame)\n"
      "  --fps F          video: frames per second (default 25)\n"
      "  --codec FOURCC   video: the only codec to try (default by extension: .mp4 avc1 (H.264),\n"
      "                   else mp4v, which no browser plays; .webm VP80; .avi MJPG)\n"
      "  --size WxH       size of one panel in pixels (default 400x520)\n"
      "  --no-shadows     render without shadows (about twice as fast)\n"
      "  -o, --out FILE   output file (required)\n"
      "  -h, --help       this text\n");
}

bool is_png(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".png";
}

int render_still(const Session& session, const std::string& out, long frame, double time, int width,
                 int height, bool shadows) {
  const bool has_poses = !session.poses.empty();
  const std::size_t count = has_poses ? session.poses.size() : session.truth.size();
  std::size_t k = static_cast<std::size_t>(frame);
  if (!std::isnan(time)) k = has_poses ? nearest_record(session.poses, time) : nearest_record(session.truth, time);
  if (k >= count) {
    return usage_error("render", "frame " + std::to_string(k) + " is past the last frame " +
                                     std::to_string(count - 1));
  }
  const double t = has_poses ? session.poses[k].t : session.truth[k].t;
  const Eigen::VectorXd* truth = session.truth.empty() ? nullptr : &session.truth[nearest_record(session.truth, t)].qpos;
  const Eigen::VectorXd* pose = has_poses ? &session.poses[k].qpos : nullptr;

  PoseComparisonScene scene(session.meta.subject, session.meta.qpos_names, session.meta.boards);
  OffscreenRenderer renderer(width, height);
  renderer.set_shadows(shadows);
  char caption[96];
  std::snprintf(caption, sizeof caption, "%s  frame %zu  t = %.2f s", session.meta.scenario.c_str(), k, t);
  const cv::Mat image = scene.render(renderer, truth, pose, caption);
  write_png(out, image);
  std::printf("%s: frame %zu (t = %.3f s), %d x %d px, %s\n", out.c_str(), k, t, image.cols, image.rows,
              truth && pose ? "truth | reconstructed | overlay"
                            : (truth ? "truth only (no poses)" : "reconstructed only (no truth)"));
  return 0;
}

int render_video(const Session& session, const std::string& out, const ClipOptions& clip, int width,
                 int height, bool shadows) {
  PoseComparisonScene scene(session.meta.subject, session.meta.qpos_names, session.meta.boards);
  OffscreenRenderer renderer(width, height);
  renderer.set_shadows(shadows);
  if (clip_times(session.truth, session.poses, clip).empty()) {
    return usage_error("render", "no frames between --start and --end");
  }
  if (!clip.fourcc.empty()) {  // refuses early, on a probe file beside the output (removed)
    const std::filesystem::path o(out);
    const std::filesystem::path probe_path = o.parent_path() / (o.stem().string() + ".probe" + o.extension().string());
    std::error_code ignored;
    try {
      VideoFile probe(probe_path, clip.fps, cv::Size(width, height), clip.fourcc);
    } catch (...) {
      std::filesystem::remove(probe_path, ignored);
      throw;
    }
    std::filesystem::remove(probe_path, ignored);
  }
  int last_decile = -1;
  const auto started = std::chrono::steady_clock::now();
  const VideoResult r = write_comparison_video(
      out, scene, renderer, session.truth, session.poses, session.meta.scenario, clip, [&](int done, int total) {
        const int decile = 10 * done / total;
        if (total >= 50 && decile != last_decile) {
          last_decile = decile;
          const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
          std::fprintf(stderr, "render: %d / %d frames (%d%%), %.1f s\n", done, total, 100 * done / total, s);
        }
      });
  std::printf("%s: %d frames at %g fps, %d x %d px, codec %s, %s\n", out.c_str(), r.frames, clip.fps,
              r.size.width, r.size.height, r.fourcc.c_str(),
              !session.truth.empty() && !session.poses.empty()
                  ? "truth | reconstructed | overlay"
                  : (session.truth.empty() ? "reconstructed only (no truth)" : "truth only (no poses)"));
  if (!browser_video_format(r.fourcc)) {
    std::fprintf(stderr, "render: note: %s is %s, which video players play but no web browser does; "
                         "for a browser write .webm (VP8) or .mp4 with --codec avc1 (H.264)\n",
                 out.c_str(), r.fourcc.c_str());
  }
  return 0;
}

int run_render(const std::vector<std::string>& args) {
  std::string session_dir, out, codec;
  long frame = -1;  // -1: not given (frame 0 unless --time)
  double time = NAN;
  ClipOptions clip;
  int width = 400, height = 520;
  bool shadows = true;
  std::vector<std::string> positional;
  if (const auto code = parse_cli(
          "render", args,
          {{{"-o", "--out"}, "a file", store_to(&out)},
           {{"--frame"}, "an index", store_number("--frame", &frame, +[](long v) { return v >= 0; }, ">= 0")},
           {{"--time"}, "seconds", store_number("--time", &time)},
           {{"--start"}, "seconds", store_number("--start", &clip.start_s)},
           {{"--end"}, "seconds", store_number("--end", &clip.end_s)},
           {{"--fps"}, "frames per second",
            store_number("--fps", &clip.fps, +[](double v) { return v > 0 && v <= 240; }, "in (0, 240]")},
           {{"--codec"}, "a fourcc", store_to(&codec)},
           {{"--no-shadows"}, "", set_flag(&shadows, false)},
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
          print_render_cmd_usage, &positional)) {
    return *code;
  }
  if (positional.size() > 1) return usage_error("render", "one session at a time");
  if (!positional.empty()) session_dir = positional[0];
  if (session_dir.empty()) return usage_error("render", "missing SESSION_DIR");
  if (out.empty()) return usage_error("render", "missing -o OUT.png (or .mp4, .webm, .avi)");
  const bool still = is_png(out);
  if (!still && video_codecs(out).empty() && codec.empty()) {
    return usage_error("render", out + ": unknown output type (use .png, .mp4, .webm or .avi)");
  }
  if (codec.size() > 0 && codec.size() != 4) return usage_error("render", "--codec takes a four-character code");
  if (!still && !std::isnan(time)) {
    char why[256];
    std::snprintf(why, sizeof why,
                  "--time T picks a still's moment (-o FILE.png); a video's span is --start and --end: "
                  "--start %g for a video from %g s", time, time);
    return usage_error("render", why);
  }

  if (frame >= 0 && !std::isnan(time)) return usage_error("render", "--frame and --time both pick the still: give one");
  if (frame < 0) frame = 0;

  const Session session = read_session(session_dir);
  if (session.truth.empty() && session.poses.empty()) {
    return usage_error("render", session_dir + " has neither truth.csv nor poses.csv frames: nothing to "
                                               "show (run forcecap reconstruct first)");
  }
  if (still) return render_still(session, out, frame, time, width, height, shadows);
  clip.fourcc = codec;
  return render_video(session, out, clip, width, height, shadows);
}

}  // namespace

static const bool registered_render_cmd =
    register_command({"render", "render a session's bodies as a PNG still or a video", &run_render});

}  // namespace forcecap::app
