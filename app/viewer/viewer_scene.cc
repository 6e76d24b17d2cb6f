#include "app/viewer/viewer_scene.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <mujoco/mujoco.h>

#include "app/balance.h"
#include "app/video.h"
#include "recon/contract/board_geometry.h"

namespace forcecap::app {

namespace {


ViewerMarker sphere(ViewerMarker::Kind kind, const Eigen::Vector3d& at, double radius,
                    const std::array<float, 4>& rgba, int side = -1) {
  ViewerMarker m{kind};
  m.side = side;
  m.type = mjGEOM_SPHERE;
  m.from = at;
  m.to = at;
  m.size = radius;
  m.rgba = rgba;
  return m;
}

ViewerMarker connector(ViewerMarker::Kind kind, int type, const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                       double width, const std::array<float, 4>& rgba, int side) {
  ViewerMarker m{kind};
  m.side = side;
  m.type = type;
  m.from = from;
  m.to = to;
  m.size = width;
  m.rgba = rgba;
  return m;
}

// the sensor rectangle of a board (its four load cells), just above the plate
void board_outline(const BoardPose& pose, int side, std::vector<ViewerMarker>& out) {
  // corners in order around the rectangle: TR, BR, BL, TL
  constexpr std::array<int, 4> ring = {kTR, kBR, kBL, kTL};
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d a = corner_position(ring[i]);
    const Eigen::Vector2d b = corner_position(ring[(i + 1) % 4]);
    const double z = kBoardSurfaceHeight + 0.002;
    out.push_back(connector(ViewerMarker::Kind::kBoardOutline, mjGEOM_CAPSULE,
                            board_to_world(pose, Eigen::Vector3d(a.x(), a.y(), z)),
                            board_to_world(pose, Eigen::Vector3d(b.x(), b.y(), z)), 0.004,
                            kBoardOutlineColour, side));
  }
}

}  // namespace

ViewerData viewer_data(const Session& session) {
  ViewerData data;
  data.meta = session.meta;
  data.poses = session.poses;
  data.truth = session.truth;
  if (!session.boards.empty()) {
    try {
      const BalanceCalibration c = balance_calibration(session, "session.json");
      data.calibration = c.cal;
      data.calibrated = c.calibrated;
    } catch (const std::exception&) {
      data.calibrated = false;  // the loads are drawn as read
    }
  }
  for (const BoardSample& s : session.boards) {
    if (s.board < 0 || s.board >= kNumBoards) continue;
    BoardSample tared = s;
    if (data.calibrated) tared.load = tared_load(data.calibration, s.board, s.load);
    data.boards[static_cast<std::size_t>(s.board)].push_back(tared);
  }
  return data;
}

std::array<double, kNumCorners> board_loads_at(const std::vector<BoardSample>& samples, double t) {
  std::array<double, kNumCorners> out{};
  if (samples.empty()) return out;
  if (t <= samples.front().t) return samples.front().load;
  if (t >= samples.back().t) return samples.back().load;
  const auto after = std::upper_bound(samples.begin(), samples.end(), t,
                                      [](double v, const BoardSample& s) { return v < s.t; });
  const BoardSample& b = *after;
  const BoardSample& a = *(after - 1);
  const double w = b.t > a.t ? (t - a.t) / (b.t - a.t) : 0;
  for (int c = 0; c < kNumCorners; ++c) out[c] = (1 - w) * a.load[c] + w * b.load[c];
  return out;
}

std::size_t viewer_frame_at(const ViewerData& data, double t) {
  return data.poses.empty() ? nearest_record(data.truth, t) : nearest_record(data.poses, t);
}

