// forcecap camera: the webcam hand tracker's set-up files (docs/live_camera.md): `calibrate`, the
// intrinsics from chessboard images; `world`, the three-pose camera-to-world transform from three
// images of a sphere.
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "app/cli.h"
#include "app/commands.h"
#include "hw/camera_intrinsics.h"
#include "hw/sphere_tracker.h"
#include "recon/momenta/calibration.h"

namespace forcecap::app {

namespace {

void print_camera_usage() {
  std::printf(
      "usage: forcecap camera calibrate IMAGES_DIR -o INTRINSICS.json [--board CxR] [--square M]\n"
      "       forcecap camera world --intrinsics INTRINSICS.json --origin IMG --x-axis IMG\n"
      "                             --xy-plane IMG [--x-distance M] [--hand left|right] -o WORLD.json\n\n"
      "calibrate: OpenCV's chessboard calibration of the webcam from the images in IMAGES_DIR (png,\n"
      "jpg, bmp, tif): the camera matrix, distortion, image size and RMS reprojection error.\n"
      "world: the paper's three-pose calibration: the sphere of --hand (default left) held at the\n"
      "world origin, at a point on the world +x axis (forward, --x-distance M from the origin when\n"
      "given: the scale is then measured, else 1) and at a point toward +y (the subject's left),\n"
      "one image each.\n\n"
      "options:\n"
      "  -o, --out FILE     the JSON file to write\n"
      "  --board CxR        inner corners of the chessboard (default 9x6)\n"
      "  --square M         side of one square, m (default 0.025)\n"
      "  -h, --help         this text\n");
}

void write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw std::runtime_error(path + ": cannot write");
}

int run_calibrate(const std::vector<std::string>& args) {
  std::string out, board_text = "9x6";
  ChessboardSpec board;
  std::vector<std::string> positional;
  if (const auto code = parse_cli("camera calibrate", args,
                                  {{{"-o", "--out"}, "a file", store_to(&out)},
                                   {{"--board"}, "CxR", store_to(&board_text)},
                                   {{"--square"},
                                    "metres",
                                    store_number(
                                        "--square", &board.square_m, +[](double v) { return v > 0; }, "> 0")}},
                                  print_camera_usage, &positional)) {
    return *code;
  }
  const auto x = board_text.find('x');
  if (x == std::string::npos || parse_number("--board", board_text.substr(0, x), &board.cols) != "" ||
      parse_number("--board", board_text.substr(x + 1), &board.rows) != "" || board.cols < 2 || board.rows < 2) {
    return usage_error("camera calibrate", "--board must look like 9x6 (inner corners, at least 2x2)");
  }
  if (positional.size() != 1) return usage_error("camera calibrate", "one IMAGES_DIR");
  if (out.empty()) return usage_error("camera calibrate", "missing -o INTRINSICS.json");
  const IntrinsicsCalibration cal = calibrate_intrinsics_dir(positional[0], board);
  for (const SkippedImage& s : cal.skipped) std::fprintf(stderr, "skipped %s: %s\n", s.file.c_str(), s.reason.c_str());
  write_file(out, intrinsics_to_json(cal.intrinsics));
  const CameraIntrinsics& in = cal.intrinsics;
  std::printf("%s: %d of %d images, %dx%d, fx %.1f fy %.1f cx %.1f cy %.1f px, RMS reprojection %.3f px\n", out.c_str(),
              in.images_used, in.images_total, in.image_size.width, in.image_size.height, in.fx(), in.fy(), in.cx(),
              in.cy(), in.rms_px);
  return 0;
}

Eigen::Vector3d sphere_in(const std::string& file, const SphereColor& color, const CameraIntrinsics& cam,
                          const SphereTrackerParams& params) {
  const cv::Mat img = cv::imread(file, cv::IMREAD_COLOR);
  if (img.empty()) throw std::runtime_error(file + ": cannot be read as an image");
  if (img.size() != cam.image_size) {
    throw std::runtime_error(file + ": image is " + std::to_string(img.cols) + "x" + std::to_string(img.rows) +
                             ", the intrinsics are for " + std::to_string(cam.image_size.width) + "x" +
                             std::to_string(cam.image_size.height));
  }
  const SphereDetection d = detect_sphere(img, color, cam, params);
  if (!d.found) throw std::runtime_error(file + ": no sphere: " + d.reason);
  std::printf("%s: sphere at camera (%.3f, %.3f, %.3f) m, radius %.1f px\n", file.c_str(), d.camera.x(), d.camera.y(),
              d.camera.z(), d.radius_px);
  return d.camera;
}

int run_world(const std::vector<std::string>& args) {
  std::string out, intrinsics, origin, x_axis, xy_plane, hand = "left";
  double x_distance = 0;
  std::vector<std::string> positional;
  if (const auto code = parse_cli("camera world", args,
                                  {{{"-o", "--out"}, "a file", store_to(&out)},
                                   {{"--intrinsics"}, "a file", store_to(&intrinsics)},
                                   {{"--origin"}, "an image", store_to(&origin)},
                                   {{"--x-axis"}, "an image", store_to(&x_axis)},
                                   {{"--xy-plane"}, "an image", store_to(&xy_plane)},
                                   {{"--x-distance"},
                                    "metres",
                                    store_number(
                                        "--x-distance", &x_distance, +[](double v) { return v > 0; }, "> 0")},
                                   {{"--hand"}, "left or right", store_to(&hand)}},
                                  print_camera_usage, &positional)) {
    return *code;
  }
  if (!positional.empty()) return usage_error("camera world", "unexpected argument " + positional[0]);
  if (hand != "left" && hand != "right") return usage_error("camera world", "--hand must be left or right");
  if (intrinsics.empty() || origin.empty() || x_axis.empty() || xy_plane.empty() || out.empty()) {
    return usage_error("camera world", "needs --intrinsics, --origin, --x-axis, --xy-plane and -o");
  }
  const CameraIntrinsics cam = intrinsics_from_json(read_camera_file(intrinsics), intrinsics);
  const SphereTrackerParams params;
  const SphereColor& color = hand == "left" ? params.left : params.right;
  const Eigen::Vector3d at_origin = sphere_in(origin, color, cam, params);
  const Eigen::Vector3d on_x = sphere_in(x_axis, color, cam, params);
  const Eigen::Vector3d in_xy = sphere_in(xy_plane, color, cam, params);
  CameraToWorld world;
  try {
    world = calibrate_camera_three_poses(at_origin, on_x, in_xy, x_distance);
  } catch (const CalibrationError& e) {
    throw std::runtime_error(origin + ", " + x_axis + ", " + xy_plane + ": " + e.what());
  }
  write_file(out, camera_to_world_to_json(world));
  std::printf("%s: camera at world (%.3f, %.3f, %.3f) m, scale %.4f\n", out.c_str(), world.translation.x(),
              world.translation.y(), world.translation.z(), world.scale);
  return 0;
}

int run_camera(const std::vector<std::string>& args) {
  if (args.empty() || args[0] == "-h" || args[0] == "--help") {
    print_camera_usage();
    return args.empty() ? 2 : 0;
  }
  const std::vector<std::string> rest(args.begin() + 1, args.end());
  if (args[0] == "calibrate") return run_calibrate(rest);
  if (args[0] == "world") return run_world(rest);
  return usage_error("camera", "unknown action " + args[0] + " (calibrate or world)");
}

}  // namespace

static const bool registered_camera = register_command(
    {"camera", "webcam hand tracker set-up: chessboard intrinsics, three-pose world frame", &run_camera});

}  // namespace forcecap::app
