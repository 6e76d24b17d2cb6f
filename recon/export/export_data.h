// What every export format writes, gathered once from a reconstructed session: the humanoid built
// for the session's subject, the reconstructed poses (poses.csv), the boards read the way the
// pipeline reads them (the same resampler and tare at the pose times) and the virtual markers.
// Formats: recon/export/bvh_export.h, motion_csv.h, opensim.h, c3d.h; docs/export.md.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "recon/body/humanoid.h"
#include "recon/contract/file_error.h"
#include "recon/contract/samples.h"
#include "recon/contract/session.h"
#include "recon/momenta/calibration.h"

namespace forcecap {

// A session that cannot be exported: names the file (and line when one is at fault) and why.
class ExportError : public FileError {
 public:
  using FileError::FileError;
};

// The virtual marker set (docs/export.md): the 15 skeleton joint centres (kin_ sites, in
// recon/contract/samples.h order, named as skeleton_joint_names() in upper case) and the heel and
// toe of each foot at sole level (LHEEL LTOE RHEEL RTOE).
inline constexpr int kNumExportMarkers = kNumSkeletonJoints + 4;
const std::array<std::string, kNumExportMarkers>& export_marker_names();
// The humanoid site of each marker, in export_marker_names() order.
const std::array<std::string, kNumExportMarkers>& export_marker_sites();

// One board at one pose time, read through the calibration.
struct ExportBoard {
  std::array<double, kNumCorners> corners{};  // tared corner loads, N, order TR BR TL BL
  double fz = 0;                              // their sum, N (the vertical force on the board)
  Eigen::Vector3d cop = Eigen::Vector3d::Zero();  // world, m, z = board surface
  // the board carried at least 1 N, so cop is measured; otherwise cop is the calibrated T-pose COP
  bool cop_valid = false;
};

struct ExportFrame {
  PoseRecord pose;
  std::array<ExportBoard, kNumBoards> boards{};
  std::array<Eigen::Vector3d, kNumExportMarkers> markers{};  // world, m
};

struct ExportData {
  std::string session;          // the session directory, for messages and file headers
  Humanoid humanoid;
  std::vector<std::string> qpos_names;
  Calibration calibration;
  std::array<bool, kNumBoards> board_present{};
  std::array<BoardPose, kNumBoards> board_poses{};
  std::vector<ExportFrame> frames;
  // the pose period, s: the median spacing of the pose times
  double frame_time = 0;
  // every spacing within 1 % of frame_time (BVH, TRC and C3D need an even clock)
  bool evenly_spaced = false;
  // empty when the boards were read (calibration and ExportFrame::boards); otherwise why not (no
  // board samples, or no calibration from them; the file is the session's boards.csv). BVH and TRC need only the
  // poses; the CSV and the .mot refuse (require_boards); the C3D has no force plates then.
  std::string boards_missing;
};

// Gathers a read session. Throws ExportError naming the session's file for: no poses ("run
// forcecap reconstruct first"), qpos columns that are not the humanoid's of the session's subject
// (poses.csv, naming the count), a non-finite qpos value (poses.csv and the row's line) and fewer
// than 2 poses. Boards that are absent or give no calibration are not an error here: they leave
// boards_missing set (ReconstructError's reason) and every frame's boards zero.
ExportData gather_export(const Session& session, const std::string& session_dir);

// Throws ExportError (boards.csv, with boards_missing's reason) when the boards were not read;
// `format` names the format that needs them.
void require_boards(const ExportData& data, const std::string& format);

// Throws ExportError (poses.csv) unless the poses are evenly spaced; `format` names the format.
void require_even_clock(const ExportData& data, const std::string& format);

}  // namespace forcecap
