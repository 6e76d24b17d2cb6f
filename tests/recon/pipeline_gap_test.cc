// The vertical COM through board reporting gaps and with weight off the boards, on a simulated
// weight shift: a gap in one board's reports while the load moves between the boards must not put
// the moved load into the vertical momentum, and a total load that stays far under the weight is
// flagged kPoseOffBoards with the height held.
#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "recon/pipeline.h"
#include "recon/reconstruct.h"
#include "tests/recon/small_session.h"

namespace forcecap {
namespace {

struct GapFixture {
  Session session;
  TrainedModels models;
  double fastest_t = 0;  // time of the fastest load change on the left board, s
};

const GapFixture& gap_fixture() {
  static const std::unique_ptr<GapFixture> f = [] {
    auto out = std::make_unique<GapFixture>();
    out->session =
        testing::weight_shift_session("pipeline_gap_test_weight_shift", 3.0, 4.0, 0.3, 0.6, 21);
    out->models = testing::small_models(out->session);

    // the fastest change of the left board's total after the calibration
    const BoardSample* prev = nullptr;
    double fastest = 0;
    for (const BoardSample& b : out->session.boards) {
      if (b.board != 0) continue;
      if (prev != nullptr && b.t > 3.5 && b.t < 6.5 && b.t - prev->t > 1e-4) {
        double d = 0;
        for (int c = 0; c < kNumCorners; ++c) d += b.load[c] - prev->load[c];
        const double rate = std::abs(d) / (b.t - prev->t);
        if (rate > fastest) {
          fastest = rate;
          out->fastest_t = b.t;
        }
      }
      prev = &b;
    }
    return out;
  }();
  return *f;
}

std::vector<double> heights(const Session& s, const PipelineOptions& o) {
  ReconstructOptions options;
  options.pipeline = o;
  const ReconstructResult r = reconstruct_session(s, gap_fixture().models, options);
  std::vector<double> z;
  for (const PoseRecord& p : r.poses) z.push_back(p.com.z());
  return z;
}

// the trivial answer to a stretch of bad input from t0 to t1: the full stream's height at t0 held
// to t1, the full stream elsewhere. Returns its largest distance from the full stream; `t` are the
// frames' times.
double hold_gap(const std::vector<double>& full, const std::vector<double>& t, double t0, double t1) {
  double held = 0, worst = 0;
  bool holding = false;
  for (std::size_t i = 0; i < std::min(full.size(), t.size()); ++i) {
    if (t[i] < t0) continue;
    if (!holding) held = full[i];
    holding = true;
    if (t[i] > t1) break;
    worst = std::max(worst, std::abs(full[i] - held));
  }
  return worst;
}

std::vector<double> frame_times(const Session& s, const PipelineOptions& o) {
  ReconstructOptions options;
  options.pipeline = o;
  std::vector<double> t;
  for (const PoseRecord& p : reconstruct_session(s, gap_fixture().models, options).poses) t.push_back(p.t);
  return t;
}

double max_gap(const std::vector<double>& a, const std::vector<double>& b) {
  double worst = 0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i)
    worst = std::max(worst, std::abs(a[i] - b[i]));
  return worst;
}

TEST(PipelineGap, ReportingGapDuringAWeightShiftLeavesTheHeight) {
  const GapFixture& f = gap_fixture();
  // the left board silent for 0.3 s around its fastest load change
  Session gap = f.session;
  std::vector<BoardSample> kept;
  for (const BoardSample& b : gap.boards)
    if (!(b.board == 0 && std::abs(b.t - f.fastest_t) < 0.15)) kept.push_back(b);
  const std::size_t removed = gap.boards.size() - kept.size();
  gap.boards = kept;
  ASSERT_GT(removed, 5u);

  // the kinematic height bounds off: they would cap what the held load does to the height
  const PipelineOptions rule = parse_method("physics_com+no_cleanup+no_height_bounds");
  PipelineOptions held = rule;
  held.vertical.board_gap_s = 10.0;  // never a gap: the held board load enters Eq. 2
  const std::vector<double> full = heights(f.session, rule);
  const double with_rule = max_gap(heights(gap, rule), full);
  const double without = max_gap(heights(gap, held), full);
  const double hold = hold_gap(full, frame_times(f.session, rule), f.fastest_t - 0.15, f.fastest_t + 0.15);
  std::printf("0.3 s gap at t = %.2f s (%zu reports): height off the full stream by %.1f mm with "
              "the gap rule, %.1f mm holding the board's load; holding the height through the gap "
              "%.1f mm\n",
              f.fastest_t, removed, with_rule * 1e3, without * 1e3, hold * 1e3);
  // measured: 7.8 mm with the rule (the load's profile inside the gap is unknown; the rule blends
  // linearly), 81 mm without, in the gcc release build (47 and 561 mm before issue 11). The
  // trivial answer, the height held through the gap, is off by 1.8 mm only: the rule beats holding
  // the board's load but not holding the height (reported in issue 11; not asserted)
  EXPECT_LT(with_rule, 0.08);
  EXPECT_GT(without, 4 * with_rule);
}

TEST(PipelineGap, WeightOnTheFloorIsFlaggedAndTheHeightHeld) {
  const GapFixture& f = gap_fixture();
  // from 4.0 s to 5.0 s 45 % of every corner's load goes to the floor beside the boards
  Session floor = f.session;
  for (BoardSample& b : floor.boards) {
    if (b.t > 4.0 && b.t < 5.0) {
      for (int c = 0; c < kNumCorners; ++c) b.load[c] *= 0.55;
    }
  }
  ReconstructOptions options;
  options.pipeline = parse_method("physics_com+no_cleanup");
  const ReconstructResult r = reconstruct_session(floor, f.models, options);
  const std::vector<double> full = heights(f.session, options.pipeline);
  int flagged = 0;
  double worst = 0;
  for (std::size_t i = 0; i < r.poses.size(); ++i) {
    const PoseRecord& p = r.poses[i];
    if (p.flags & kPoseOffBoards) ++flagged;
    if (p.t < 3.9) {
      EXPECT_FALSE(p.flags & kPoseOffBoards) << p.t;
    }
    // from the detection on (0.2 s of false fall are rewound) the height stays within a few cm
    // of the full stream's, which itself moves by +-1 cm meanwhile
    if (flagged > 0 && i < full.size()) worst = std::max(worst, std::abs(p.com.z() - full[i]));
    ASSERT_TRUE(std::isfinite(p.com.z()));
  }
  const double hold = hold_gap(full, frame_times(f.session, options.pipeline), 4.0, 5.0);
  std::printf("45 %% of the weight on the floor for 1 s: %d frames flagged, height off the full "
              "stream by %.1f mm at most after the detection; the height at 4.0 s held to 5.0 s "
              "%.1f mm\n", flagged, worst * 1e3, hold * 1e3);
  // 1 s minus the 0.2 s detection, plus the 0.3 s back on the boards before the hold ends
  EXPECT_GE(flagged, 70);
  EXPECT_LE(flagged, 115);
  // measured 8.0 mm (3.1 cm before issue 11); the height at 4.0 s held to 5.0 s is off by 10.4 mm:
  // the hold is about the trivial answer, as it should be (not asserted against it: the full
  // stream itself moves by only 1 cm)
  EXPECT_LT(worst, 0.04);
}

}  // namespace
}  // namespace forcecap
