#include "app/report.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "app/balance.h"
#include "app/plot_svg.h"
#include "app/render.h"
#include "app/video.h"
#include "sim/rig.h"

namespace forcecap::app {

namespace {

namespace fs = std::filesystem;

constexpr const char* kTruthColour = "#555555";
constexpr const char* kPoseColour = "#e8741a";

constexpr const char* kStyle = R"(
body { font-family: sans-serif; margin: 24px; color: #222; max-width: 1400px; }
h1 { margin-bottom: 4px; } h2 { border-bottom: 1px solid #ccc; padding-bottom: 4px; margin-top: 36px; }
table { border-collapse: collapse; font-size: 12px; margin: 8px 0; }
th, td { border: 1px solid #ccc; padding: 3px 6px; text-align: right; }
th { background: #f0f0f0; } td.name { text-align: left; }
tr.mean td { font-weight: bold; background: #fafafa; }
td.over { background: #f8d0d0; } td.best { background: #d4f0d4; font-weight: bold; }
.plots { display: flex; flex-wrap: wrap; gap: 8px; }
.plots svg { border: 1px solid #eee; }
.tables { display: flex; flex-wrap: wrap; gap: 16px; align-items: flex-start; }
figure { display: inline-block; margin: 6px; } figcaption { font-size: 12px; color: #444; }
.note { color: #a33; } .physics { font-size: 13px; color: #444; }
nav a { margin-right: 12px; font-size: 13px; }
)";

std::string anchor(const ScenarioEvaluation& e) {
  std::string id = "s-" + e.name + (e.method.empty() ? "" : "-" + e.method);
  for (char& c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-';
    if (!ok) c = '_';
  }
  return id;
}

std::string cell(double v, const char* cls = nullptr) {
  std::string out = "<td";
  if (cls) out += std::string(" class=\"") + cls + "\"";
  return out + ">" + xml_escape(format_metric(v)) + "</td>";
}

std::vector<double> degrees(const std::vector<double>& rad) {
  std::vector<double> out(rad.size());
  for (std::size_t i = 0; i < rad.size(); ++i) out[i] = rad[i] * 180.0 / M_PI;
  return out;
}

// everything drawn for one scenario
struct ScenarioSection {
  std::string html;
  int plots = 0;
  int stills = 0;
  std::vector<std::string> warnings;
};

class StillRenderer {
 public:
  StillRenderer(int width, int height) : width_(width), height_(height) {}
  // the shared renderer, created on first use; null (with the reason kept) when OSMesa fails
  OffscreenRenderer* get() {
    if (!renderer_ && failure_.empty()) {
      try {
        renderer_ = std::make_unique<OffscreenRenderer>(width_, height_);
      } catch (const std::exception& e) {
        failure_ = e.what();
      }
    }
    return renderer_.get();
  }
  const std::string& failure() const { return failure_; }

 private:
  int width_, height_;
  std::unique_ptr<OffscreenRenderer> renderer_;
  std::string failure_;
};

std::string svg_block(const std::vector<PlotSeries>& series, const std::string& title,
                      const std::string& y_label, double min_y_span, int& plots, int width = 440,
                      int height = 260) {
  PlotOptions o;
  o.min_y_span = min_y_span;
  o.title = title;
  o.x_label = "time (s)";
  o.y_label = y_label;
  o.width = width;
  o.height = height;
  ++plots;
  return plot_svg(series, o);
}

void plots_and_stills(const ScenarioEvaluation& e, const ReportOptions& options, StillRenderer& stills,
                      ScenarioSection& out) {
  const Humanoid humanoid = make_humanoid(e.subject);
  const std::vector<std::string> names = e.qpos_names.empty() ? qpos_names(humanoid) : e.qpos_names;
  if (names != qpos_names(humanoid)) {
    throw std::invalid_argument("the qpos columns do not match the subject's humanoid");
  }
  const BodyModel body(humanoid);
  const FrameSeries series = frame_series(body, e.truth, e.poses, options.max_dt_s);
  if (series.t.empty()) throw std::invalid_argument("no pose frame lies near a truth record");
  std::ostringstream html;

  // the paper's Fig. 5: COM true vs reconstructed
  html << "<h3>Centre of mass</h3>\n<div class=\"plots\">\n";
  const std::array<const char*, 3> axes = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    html << svg_block({{"true", series.t, series.com_true[a], kTruthColour, false},
                       {"reconstructed", series.t, series.com_pose[a], kPoseColour, false}},
                      std::string("COM ") + axes[a], std::string("c_") + axes[a] + " (m)", 0.02, out.plots);
  }
  html << "</div>\n";

  // the paper's Fig. 6: joint angles true vs reconstructed
  std::ostringstream joints;
  for (const std::string& joint : options.joints) {
    const auto it = std::find(names.begin(), names.end(), joint);
    if (it == names.end()) continue;
    const auto col = static_cast<Eigen::Index>(it - names.begin());
    std::vector<double> q_true, q_pose;
    for (std::size_t i = 0; i < series.t.size(); ++i) {
      q_true.push_back(e.truth[series.truth_index[i]].qpos(col));
      q_pose.push_back(e.poses[series.pose_index[i]].qpos(col));
    }
    joints << svg_block({{"true", series.t, degrees(q_true), kTruthColour, false},
                         {"reconstructed", series.t, degrees(q_pose), kPoseColour, false}},
                        joint.substr(0, 2) == "q_" ? joint.substr(2) : joint, "angle (deg)", 2.0, out.plots, 340,
                        220);
  }
  if (!joints.str().empty()) html << "<h3>Joint angles</h3>\n<div class=\"plots\">\n" << joints.str() << "</div>\n";

  // errors over time
  html << "<h3>Errors over time</h3>\n<div class=\"plots\">\n";
  html << svg_block({{"horizontal", series.t, series.com_err_h_cm, "#1f77b4", false},
                     {"vertical", series.t, series.com_err_v_cm, "#2ca02c", true}},
                    "COM error", "error (cm)", 0.5, out.plots, 660);
  html << svg_block({{"MPJPE", series.t, series.mpjpe_cm, "#d62728", false}}, "MPJPE per frame",
                    "error (cm)", 0.5, out.plots, 660);
  html << "</div>\n";

  // stills at the worst frames
  if (options.stills > 0) {
    // the worst of the scored frames (the calibration T-pose is not scored)
    std::vector<double> scored_mpjpe = series.mpjpe_cm;
    for (std::size_t i = 0; i < scored_mpjpe.size(); ++i) {
      if (series.t[i] < e.scored_from_s) scored_mpjpe[i] = NAN;
    }
    const auto worst = worst_frames(scored_mpjpe, series.t, options.stills, options.min_still_gap_s);
    OffscreenRenderer* renderer = stills.get();
    html << "<h3>Worst frames by MPJPE</h3>\n";
    if (!renderer) {
      out.warnings.push_back(e.name + ": stills not rendered: " + stills.failure());
      html << "<p class=\"note\">Stills not rendered: " << xml_escape(stills.failure()) << "</p>\n";
    } else {
      PoseComparisonScene scene(e.subject, names, e.boards);
      html << "<div>\n";
      for (std::size_t w : worst) {
        char caption[96];
        std::snprintf(caption, sizeof caption, "t = %.2f s, MPJPE %.1f cm", series.t[w], series.mpjpe_cm[w]);
        const cv::Mat image = scene.render(*renderer, &e.truth[series.truth_index[w]].qpos,
                                           &e.poses[series.pose_index[w]].qpos, caption);
        html << "<figure><img src=\"data:image/png;base64," << base64_encode(encode_png(image))
             << "\" width=\"" << image.cols << "\" height=\"" << image.rows << "\" alt=\"frame "
             << series.pose_index[w] << "\"><figcaption>pose frame " << series.pose_index[w] << ", "
             << caption << ": truth (grey), reconstructed (orange), overlay</figcaption></figure>\n";
        ++out.stills;
      }
      html << "</div>\n";
    }
  }
  out.html += html.str();
}

// the scenario with the largest MPJPE among those with truth and poses; null when none has one
const ScenarioEvaluation* worst_scenario(const std::vector<ScenarioEvaluation>& evaluations) {
  const ScenarioEvaluation* worst = nullptr;
  for (const auto& e : evaluations) {
    if (e.truth.empty() || e.poses.empty() || !std::isfinite(e.metrics.mpjpe_cm)) continue;
    if (!worst || e.metrics.mpjpe_cm > worst->metrics.mpjpe_cm) worst = &e;
  }
  return worst;
}

// A short clip of the worst scenario around its worst scored frame, inline in a codec browsers
// play (the first of options.clip_codecs this OpenCV writes). Renders with its own small renderer
// (the stills' one has the stills' size).
std::string clip_section(const std::vector<ScenarioEvaluation>& evaluations, const ReportOptions& options,
                         const fs::path& dir, ReportResult& result) {
  const ScenarioEvaluation* e = worst_scenario(evaluations);
  if (!e || !(options.clip_seconds > 0)) return "";
  std::ostringstream html;
  html << "<section id=\"clip\">\n<h2>Clip of the worst scenario</h2>\n";
  fs::path file;
  try {
    const BrowserVideoFormat format = first_browser_video_format(dir, options.clip_codecs);
    file = dir / ("worst_clip.tmp" + format.extension);
    const Humanoid humanoid = make_humanoid(e->subject);
    const std::vector<std::string> names = e->qpos_names.empty() ? qpos_names(humanoid) : e->qpos_names;
    const FrameSeries series = frame_series(BodyModel(humanoid), e->truth, e->poses, options.max_dt_s);
    std::vector<double> scored = series.mpjpe_cm;
    for (std::size_t i = 0; i < scored.size(); ++i) {
      if (series.t[i] < e->scored_from_s) scored[i] = NAN;
    }
    const auto worst = worst_frames(scored, series.t, 1, 0);
    const double centre = worst.empty() ? 0.5 * (e->poses.front().t + e->poses.back().t) : series.t[worst[0]];
    ClipOptions clip;
    clip.fps = options.clip_fps;
    clip.start_s = std::max(e->poses.front().t,
                            std::min(centre - 0.5 * options.clip_seconds, e->poses.back().t - options.clip_seconds));
    clip.end_s = clip.start_s + options.clip_seconds;
    clip.fourcc = format.fourcc;
    PoseComparisonScene scene(e->subject, names, e->boards);
    OffscreenRenderer renderer(options.clip_width, options.clip_height);
    renderer.set_shadows(false);
    const VideoResult v = write_comparison_video(file, scene, renderer, e->truth, e->poses, e->name, clip);
    std::ifstream in(file, std::ios::binary);
    const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    in.close();
    fs::remove(file);
    if (bytes.empty()) throw std::runtime_error(file.string() + ": the video writer wrote nothing");
    char caption[200];
    std::snprintf(caption, sizeof caption,
                  "%s (%s): %.2f to %.2f s, %d frames at %g fps, codec %s; MPJPE %.1f cm over the scenario",
                  e->name.c_str(), e->method.c_str(), clip.start_s, clip.start_s + (v.frames - 1) / clip.fps,
                  v.frames, clip.fps, v.fourcc.c_str(), e->metrics.mpjpe_cm);
    html << "<figure><video controls loop muted autoplay playsinline width=\"" << v.size.width << "\" height=\""
         << v.size.height << "\" src=\"data:" << format.mime << ";base64," << base64_encode(bytes)
         << "\"></video><figcaption>" << xml_escape(caption)
         << ": truth (grey), reconstructed (orange), overlay</figcaption></figure>\n";
    result.clip_frames = v.frames;
  } catch (const std::exception& ex) {
    std::error_code ec;
    if (!file.empty()) fs::remove(file, ec);
    result.warnings.push_back(e->name + ": clip not rendered: " + ex.what());
    html << "<p class=\"note\">Clip not rendered: " << xml_escape(ex.what()) << "</p>\n";
  }
  html << "</section>\n";
  return html.str();
}

// the posturography of a scenario's board COP: the measured COP, which the reconstruction does
// not change (docs/posturography.md)
BalanceAnalysis board_balance(const ScenarioEvaluation& e) {
  Session session;
  session.meta.boards = e.boards;
  if (!e.calibration_json.empty()) session.meta.calibration_json = e.calibration_json;
  session.boards = e.board_samples;
  const BalanceCalibration c = balance_calibration(session, e.name + " (calibration)");
  return analyze_balance(e.name, session.boards, c.cal, c.calibrated);
}

// the statokinesigram of the whole session, or nothing when the scenario has no COP
std::string balance_block(const BalanceAnalysis* balance, int& plots) {
  if (!balance || !balance->whole) return "";
  ++plots;
  return "<h3>Board COP</h3>\n<div class=\"plots\">\n" +
         statokinesigram_svg(balance->series, 0, balance->series.samples.size(), *balance->whole,
                             "Statokinesigram of the board COP", 380) +
         "</div>\n";
}

ScenarioSection scenario_section(const ScenarioEvaluation& e, const ReportOptions& options,
                                 StillRenderer& stills, const BalanceAnalysis* balance) {
  ScenarioSection out;
  std::ostringstream head;
  head << "<section id=\"" << anchor(e) << "\">\n<h2>" << xml_escape(e.name)
       << (e.method.empty() ? "" : " (" + xml_escape(e.method) + ")") << "</h2>\n";
  const std::string step = step_words(e.physics);  // the rig's step, when known
  char physics[240];
  std::snprintf(physics, sizeof physics,
                "%d frames; subject %.2f m, %.0f kg; rig Newton residual %.3f %% of body weight%s, Euler "
                "residual %.3f %%; %s",
                e.frames, e.subject.height, e.subject.mass, e.physics.newton_residual_pct_bw, step.c_str(),
                e.physics.euler_residual_pct, e.physics.fell ? "FELL" : "did not fall");
  head << "<p class=\"physics\">" << xml_escape(physics);
  if (!e.physics.failure.empty()) head << " (" << xml_escape(e.physics.failure) << ")";
  head << "</p>\n";
  if (!e.failure.empty()) head << "<p class=\"note\">FAILED: " << xml_escape(e.failure) << "</p>\n";
  out.html = head.str();
  if (e.truth.empty() || e.poses.empty()) {
    out.html += "<p class=\"note\">No truth and poses available for this scenario: metrics only.</p>\n";
  } else {
    try {
      plots_and_stills(e, options, stills, out);
    } catch (const std::exception& ex) {
      out.warnings.push_back(e.name + ": plots not drawn: " + ex.what());
      out.html += "<p class=\"note\">Plots not drawn: " + xml_escape(ex.what()) + "</p>\n";
    }
  }
  out.html += balance_block(balance, out.plots);
  out.html += "</section>\n";
  return out;
}

}  // namespace

FrameSeries frame_series(const BodyModel& body, const std::vector<TruthRecord>& truth,
                         const std::vector<PoseRecord>& poses, double max_dt_s) {
  FrameSeries out;
  if (truth.empty()) return out;
  BodyData data(body);
  std::array<int, kNumSkeletonJoints> sites{};
  for (int j = 0; j < kNumSkeletonJoints; ++j) {
    sites[j] = body.site((std::string("kin_") + skeleton_joint_names()[j]).c_str());
  }
  auto joints = [&](const Eigen::VectorXd& qpos, const char* what) {
    if (qpos.size() != body.nq()) {
      throw std::invalid_argument(std::string(what) + " qpos has " + std::to_string(qpos.size()) +
                                  " values, the body has " + std::to_string(body.nq()));
    }
    set_state(body, data, qpos);
    std::array<Eigen::Vector3d, kNumSkeletonJoints> x;
    for (int j = 0; j < kNumSkeletonJoints; ++j) x[j] = site_position(body, data, sites[j]);
    return x;
  };
  std::size_t ti = 0;
  for (std::size_t pi = 0; pi < poses.size(); ++pi) {
    const PoseRecord& pose = poses[pi];
    while (ti + 1 < truth.size() && std::abs(truth[ti + 1].t - pose.t) <= std::abs(truth[ti].t - pose.t)) ++ti;
    const TruthRecord& tr = truth[ti];
    if (std::abs(tr.t - pose.t) > max_dt_s) continue;
    const auto xt = joints(tr.qpos, "true");
    const auto xp = joints(pose.qpos, "reconstructed");
    double sum = 0;
    for (int j = 0; j < kNumSkeletonJoints; ++j) sum += (xt[j] - xp[j]).norm();
    out.pose_index.push_back(pi);
    out.truth_index.push_back(ti);
    out.t.push_back(pose.t);
    for (int a = 0; a < 3; ++a) {
      out.com_true[a].push_back(tr.com(a));
      out.com_pose[a].push_back(pose.com(a));
    }
    out.com_err_h_cm.push_back(100 * (tr.com - pose.com).head<2>().norm());
    out.com_err_v_cm.push_back(100 * std::abs(tr.com.z() - pose.com.z()));
    out.mpjpe_cm.push_back(100 * sum / kNumSkeletonJoints);
  }
  return out;
}

std::vector<std::size_t> worst_frames(const std::vector<double>& error, const std::vector<double>& t,
                                      int count, double min_gap) {
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < error.size() && i < t.size(); ++i) {
    if (!std::isnan(error[i])) order.push_back(i);
  }
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return error[a] > error[b]; });
  std::vector<std::size_t> chosen;
  for (std::size_t i : order) {
    if (static_cast<int>(chosen.size()) >= count) break;
    const bool far = std::all_of(chosen.begin(), chosen.end(),
                                 [&](std::size_t c) { return std::abs(t[c] - t[i]) >= min_gap; });
    if (far) chosen.push_back(i);
  }
  return chosen;
}

std::string metrics_table_html(const std::vector<ScenarioEvaluation>& evaluations) {
  std::ostringstream h;
  h << "<table class=\"metrics\">\n<tr><th>scenario</th><th>method</th><th>frames</th><th>newton %</th>"
       "<th>fell</th>";
  for (const MetricColumn& c : metric_columns()) h << "<th>" << xml_escape(c.header) << "</th>";
  h << "<th>p50 us</th><th>p99 us</th><th>status</th></tr>\n";
  for (const auto& e : evaluations) {
    h << "<tr><td class=\"name\"><a href=\"#" << anchor(e) << "\">" << xml_escape(e.name) << "</a></td>"
      << "<td class=\"name\">" << xml_escape(e.method) << "</td><td>" << e.frames << "</td>"
      << cell(e.physics.newton_residual_pct_bw) << "<td" << (e.physics.fell ? " class=\"over\">YES" : ">no")
      << "</td>";
    for (const MetricColumn& c : metric_columns()) {
      const double v = e.metrics.*c.field;
      const auto th = e.thresholds.find(c.threshold);
      const bool over = th != e.thresholds.end() && (c.absolute ? std::abs(v) : v) > th->second;
      h << cell(v, over ? "over" : nullptr);
    }
    h << cell(e.us_per_frame_p50) << cell(e.us_per_frame_p99)
      << (e.failure.empty() ? "<td class=\"name\">ok</td>"
                            : "<td class=\"name over\">FAILED: " + xml_escape(e.failure) + "</td>")
      << "</tr>\n";
  }
  // one mean row per method: the mean over the scored scenarios, the failed ones counted
  for (const std::string& method : methods_in_order(evaluations)) {
    const EvaluationSummary s = summarize(of_method(evaluations, method));
    h << "<tr class=\"mean\"><td class=\"name\">" << xml_escape(mean_label(s)) << "</td><td class=\"name\">"
      << xml_escape(method) << "</td><td>" << s.frames << "</td>" << cell(s.newton_residual_pct_bw) << "<td>"
      << s.fell << "</td>";
    for (const MetricColumn& c : metric_columns()) h << cell(s.metrics.*c.field);
    h << cell(s.us_per_frame_p50) << cell(s.us_per_frame_p99)
      << (s.failed == 0 ? "<td class=\"name\">ok</td>"
                        : "<td class=\"name over\">" + std::to_string(s.failed) + " FAILED</td>")
      << "</tr>\n";
  }
  h << "</table>\n";
  return h.str();
}

std::string compare_table_html(const std::vector<CompareRow>& rows) {
  const auto best = best_rows(rows);
  std::ostringstream h;
  h << "<table class=\"compare\">\n<tr><th>method</th><th>failed</th>";
  for (const MetricColumn& c : metric_columns()) h << "<th>" << xml_escape(c.header) << "</th>";
  h << "<th>p50 us</th><th>p99 us</th></tr>\n";
  for (std::size_t r = 0; r < rows.size(); ++r) {
    std::vector<double> values;
    for (const MetricColumn& c : metric_columns()) values.push_back(rows[r].metrics.*c.field);
    values.push_back(rows[r].us_per_frame_p50);
    values.push_back(rows[r].us_per_frame_p99);
    h << "<tr><td class=\"name\">" << xml_escape(rows[r].method) << "</td><td"
      << (rows[r].failed > 0 ? " class=\"over\">" : ">") << rows[r].failed << "/" << rows[r].scenarios
      << "</td>";
    for (std::size_t c = 0; c < values.size(); ++c) {
      const bool is_best = std::find(best[c].begin(), best[c].end(), r) != best[c].end();
      h << (is_best ? "<td class=\"best\">" : "<td>") << xml_escape(format_metric(values[c]))
        << (is_best ? "*" : "") << "</td>";
    }
    h << "</tr>\n";
  }
  h << "</table>\n<p class=\"physics\">* best in its column (smallest; smallest magnitude for drift) "
       "among the methods with the fewest failed scenarios; failed scenarios are counted, never "
       "averaged</p>\n";
  return h.str();
}

std::string tables_html(const std::vector<ScenarioEvaluation>& evaluations) {
  std::ostringstream h;
  // one table with a row group per accuracy table: the three sets of numbers in the same columns
  h << "<table class=\"compare\">\n<tr><th>table</th><th>method</th><th>scenarios</th><th>failed</th>";
  for (const MetricColumn& c : metric_columns()) h << "<th>" << xml_escape(c.header) << "</th>";
  h << "</tr>\n";
  for (const std::string& table : table_names()) {
    const std::vector<ScenarioEvaluation> in_table = of_table(evaluations, table);
    const std::vector<CompareRow> rows = compare_rows(in_table);
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const CompareRow& r = rows[i];
      h << "<tr>";
      // the table's title once, over its whole row group
      if (i == 0) {
        h << "<td class=\"name\" rowspan=\"" << rows.size() << "\">" << xml_escape(table_title(table)) << "</td>";
      }
      h << "<td class=\"name\">" << xml_escape(r.method) << "</td><td>" << r.scenarios << "</td><td"
        << (r.failed > 0 ? " class=\"over\">" : ">") << r.failed << "</td>";
      for (const MetricColumn& c : metric_columns()) h << cell(r.metrics.*c.field);
      h << "</tr>\n";
    }
  }
  h << "</table>\n<p class=\"physics\">Means over the scored scenarios of each table; failed ones "
       "counted, never averaged. Each table's methods, best marked:</p>\n";
  h << "<div class=\"tables\">\n";
  for (const std::string& table : table_names()) {
    const std::vector<ScenarioEvaluation> in_table = of_table(evaluations, table);
    if (in_table.empty()) continue;
    h << "<div>\n<h3>" << xml_escape(table_title(table)) << "</h3>\n"
      << compare_table_html(compare_rows(in_table)) << "</div>\n";
  }
  h << "</div>\n";
  return h.str();
}

std::string base64_encode(const std::vector<unsigned char>& bytes) {
  static const char* alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (bytes[i] << 16) | (bytes[i + 1] << 8) | bytes[i + 2];
    out += alphabet[(v >> 18) & 63];
    out += alphabet[(v >> 12) & 63];
    out += alphabet[(v >> 6) & 63];
    out += alphabet[v & 63];
  }
  if (i + 1 == bytes.size()) {
    const unsigned v = bytes[i] << 16;
    out += alphabet[(v >> 18) & 63];
    out += alphabet[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == bytes.size()) {
    const unsigned v = (bytes[i] << 16) | (bytes[i + 1] << 8);
    out += alphabet[(v >> 18) & 63];
    out += alphabet[(v >> 12) & 63];
    out += alphabet[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

ReportResult write_report(const std::filesystem::path& dir,
                          const std::vector<ScenarioEvaluation>& evaluations,
                          const ReportOptions& options) {
  ReportResult result;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir.string() + ": cannot create directory: " + ec.message());
  result.index = dir / "index.html";

  StillRenderer stills(options.still_width, options.still_height);
  // the board COP's posturography, once per scenario (every method reads the same boards)
  std::map<std::string, BalanceAnalysis> balance;
  std::vector<MeasuresRow> balance_rows;
  for (const auto& e : evaluations) {
    if (e.board_samples.empty() || balance.count(e.name)) continue;
    try {
      const BalanceAnalysis& a = balance.emplace(e.name, board_balance(e)).first->second;
      if (a.whole) balance_rows.push_back({e.name, *a.whole});
    } catch (const std::exception& ex) {
      result.warnings.push_back(e.name + ": no posturography: " + ex.what());
    }
  }
  std::vector<ScenarioSection> sections;
  std::map<std::string, bool> drawn;
  for (const auto& e : evaluations) {
    const auto it = balance.find(e.name);
    const bool first = !drawn[e.name];
    drawn[e.name] = true;
    sections.push_back(scenario_section(e, options, stills, first && it != balance.end() ? &it->second : nullptr));
  }

  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>"
       << xml_escape(options.title) << "</title>\n<style>" << kStyle << "</style>\n</head>\n<body>\n"
       << "<h1>" << xml_escape(options.title) << "</h1>\n"
       << "<p class=\"physics\">" << evaluations.size()
       << " scenario(s). Grey: truth from the rig; orange: reconstruction. docs/report.md explains "
          "every plot; docs/metrics.md every metric.</p>\n<nav>";
  for (const auto& e : evaluations) {
    html << "<a href=\"#" << anchor(e) << "\">" << xml_escape(e.name)
         << (e.method.empty() ? "" : " (" + xml_escape(e.method) + ")") << "</a>";
  }
  html << "</nav>\n<section id=\"summary\">\n<h2>Summary</h2>\n" << metrics_table_html(evaluations)
       << "</section>\n";
  if (!balance_rows.empty()) {
    html << "<section id=\"posturography\">\n<h2>Posturography of the board COP</h2>\n<p class=\"physics\">"
            "The measured COP of the whole session per scenario (the reconstruction does not change it), "
            "window-averaged at "
         << CopResampleParams{}.rate_hz
         << " Hz; AP = world x, ML = world y. docs/posturography.md defines every measure.</p>\n"
         << measures_table_html(balance_rows, "scenario") << "</section>\n";
  }
  html << clip_section(evaluations, options, dir, result);
  for (const auto& [title, body] : options.extra_sections) {
    html << "<section>\n<h2>" << xml_escape(title) << "</h2>\n" << body << "\n</section>\n";
  }
  for (auto& s : sections) {
    html << s.html;
    result.plots += s.plots;
    result.stills += s.stills;
    result.warnings.insert(result.warnings.end(), s.warnings.begin(), s.warnings.end());
  }
  html << "</body>\n</html>\n";

  // through a temporary file: a failed write leaves the earlier report
  replace_file(result.index, html.str());
  return result;
}

}  // namespace forcecap::app
