#include "recon/momenta/calibration.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "recon/contract/board_geometry.h"

namespace forcecap {

namespace {

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

nlohmann::json vec3_json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

Eigen::Vector3d vec3_from(const nlohmann::json& j) {
  return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
}

}  // namespace

std::string calibration_to_json(const Calibration& cal) {
  nlohmann::json j;
  j["weight_n"] = cal.weight_n;
  j["mass_kg"] = cal.mass_kg;
  j["force_sd_n"] = cal.force_sd_n;
  j["single_board"] = cal.single_board;
  for (int b = 0; b < kNumBoards; ++b) {
    nlohmann::json board;
    board["tare"] = cal.tare[b];
    board["pose"] = {cal.boards[b].x, cal.boards[b].y, cal.boards[b].yaw};
    board["used"] = cal.board_used[b];
    board["load_n"] = cal.board_load_n[b];
    board["cop_world"] = vec3_json(cal.cop_world[b]);
    board["foot_world"] = vec3_json(cal.foot_world[b]);
    j["boards"].push_back(board);
  }
  return j.dump();
}

Calibration calibration_from_json(const std::string& text, const std::string& file) {
  Calibration cal;
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    cal.weight_n = j.at("weight_n").get<double>();
    cal.mass_kg = j.at("mass_kg").get<double>();
    cal.force_sd_n = j.at("force_sd_n").get<double>();
    cal.single_board = j.at("single_board").get<bool>();
    const nlohmann::json& boards = j.at("boards");
    if (!boards.is_array() || boards.size() != kNumBoards) {
      throw CalibrationError(file + ": \"boards\" must be an array of " +
                             std::to_string(kNumBoards));
    }
    for (int b = 0; b < kNumBoards; ++b) {
      const nlohmann::json& board = boards.at(b);
      cal.tare[b] = board.at("tare").get<std::array<double, kNumCorners>>();
      const auto pose = board.at("pose").get<std::array<double, 3>>();
      cal.boards[b] = BoardPose{pose[0], pose[1], pose[2]};
      cal.board_used[b] = board.at("used").get<bool>();
      cal.board_load_n[b] = board.at("load_n").get<double>();
      cal.cop_world[b] = vec3_from(board.at("cop_world"));
      cal.foot_world[b] = vec3_from(board.at("foot_world"));
    }
  } catch (const nlohmann::json::exception& e) {
    throw CalibrationError(file + ": malformed calibration: " + e.what());
  }
  if (!(cal.weight_n > 0) || !(cal.mass_kg > 0)) {
    throw CalibrationError(file + ": calibration weight and mass must be positive");
  }
  return cal;
}

std::array<double, kNumCorners> tared_load(const Calibration& cal, int board,
                                           const std::array<double, kNumCorners>& load) {
  std::array<double, kNumCorners> out{};
  for (int c = 0; c < kNumCorners; ++c) out[c] = load[c] - cal.tare[board][c];
  return out;
}

bool board_cop_world(const BoardPose& pose, const std::array<double, kNumCorners>& load,
                     Eigen::Vector3d* cop, double min_total_n) {
  Eigen::Vector2d c2;
  if (!board_cop(load, &c2, min_total_n)) return false;
  // the board frame's origin is on the top surface
  *cop = board_to_world(pose, Eigen::Vector3d(c2.x(), c2.y(), 0.0));
  cop->z() = kBoardSurfaceHeight;
  return true;
}

