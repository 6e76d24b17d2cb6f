// BVH reference motions: parsing Biovision hierarchy files, joint maps that name which BVH joint
// drives which humanoid joint group, and retargeting a clip to humanoid qpos frames in forcecap's
// world frame (z up, x forward). Formats, variants and the retargeting method: docs/bvh.md.
#pragma once

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "recon/contract/file_error.h"
#include "recon/body/humanoid.h"

namespace forcecap {

// A malformed BVH or joint-map file, or a joint map that does not fit its clip.
// what() is "FILE:LINE: REASON".
class BvhError : public FileError {
 public:
  using FileError::FileError;
};

// One BVH channel: a translation along or a rotation about a local axis.
enum class BvhChannel { kXposition, kYposition, kZposition, kXrotation, kYrotation, kZrotation };

// One joint of the hierarchy; End Site blocks are joints with end_site set and no channels.
struct BvhJoint {
  std::string name;             // End Sites are named "<parent>/End"
  int parent = -1;              // index into BvhClip::joints, -1 for the root
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // from the parent, file units
  std::vector<BvhChannel> channels;  // in file order
  int first_channel = 0;        // column of channels[0] in BvhClip::frames
  bool end_site = false;
  int line = 0;                 // where the joint was declared
};

// A parsed clip. Joints are in file order, so a parent always precedes its children.
struct BvhClip {
  std::string file;
  std::vector<BvhJoint> joints;
  double frame_time = 0;        // s
  Eigen::MatrixXd frames;       // one row per frame, one column per channel (degrees, file units)

  int num_frames() const { return static_cast<int>(frames.rows()); }
  int num_channels() const { return static_cast<int>(frames.cols()); }
  // Index of the joint with this name, or -1.
  int find_joint(const std::string& name) const;
  // The joint's rotation relative to its parent at a frame (channel order applied as written).
  Eigen::Quaterniond local_rotation(int frame, int joint) const;
  // The joint's translation from its parent at a frame: the offset, with every axis that has a
  // position channel replaced by that channel's value.
  Eigen::Vector3d local_translation(int frame, int joint) const;
  // Forward kinematics in file coordinates and units: global pose of every joint at a frame,
  // or of the rest pose (offsets only, no rotation) when frame is -1.
  std::vector<Eigen::Isometry3d> global_poses(int frame) const;
  // Extent of the rest pose along the file's up axis (1 = y, 2 = z), file units.
  double rest_height(int up_axis) const;
};

// Parses BVH text; `file` names it in errors. Throws BvhError with the offending line.
BvhClip parse_bvh(const std::string& text, const std::string& file);
// Reads and parses a BVH file. Throws BvhError (line 0 when the file cannot be read).
BvhClip load_bvh(const std::filesystem::path& path);

// Length units of a BVH file.
enum class BvhUnits { kMetres, kCentimetres, kInches };

// Metres per file unit.
double metres_per_unit(BvhUnits units);
// Units guessed from a rest-pose height in file units: 0.5..3 metres, 3..100 inches, 100..300
// centimetres. Throws BvhError(file, 0, ...) for a height outside all three ranges.
BvhUnits detect_units(double rest_height, const std::string& file);

// Which BVH joint drives which humanoid joint group, and how the file's axes lie.
struct JointMapEntry {
  std::string humanoid;         // root, lumbar, thoracic, neck, lshoulder, lelbow, lhip, lknee,
                                // lankle, rshoulder, relbow, rhip, rknee, rankle
  std::string bvh;              // joint name in the BVH hierarchy
  int line = 0;
};

struct JointMap {
  std::string file;
  std::vector<JointMapEntry> entries;
  int up_axis = 1;                                   // 1: y up, 2: z up
  // The subject's anterior in file axes; absent: from the mapped hips (left hip minus right hip,
  // crossed with up), else +z for y up and -y for z up.
  std::optional<Eigen::Vector3d> forward;
  std::optional<BvhUnits> units;                     // absent: detected from the skeleton
  // The entry for a humanoid joint group, or nullptr.
  const JointMapEntry* find(const std::string& humanoid) const;
};

// The humanoid joint groups a joint map may name.
const std::vector<std::string>& humanoid_joint_groups();

// Parses joint-map text (format: docs/bvh.md); `file` names it in errors. Throws BvhError.
JointMap parse_joint_map(const std::string& text, const std::string& file);
// Reads and parses a joint-map file. Throws BvhError.
JointMap load_joint_map(const std::filesystem::path& path);

// Retargets a clip to humanoid qpos frames (root 7 + hinges in Humanoid::joints order) sampled
// every dt_out seconds over the clip's duration, in forcecap's world frame: initial heading +x,
// initial root at x = y = 0, lowest sole point of the whole motion at z = 0. Throws BvhError
// (naming the joint map's line) for a mapped joint missing from the clip, std::invalid_argument
// for dt_out <= 0 or a humanoid that does not load.
std::vector<Eigen::VectorXd> retarget_bvh(const BvhClip& clip, const JointMap& map,
                                          const Humanoid& humanoid, double dt_out);

}  // namespace forcecap
