// BVH export of the reconstructed motion (docs/export.md, "BVH"): the humanoid's own skeleton
// (one BVH joint per body, named as the body, offsets from the humanoid built for the session's
// subject) in metres, Y up: BVH X = world x (forward), Y = world z (up), Z = -world y (the
// subject's right). Every joint has the rotation channels `Xrotation Zrotation Yrotation`, the
// humanoid's x, y, z hinges in the order MuJoCo applies them (a y hinge of angle q is a Zrotation
// of -q); the root adds `Xposition Yposition Zposition` first. Frame time: the pose period.
// Every joint's three angles are continuous from frame to frame (continuous_xzy_deg), so that an
// importer that interpolates the channels does not flip a body through a bend past 90 degrees or
// spin it at a turn past 180.
#pragma once

#include <string>

#include <Eigen/Core>

#include "recon/export/export_data.h"

namespace forcecap {

// The fixed rotation from forcecap's world (z up) to the Y-up axes of the BVH, TRC and MOT files:
// v_yup = kYupFromWorld * v_world, i.e. (x, y, z) -> (x, z, -y).
Eigen::Matrix3d yup_from_world();

// Of the triples (a, b, c) (deg) of one rotation Rx(a) Rz(b) Ry(c), the one nearest `previous`
// (sum of squared differences): `angles` or (a + 180, 180 - b, c + 180), each angle moved by a
// multiple of 360. `angles` unchanged when there is no previous frame.
Eigen::Vector3d continuous_xzy_deg(const Eigen::Vector3d& angles, const Eigen::Vector3d* previous);

// The BVH text. Throws ExportError when the poses are not evenly spaced (require_even_clock).
std::string format_bvh(const ExportData& data);

}  // namespace forcecap
