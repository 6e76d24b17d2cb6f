// What the viewer (forcecap view) draws at one frame, as plain data: which bodies, which markers
// where, which flags, which plot values. A pure function of (session data, frame index, options),
// so it is tested without a window; app/viewer/viewer.h turns it into MuJoCo geoms and pixels.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "recon/contract/session.h"
#include "recon/momenta/calibration.h"

namespace forcecap::app {

// The session as the viewer reads it. Frames are the poses when there are any (the truth nearest
// in time goes with each), else the truth frames. A live caller appends to poses, truth and
// boards as they come (times increasing) between drawn frames.
struct ViewerData {
  SessionMeta meta;
  std::vector<PoseRecord> poses;
  std::vector<TruthRecord> truth;
  // per board, its samples in time order, corner loads tared by the calibration
  std::array<std::vector<BoardSample>, kNumBoards> boards;
  Calibration calibration;
  bool calibrated = false;  // calibration holds the session's tare (else loads are drawn as read)
  // a live feed's end, drawn in the window once the feed has ended: "the live session ended", or
  // "the live session stopped: " and the error that stopped it ("" while it runs, and for a
  // recorded session)
  std::string ended_note;

  std::size_t frame_count() const { return poses.empty() ? truth.size() : poses.size(); }
  double frame_time(std::size_t k) const { return poses.empty() ? truth[k].t : poses[k].t; }
};

// Reads a session for the viewer: the board stream is split per board and tared with the
// session's calibration (calibration_json, or the calibration period's as `forcecap balance`
// finds it; loads as read when neither works). Throws what read_session throws.
ViewerData viewer_data(const Session& session);

struct ViewerOptions {
  bool show_truth = true;      // the ghost, when the session has truth
  bool show_markers = true;    // COM, COP, forces
  bool show_boards = true;     // board outlines
  double newtons_per_m = 1000; // length of the reaction arrows: 1 m per this many newtons
  double min_board_load_n = 20;  // a board under this carries no COP or arrow
};

// One marker: a sphere at `from` (to unused), or a connector (capsule, arrow) from `from` to `to`.
struct ViewerMarker {
  enum class Kind { kCom, kComGround, kCop, kReaction, kBoardOutline };
  Kind kind;
  int side = -1;  // board side for kCop, kReaction, kBoardOutline; -1 otherwise
  int type = 0;   // mjtGeom: mjGEOM_SPHERE, mjGEOM_CAPSULE or mjGEOM_ARROW
  Eigen::Vector3d from = Eigen::Vector3d::Zero();
  Eigen::Vector3d to = Eigen::Vector3d::Zero();
  double size = 0;  // m: sphere radius or connector width
  std::array<float, 4> rgba{};
};

// Colours: the reconstructed body (app/render.h kPoseTint), the ghost truth, markers.
inline constexpr std::array<double, 4> kGhostTint = {0.55, 0.6, 0.75, 0.3};
inline constexpr std::array<float, 4> kComColour = {0.85f, 0.1f, 0.1f, 1};
inline constexpr std::array<float, 4> kTrueComColour = {0.2f, 0.3f, 0.9f, 1};
inline constexpr std::array<float, 4> kCopColour = {0.1f, 0.65f, 0.2f, 1};
inline constexpr std::array<float, 4> kReactionColour = {0.1f, 0.75f, 0.3f, 0.9f};
inline constexpr std::array<float, 4> kBoardOutlineColour = {0.15f, 0.15f, 0.15f, 1};

struct ViewerFrame {
  std::size_t index = 0;
  double t = 0;  // s
  const Eigen::VectorXd* pose = nullptr;   // the reconstructed body, when the session has poses
  const Eigen::VectorXd* truth = nullptr;  // the ghost, when shown and the session has truth
  std::vector<ViewerMarker> markers;
  std::uint32_t flags = kPoseOk;
  std::vector<std::string> flag_names;  // one per set bit (pose_flag_names)
  // plot values: COMs (m) and the eight tared corner loads (N, left TR BR TL BL, then right)
  std::optional<Eigen::Vector3d> com_pose, com_truth;
  std::array<double, kNumBoards * kNumCorners> corner_loads{};
  std::array<double, kNumBoards> board_load{};  // N
  std::array<std::optional<Eigen::Vector3d>, kNumBoards> cop;  // world, m
};

// The scene at frame k. Throws std::out_of_range when k is past the last frame.
ViewerFrame build_viewer_frame(const ViewerData& data, std::size_t k, const ViewerOptions& options);

// The frame nearest to time t (0 when there are none).
std::size_t viewer_frame_at(const ViewerData& data, double t);

// Names of the set bits of a poses.csv flags value ("no_left_board", ...; "bit_N" for unknown ones).
std::vector<std::string> pose_flag_names(std::uint32_t flags);

// Tared corner loads of one board at time t, linearly interpolated between the samples around t
// (held before the first and after the last); all zero when the board has no samples.
std::array<double, kNumCorners> board_loads_at(const std::vector<BoardSample>& samples, double t);

}  // namespace forcecap::app
