// Gathering a reconstructed session for export (recon/export/export_data.h).
#include "recon/export/export_data.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "recon/body/kinematics.h"
#include "recon/momenta/resample.h"
#include "recon/pipeline.h"
#include "recon/reconstruct.h"

namespace forcecap {

namespace {

std::array<std::string, kNumExportMarkers> make_marker_names() {
  std::array<std::string, kNumExportMarkers> out;
  for (int j = 0; j < kNumSkeletonJoints; ++j) {
    std::string n = skeleton_joint_names()[static_cast<std::size_t>(j)];
    for (char& c : n) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    out[static_cast<std::size_t>(j)] = n;
  }
  const char* feet[] = {"LHEEL", "LTOE", "RHEEL", "RTOE"};
  for (int i = 0; i < 4; ++i) out[static_cast<std::size_t>(kNumSkeletonJoints + i)] = feet[i];
  return out;
}

std::array<std::string, kNumExportMarkers> make_marker_sites() {
  std::array<std::string, kNumExportMarkers> out;
  for (int j = 0; j < kNumSkeletonJoints; ++j) {
    out[static_cast<std::size_t>(j)] =
        std::string("kin_") + skeleton_joint_names()[static_cast<std::size_t>(j)];
  }
  const char* feet[] = {"lheel", "ltoe", "rheel", "rtoe"};
  for (int i = 0; i < 4; ++i) out[static_cast<std::size_t>(kNumSkeletonJoints + i)] = feet[i];
  return out;
}

std::string poses_file(const std::string& dir) { return dir + "/poses.csv"; }

// the resampler as the pipeline builds it (recon/pipeline.cc): the default settings at the pose
// rate, with the per-board load limit of the calibrated weight
ResampleParams export_resample_params(double rate_hz, const Calibration& cal) {
  ResampleParams p = PipelineOptions{}.resample;
  p.rate_hz = rate_hz;
  if (cal.weight_n > 0) {
    p.max_board_load_n = std::min(p.max_board_load_n, kMaxBoardLoadWeights * cal.weight_n);
  }
  return p;
}

// the board stream resampled and tared at every pose time, the way the pipeline reads it
void read_boards(const Session& session, ExportData* data) {
  std::vector<BoardSample> boards = session.boards;
  std::stable_sort(boards.begin(), boards.end(),
                   [](const BoardSample& a, const BoardSample& b) { return a.t < b.t; });
  BoardResampler resampler(export_resample_params(1.0 / data->frame_time, data->calibration));
  std::size_t next = 0;
  ResampledFrame frame;
  for (ExportFrame& f : data->frames) {
    while (next < boards.size() && !(boards[next].t > f.pose.t)) resampler.add(boards[next++]);
    resampler.frame(f.pose.t, &frame);
    const TaredFrame tared = tare_frame(data->calibration, frame);
    for (int b = 0; b < kNumBoards; ++b) {
      ExportBoard& out = f.boards[static_cast<std::size_t>(b)];
      for (int c = 0; c < kNumCorners; ++c) {
        out.corners[static_cast<std::size_t>(c)] =
            tared.corners[static_cast<std::size_t>(kNumCorners * b + c)];
      }
      out.fz = tared.fz[static_cast<std::size_t>(b)];
      out.cop = tared.cop[static_cast<std::size_t>(b)];
      Eigen::Vector3d measured;
      out.cop_valid = board_cop_world(data->board_poses[static_cast<std::size_t>(b)], out.corners,
                                      &measured);
    }
  }
}

void check_poses(const Session& session, const std::string& dir, const Humanoid& humanoid) {
  const std::string file = poses_file(dir);
  if (session.poses.empty()) {
    throw ExportError(file, 0, "the session has no reconstructed poses: run forcecap reconstruct first");
  }
  const std::vector<std::string> want = qpos_names(humanoid);
  if (session.meta.qpos_names != want) {
    throw ExportError(file, 1, "the qpos columns (" + std::to_string(session.meta.qpos_names.size()) +
                                   ") are not the forcecap humanoid's (" +
                                   std::to_string(want.size()) +
                                   ": root_x .. q_" + humanoid.joints.back().name + ")");
  }
  for (std::size_t i = 0; i < session.poses.size(); ++i) {
    const PoseRecord& p = session.poses[i];
    const int line = static_cast<int>(i) + 2;
    if (p.qpos.size() != static_cast<Eigen::Index>(want.size())) {
      throw ExportError(file, line, "a pose of " + std::to_string(p.qpos.size()) + " qpos values, expected " +
                                        std::to_string(want.size()));
    }
    if (!p.qpos.allFinite() || !std::isfinite(p.t)) {
      throw ExportError(file, line, "a qpos value or the time is not finite");
    }
    if (p.qpos.segment<4>(3).norm() < 1e-6) throw ExportError(file, line, "a zero root quaternion");
  }
  if (session.poses.size() < 2) throw ExportError(file, 0, "one pose: an export needs at least 2");
}

}  // namespace

const std::array<std::string, kNumExportMarkers>& export_marker_names() {
  static const std::array<std::string, kNumExportMarkers> names = make_marker_names();
  return names;
}

const std::array<std::string, kNumExportMarkers>& export_marker_sites() {
  static const std::array<std::string, kNumExportMarkers> sites = make_marker_sites();
  return sites;
}

ExportData gather_export(const Session& session, const std::string& session_dir) {
  ExportData data;
  data.session = session_dir;
  try {
    data.humanoid = make_humanoid(session.meta.subject);
  } catch (const std::invalid_argument& e) {
    throw ExportError(session_dir + "/session.json", 0, e.what());
  }
  check_poses(session, session_dir, data.humanoid);
  data.qpos_names = session.meta.qpos_names;
  data.board_present = session.meta.board_present;
  data.board_poses = session.meta.boards;

  std::vector<double> dt;
  for (std::size_t i = 1; i < session.poses.size(); ++i) dt.push_back(session.poses[i].t - session.poses[i - 1].t);
  std::vector<double> sorted = dt;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
  data.frame_time = sorted[sorted.size() / 2];
  data.evenly_spaced = std::all_of(dt.begin(), dt.end(), [&](double d) {
    return std::abs(d - data.frame_time) <= 0.01 * data.frame_time;
  });

  try {
    data.calibration = calibrate_session(session, ReconstructOptions{});
  } catch (const std::exception& e) {
    data.boards_missing = std::string("the boards give no calibration: ") + e.what();
  }

  const BodyModel body(data.humanoid);
  BodyData state(body);
  std::array<int, kNumExportMarkers> sites{};
  for (int m = 0; m < kNumExportMarkers; ++m) {
    sites[static_cast<std::size_t>(m)] = body.site(export_marker_sites()[static_cast<std::size_t>(m)].c_str());
  }
  data.frames.resize(session.poses.size());
  for (std::size_t i = 0; i < session.poses.size(); ++i) {
    ExportFrame& f = data.frames[i];
    f.pose = session.poses[i];
    set_state(body, state, f.pose.qpos);
    for (int m = 0; m < kNumExportMarkers; ++m) {
      f.markers[static_cast<std::size_t>(m)] = site_position(body, state, sites[static_cast<std::size_t>(m)]);
    }
  }
  if (data.boards_missing.empty()) read_boards(session, &data);
  return data;
}

void require_boards(const ExportData& data, const std::string& format) {
  if (data.boards_missing.empty()) return;
  throw ExportError(data.session + "/boards.csv", 0,
                    format + " needs the boards' forces, and " + data.boards_missing +
                        " (BVH and TRC need only the poses)");
}

void require_even_clock(const ExportData& data, const std::string& format) {
  if (data.evenly_spaced) return;
  for (std::size_t i = 1; i < data.frames.size(); ++i) {
    const double d = data.frames[i].pose.t - data.frames[i - 1].pose.t;
    if (std::abs(d - data.frame_time) > 0.01 * data.frame_time) {
      throw ExportError(data.session + "/poses.csv", static_cast<int>(i) + 2,
                        format + " needs evenly spaced poses: this one follows the previous by " +
                            std::to_string(d) + " s, the median spacing is " +
                            std::to_string(data.frame_time) + " s");
    }
  }
}

}  // namespace forcecap
