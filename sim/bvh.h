// BVH reference motions: parsing Biovision hierarchy files, joint maps that name which BVH joint
// drives which humanoid joint group, and retargeting a clip to humanoid qpos frames in forcecap's
// world frame (z up, x forward). Formats, variants and the retargeting method: docs/bvh.md.
#pragma once

#include <algorithm>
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
  double start_s = 0;           // clip time of the first frame in the file (clip_from), s

  int num_frames() const { return static_cast<int>(frames.rows()); }
  // Length, s: (frames - 1) x frame time.
  double duration_s() const { return frame_time * std::max(0, num_frames() - 1); }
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
// The clip from clip time start_s on: the frames from the one nearest start_s (a take that opens
// mid-motion is played from where it settles), as if the file began there: a joint map's
// `reference: frame N` then counts from that frame. start_s 0 gives the clip unchanged. Throws
// std::invalid_argument for a negative start or one that leaves fewer than two frames.
BvhClip clip_from(const BvhClip& clip, double start_s);

// Length units of a BVH file.
enum class BvhUnits { kMetres, kCentimetres, kMillimetres, kInches };

// Metres per file unit.
double metres_per_unit(BvhUnits units);
// Name of the units as written in a joint map: "m", "cm", "mm", "in".
const char* units_name(BvhUnits units);
// Units guessed from a standing height in file units: 0.5..3 metres, 3..100 inches, 100..300
// centimetres, 500..3000 millimetres. Throws BvhError(file, 0, ...) for a height outside them.
BvhUnits detect_units(double rest_height, const std::string& file);

// Which BVH joint drives which humanoid joint group, and how the file's axes lie.
struct JointMapEntry {
  std::string humanoid;         // root, lumbar, thoracic, neck, lshoulder, lelbow, lhip, lknee,
                                // lankle, rshoulder, relbow, rhip, rknee, rankle
  std::string bvh;              // joint name in the BVH hierarchy
  int line = 0;
};

// The pose at which each humanoid segment's twist about its bone is matched to the BVH joint's:
// a frame of the clip (`reference: frame N`, the default frame 0) or the file's own offsets with
// every rotation zero (`reference: rest`, for files whose zero pose is a standing T-pose).
struct BvhReference {
  bool rest = false;
  int frame = 0;                // when !rest
  int line = 0;                 // the map's line, 0 when defaulted
  // "frame N" or "rest"
  std::string describe() const;
};

struct JointMap {
  std::string file;
  std::vector<JointMapEntry> entries;
  int up_axis = 1;                                   // 1: y up, 2: z up
  // The subject's anterior in file axes at the reference pose; absent: from the mapped hips
  // (left hip minus right hip, crossed with up), else +z for y up and -y for z up.
  std::optional<Eigen::Vector3d> forward;
  std::optional<BvhUnits> units;                     // absent: detected from the reference pose
  BvhReference reference;
  int units_line = 0;                                // where units: / forward: were given, or 0
  int forward_line = 0;
  // The entry for a humanoid joint group, or nullptr.
  const JointMapEntry* find(const std::string& humanoid) const;
};

// The humanoid joint groups a joint map may name.
const std::vector<std::string>& humanoid_joint_groups();

// Parses joint-map text (format: docs/bvh.md); `file` names it in errors. Throws BvhError.
JointMap parse_joint_map(const std::string& text, const std::string& file);
// Reads and parses a joint-map file. Throws BvhError.
JointMap load_joint_map(const std::filesystem::path& path);

// The retargeting check's thresholds (docs/bvh.md, "The retargeting check"): the largest angle
// allowed between a humanoid segment and its BVH bone at any output frame when the joint limits
// are ignored (what the map, the reference pose and the humanoid's hinges leave), and with them.
constexpr double kRetargetCheckDeg = 15.0;
constexpr double kRetargetLimitDeg = 30.0;

// The worst angles of one mapped segment against its BVH bone over the clip.
struct SegmentCheck {
  std::string group;            // humanoid joint group, e.g. "lelbow"
  std::string bvh;              // its BVH joint
  double worst_deg = 0;         // the output, joint limits applied
  double time_s = 0;            // clip time of worst_deg
  double free_deg = 0;          // the same retargeting without joint limits
  double free_time_s = 0;
};

// What retarget_bvh decided and measured, for the rig to print (describe()).
struct RetargetInfo {
  Eigen::Vector3d forward = Eigen::Vector3d::Zero();  // the subject's anterior, file axes
  std::string forward_source;   // "map", "hips" or "default"
  std::string reference;        // "frame N" or "rest"
  BvhUnits units = BvhUnits::kMetres;
  bool units_detected = false;
  double scale = 0;             // humanoid metres per file unit of root translation
  double body_ratio = 0;        // humanoid leg over the actor's leg (both metres)
  double actor_height_m = 0;    // joint extent along up at the reference pose
  double actor_hip_height_m = 0;
  std::vector<SegmentCheck> segments;  // every mapped segment, worst first
  // One paragraph: forward and its source, reference, units, scale, height, worst segments.
  std::string describe() const;
};

// Retargets a clip to humanoid qpos frames (root 7 + hinges in Humanoid::joints order) sampled
// every dt_out seconds over the clip's duration, in forcecap's world frame: initial heading +x,
// initial root at x = y = 0, lowest sole point of the whole motion at z = 0. Throws BvhError
// (naming the joint map's line) for a mapped joint missing from the clip, a reference frame
// outside the clip, a reference pose whose size is not a person's, and a retargeting check
// failure (a segment more than kRetargetCheckDeg from its bone without joint limits, or more than
// kRetargetLimitDeg with them: the error names the joints and the clip time); std::invalid_argument for dt_out <= 0 or a humanoid that does not load.
// `info`, when given, receives what was chosen and measured (also when the check throws);
// `check_deg` replaces kRetargetCheckDeg and, doubled, kRetargetLimitDeg (infinity turns the
// check off, for a caller that wants the clamped motion and reads the angles from info).
std::vector<Eigen::VectorXd> retarget_bvh(const BvhClip& clip, const JointMap& map,
                                          const Humanoid& humanoid, double dt_out,
                                          RetargetInfo* info = nullptr,
                                          double check_deg = kRetargetCheckDeg);

}  // namespace forcecap
