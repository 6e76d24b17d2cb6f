#include "recon/arms/move.h"

#include <cmath>

namespace forcecap {

void move_reset(MoveState& state) {
  for (int h = 0; h < 2; ++h) {
    state.count[h] = 0;
    state.invalid[h] = false;
    state.t[h] = state.prev_t[h] = 0;
  }
}

void move_step(const ArmModel& model, MoveState& state, const HandSample* hands, double t,
               ArmTargets& out) {
  const ArmOptions& opt = model.options();
  for (int h = 0; h < 2; ++h) {
    // take a new valid sample into the history
    if (hands != nullptr) {
      const HandSample& s = *hands;
      const bool valid = h == 0 ? s.left_valid : s.right_valid;
      Eigen::Vector3d p = h == 0 ? s.left : s.right;
      if (opt.hands_in_camera_frame) p = opt.camera.apply(p);
      state.invalid[h] = !valid || !p.allFinite() || !std::isfinite(s.t);
      if (!state.invalid[h] && (state.count[h] == 0 || s.t != state.t[h])) {
        state.prev_t[h] = state.t[h];
        state.prev_pos[h] = state.pos[h];
        state.t[h] = s.t;
        state.pos[h] = p;
        ++state.count[h];
      }
    }
    // the latest sample is a target while it is fresh
    const bool fresh =
        !state.invalid[h] && state.count[h] > 0 && t - state.t[h] <= opt.stale_s;
    if (!fresh) {
      out.move_weight[h] = 0;
      out.flags |= h == 0 ? kArmLeftHandLost : kArmRightHandLost;
      continue;
    }
    Eigen::Vector3d p = state.pos[h];
    const double span = state.t[h] - state.prev_t[h];
    if (opt.move_latency_s > 0 && state.count[h] >= 2 && span > 0)
      p += (state.pos[h] - state.prev_pos[h]) * (opt.move_latency_s / span);
    out.move_hand[h] = p;
    out.move_weight[h] = 1.0;
  }
}

}  // namespace forcecap
