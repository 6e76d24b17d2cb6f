#include "app/report.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "app/evaluation.h"
#include "app/plot_svg.h"
#include "app/render.h"
#include "sim/metrics.h"
#include "sim/scene.h"
#include "tests/app/video_container.h"

namespace forcecap::app {
namespace {

namespace fs = std::filesystem;

std::size_t report_count(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (auto p = text.find(needle); p != std::string::npos; p = text.find(needle, p + needle.size())) ++n;
  return n;
}

std::string report_slurp(const fs::path& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// the bytes of the page's inline clip (data:MIME;base64,...) and its MIME type
std::string inline_clip(const std::string& html, std::string* mime) {
  const std::size_t at = html.find("src=\"data:video/");
  if (at == std::string::npos) return "";
  const std::size_t semi = html.find(';', at), start = html.find(',', at) + 1, end = html.find('"', start);
  *mime = html.substr(at + 10, semi - at - 10);
  std::string out;
  int bits = 0, value = 0;
  for (std::size_t i = start; i < end && html[i] != '='; ++i) {
    const char c = html[i];
    const int v = c >= 'A' && c <= 'Z' ? c - 'A' : c >= 'a' && c <= 'z' ? c - 'a' + 26 : c >= '0' && c <= '9' ? c - '0' + 52 : c == '+' ? 62 : 63;
    value = (value << 6) | v;
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((value >> bits) & 0xff);
    }
  }
  return out;
}

// frames OpenCV decodes from a clip's bytes (written to `file` for the reader)
int decoded_frames(const std::string& bytes, const fs::path& file) {
  std::ofstream(file, std::ios::binary) << bytes;
  cv::VideoCapture in(file.string());
  int n = 0;
  for (cv::Mat m; in.read(m);) ++n;
  return n;
}

fs::path report_scratch(const std::string& name) {
  const fs::path dir = fs::path(FORCECAP_TEST_TMP) / "app_report" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// a scenario whose every number is distinct, derived from one base value
ScenarioEvaluation synthetic(const std::string& name, const std::string& method, double base) {
  ScenarioEvaluation e;
  e.name = name;
  e.method = method;
  e.frames = static_cast<int>(100 * base);
  e.physics.newton_residual_pct_bw = 0.1 * base;
  e.physics.euler_residual_pct = 0.2 * base;
  int i = 1;
  for (const MetricColumn& c : metric_columns()) e.metrics.*c.field = base * i++;
  e.metrics.frames = e.frames;
  e.us_per_frame_p50 = 100 * base;
  e.us_per_frame_p99 = 300 * base;
  e.thresholds["mpjpe_cm"] = 7.5;
  return e;
}

// truth and poses of a subject bending the knees, the reconstruction off by a known amount
class SyntheticMotion : public ::testing::Test {
 protected:
  SyntheticMotion() : humanoid_(make_humanoid(Subject{})), body_(humanoid_), data_(body_) {}

  void make(int frames, double knee_error) {
    const auto names = qpos_names(humanoid_);
    const int lknee = body_.qpos_index("lknee");
    const int rknee = body_.qpos_index("rknee");
    for (int k = 0; k < frames; ++k) {
      Eigen::VectorXd q = Eigen::VectorXd::Zero(body_.nq());
      q(2) = humanoid_.standing_root_height;
      q(3) = 1;
      const double bend = 0.4 + 0.3 * std::sin(0.05 * k);
      q(lknee) = q(rknee) = bend;
      TruthRecord tr;
      tr.t = 0.01 * k;
      tr.qpos = q;
      set_state(body_, data_, q);
      tr.com = com(body_, data_);
      PoseRecord p;
      p.t = tr.t;
      p.qpos = q;
      // the error peaks at a few frames
      p.qpos(lknee) += knee_error * (1 + std::sin(0.11 * k));
      p.com = tr.com + Eigen::Vector3d(0.01, 0, 0);
      truth_.push_back(tr);
      poses_.push_back(p);
    }
    evaluation_.name = "knees";
    evaluation_.method = "test";
    evaluation_.truth = truth_;
    evaluation_.poses = poses_;
    evaluation_.qpos_names = names;
    evaluation_.metrics = score_poses(body_, truth_, poses_);
    evaluation_.frames = evaluation_.metrics.frames;
  }

  Humanoid humanoid_;
  BodyModel body_;
  BodyData data_;
  std::vector<TruthRecord> truth_;
  std::vector<PoseRecord> poses_;
  ScenarioEvaluation evaluation_;
};

TEST(EvaluationJson, HasEveryDesignKey) {
  const nlohmann::json j = evaluation_json({synthetic("a", "m", 1.0)});
  ASSERT_TRUE(j.contains("scenarios"));
  ASSERT_EQ(j["scenarios"].size(), 1u);
  const auto& s = j["scenarios"][0];
  for (const char* key : {"name", "method", "frames", "physics", "metrics", "timing"}) {
    EXPECT_TRUE(s.contains(key)) << key;
  }
  for (const char* key : {"newton_residual_pct_bw", "euler_residual_pct", "fell"}) {
    EXPECT_TRUE(s["physics"].contains(key)) << key;
  }
  for (const auto* obj : {&s, &j["summary"]}) {
    const auto& m = (*obj)["metrics"];
    EXPECT_TRUE(m["com_rmse_cm"].contains("horizontal"));
    EXPECT_TRUE(m["com_rmse_cm"].contains("vertical"));
    for (const char* key : {"com_drift_cm_per_min", "linmom_rmse", "angmom_rmse", "mpjpe_cm",
                            "joint_angle_err_deg", "hand_err_cm", "foot_err_cm", "footskate_cm_s", "jitter"}) {
      EXPECT_TRUE(m.contains(key)) << key;
      EXPECT_TRUE(m[key].is_number()) << key;
    }
    EXPECT_TRUE((*obj)["timing"].contains("us_per_frame_p50"));
    EXPECT_TRUE((*obj)["timing"].contains("us_per_frame_p99"));
  }
  EXPECT_DOUBLE_EQ(s["metrics"]["com_rmse_cm"]["horizontal"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(s["metrics"]["mpjpe_cm"].get<double>(), 6.0);
  EXPECT_FALSE(s["physics"]["fell"].get<bool>());
}

TEST(EvaluationJson, RoundTripsThroughTheFile) {
  const fs::path dir = report_scratch("roundtrip");
  std::vector<ScenarioEvaluation> in = {synthetic("squat", "fibonacci", 1.5), synthetic("lean", "fibonacci", 2.5)};
  in[0].physics.fell = true;
  in[0].physics.failure = "pelvis below 0.5 m";
  in[1].physics.timestep_s = 0.0005;  // the rig ran finer than the scenario's step; in[0]'s is unknown
  in[1].metrics.jitter = NAN;  // written as null, read back as NaN
  in[1].subject = {1.62, 55.0, Sex::kFemale};
  in[1].session = dir / "sessions" / "lean";
  in[1].boards = {BoardPose{0, 0.2, 0}, BoardPose{0, -0.2, 0}};
  write_evaluation_json(dir / "evaluation.json", in);
  const std::string text = report_slurp(dir / "evaluation.json");
  EXPECT_NE(text.find("\"session\": \"sessions/lean\""), std::string::npos) << "stored relative";
  EXPECT_NE(text.find("\"timestep_s\": 0.0005"), std::string::npos) << text;
  EXPECT_EQ(text.find("timestep_s"), text.rfind("timestep_s")) << "written for the run that has a step only";

  const auto out = read_evaluation_json(dir / "evaluation.json");
  ASSERT_EQ(out.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(out[i].name, in[i].name);
    EXPECT_EQ(out[i].method, in[i].method);
    EXPECT_EQ(out[i].frames, in[i].frames);
    EXPECT_EQ(out[i].physics.fell, in[i].physics.fell);
    EXPECT_EQ(out[i].physics.failure, in[i].physics.failure);
    EXPECT_EQ(out[i].physics.timestep_s, in[i].physics.timestep_s);
    EXPECT_DOUBLE_EQ(out[i].physics.newton_residual_pct_bw, in[i].physics.newton_residual_pct_bw);
    EXPECT_DOUBLE_EQ(out[i].physics.euler_residual_pct, in[i].physics.euler_residual_pct);
    for (const MetricColumn& c : metric_columns()) {
      const double a = in[i].metrics.*c.field, b = out[i].metrics.*c.field;
      if (std::isnan(a)) {
        EXPECT_TRUE(std::isnan(b)) << c.key;
      } else {
        EXPECT_DOUBLE_EQ(a, b) << c.key;
      }
    }
    EXPECT_DOUBLE_EQ(out[i].us_per_frame_p50, in[i].us_per_frame_p50);
    EXPECT_DOUBLE_EQ(out[i].us_per_frame_p99, in[i].us_per_frame_p99);
    EXPECT_EQ(out[i].thresholds, in[i].thresholds);
    EXPECT_DOUBLE_EQ(out[i].subject.height, in[i].subject.height);
    EXPECT_EQ(out[i].subject.sex, in[i].subject.sex);
  }
  EXPECT_EQ(fs::weakly_canonical(out[1].session).string(), fs::weakly_canonical(in[1].session).string());
  EXPECT_DOUBLE_EQ(out[1].boards[0].y, 0.2);
}

TEST(EvaluationJson, ErrorsNameTheFileAndKey) {
  const fs::path dir = report_scratch("errors");
  auto message = [&](const std::string& name, const std::string& content) {
    std::ofstream(dir / name) << content;
    try {
      read_evaluation_json(dir / name);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string broken = message("broken.json", "{\"scenarios\": [\n{\"name\": \"a\",\n oops}]}");
  EXPECT_NE(broken.find("broken.json:3:"), std::string::npos) << broken;
  nlohmann::json j = evaluation_json({synthetic("squat", "m", 1)});
  j["scenarios"][0]["metrics"].erase("mpjpe_cm");
  const std::string missing = message("missing.json", j.dump());
  EXPECT_NE(missing.find("missing.json"), std::string::npos) << missing;
  EXPECT_NE(missing.find("squat"), std::string::npos) << missing;
  EXPECT_NE(missing.find("mpjpe_cm: missing"), std::string::npos) << missing;
  j = evaluation_json({synthetic("squat", "m", 1)});
  j["scenarios"][0]["frames"] = "many";
  EXPECT_NE(message("typed.json", j.dump()).find("frames: not an integer"), std::string::npos);
  for (const nlohmann::json& bad : {nlohmann::json(0.0), nlohmann::json(-0.001), nlohmann::json(nullptr)}) {
    j = evaluation_json({synthetic("squat", "m", 1)});
    j["scenarios"][0]["physics"]["timestep_s"] = bad;
    const std::string step = message("step.json", j.dump());
    EXPECT_NE(step.find("scenario squat: timestep_s: not a step"), std::string::npos) << step;
  }
  EXPECT_NE(message("absent.json", "").find("not valid JSON"), std::string::npos);
  EXPECT_THROW(read_evaluation_json(dir / "no_such.json"), std::runtime_error);
}

TEST(EvaluationSummary, IsTheMeanOverScenarios) {
  // by hand: bases 1, 2 and 6 average to 3; frames add up to 900; one fall
  std::vector<ScenarioEvaluation> e = {synthetic("a", "m", 1), synthetic("b", "m", 2), synthetic("c", "m", 6)};
  e[2].physics.fell = true;
  const EvaluationSummary s = summarize(e);
  EXPECT_EQ(s.scenarios, 3);
  EXPECT_EQ(s.frames, 900);
  EXPECT_EQ(s.fell, 1);
  EXPECT_NEAR(s.metrics.com_rmse_cm_horizontal, 3.0, 1e-12);
  EXPECT_NEAR(s.metrics.mpjpe_cm, 18.0, 1e-12);   // 6th column: 6, 12, 36
  EXPECT_NEAR(s.metrics.jitter, 33.0, 1e-12);     // 11th column: 11, 22, 66
  EXPECT_NEAR(s.us_per_frame_p99, 900.0, 1e-9);
  EXPECT_NEAR(s.newton_residual_pct_bw, 0.3, 1e-12);
  const nlohmann::json j = evaluation_json(e);
  EXPECT_NEAR(j["summary"]["metrics"]["com_rmse_cm"]["horizontal"].get<double>(), 3.0, 1e-12);
  EXPECT_NEAR(j["summary"]["metrics"]["footskate_cm_s"].get<double>(), 30.0, 1e-12);
  EXPECT_EQ(j["summary"]["frames"].get<int>(), 900);
  EXPECT_FALSE(j.contains("summary_by_method"));
}

TEST(EvaluationMerge, SortsShardsAndRejectsDuplicates) {
  const std::vector<ScenarioEvaluation> shard0 = {synthetic("squat", "m", 1), synthetic("lean", "m", 2)};
  const std::vector<ScenarioEvaluation> shard1 = {synthetic("one_leg", "m", 3)};
  const auto merged = merge_evaluations({shard0, shard1});
  ASSERT_EQ(merged.size(), 3u);
  EXPECT_EQ(merged[0].name, "lean");
  EXPECT_EQ(merged[1].name, "one_leg");
  EXPECT_EQ(merged[2].name, "squat");
  EXPECT_THROW(merge_evaluations({shard0, shard0}), std::invalid_argument);
  // the same scenario under two methods is two rows
  EXPECT_EQ(merge_evaluations({shard0, {synthetic("squat", "other", 4)}}).size(), 3u);
}

// a shard written before session 17 names paper_ik by its old word "paper", which parse_method now
// refuses: reading carries the method string without parsing it, so the old shard reads and merges
// beside a new one, its rows under the name they were written with
TEST(EvaluationMerge, ReadsAShardWhoseMethodIsTheOldPaperWord) {
  const fs::path dir = report_scratch("old_method_word");
  write_evaluation_json(dir / "old.json", {synthetic("squat", "paper", 1), synthetic("lean", "paper", 2)});
  write_evaluation_json(dir / "new.json", {synthetic("squat", "paper_ik", 1)});
  const auto merged =
      merge_evaluations({read_evaluation_json(dir / "old.json"), read_evaluation_json(dir / "new.json")});
  ASSERT_EQ(merged.size(), 3u);
  EXPECT_EQ(merged[0].name, "lean");
  EXPECT_EQ(merged[0].method, "paper");
  EXPECT_EQ(merged[1].method, "paper");
  EXPECT_EQ(merged[2].method, "paper_ik");
  EXPECT_DOUBLE_EQ(merged[1].metrics.mpjpe_cm, merged[2].metrics.mpjpe_cm);
}

TEST(EvaluationTables, CompareMarksTheBestOfEveryColumn) {
  std::vector<CompareRow> rows(3);
  rows[0].method = "fibonacci";
  rows[1].method = "gauss_newton";
  rows[2].method = "nlopt";
  rows[0].metrics.mpjpe_cm = 4.0;
  rows[1].metrics.mpjpe_cm = 3.0;
  rows[2].metrics.mpjpe_cm = 5.0;
  rows[0].metrics.com_drift_cm_per_min = -0.5;  // smallest magnitude wins
  rows[1].metrics.com_drift_cm_per_min = 2.0;
  rows[2].metrics.com_drift_cm_per_min = -3.0;
  rows[0].metrics.jitter = NAN;  // unknown: never best
  rows[1].metrics.jitter = 20;
  rows[2].metrics.jitter = 10;
  rows[0].us_per_frame_p50 = 50;
  rows[1].us_per_frame_p50 = 900;
  rows[2].us_per_frame_p50 = 5000;
  const auto best = best_rows(rows);
  auto column = [](const std::string& key) {
    for (std::size_t c = 0; c < metric_columns().size(); ++c) {
      if (key == metric_columns()[c].key) return c;
    }
    return std::size_t(-1);
  };
  EXPECT_EQ(best[column("mpjpe_cm")], std::vector<std::size_t>{1});
  EXPECT_EQ(best[column("com_drift_cm_per_min")], std::vector<std::size_t>{0});
  EXPECT_EQ(best[column("jitter")], std::vector<std::size_t>{2});
  EXPECT_EQ(best[column("hand_err_cm")], (std::vector<std::size_t>{0, 1, 2})) << "ties all marked";
  EXPECT_EQ(best[metric_columns().size()], std::vector<std::size_t>{0}) << "p50";

  const std::string table = compare_table(rows);
  EXPECT_NE(table.find("3.00*"), std::string::npos) << table;
  EXPECT_EQ(table.find("4.00*"), std::string::npos) << table;
  EXPECT_NE(table.find("-0.50*"), std::string::npos) << table;
  EXPECT_NE(table.find("10.0*"), std::string::npos) << table;
  EXPECT_NE(table.find("50.0*"), std::string::npos) << table;
  const std::string html = compare_table_html(rows);
  EXPECT_NE(html.find("<td class=\"best\">3.00*</td>"), std::string::npos) << html;
}

TEST(EvaluationTables, MetricsTableHasARowPerScenarioAndMeanRows) {
  const std::vector<ScenarioEvaluation> one = {synthetic("squat", "fib", 1), synthetic("lean", "fib", 3)};
  const std::string table = metrics_table(one);
  EXPECT_EQ(report_count(table, "\n"), 6u) << table;  // header, rule, 2 rows, rule, mean
  EXPECT_NE(table.find("mean (2)"), std::string::npos) << table;
  EXPECT_NE(table.find("MPJPE cm"), std::string::npos);
  std::vector<ScenarioEvaluation> two = one;
  two.push_back(synthetic("squat", "gn", 2));
  EXPECT_EQ(report_count(metrics_table(two), "mean ("), 2u);
  // mpjpe 6 and 18 against a threshold of 7.5: one cell flagged
  EXPECT_EQ(report_count(metrics_table_html(one), "class=\"over\""), 1u);
}

TEST(EvaluationTables, EveryScenarioThresholdNameFlagsItsColumn) {
  // each name a scenario's thresholds may use (metric_map), set below the value, flags one cell
  ScenarioEvaluation e = synthetic("squat", "fib", 1);
  for (const auto& [name, value] : metric_map(e.metrics)) {
    e.thresholds = {{name, 0.5 * value}};
    EXPECT_EQ(report_count(metrics_table_html({e}), "class=\"over\""), 1u) << name;
    e.thresholds = {{name, 2 * value}};
    EXPECT_EQ(report_count(metrics_table_html({e}), "class=\"over\""), 0u) << name;
  }
}

TEST(PlotSvg, OnePolylinePerFiniteRunAndBalancedTags) {
  std::vector<double> x, a, b;
  for (int i = 0; i < 200; ++i) {
    x.push_back(0.01 * i);
    a.push_back(std::sin(0.1 * i));
    b.push_back(i == 100 ? NAN : 0.5 * std::cos(0.1 * i));
  }
  PlotOptions o;
  o.title = "COM <x> & friends";
  o.x_label = "time (s)";
  o.y_label = "m";
  const std::string one = plot_svg({{"true", x, a, "#555", false}}, o);
  EXPECT_EQ(report_count(one, "<polyline"), 1u);
  const std::string svg = plot_svg({{"true", x, a, "#555", false}, {"recon", x, b, "#e8741a", true}}, o);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_EQ(report_count(svg, "<polyline"), 3u) << "the NaN splits the second series";
  EXPECT_EQ(report_count(svg, "<svg"), report_count(svg, "</svg>"));
  EXPECT_EQ(report_count(svg, "<text"), report_count(svg, "</text>"));
  EXPECT_EQ(report_count(svg, "<"), report_count(svg, ">"));
  EXPECT_NE(svg.find("COM &lt;x&gt; &amp; friends"), std::string::npos);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  EXPECT_THROW(plot_svg({{"bad", {1, 2}, {1}, "#000", false}}, o), std::invalid_argument);
}

TEST(PlotSvg, LongSeriesAreThinnedButKeepTheirPeak) {
  std::vector<double> x, y;
  for (int i = 0; i < 200000; ++i) {
    x.push_back(i);
    y.push_back(i == 123457 ? 10.0 : std::sin(0.001 * i));
  }
  PlotOptions o;
  o.max_points = 1000;
  const std::string svg = plot_svg({{"long", x, y, "#000", false}}, o);
  EXPECT_LT(svg.size(), 40000u);
  // the peak maps to the top of the plot area: y = 30 px margin + 5 % padding of the range
  const double top = 30 + (300 - 30 - 42) * 0.05 / 1.1;
  char needle[32];
  std::snprintf(needle, sizeof needle, ",%.1f ", top);
  EXPECT_NE(svg.find(needle), std::string::npos) << needle;
}

TEST(PlotSvg, MinimumSpanKeepsNoiseFlat) {
  // a flat series with 1e-8 m of noise: without a minimum span its ticks need eight decimals
  std::vector<double> x, y;
  for (int i = 0; i < 50; ++i) {
    x.push_back(i);
    y.push_back(1e-8 * std::sin(i));
  }
  PlotOptions o;
  EXPECT_NE(plot_svg({{"y", x, y, "#000", false}}, o).find("0.00000001"), std::string::npos);
  o.min_y_span = 0.02;
  const std::string svg = plot_svg({{"y", x, y, "#000", false}}, o);
  EXPECT_EQ(svg.find("0.0000"), std::string::npos);
  EXPECT_NE(svg.find(">0.010<"), std::string::npos) << svg;
}

TEST(PlotSvg, NiceTicksAreRoundAndInside) {
  const auto t = nice_ticks(-0.13, 0.92, 5);
  ASSERT_GE(t.size(), 4u);
  const double step = t[1] - t[0];
  EXPECT_NEAR(step, 0.2, 1e-12);
  EXPECT_GE(t.front(), -0.13);
  EXPECT_LE(t.back(), 0.92);
  EXPECT_NEAR(t.front(), 0.0, 1e-12);
  EXPECT_TRUE(nice_ticks(1, 1).empty());
}

TEST(Base64, MatchesTheRfcVectors) {
  auto enc = [](const std::string& s) { return base64_encode(std::vector<unsigned char>(s.begin(), s.end())); };
  EXPECT_EQ(enc(""), "");
  EXPECT_EQ(enc("f"), "Zg==");
  EXPECT_EQ(enc("fo"), "Zm8=");
  EXPECT_EQ(enc("foo"), "Zm9v");
  EXPECT_EQ(enc("foobar"), "Zm9vYmFy");
  EXPECT_EQ(base64_encode({0xff, 0xfe, 0x00}), "//4A");
}

TEST(WorstFrames, GreatestFirstAndApart) {
  const std::vector<double> t = {0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7};
  const std::vector<double> e = {1, 9, 8.5, 2, NAN, 7, 3, 6};
  EXPECT_EQ(worst_frames(e, t, 3, 0.15), (std::vector<std::size_t>{1, 5, 7}));
  EXPECT_EQ(worst_frames(e, t, 3, 0.0), (std::vector<std::size_t>{1, 2, 5}));
  EXPECT_EQ(worst_frames(e, t, 10, 1.0).size(), 1u);
}

TEST_F(SyntheticMotion, FrameSeriesAgreesWithScorePoses) {
  make(300, 0.2);
  const FrameSeries fs = frame_series(body_, truth_, poses_, 0.005);
  ASSERT_EQ(fs.t.size(), 300u);
  double mpjpe = 0, h2 = 0;
  for (std::size_t i = 0; i < fs.t.size(); ++i) {
    mpjpe += fs.mpjpe_cm[i] / fs.t.size();
    h2 += fs.com_err_h_cm[i] * fs.com_err_h_cm[i] / fs.t.size();
  }
  EXPECT_NEAR(mpjpe, evaluation_.metrics.mpjpe_cm, 1e-9);
  EXPECT_NEAR(std::sqrt(h2), evaluation_.metrics.com_rmse_cm_horizontal, 1e-9);
  EXPECT_NEAR(std::sqrt(h2), 1.0, 1e-9);  // the 1 cm offset
  EXPECT_GT(evaluation_.metrics.mpjpe_cm, 0.1);
}

TEST_F(SyntheticMotion, ReportHasEveryPlotAndTheStills) {
  make(300, 0.3);
  ScenarioEvaluation metrics_only = synthetic("lean", "test", 2);
  const fs::path dir = report_scratch("report");
  ReportOptions options;
  options.extra_sections.emplace_back("Methods compared", compare_table_html(compare_rows({evaluation_})));
  options.still_width = 160;
  options.still_height = 200;
  options.clip_seconds = 1;  // 11 frames at 10 fps, inside the 3 s of motion
  const ReportResult r = write_report(dir, {evaluation_, metrics_only}, options);
  EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
  const std::string html = report_slurp(dir / "index.html");
  EXPECT_EQ(r.index.string(), (dir / "index.html").string());
  // 3 COM axes + 7 joints + COM error + MPJPE
  EXPECT_EQ(r.plots, 12);
  EXPECT_EQ(report_count(html, "<svg"), 12u);
  EXPECT_EQ(report_count(html, "</svg>"), 12u);
  EXPECT_EQ(r.stills, 3);
  EXPECT_EQ(report_count(html, "<img src=\"data:image/png;base64,"), 3u);
  // the worst scenario's clip: the one with poses and truth, as an inline H.264 MP4
  EXPECT_EQ(r.clip_frames, 11);
  EXPECT_EQ(report_count(html, "<video "), 1u);
  EXPECT_EQ(report_count(html, "src=\"data:video/mp4;base64,"), 1u);
  EXPECT_NE(html.find("11 frames at 10 fps"), std::string::npos);
  // a codec browsers play, by the clip's own container: H.264 in MP4 here (never mp4v)
  std::string mime;
  const std::string clip = inline_clip(html, &mime);
  EXPECT_EQ(mime, "video/mp4");
  EXPECT_EQ(testing::container_codec(clip), "avc1");
  EXPECT_EQ(decoded_frames(clip, dir / "clip.mp4"), 11);
  EXPECT_NE(html.find("Methods compared"), std::string::npos);
  EXPECT_NE(html.find("metrics only"), std::string::npos);
  EXPECT_NE(html.find("<table class=\"metrics\">"), std::string::npos);
  EXPECT_EQ(html.find("src=\"http"), std::string::npos) << "self-contained";
}

// where H.264 is not wanted (or not there) the clip is VP8 in WebM, and a codec no browser plays
// is never used: no clip and a warning instead
TEST_F(SyntheticMotion, ReportClipIsAlwaysABrowserCodec) {
  make(300, 0.3);
  ReportOptions options;
  options.stills = 0;
  options.clip_seconds = 0.5;  // 6 frames at 10 fps
  options.clip_codecs = {"mp4v", "VP80"};
  const fs::path dir = report_scratch("report_webm");
  const ReportResult r = write_report(dir, {evaluation_}, options);
  EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
  const std::string html = report_slurp(dir / "index.html");
  std::string mime;
  const std::string clip = inline_clip(html, &mime);
  EXPECT_EQ(mime, "video/webm");
  EXPECT_EQ(testing::container_codec(clip), "V_VP8");
  EXPECT_EQ(decoded_frames(clip, dir / "clip.webm"), 6);
  EXPECT_NE(html.find("codec VP80"), std::string::npos);

  options.clip_codecs = {"mp4v"};
  const fs::path none = report_scratch("report_mp4v");
  const ReportResult n = write_report(none, {evaluation_}, options);
  ASSERT_EQ(n.warnings.size(), 1u);
  EXPECT_NE(n.warnings[0].find("not played by browsers: mp4v"), std::string::npos) << n.warnings[0];
  EXPECT_EQ(n.clip_frames, 0);
  EXPECT_EQ(report_slurp(none / "index.html").find("<video "), std::string::npos);
  for (const auto& entry : fs::directory_iterator(none))  // no probe or clip file left behind
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
}

TEST_F(SyntheticMotion, RendererDrawsBothBodies) {
  make(10, 0.8);
  OffscreenRenderer renderer(160, 200);
  PoseComparisonScene scene(Subject{}, qpos_names(humanoid_));
  const cv::Mat image = scene.render(renderer, &truth_[5].qpos, &poses_[5].qpos, "t = 0.05 s");
  ASSERT_EQ(image.cols, 3 * 160);
  ASSERT_EQ(image.rows, 200);
  ASSERT_EQ(image.type(), CV_8UC3);
  cv::Scalar mean, stddev;
  cv::meanStdDev(image, mean, stddev);
  EXPECT_GT(stddev[0] + stddev[1] + stddev[2], 10.0);
  // the truth panel holds grey body pixels, the reconstruction panel orange ones
  auto pixels = [&](int panel, auto predicate) {
    int n = 0;
    for (int y = 0; y < image.rows; ++y) {
      for (int x = panel * 160; x < (panel + 1) * 160; ++x) {
        const cv::Vec3b p = image.at<cv::Vec3b>(y, x);
        if (predicate(p[2], p[1], p[0])) ++n;
      }
    }
    return n;
  };
  auto orange = [](int r, int g, int b) { return r > 120 && r - b > 80 && g > b + 20; };
  EXPECT_EQ(pixels(0, orange), 0);
  EXPECT_GT(pixels(1, orange), 200);
  EXPECT_GT(pixels(2, orange), 100);
  // the body differs from the floor and sky: render the truth panel again without bodies
  mjvOption none;
  mjv_defaultOption(&none);
  none.geomgroup[1] = none.geomgroup[2] = 0;
  ModelPtr model = compile_mjcf(scene.mjcf());
  mjData* d = mj_makeData(model.get());
  for (int i = 0; i < scene.body_nq(); ++i) d->qpos[i] = d->qpos[scene.body_nq() + i] = truth_[5].qpos(i);
  RenderCamera camera;
  camera.lookat = Eigen::Vector3d(0, 0, 0.5 * 1.75);
  camera.distance = 1.65 * 1.75;
  const cv::Mat empty = renderer.render(model.get(), d, camera, &none);
  mjvOption bodies = none;
  bodies.geomgroup[1] = 1;
  const cv::Mat full = renderer.render(model.get(), d, camera, &bodies);
  mj_deleteData(d);
  cv::Mat diff;
  cv::absdiff(full, empty, diff);
  cv::Mat grey;
  cv::cvtColor(diff, grey, cv::COLOR_BGR2GRAY);
  const int changed = cv::countNonZero(grey > 30);
  EXPECT_GT(changed, 0.02 * grey.total()) << changed << " of " << grey.total() << " pixels";
  const std::vector<unsigned char> png = encode_png(image);
  EXPECT_GT(png.size(), 2000u);
  EXPECT_EQ(png[1], 'P');
}

// the columns' threshold names are metric_map's names, every one of them
TEST(EvaluationTables, ColumnThresholdNamesAreMetricMapNames) {
  std::set<std::string> columns, map;
  for (const MetricColumn& c : metric_columns()) columns.insert(c.threshold);
  for (const auto& kv : metric_map(Metrics{})) map.insert(kv.first);
  EXPECT_EQ(columns, map);
}

}  // namespace
}  // namespace forcecap::app
