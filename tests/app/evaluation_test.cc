// The evaluation's honesty: only the frames after calibration are scored, a failed scenario is
// counted and never averaged, and the three accuracy tables keep their tables apart.
#include "app/evaluation.h"
#include "app/report.h"

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "recon/body/kinematics.h"
#include "sim/metrics.h"

namespace forcecap::app {
namespace {

std::size_t count_in(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (auto p = text.find(needle); p != std::string::npos; p = text.find(needle, p + needle.size())) ++n;
  return n;
}

ScenarioEvaluation scored(const std::string& name, const std::string& method, double mpjpe) {
  ScenarioEvaluation e;
  e.name = name;
  e.method = method;
  e.frames = 100;
  e.metrics.frames = 100;
  e.metrics.mpjpe_cm = mpjpe;
  e.metrics.com_rmse_cm_horizontal = mpjpe / 2;
  e.physics.newton_residual_pct_bw = 0.1;
  e.us_per_frame_p50 = 50;
  e.us_per_frame_p99 = 90;
  return e;
}

// A standing subject: truth for 4 s at 100 Hz; the reconstruction is exact during the 2 s of
// calibration and the whole body 6 cm off sideways afterwards.
class CalibrationThenMotion : public ::testing::Test {
 protected:
  static constexpr double kCalibrationS = 2.0;
  static constexpr double kOffsetM = 0.06;

  CalibrationThenMotion() : humanoid_(make_humanoid(Subject{})), body_(humanoid_), data_(body_) {
    const int lknee = body_.qpos_index("lknee");
    for (int k = 0; k < 400; ++k) {
      Eigen::VectorXd q = Eigen::VectorXd::Zero(body_.nq());
      q(2) = humanoid_.standing_root_height;
      q(3) = 1;
      q(lknee) = 0.3 * std::sin(0.02 * k);
      TruthRecord tr;
      tr.t = 0.01 * k;
      tr.qpos = q;
      set_state(body_, data_, q);
      tr.com = com(body_, data_);
      PoseRecord p;
      p.t = tr.t;
      p.qpos = q;
      p.com = tr.com;
      if (tr.t >= kCalibrationS) {
        p.qpos(1) += kOffsetM;  // the root, so every joint moves by the same 6 cm
        p.com.y() += kOffsetM;
      }
      truth_.push_back(tr);
      poses_.push_back(p);
    }
  }

