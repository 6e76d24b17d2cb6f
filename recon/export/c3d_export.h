// The session as C3D (docs/export.md, "C3D"): the virtual markers and the reconstructed COM as
// points (mm, forcecap's world frame: z up, x forward), each present board as a type-2 force plate
// with six analog channels Fx Fy Fz Mx My Mz (N, N mm), one analog sample per frame.
//
// Plate frame (C3D's convention, z down): x = the board's right (its x), y = the board's bottom
// (minus its y), z down; corners 1..4 at +x+y, -x+y, -x-y, +x-y of the plate's 511 x 316 mm top
// surface (kBoardPlateSizeX/Y) at its height, in the lab; origin at floor level under the surface
// centre, where the corner load cells stand, so ORIGIN = (0, 0, -53 mm). The channels are the
// force the subject applies to the plate, about that origin: Fz = the sum of the four tared corner
// loads (positive, down), Fx = Fy = 0 (the board has no shear sensors), Mx = sum y_i F_i and
// My = -sum x_i F_i over the corners' plate positions (x_i, y_i, 0), Mz = 0 (not measured).
#pragma once

#include "recon/export/c3d.h"
#include "recon/export/export_data.h"

namespace forcecap {

// When the session's boards were not read (ExportData::boards_missing) the file has the points
// and no force plate or analog channel (FORCE_PLATFORM:USED = 0). Throws ExportError for unevenly
// spaced poses (require_even_clock).
C3dFile make_c3d(const ExportData& data);

}  // namespace forcecap
