// An empty board's silence in the whole pipeline (forcecap's empty-board rule,
// ComVerticalParams::empty_board_fraction): on the rig's one-leg stance (scenarios/ci/ci_one_leg),
// the lifted foot's board is emptied of its reports for 1.5 s, as a real board does whose reading
// stops changing (it reports on change). That silence is no reporting gap: no frame may be flagged
// kPoseBoardGap and the COM must stay with the run that kept every report. As a reporting gap (the
// rule off, `+empty_board_gaps`), the same silence is a lost link past 0.5 s: flagged, the COM
// held.
#include <algorithm>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "recon/pipeline.h"
#include "recon/reconstruct.h"
#include "sim/rig.h"
#include "sim/scenario.h"
#include "tests/recon/small_session.h"

namespace forcecap {
namespace {

namespace fs = std::filesystem;

struct OneLegStance {
  Session session;
  TrainedModels models;
  double empty_from = 0;  // the right board carries under 2 % of the weight from here ...
  double empty_to = 0;    // ... to here, s
};

const OneLegStance& one_leg_stance() {
  static const std::unique_ptr<OneLegStance> f = [] {
    auto out = std::make_unique<OneLegStance>();
    out->session = simulate_scenario(
        load_scenario(fs::path(FORCECAP_SOURCE_DATA_DIR) / "scenarios/ci/ci_one_leg.yaml"));
    out->models = testing::small_models(out->session);
    // the longest run of the right board's reports under 2 % of the weight
    const double weight = out->session.meta.subject.mass * 9.81;
    double run_from = -1, best = 0;
    for (const BoardSample& b : out->session.boards) {
      if (b.board != 1) continue;
      double total = 0;
      for (int c = 0; c < kNumCorners; ++c) total += b.load[c];
      if (total < 0.02 * weight) {
        if (run_from < 0) run_from = b.t;
        if (b.t - run_from > best) {
          best = b.t - run_from;
          out->empty_from = run_from;
          out->empty_to = b.t;
        }
      } else {
        run_from = -1;
      }
    }
    return out;
  }();
  return *f;
}

ReconstructResult reconstruct_one_leg(const Session& s, const std::string& method) {
  ReconstructOptions options;
  options.pipeline = parse_method(method);
  return reconstruct_session(s, one_leg_stance().models, options);
}

TEST(PipelineEmptyBoard, AnEmptyBoardsSilenceIsNoLostLink) {
  const OneLegStance& f = one_leg_stance();
  ASSERT_GT(f.empty_to - f.empty_from, 2.5) << "the one-leg stance lifts the right foot for seconds";
  // the right board silent for 1.5 s in the middle of its empty stretch
  const double t0 = f.empty_from + 0.5, t1 = t0 + 1.5;
  Session quiet = f.session;
  std::vector<BoardSample> kept;
  for (const BoardSample& b : quiet.boards)
    if (b.board != 1 || b.t < t0 || b.t >= t1) kept.push_back(b);
  ASSERT_LT(kept.size() + 50, quiet.boards.size());
  quiet.boards = kept;

  const ReconstructResult all = reconstruct_one_leg(f.session, "forcecap");
  const ReconstructResult rule = reconstruct_one_leg(quiet, "forcecap");
  const ReconstructResult gaps = reconstruct_one_leg(quiet, "forcecap+empty_board_gaps");
  ASSERT_EQ(rule.poses.size(), all.poses.size());
  ASSERT_EQ(gaps.poses.size(), all.poses.size());
  int flagged_rule = 0, flagged_gaps = 0;
  double worst_rule = 0, worst_gaps = 0;
  for (std::size_t i = 0; i < all.poses.size(); ++i) {
    const double t = all.poses[i].t;
    if (t < t0 || t > t1 + 0.5) continue;
    flagged_rule += (rule.poses[i].flags & kPoseBoardGap) != 0;
    flagged_gaps += (gaps.poses[i].flags & kPoseBoardGap) != 0;
    worst_rule = std::max(worst_rule, (rule.poses[i].com - all.poses[i].com).norm());
    worst_gaps = std::max(worst_gaps, (gaps.poses[i].com - all.poses[i].com).norm());
  }
  std::printf("right board silent for 1.5 s while empty: COM within %.2f mm of the full stream, "
              "%d frames flagged; as a reporting gap %.2f mm, %d frames flagged\n",
              1e3 * worst_rule, flagged_rule, 1e3 * worst_gaps, flagged_gaps);
  EXPECT_EQ(flagged_rule, 0);
  EXPECT_GT(flagged_gaps, 50);
  // measured 1.21 mm (24.5 mm as a reporting gap): the resampler holds the silent board's last
  // load, and the full stream's reports differ from it only by the empty board's 0-2 N of noise
  EXPECT_LT(worst_rule, 2e-3);
  EXPECT_GT(worst_gaps, 5 * worst_rule);
}

}  // namespace
}  // namespace forcecap
