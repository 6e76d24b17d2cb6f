// The session as C3D (recon/export/c3d_export.h).
#include "recon/export/c3d_export.h"

#include "recon/contract/board_geometry.h"

namespace forcecap {

namespace {

constexpr double kMm = 1000.0;

// the plate frame's x, y of a board-frame point: x the board's x, y minus the board's y
Eigen::Vector2d plate_xy(const Eigen::Vector2d& board) { return Eigen::Vector2d(board.x(), -board.y()); }

C3dForcePlate plate_of(const BoardPose& pose, int first_channel) {
  C3dForcePlate p;
  const double hx = 0.5 * kBoardPlateSizeX, hy = 0.5 * kBoardPlateSizeY;
  // quadrants of the plate frame +x+y, -x+y, -x-y, +x-y; plate y = -board y
  const double qx[4] = {1, -1, -1, 1};
  const double qy[4] = {1, 1, -1, -1};
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d board(qx[k] * hx, -qy[k] * hy, kBoardSurfaceHeight);
    p.corners[static_cast<std::size_t>(k)] = kMm * board_to_world(pose, board);
  }
  p.origin = Eigen::Vector3d(0, 0, -kMm * kBoardSurfaceHeight);
  for (int i = 0; i < 6; ++i) p.channel[static_cast<std::size_t>(i)] = first_channel + i;
  return p;
}

// Fx Fy Fz Mx My Mz of one board (N, N mm) in the plate frame, about its origin
std::array<float, 6> plate_channels(const ExportBoard& b) {
  double mx = 0, my = 0;
  for (int c = 0; c < kNumCorners; ++c) {
    const Eigen::Vector2d xy = kMm * plate_xy(corner_position(c));
    mx += xy.y() * b.corners[static_cast<std::size_t>(c)];
    my -= xy.x() * b.corners[static_cast<std::size_t>(c)];
  }
  return {0.0f, 0.0f, static_cast<float>(b.fz), static_cast<float>(mx), static_cast<float>(my), 0.0f};
}

}  // namespace

C3dFile make_c3d(const ExportData& data) {
  require_even_clock(data, "C3D");
  C3dFile c;
  c.point_rate = 1.0 / data.frame_time;
  c.point_units = "mm";
  for (const std::string& m : export_marker_names()) c.point_labels.push_back(m);
  c.point_labels.push_back("COM");
  std::vector<int> boards;
  // no force plates when the boards were not read: the markers alone (FORCE_PLATFORM:USED = 0)
  for (int b = 0; b < kNumBoards && data.boards_missing.empty(); ++b)
    if (data.board_present[static_cast<std::size_t>(b)]) boards.push_back(b);
  const char* names[6] = {"FX", "FY", "FZ", "MX", "MY", "MZ"};
  const char* units[6] = {"N", "N", "N", "Nmm", "Nmm", "Nmm"};
  for (std::size_t p = 0; p < boards.size(); ++p) {
    c.plates.push_back(plate_of(data.board_poses[static_cast<std::size_t>(boards[p])],
                                static_cast<int>(6 * p + 1)));
    for (int i = 0; i < 6; ++i) {
      c.analog_labels.push_back(std::string(names[i]) + std::to_string(p + 1));
      c.analog_units.push_back(units[i]);
    }
  }
  for (const ExportFrame& f : data.frames) {
    std::vector<Eigen::Vector3f> points;
    for (const Eigen::Vector3d& m : f.markers) points.push_back((kMm * m).cast<float>());
    points.push_back((kMm * f.pose.com).cast<float>());
    c.points.push_back(std::move(points));
    std::vector<float> analog;
    for (const int b : boards) {
      const std::array<float, 6> ch = plate_channels(f.boards[static_cast<std::size_t>(b)]);
      analog.insert(analog.end(), ch.begin(), ch.end());
    }
    c.analog.push_back(std::move(analog));
  }
  return c;
}

}  // namespace forcecap
