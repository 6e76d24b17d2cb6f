#include "recon/momenta/feet.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "recon/contract/board_geometry.h"

namespace forcecap {

Eigen::Vector3d foot_forward_on_board(const BoardPose& pose) {
  // the board axis with the largest world +x component
  const Eigen::Matrix3d r = board_rotation(pose);
  Eigen::Vector3d best = r.col(0);
  for (int axis = 0; axis < 2; ++axis) {
    for (const double sign : {1.0, -1.0}) {
      const Eigen::Vector3d d = sign * r.col(axis);
      if (d.x() > best.x()) best = d;
    }
  }
  best.z() = 0;
  return best.normalized();
}

FeetModel::FeetModel(const FeetParams& params, const Calibration& cal) : params_(params), cal_(cal) {
  if (!(params_.dt > 0) || !(params_.land_blend_s > 0) || !(params_.lift_min_s >= 0)) {
    throw std::invalid_argument("Feet: dt and land_blend_s must be positive, lift_min_s >= 0");
  }
  lift_frames_ = static_cast<int>(std::lround(params_.lift_min_s / params_.dt));
  blend_total_ = std::max(1, static_cast<int>(std::lround(params_.land_blend_s / params_.dt)));
  for (int b = 0; b < kNumBoards; ++b) {
    offset_[b] = cal_.foot_world[b] - cal_.cop_world[b];
    const int board = cal_.single_board ? (cal_.board_used[0] ? 0 : 1) : b;
    forward_[b] = foot_forward_on_board(cal_.boards[board]);
  }
}

void FeetModel::set_targets(FeetData& d, int b, const Eigen::Vector3d& pos) const {
  FootState& f = d.foot[b];
  f.pos = pos;
  f.heel = pos - forward_[b] * (params_.foot_length_m / 2);
  f.toe = pos + forward_[b] * (params_.foot_length_m / 2);
}

void FeetModel::reset(FeetData& d) const {
  d = FeetData{};
  for (int b = 0; b < kNumBoards; ++b) {
    d.foot[b].target = cal_.foot_world[b];
    set_targets(d, b, cal_.foot_world[b]);
  }
}

void FeetModel::step(FeetData& d, const FeetInput& in) const {
  // one board under both feet: nothing tells the feet apart, they stay put
  if (cal_.single_board) return;

  for (int b = 0; b < kNumBoards; ++b) {
    FootState& f = d.foot[b];
    const bool low = !(in.fz[b] >= params_.lift_threshold_n);
    f.low_frames = low ? f.low_frames + 1 : 0;

    switch (f.phase) {
      case FootPhase::kStance:
      case FootPhase::kLanding:
        // a long enough period of zero load lifts the foot from wherever it is
        if (f.low_frames > lift_frames_) {
          const Eigen::Vector3d ground = f.phase == FootPhase::kStance ? f.pos : f.target;
          f.phase = FootPhase::kLifted;
          f.contact = false;
          set_targets(d, b, ground + Eigen::Vector3d(0, 0, params_.lift_height_m));
          break;
        }
        if (f.phase == FootPhase::kLanding) {
          // follow the COP while it settles; smoothstep (or the paper's linear) blend from the
          // lifted target
          if (!low) f.target = in.cop[b] + offset_[b];
          ++f.blend_frames;
          const double s = std::min(1.0, static_cast<double>(f.blend_frames) / blend_total_);
          const double w = params_.smoothstep_landing ? s * s * (3 - 2 * s) : s;
          set_targets(d, b, f.blend_from + w * (f.target - f.blend_from));
          if (f.blend_frames >= blend_total_) f.phase = FootPhase::kStance;
        }
        break;
      case FootPhase::kLifted:
        // landing: the board carries the foot again
        if (in.fz[b] >= params_.land_threshold_n) {
          f.phase = FootPhase::kLanding;
          f.contact = true;
          f.blend_from = f.pos;
          f.blend_frames = 0;
          f.target = in.cop[b] + offset_[b];
        }
        break;
    }
  }
}

}  // namespace forcecap