Calibration calibrate_tpose(const CalibrationParams& params,
                            const std::array<BoardPose, kNumBoards>& boards,
                            const std::vector<ResampledFrame>& standing,
                            const std::vector<ResampledFrame>& empty) {
  Calibration cal;
  cal.boards = boards;

  // tare: the mean of each corner over the empty period
  if (!empty.empty()) {
    for (const ResampledFrame& f : empty) {
      for (int b = 0; b < kNumBoards; ++b) {
        for (int c = 0; c < kNumCorners; ++c) cal.tare[b][c] += f.load[b][c] / empty.size();
      }
    }
    for (int b = 0; b < kNumBoards; ++b) {
      double sum = 0;
      for (double v : cal.tare[b]) sum += v;
      if (sum > params.max_empty_load_n) {
        throw CalibrationError("the empty-board period is not empty: board " + std::to_string(b) +
                               " weighs " + fmt(sum) + " N (limit " +
                               fmt(params.max_empty_load_n) + " N)");
      }
    }
  }

  // the standing window must be long enough
  if (standing.size() < 2 || standing.back().t - standing.front().t < params.min_duration_s) {
    const double d = standing.size() < 2 ? 0.0 : standing.back().t - standing.front().t;
    throw CalibrationError("the standing window lasts " + fmt(d) + " s, at least " +
                           fmt(params.min_duration_s) + " s is needed");
  }

  // mean corner loads and the mean and SD of the total
  std::array<std::array<double, kNumCorners>, kNumBoards> mean{};
  double sum = 0, sum2 = 0;
  const double n = static_cast<double>(standing.size());
  for (const ResampledFrame& f : standing) {
    double total = 0;
    for (int b = 0; b < kNumBoards; ++b) {
      const auto load = tared_load(cal, b, f.load[b]);
      for (int c = 0; c < kNumCorners; ++c) {
        mean[b][c] += load[c] / n;
        total += load[c];
      }
    }
    sum += total;
    sum2 += total * total;
  }
  cal.weight_n = sum / n;
  cal.force_sd_n = std::sqrt(std::max(0.0, sum2 / n - cal.weight_n * cal.weight_n));
  if (cal.force_sd_n > params.max_force_sd_n) {
    throw CalibrationError("the subject was not still: total force SD " + fmt(cal.force_sd_n) +
                           " N over the standing window exceeds " + fmt(params.max_force_sd_n) +
                           " N");
  }
  cal.mass_kg = cal.weight_n / params.g;

  // which boards carried the subject, and their COPs
  int used = 0, last_used = 0;
  for (int b = 0; b < kNumBoards; ++b) {
    cal.board_load_n[b] = total_load(mean[b]);
    cal.board_used[b] = cal.board_load_n[b] >= params.min_board_load_n;
    if (!cal.board_used[b]) continue;
    ++used;
    last_used = b;
    for (const ResampledFrame& f : standing) {
      if (!f.fresh[b]) {
        throw CalibrationError("board " + std::to_string(b) + " went silent at t = " + fmt(f.t) +
                               " s during the standing window");
      }
    }
    board_cop_world(boards[b], mean[b], &cal.cop_world[b], params.min_board_load_n);
  }
  if (used == 0) {
    throw CalibrationError("no board carried more than " + fmt(params.min_board_load_n) +
                           " N during the standing window");
  }

  // feet: one per board, or both on the single board either side of its COP
  cal.single_board = used == 1;
  if (cal.single_board) {
    const Eigen::Vector3d cop = cal.cop_world[last_used];
    cal.cop_world = {cop, cop};
    // board +x is the board's right: the left foot is on its -x side
    const Eigen::Vector3d half = board_rotation(boards[last_used]) *
                                 Eigen::Vector3d(params.single_board_foot_separation_m / 2, 0, 0);
    cal.foot_world[static_cast<int>(BoardSide::kLeft)] = cop - half;
    cal.foot_world[static_cast<int>(BoardSide::kRight)] = cop + half;
  } else {
    cal.foot_world = cal.cop_world;
  }
  return cal;
}

CameraToWorld calibrate_camera_three_poses(const Eigen::Vector3d& at_origin,
                                           const Eigen::Vector3d& on_x_axis,
                                           const Eigen::Vector3d& in_xy_plane, double x_distance_m,
                                           const CameraCalibrationParams& params) {
  // the three points must be distinct and span a plane
  const Eigen::Vector3d dx = on_x_axis - at_origin;
  const Eigen::Vector3d dp = in_xy_plane - at_origin;
  const double sep = std::min({dx.norm(), dp.norm(), (in_xy_plane - on_x_axis).norm()});
  if (!(sep >= params.min_separation)) {
    throw CalibrationError("camera poses too close together: " + fmt(sep) +
                           " apart, at least " + fmt(params.min_separation) + " needed");
  }
  const Eigen::Vector3d normal = dx.cross(dp);
  const double sin_angle = normal.norm() / (dx.norm() * dp.norm());
  if (!(sin_angle >= std::sin(params.min_angle_rad))) {
    throw CalibrationError("camera poses are collinear: the x-y point is " +
                           fmt(std::asin(std::min(1.0, sin_angle))) +
                           " rad off the x axis, at least " + fmt(params.min_angle_rad) +
                           " rad needed");
  }

  // world axes in camera coordinates: x along dx, z normal to the plane toward +y's side
  const Eigen::Vector3d ex = dx.normalized();
  const Eigen::Vector3d ez = normal.normalized();
  const Eigen::Vector3d ey = ez.cross(ex);
  CameraToWorld out;
  out.rotation.row(0) = ex.transpose();
  out.rotation.row(1) = ey.transpose();
  out.rotation.row(2) = ez.transpose();
  out.scale = x_distance_m > 0 ? x_distance_m / dx.norm() : 1.0;
  out.translation = -out.scale * (out.rotation * at_origin);
  return out;
}

TaredFrame tare_frame(const Calibration& cal, const ResampledFrame& frame) {
  TaredFrame out;
  for (int b = 0; b < kNumBoards; ++b) {
    const std::array<double, kNumCorners> tared = tared_load(cal, b, frame.load[b]);
    for (int c = 0; c < kNumCorners; ++c) out.corners[static_cast<std::size_t>(kNumCorners * b + c)] = tared[c];
    out.fz[b] = total_load(tared);
    out.cop[b] = cal.cop_world[b];
    board_cop_world(cal.boards[b], tared, &out.cop[b]);
  }
  return out;
}

}  // namespace forcecap
