// The evaluation report: one self-contained index.html (inline SVG plots, inline PNG stills) with
// the summary table, per scenario the COM and joint-angle curves true vs reconstructed, the errors
// over time and renders of the worst frames, and sections the caller adds (comparisons, sweeps).
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "app/evaluation.h"
#include "recon/body/kinematics.h"

namespace forcecap::app {

struct ReportOptions {
  // (title, preformatted HTML) sections placed after the summary table, in order.
  std::vector<std::pair<std::string, std::string>> extra_sections;
  std::string title = "forcecap evaluation";
  int stills = 3;            // worst frames (by MPJPE) rendered per scenario; 0 renders none
  int still_width = 300;     // px, one panel of a still
  int still_height = 390;
  double min_still_gap_s = 0.5;  // the worst frames shown lie at least this far apart
  // A clip of the scenario with the largest MPJPE, centred on its worst scored frame, inline
  // (<video>), without shadows; 0 s renders none. Small on purpose: about 3 s of CPU (OSMesa) and
  // some 100 kB in the page. Its codec: the first of clip_codecs that browsers play
  // (browser_video_format in app/video.h: never mp4v) and this OpenCV writes; none: no clip and a
  // warning.
  double clip_seconds = 3;
  double clip_fps = 10;
  int clip_width = 200;      // px, one panel of the clip
  int clip_height = 260;
  std::vector<std::string> clip_codecs = {"avc1", "VP80", "VP90"};
  double max_dt_s = 0.005;       // pose and truth frames further apart are not paired
  // qpos columns plotted true vs reconstructed (the paper's Fig. 6); absent ones are skipped.
  std::vector<std::string> joints = {"q_lhip_y",  "q_rhip_y",      "q_lknee",      "q_rknee",
                                     "q_lumbar_y", "q_lshoulder_y", "q_rshoulder_y"};
};

// What write_report produced, and what it had to leave out (one line per problem).
struct ReportResult {
  std::filesystem::path index;
  int plots = 0;
  int stills = 0;
  int clip_frames = 0;  // frames of the worst scenario's clip (0: none)
  std::vector<std::string> warnings;
};

// Writes dir/index.html (dir created if needed). Scenarios without truth and poses get their
// metrics but no plots or stills; a scenario whose plots or stills fail gets a note in the page
// and a warning in the result. Throws std::runtime_error naming the file when it cannot be written.
ReportResult write_report(const std::filesystem::path& dir,
                          const std::vector<ScenarioEvaluation>& evaluations,
                          const ReportOptions& options);

// Per pose frame paired with a truth record: the quantities the report plots.
struct FrameSeries {
  std::vector<std::size_t> pose_index;
  std::vector<std::size_t> truth_index;
  std::vector<double> t;                 // s
  std::vector<double> com_true[3];       // m
  std::vector<double> com_pose[3];       // m
  std::vector<double> com_err_h_cm;      // |c_xy - ĉ_xy|, cm
  std::vector<double> com_err_v_cm;      // |c_z - ĉ_z|, cm
  std::vector<double> mpjpe_cm;          // mean over the 15 skeleton joints, cm
};

// Pairs each pose with the truth record nearest in time (within max_dt_s, as score_poses does) and
// computes the per-frame series. Throws std::invalid_argument when a qpos has the wrong size.
FrameSeries frame_series(const BodyModel& body, const std::vector<TruthRecord>& truth,
                         const std::vector<PoseRecord>& poses, double max_dt_s);

// Indices of the `count` largest values of error, greatest first, each at least min_gap apart in
// t from every one chosen before it (NaN values are never chosen).
std::vector<std::size_t> worst_frames(const std::vector<double>& error, const std::vector<double>& t,
                                      int count, double min_gap);

// HTML table of metrics_table's rows; a value above its scenario's threshold gets class "over".
std::string metrics_table_html(const std::vector<ScenarioEvaluation>& evaluations);
// HTML table of compare_table's rows; the best value per column gets class "best" and a '*'.
std::string compare_table_html(const std::vector<CompareRow>& rows);
// The three accuracy tables of `forcecap evaluate --tables` side by side: one table with a row
// group per accuracy table (table_names(), those present; a row per method), then per table
// compare_table_html of its scenarios under that table's title.
std::string tables_html(const std::vector<ScenarioEvaluation>& evaluations);

// Standard base64 (RFC 4648, with padding).
std::string base64_encode(const std::vector<unsigned char>& bytes);

}  // namespace forcecap::app
