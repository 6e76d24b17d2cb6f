// Calibration (paper section 6 and 5): the T-pose on the boards gives the body weight, each foot's
// COP in the world and a stillness check; an optional empty-board period gives the tare. Three
// poses of a hand tracker give the camera-to-world transform.
#pragma once

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "recon/momenta/resample.h"
#include "recon/contract/samples.h"
#include "recon/contract/session.h"

namespace forcecap {

// A calibration window that cannot be used; what() says why.
class CalibrationError : public std::runtime_error {
 public:
  explicit CalibrationError(const std::string& reason)
      : std::runtime_error("calibration: " + reason) {}
};

// T-pose calibration settings.
struct CalibrationParams {
  // Gravity, m/s^2: mass = weight / g.
  double g = 9.81;
  // Shortest usable standing window, s. The paper stands 5 s; 1 s already averages the 0.8 N
  // sample noise to well under 0.1 N.
  double min_duration_s = 1.0;
  // Largest SD of the total vertical force over the standing window, N. Quiet standing measures
  // 1.7 N (0.17 kg); holding a T-pose sways more, and 10 N (about 1.5 % of body weight) still means
  // the COM accelerates by under 0.15 m/s^2, so weight and COP are those of a still body.
  double max_force_sd_n = 10.0;
  // A board carrying less than this on average is taken as unused: one board under both feet.
  double min_board_load_n = 50.0;
  // Each board must weigh less than this (per board, N) over the empty period to be a tare.
  double max_empty_load_n = 50.0;
  // Distance between the sole centres when one board carries both feet, m: the usual stance
  // width of the balance-study set-up; the boards cannot tell it.
  double single_board_foot_separation_m = 0.20;
};

// The calibrated constants every stage reads.
struct Calibration {
  double weight_n = 0;   // mean total vertical force of the standing window, tare removed
  double mass_kg = 0;    // weight_n / g
  double force_sd_n = 0;  // SD of the total over the standing window
  // Per-corner offsets subtracted from every reading, N: the mean of the empty period when one was
  // given, else zero (a board reads zero when empty by its own factory calibration).
  std::array<std::array<double, kNumCorners>, kNumBoards> tare{};
  std::array<BoardPose, kNumBoards> boards{};   // board poses from the session rig
  std::array<bool, kNumBoards> board_used{};     // the board carried load in the T-pose
  bool single_board = false;                     // one board under both feet
  std::array<double, kNumBoards> board_load_n{};  // mean load per board, N
  // Mean COP of each board in the world, m (z = board surface). In single-board mode both
  // entries hold the one loaded board's COP.
  std::array<Eigen::Vector3d, kNumBoards> cop_world{Eigen::Vector3d::Zero(),
                                                    Eigen::Vector3d::Zero()};
  // Sole centre of the left and right foot in the world, m. With two boards it is the board's
  // COP; with one board the COP offset by half the foot separation along the board's left-right
  // axis.
  std::array<Eigen::Vector3d, kNumBoards> foot_world{Eigen::Vector3d::Zero(),
                                                     Eigen::Vector3d::Zero()};

  // The midpoint of the two calibrated sole centres, world x, y.
  Eigen::Vector2d feet_midpoint() const {
    return 0.5 * (foot_world[0].head<2>() + foot_world[1].head<2>());
  }

  // The load-weighted COP of the used boards in the T-pose, world x, y: where the COM stood
  // (fallback when no board carried load).
  Eigen::Vector2d standing_cop(const Eigen::Vector2d& fallback) const {
    double w = 0;
    Eigen::Vector2d sum(0, 0);
    for (int b = 0; b < kNumBoards; ++b) {
      if (!board_used[b]) continue;
      sum += board_load_n[b] * cop_world[b].head<2>();
      w += board_load_n[b];
    }
    return w > 0 ? Eigen::Vector2d(sum / w) : fallback;
  }
};

// Calibrates from resampled frames of the subject standing still in a T-pose and, optionally,
// frames of the empty boards (an empty vector means no tare). Throws CalibrationError when the
// window is too short, the subject was not still (force SD above max_force_sd_n), no board carried
// load, the empty period was not empty, or a loaded board went silent.
Calibration calibrate_tpose(const CalibrationParams& params,
                            const std::array<BoardPose, kNumBoards>& boards,
                            const std::vector<ResampledFrame>& standing,
                            const std::vector<ResampledFrame>& empty = {});

// The calibration as JSON text, for SessionMeta::calibration_json.
std::string calibration_to_json(const Calibration& cal);

// Reads calibration_to_json's text back. Throws CalibrationError naming `file` and the reason for
// malformed JSON, a missing field or a non-positive weight.
Calibration calibration_from_json(const std::string& text, const std::string& file);

// Corner loads with the calibration's tare of that board removed.
std::array<double, kNumCorners> tared_load(const Calibration& cal, int board,
                                           const std::array<double, kNumCorners>& load);

// COP of one board in the world frame (z = board surface height). Returns false and leaves cop
// untouched when the board carries less than min_total_n.
bool board_cop_world(const BoardPose& pose, const std::array<double, kNumCorners>& load,
                     Eigen::Vector3d* cop, double min_total_n = 1.0);

// One resampled frame read through the calibration: the tared corner loads (left board TR BR TL
// BL, then right), each board's total and its COP in the world, the calibrated T-pose COP for a
// board too lightly loaded to have one. The pipeline and the training data both read the boards
// through it, so they see the same numbers.
struct TaredFrame {
  std::array<double, kNumBoards * kNumCorners> corners{};
  std::array<double, kNumBoards> fz{};
  std::array<Eigen::Vector3d, kNumBoards> cop{};
};
TaredFrame tare_frame(const Calibration& cal, const ResampledFrame& frame);

// Camera-to-world transform: p_world = scale * rotation * p_camera + translation.
struct CameraToWorld {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  double scale = 1.0;
  // Maps a camera-frame point to the world.
  Eigen::Vector3d apply(const Eigen::Vector3d& p_camera) const {
    return scale * (rotation * p_camera) + translation;
  }
};

// Three-pose camera calibration settings.
struct CameraCalibrationParams {
  // The three points must be at least this far apart, in camera units.
  double min_separation = 0.05;
  // The x-y point must leave the x axis by at least this angle, rad (6 degrees): closer to
  // collinear, the y axis is mostly noise.
  double min_angle_rad = 0.1;
};

// Camera-to-world transform from the tracker held at three poses, each given in the camera frame:
// at the world origin, at a point on the world +x axis, and at a point in the world x-y plane on
// the +y side. When x_distance_m > 0 it is the world distance of the +x point from the origin and
// the scale is estimated from it; otherwise the scale is 1. Throws CalibrationError for points too
// close together or (nearly) collinear.
CameraToWorld calibrate_camera_three_poses(const Eigen::Vector3d& at_origin,
                                           const Eigen::Vector3d& on_x_axis,
                                           const Eigen::Vector3d& in_xy_plane,
                                           double x_distance_m = 0,
                                           const CameraCalibrationParams& params = {});

}  // namespace forcecap