std::vector<std::string> pose_flag_names(std::uint32_t flags) {
  static const std::array<std::pair<std::uint32_t, const char*>, 7> names = {{
      {kPoseNoLeftBoard, "no_left_board"},
      {kPoseNoRightBoard, "no_right_board"},
      {kPoseNoHands, "no_hands"},
      {kPoseBadSample, "bad_sample"},
      {kPoseNotCalibrated, "not_calibrated"},
      {kPoseOffBoards, "off_boards"},
      {kPoseBoardGap, "board_gap"},
  }};
  std::vector<std::string> out;
  std::uint32_t known = 0;
  for (const auto& [bit, name] : names) {
    known |= bit;
    if (flags & bit) out.emplace_back(name);
  }
  for (int b = 0; b < 32; ++b) {
    const std::uint32_t bit = 1u << b;
    if ((flags & bit) && !(known & bit)) out.push_back("bit_" + std::to_string(b));
  }
  return out;
}

ViewerFrame build_viewer_frame(const ViewerData& data, std::size_t k, const ViewerOptions& options) {
  if (k >= data.frame_count()) {
    throw std::out_of_range("viewer: frame " + std::to_string(k) + " of " + std::to_string(data.frame_count()));
  }
  ViewerFrame f;
  f.index = k;
  f.t = data.frame_time(k);
  const TruthRecord* truth = data.truth.empty() ? nullptr : &data.truth[nearest_record(data.truth, f.t)];
  if (!data.poses.empty()) {
    const PoseRecord& p = data.poses[k];
    f.pose = &p.qpos;
    f.flags = p.flags;
    f.com_pose = p.com;
  }
  if (truth) {
    f.com_truth = truth->com;
    if (options.show_truth) f.truth = &truth->qpos;
  }
  f.flag_names = pose_flag_names(f.flags);

  // COM (the reconstruction's, else the truth's) and its ground projection; the true COM too
  if (options.show_markers) {
    const std::optional<Eigen::Vector3d>& com = f.com_pose ? f.com_pose : f.com_truth;
    if (com) {
      f.markers.push_back(sphere(ViewerMarker::Kind::kCom, *com, 0.035, f.com_pose ? kComColour : kTrueComColour));
      // projected onto the support plane: the boards' top surface where the person stands on
      // boards (on the floor, 5 cm lower, the dot would sit inside a board and not be seen)
      bool on_boards = false;
      for (int b = 0; b < kNumBoards; ++b) on_boards = on_boards || data.meta.board_present[b];
      const double support_z = on_boards ? kBoardSurfaceHeight + 0.004 : 0.003;
      const Eigen::Vector3d ground(com->x(), com->y(), support_z);
      f.markers.push_back(sphere(ViewerMarker::Kind::kComGround, ground, 0.02, f.com_pose ? kComColour : kTrueComColour));
      f.markers.push_back(connector(ViewerMarker::Kind::kComGround, mjGEOM_CAPSULE, *com, ground, 0.003,
                                    {0.4f, 0.4f, 0.4f, 0.6f}, -1));
    }
    if (f.com_pose && f.com_truth && options.show_truth) {
      f.markers.push_back(sphere(ViewerMarker::Kind::kCom, *f.com_truth, 0.03, kTrueComColour));
    }
  }

  // each board: tared loads at the frame's time, its COP and vertical reaction
  for (int b = 0; b < kNumBoards; ++b) {
    if (!data.meta.board_present[b]) continue;
    const std::array<double, kNumCorners> load = board_loads_at(data.boards[b], f.t);
    for (int c = 0; c < kNumCorners; ++c) f.corner_loads[b * kNumCorners + c] = load[c];
    f.board_load[b] = total_load(load);
    if (options.show_boards) board_outline(data.meta.boards[b], b, f.markers);
    Eigen::Vector3d cop;
    if (!data.boards[b].empty() && board_cop_world(data.meta.boards[b], load, &cop, options.min_board_load_n)) {
      f.cop[b] = cop;
      if (options.show_markers) {
        f.markers.push_back(sphere(ViewerMarker::Kind::kCop, cop, 0.018, kCopColour, b));
        const double length = f.board_load[b] / options.newtons_per_m;
        f.markers.push_back(connector(ViewerMarker::Kind::kReaction, mjGEOM_ARROW, cop,
                                      cop + Eigen::Vector3d(0, 0, length), 0.012, kReactionColour, b));
      }
    }
  }
  return f;
}

}  // namespace forcecap::app