  Humanoid humanoid_;
  BodyModel body_;
  BodyData data_;
  std::vector<TruthRecord> truth_;
  std::vector<PoseRecord> poses_;
};

TEST_F(CalibrationThenMotion, OnlyTheMotionIsScored) {
  const Metrics after = score_from(body_, truth_, poses_, kCalibrationS);
  const Metrics all = score_poses(body_, truth_, poses_);
  // after calibration every scored frame is 6 cm off: the errors are the offset itself
  EXPECT_EQ(after.frames, 200);
  EXPECT_NEAR(after.com_rmse_cm_horizontal, 100 * kOffsetM, 1e-9);
  EXPECT_NEAR(after.mpjpe_cm, 100 * kOffsetM, 1e-6);
  EXPECT_NEAR(after.foot_err_cm, 100 * kOffsetM, 1e-6);
  // the whole session dilutes it with the perfect T-pose half: RMSE by 1/sqrt(2), means by 1/2
  EXPECT_EQ(all.frames, 400);
  EXPECT_NEAR(all.com_rmse_cm_horizontal, 100 * kOffsetM / std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(all.mpjpe_cm, 100 * kOffsetM / 2, 1e-6);
  // so the default (after calibration) is the worse, honest number
  EXPECT_GT(after.mpjpe_cm, 1.9 * all.mpjpe_cm);
  // minus infinity scores everything
  EXPECT_NEAR(score_from(body_, truth_, poses_, -INFINITY).mpjpe_cm, all.mpjpe_cm, 1e-12);
  // nothing after the end is an error, not a zero score
  EXPECT_THROW(score_from(body_, truth_, poses_, 10.0), std::invalid_argument);
}

TEST(EvaluationFailures, AreCountedNotAveraged) {
  std::vector<ScenarioEvaluation> e = {scored("a", "m", 2.0), scored("b", "m", 4.0),
                                       failed_evaluation("c", "m", "the rig failed: fell at t = 3.2 s")};
  const EvaluationSummary s = summarize(e);
  EXPECT_EQ(s.scenarios, 3);
  EXPECT_EQ(s.failed, 1);
  EXPECT_EQ(s.frames, 200);
  EXPECT_NEAR(s.metrics.mpjpe_cm, 3.0, 1e-12) << "the mean of the two scored, the failed one left out";
  EXPECT_NEAR(s.newton_residual_pct_bw, 0.1, 1e-12);
  EXPECT_EQ(mean_label(s), "mean (2 of 3; 1 failed)");

  const std::string table = metrics_table(e);
  EXPECT_NE(table.find("FAILED: the rig failed: fell at t = 3.2 s"), std::string::npos) << table;
  EXPECT_NE(table.find("mean (2 of 3; 1 failed)"), std::string::npos) << table;
  EXPECT_NE(table.find("1 FAILED"), std::string::npos) << table;

  const nlohmann::json j = evaluation_json(e);
  EXPECT_EQ(j["summary"]["failed"].get<int>(), 1);
  EXPECT_EQ(j["summary"]["scenarios"].get<int>(), 3);
  EXPECT_NEAR(j["summary"]["metrics"]["mpjpe_cm"].get<double>(), 3.0, 1e-12);
  EXPECT_EQ(j["scenarios"][2]["failure"].get<std::string>(), "the rig failed: fell at t = 3.2 s");
  EXPECT_TRUE(j["scenarios"][2]["metrics"]["mpjpe_cm"].is_null());
  EXPECT_TRUE(j["scenarios"][0]["failure"].is_null());
  // and back: the failure survives the file
  const auto back = evaluations_from_json(j, "evaluation.json");
  ASSERT_EQ(back.size(), 3u);
  EXPECT_EQ(back[2].failure, e[2].failure);
  EXPECT_TRUE(back[0].failure.empty());
  EXPECT_EQ(summarize(back).failed, 1);

  // every scenario failed: no number at all rather than a zero
  const EvaluationSummary none = summarize({e[2]});
  EXPECT_EQ(none.failed, 1);
  EXPECT_TRUE(std::isnan(none.metrics.mpjpe_cm));
}

TEST(EvaluationFailures, AMethodWithMoreFailuresIsNeverBest) {
  // method b's mean is lower only because its hard scenario failed
  std::vector<ScenarioEvaluation> e = {scored("easy", "a", 2.0), scored("hard", "a", 8.0),
                                       scored("easy", "b", 1.5), failed_evaluation("hard", "b", "diverged")};
  const auto rows = compare_rows(e);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].failed, 0);
  EXPECT_EQ(rows[1].failed, 1);
  EXPECT_EQ(rows[1].scenarios, 2);
  EXPECT_NEAR(rows[1].metrics.mpjpe_cm, 1.5, 1e-12);
  std::size_t mpjpe = 0;
  while (std::string(metric_columns()[mpjpe].key) != "mpjpe_cm") ++mpjpe;
  EXPECT_EQ(best_rows(rows)[mpjpe], std::vector<std::size_t>{0});
  const std::string table = compare_table(rows);
  EXPECT_NE(table.find("1/2"), std::string::npos) << table;
  EXPECT_NE(table.find("5.00*"), std::string::npos) << table;
  EXPECT_EQ(table.find("1.50*"), std::string::npos) << table;
}

TEST(EvaluationTables, ThreeTablesKeepTheirScenariosApart) {
  std::vector<ScenarioEvaluation> e = {scored("e1", "paper_ik", 3.0), scored("e2", "paper_ik", 5.0),
                                       scored("r1", "paper_ik", 9.0), failed_evaluation("r2", "paper_ik", "fell"),
                                       scored("t1", "paper_ik", 7.0)};
  for (int i : {0, 1}) e[i].table = "eval";
  for (int i : {2, 3}) e[i].table = "real_heldout";
  e[4].table = "cv_train";
  const std::string text = tables_table(e);
  EXPECT_EQ(count_in(text, "\neval "), 1u) << text;
  EXPECT_EQ(count_in(text, "\nreal_heldout "), 1u) << text;
  EXPECT_EQ(count_in(text, "\ncv_train "), 1u) << text;
  EXPECT_NE(text.find("4.00"), std::string::npos) << "eval's mean MPJPE\n" << text;
  EXPECT_NE(text.find("9.00"), std::string::npos) << "real_heldout's, the failed one left out\n" << text;
  const nlohmann::json j = evaluation_json(e);
  ASSERT_TRUE(j.contains("tables"));
  EXPECT_EQ(j["tables"]["eval"]["scenarios"].get<int>(), 2);
  EXPECT_EQ(j["tables"]["real_heldout"]["summary_by_method"]["paper_ik"]["failed"].get<int>(), 1);
  EXPECT_NEAR(j["tables"]["real_heldout"]["summary_by_method"]["paper_ik"]["metrics"]["mpjpe_cm"].get<double>(), 9.0,
              1e-12);
  EXPECT_NEAR(j["tables"]["cv_train"]["summary_by_method"]["paper_ik"]["metrics"]["mpjpe_cm"].get<double>(), 7.0,
              1e-12);
  EXPECT_EQ(j["scenarios"][2]["table"].get<std::string>(), "real_heldout");
  EXPECT_EQ(evaluations_from_json(j, "x.json")[2].table, "real_heldout");
  // the HTML: one row group per table (its title in the combined table and over its own table)
  const std::string html = tables_html(e);
  for (const std::string& table : table_names()) EXPECT_EQ(count_in(html, table_title(table)), 2u) << table;
  EXPECT_EQ(count_in(html, "<td class=\"over\">1</td>"), 1u) << "real_heldout's one failure, flagged";
  EXPECT_EQ(count_in(html, "<td class=\"over\">1/2</td>"), 1u) << "and in its own table";
  // without tables there is no "tables" key
  EXPECT_FALSE(evaluation_json({scored("x", "paper_ik", 1.0)}).contains("tables"));
}

}  // namespace
}  // namespace forcecap::app
