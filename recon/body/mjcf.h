// Compiling an MJCF document held in memory: the one route by which forcecap loads MuJoCo models
// (the body model of recon/body/kinematics.h, the rig's scene, the BVH retargeting model).
//
// mj_loadXML keeps the model it parsed last in a process-wide slot (for mj_saveLastXML) and frees
// the previous one on every call, so two threads loading at once race on that slot; `forcecap
// evaluate --jobs N` builds models on N threads. Every load here goes through one mutex. Loading
// is rare (once per session and model), so the lock costs nothing measurable.
#pragma once

#include <string>

#include <mujoco/mujoco.h>

namespace forcecap {

// Compiles `xml` through a one-file virtual file system named `name` (which appears in MuJoCo's
// error messages). Returns the model (free it with mj_deleteModel), or null with MuJoCo's reason in
// *error. Throws std::runtime_error when the in-memory file cannot be created. Thread-safe.
mjModel* compile_mjcf(const std::string& xml, const char* name, std::string* error);

}  // namespace forcecap
