#include "hw/sample_source.h"

#include <time.h>

namespace forcecap {

double clock_now_s(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double monotonic_now_s() { return clock_now_s(CLOCK_MONOTONIC); }

double monotonic_minus_realtime_s() {
  double best_bracket = 0, offset = 0;
  for (int attempt = 0; attempt < 4; ++attempt) {
    const double before = clock_now_s(CLOCK_MONOTONIC);
    const double real = clock_now_s(CLOCK_REALTIME);
    const double after = clock_now_s(CLOCK_MONOTONIC);
    const double bracket = after - before;
    if (attempt == 0 || bracket < best_bracket) {
      best_bracket = bracket;
      offset = 0.5 * (before + after) - real;
    }
    if (bracket < 20e-6) break;  // a read back to back: no preemption between
  }
  return offset;
}

}  // namespace forcecap
