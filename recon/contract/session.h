// Session directories: the one file format every source writes and every consumer reads
// (docs/session_format.md). session.json holds the metadata; one CSV per stream.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "recon/contract/file_error.h"
#include "recon/body/humanoid.h"
#include "recon/contract/samples.h"

namespace forcecap {

// The version written. Version 1 (the rig's sessions before issue 13) is still read; a version
// above this one is refused with a message that says to update forcecap.
inline constexpr int kSessionFormatVersion = 2;
inline constexpr int kOldestSessionFormatVersion = 1;

// Error in a session file: names the file, the 1-based line (0 when not line-specific) and why.
class SessionError : public FileError {
 public:
  using FileError::FileError;
};

struct BoardPose {
  double x = 0, y = 0, yaw = 0;  // m, m, rad: the board's centre and heading in the world
};

struct CameraPose {
  Eigen::Vector3d position = Eigen::Vector3d(3.0, 0.0, 1.2);
  Eigen::Vector3d look_at = Eigen::Vector3d(0.0, 0.0, 1.0);
};

// Closed-loop checks of the simulation, written by sim/.
struct PhysicsChecks {
  double newton_residual_pct_bw = 0;  // RMS |sum contact force - m (c'' - g)| / (m g), percent
  double euler_residual_pct = 0;      // RMS Euler residual about the COM, percent of (m g * height)
  bool fell = false;
  bool foot_slid = false;
  std::string failure;                // empty when the run is sound
  double timestep_s = 0;              // the MuJoCo step the run used, s (0: not recorded)
};

// Calibration stances: the subject's pose during the calibration period.
inline constexpr const char* kStanceTpose = "tpose";
inline constexpr const char* kStanceArmsDown = "arms_down";

struct SessionMeta {
  // The version the session was read as (2 for a new one; write_session always writes 2).
  int format_version = kSessionFormatVersion;
  std::string source = "sim";         // sim / live / import
  Subject subject;
  // false when session.json gave no subject mass: reconstruct takes it from the board's calibration
  bool subject_mass_given = true;
  std::array<BoardPose, kNumBoards> boards{};
  // which boards the recording has (one board under both feet, or two); an absent board's pose is
  // unused and not written
  std::array<bool, kNumBoards> board_present{true, true};
  CameraPose camera;
  std::vector<std::string> devices;   // subset of boards, hands, imu, skeleton
  double board_rate_hz = 55, hand_rate_hz = 60, imu_rate_hz = 100, skeleton_rate_hz = 30;
  std::string scenario;
  std::uint64_t seed = 0;
  std::vector<std::string> qpos_names;  // columns of qpos in truth.csv and poses.csv
  PhysicsChecks physics;
  std::string calibration_json = "{}";  // recon's calibration, opaque to the session layer
  // The calibration period in the boards' time (s); unset for the rig's sessions, which calibrate
  // over a fixed window after the first sample (ReconstructOptions).
  std::optional<double> calibration_start_s, calibration_end_s;
  std::string stance = kStanceTpose;  // kStanceTpose or kStanceArmsDown
  std::string notes;                  // free text
  // Findings about the recording kept with it (e.g. a given mass that disagrees with the board's)
  std::vector<std::string> warnings;
  // Simulator-only fields present in session.json (rig sessions); an import writes none of them
  bool has_rig_fields = true;
};

// Non-fatal recoveries the reader applied (e.g. a truncated last line dropped). Each names file and line.
struct SessionWarning {
  std::string file;
  int line = 0;
  std::string reason;
};

struct Session {
  SessionMeta meta;
  std::vector<BoardSample> boards;
  std::vector<HandSample> hands;
  std::vector<ImuSample> imu;
  std::vector<SkeletonSample> skeleton;
  std::vector<TruthRecord> truth;
  std::vector<PoseRecord> poses;
  std::vector<SessionWarning> warnings;
};

// Writes the whole session into dir (created if needed). Every file is formatted (and checked)
// before any is written, so a session that fails the checks changes nothing in dir; the files then
// go in together through replace_files, so a failed write (a full disk) changes nothing either and
// no file is ever half written. Stream files of an earlier session that this one lacks are removed
// after the new files are in. Throws SessionError on a check or I/O failure, naming the file.
void write_session(const std::filesystem::path& dir, const Session& session);

// Replaces path by text: writes PATH.tmp in the same directory, then renames it over path, so a
// reader never sees half a file and a failed write leaves path as it was (the temporary file is
// removed). Throws SessionError naming the file.
void replace_file(const std::filesystem::path& path, const std::string& text);

// Replaces a set of files together: every PATH.tmp is written first, then each is renamed over its
// path. A failed write removes every temporary and leaves all the files as they were; only a
// failed rename (which needs no space: a permission change or a directory removed between the
// two steps) can leave the files renamed before it replaced. Throws SessionError naming the file.
void replace_files(const std::vector<std::pair<std::filesystem::path, std::string>>& files);

// Reads a session directory. Streams whose file is absent are empty (devices says which are
// expected; an expected stream that is missing is an error). Throws SessionError naming file, line
// and reason for malformed input; a truncated last line is dropped and reported in warnings. An
// empty (0-byte) poses.csv, what a writer killed before its first byte leaves, is ignored with a
// warning: poses.csv is the reconstruction's output, which the next reconstruct replaces.
Session read_session(const std::filesystem::path& dir);

// Parses one stream from text (the same rules as read_session; `file` names it in errors).
std::vector<BoardSample> parse_boards_csv(const std::string& text, const std::string& file);

// Append-only writer for a live recording: rows are written as they come and the files are
// flushed at least once a second, so a killed recorder loses at most the last second.
class SessionRecorder {
 public:
  SessionRecorder(const std::filesystem::path& dir, const SessionMeta& meta);
  ~SessionRecorder();
  void add(const BoardSample& s);
  void add(const HandSample& s);
  void add(const ImuSample& s);
  void add(const SkeletonSample& s);
  void add(const TruthRecord& s);
  void add(const PoseRecord& s);
  // Writes out what is buffered when the wall clock has moved on a second since the last write
  // (a live recording whose devices fell silent still reaches the files within the second).
  void flush_if_due();
  // Rewrites session.json (e.g. with physics checks filled in) and flushes every stream.
  void finish(const SessionMeta& meta);
  // Rewrites session.json alone, through replace_file (a live recording's notes as they come, so
  // a killed recorder keeps them). Throws SessionError naming the file.
  void write_meta(const SessionMeta& meta);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The parsers and formatters behind read_session and write_session, one per file, for tools and
// tests that handle a single stream. Parsers follow the same rules as read_session and append
// their recoveries to *warnings when it is given; formatters check what the reader checks (finite,
// increasing timestamps; integer columns in range; qpos widths) and throw SessionError naming
// the row's line. `file` names the file in errors.
std::vector<BoardSample> parse_boards_csv(const std::string& text, const std::string& file,
                                          std::vector<SessionWarning>* warnings);
std::vector<HandSample> parse_hands_csv(const std::string& text, const std::string& file,
                                        std::vector<SessionWarning>* warnings = nullptr);
std::vector<ImuSample> parse_imu_csv(const std::string& text, const std::string& file,
                                     std::vector<SessionWarning>* warnings = nullptr);
std::vector<SkeletonSample> parse_skeleton_csv(const std::string& text, const std::string& file,
                                               std::vector<SessionWarning>* warnings = nullptr);
std::vector<TruthRecord> parse_truth_csv(const std::string& text, const std::string& file,
                                         const std::vector<std::string>& qpos_names,
                                         std::vector<SessionWarning>* warnings = nullptr);
std::vector<PoseRecord> parse_poses_csv(const std::string& text, const std::string& file,
                                        const std::vector<std::string>& qpos_names,
                                        std::vector<SessionWarning>* warnings = nullptr);
SessionMeta parse_session_json(const std::string& text, const std::string& file);

std::string format_boards_csv(const std::vector<BoardSample>& samples, const std::string& file);
std::string format_hands_csv(const std::vector<HandSample>& samples, const std::string& file);
std::string format_imu_csv(const std::vector<ImuSample>& samples, const std::string& file);
std::string format_skeleton_csv(const std::vector<SkeletonSample>& samples,
                                const std::string& file);
std::string format_truth_csv(const std::vector<TruthRecord>& records,
                             const std::vector<std::string>& qpos_names, const std::string& file);
std::string format_poses_csv(const std::vector<PoseRecord>& records,
                             const std::vector<std::string>& qpos_names, const std::string& file);
// Throws SessionError for metadata the reader would reject (unknown source or device, bad qpos
// names, calibration_json that is not JSON).
std::string format_session_json(const SessionMeta& meta);

// The header columns of a stream file ("boards.csv", "hands.csv", "imu.csv", "skeleton.csv",
// "truth.csv", "poses.csv"); truth and poses include the qpos names. Throws std::invalid_argument
// for another name.
std::vector<std::string> session_columns(const std::string& file_name,
                                         const std::vector<std::string>& qpos_names);

}  // namespace forcecap
