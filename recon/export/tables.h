// The text-table exports (docs/export.md): forcecap's motion CSV and OpenSim's .mot (ground
// reaction forces) and .trc (virtual markers). The OpenSim files are Y up: (x, y, z) of
// forcecap's world -> (x, z, -y) (yup_from_world in recon/export/bvh_export.h).
#pragma once

#include <string>

#include "recon/export/export_data.h"

namespace forcecap {

// forcecap's motion CSV: one row per pose; columns (SI units, forcecap's world frame, z up)
//   t, com_x com_y com_z, p_x p_y p_z, l_x l_y l_z, then per foot (l, r):
//   lfoot_fz, lfoot_cop_x lfoot_cop_y lfoot_cop_z, rfoot_fz, rfoot_cop_x ..., then lcontact,
//   rcontact, flags. A foot's values are its board's (the left board's for the left foot): the
//   vertical force in N and the COP in m; the COP is "nan" where the board carries under 1 N.
// Throws ExportError when the session's boards were not read (require_boards).
std::string format_motion_csv(const ExportData& data);
// The header row of format_motion_csv.
std::string motion_csv_header();

// OpenSim .mot of the ground reaction forces, for ExternalLoads: header `NAME`, `version=1`,
// `nRows=`, `nColumns=`, `inDegrees=no`, `endheader`; columns time, then the right foot's
// ground_force_vx vy vz px py pz, the left foot's 1_ground_force_vx .. pz, then the torques
// ground_torque_x y z and 1_ground_torque_x y z (OpenSim's example gait data layout). Force on the
// body in N, point in m, torque in N m. A vertical-only board measures no shear: vx = vz = 0, and
// with the force at its own COP the torque about the point is zero except for the free moment about
// the vertical, which the board cannot measure either: written 0 (docs/export.md). `name` is the
// first header line (the file name). Throws ExportError when the boards were not read.
std::string format_mot(const ExportData& data, const std::string& name);

// OpenSim .trc of the virtual markers (export_marker_names()), in mm: `PathFileType 4 (X/Y/Z)
// NAME`, the DataRate CameraRate NumFrames NumMarkers Units OrigDataRate OrigDataStartFrame
// OrigNumFrames line and its values, `Frame# Time` with the marker names, the X1 Y1 Z1 ... line,
// a blank line, then one row per pose (Frame# from 1, Time the pose time). Throws ExportError for
// unevenly spaced poses.
std::string format_trc(const ExportData& data, const std::string& name);

}  // namespace forcecap
