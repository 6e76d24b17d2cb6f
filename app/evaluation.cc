#include "app/evaluation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

namespace forcecap::app {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// a number, or null when it is not finite
json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// sets a dotted key ("a.b") in an object
void set_dotted(json& object, const std::string& key, const json& value) {
  const auto dot = key.find('.');
  if (dot == std::string::npos) {
    object[key] = value;
  } else {
    object[key.substr(0, dot)][key.substr(dot + 1)] = value;
  }
}

json metrics_json(const Metrics& m) {
  json out = json::object();
  for (const MetricColumn& c : metric_columns()) set_dotted(out, c.key, number(m.*c.field));
  return out;
}

const char* sex_name(Sex s) { return s == Sex::kFemale ? "female" : "male"; }

json summary_json(const EvaluationSummary& s) {
  return {{"scenarios", s.scenarios},
          {"failed", s.failed},
          {"frames", s.frames},
          {"physics",
           {{"newton_residual_pct_bw", number(s.newton_residual_pct_bw)},
            {"euler_residual_pct", number(s.euler_residual_pct)},
            {"fell", s.fell}}},
          {"metrics", metrics_json(s.metrics)},
          {"timing",
           {{"us_per_frame_p50", number(s.us_per_frame_p50)},
            {"us_per_frame_p99", number(s.us_per_frame_p99)}}}};
}

json scenario_json(const ScenarioEvaluation& e, const fs::path& session) {
  json thresholds = json::object();
  for (const auto& [key, value] : e.thresholds) thresholds[key] = number(value);
  json boards = json::array();
  for (const BoardPose& b : e.boards) boards.push_back({{"x", b.x}, {"y", b.y}, {"yaw", b.yaw}});
  json out = {{"name", e.name},
          {"method", e.method},
          {"frames", e.frames},
          {"subject",
           {{"height", e.subject.height}, {"mass", e.subject.mass}, {"sex", sex_name(e.subject.sex)}}},
          {"physics",
           {{"newton_residual_pct_bw", number(e.physics.newton_residual_pct_bw)},
            {"euler_residual_pct", number(e.physics.euler_residual_pct)},
            {"fell", e.physics.fell},
            {"foot_slid", e.physics.foot_slid},
            {"failure", e.physics.failure}}},
          {"metrics", metrics_json(e.metrics)},
          {"timing",
           {{"us_per_frame_p50", number(e.us_per_frame_p50)},
            {"us_per_frame_p99", number(e.us_per_frame_p99)}}},
          {"thresholds", thresholds},
          {"boards", boards},
          {"session", session.generic_string()},
          {"failure", e.failure.empty() ? json(nullptr) : json(e.failure)},
          {"scored_from_s", std::isfinite(e.scored_from_s) ? json(e.scored_from_s) : json("all")}};
  // the rig's step, when the run got far enough to have one
  if (e.physics.timestep_s > 0) out["physics"]["timestep_s"] = e.physics.timestep_s;
  if (!e.table.empty()) out["table"] = e.table;
  return out;
}

// typed access with errors that name the file, the scenario and the key
struct Reader {
  const std::string& file;
  std::string where;

  [[noreturn]] void fail(const std::string& key, const std::string& reason) const {
    throw std::runtime_error(file + ": " + where + key + ": " + reason);
  }
  const json& at(const json& object, const std::string& key) const {
    if (!object.is_object()) fail(key, "parent is not an object");
    const auto it = object.find(key);
    if (it == object.end()) fail(key, "missing");
    return *it;
  }
  double num(const json& object, const std::string& key) const {
    const json& v = at(object, key);
    if (v.is_null()) return kNaN;
    if (!v.is_number()) fail(key, "not a number");
    return v.get<double>();
  }
  double dotted(const json& object, const std::string& key) const {
    const auto dot = key.find('.');
    if (dot == std::string::npos) return num(object, key);
    return num(at(object, key.substr(0, dot)), key.substr(dot + 1));
  }
  int integer(const json& object, const std::string& key) const {
    const json& v = at(object, key);
    if (!v.is_number_integer()) fail(key, "not an integer");
    const auto i = v.get<long long>();
    if (i < 0 || i > std::numeric_limits<int>::max()) fail(key, "out of range");
    return static_cast<int>(i);
  }
  bool boolean(const json& object, const std::string& key) const {
    const json& v = at(object, key);
    if (!v.is_boolean()) fail(key, "not true or false");
    return v.get<bool>();
  }
  std::string text(const json& object, const std::string& key) const {
    const json& v = at(object, key);
    if (!v.is_string()) fail(key, "not a string");
    return v.get<std::string>();
  }
};

ScenarioEvaluation scenario_from_json(const json& s, const std::string& file, std::size_t index) {
  Reader r{file, "scenarios[" + std::to_string(index) + "]."};
  ScenarioEvaluation e;
  e.name = r.text(s, "name");
  r.where = "scenario " + e.name + ": ";
  e.method = s.contains("method") ? r.text(s, "method") : std::string();
  e.frames = r.integer(s, "frames");
  const json& physics = r.at(s, "physics");
  e.physics.newton_residual_pct_bw = r.num(physics, "newton_residual_pct_bw");
  e.physics.euler_residual_pct =
      physics.contains("euler_residual_pct") ? r.num(physics, "euler_residual_pct") : kNaN;
  e.physics.fell = r.boolean(physics, "fell");
  if (physics.contains("foot_slid")) e.physics.foot_slid = r.boolean(physics, "foot_slid");
  if (physics.contains("failure")) e.physics.failure = r.text(physics, "failure");
  if (physics.contains("timestep_s")) {
    e.physics.timestep_s = r.num(physics, "timestep_s");
    if (!(std::isfinite(e.physics.timestep_s) && e.physics.timestep_s > 0)) r.fail("timestep_s", "not a step");
  }
  const json& metrics = r.at(s, "metrics");
  e.metrics.frames = e.frames;
  for (const MetricColumn& c : metric_columns()) e.metrics.*c.field = r.dotted(metrics, c.key);
  const json& timing = r.at(s, "timing");
  e.us_per_frame_p50 = r.num(timing, "us_per_frame_p50");
  e.us_per_frame_p99 = r.num(timing, "us_per_frame_p99");
  if (s.contains("subject")) {
    const json& subject = r.at(s, "subject");
    e.subject.height = r.num(subject, "height");
    e.subject.mass = r.num(subject, "mass");
    const std::string sex = r.text(subject, "sex");
    if (sex != "male" && sex != "female") r.fail("subject.sex", "neither male nor female: " + sex);
    e.subject.sex = sex == "female" ? Sex::kFemale : Sex::kMale;
  }
  if (s.contains("thresholds")) {
    const json& thresholds = r.at(s, "thresholds");
    if (!thresholds.is_object()) r.fail("thresholds", "not an object");
    for (const auto& [key, value] : thresholds.items()) e.thresholds[key] = r.num(thresholds, key);
  }
  if (s.contains("boards")) {
    const json& boards = r.at(s, "boards");
    if (!boards.is_array() || boards.size() != kNumBoards) r.fail("boards", "not an array of two boards");
    for (int b = 0; b < kNumBoards; ++b) {
      e.boards[b] = {r.num(boards[b], "x"), r.num(boards[b], "y"), r.num(boards[b], "yaw")};
    }
  }
  if (s.contains("session")) e.session = r.text(s, "session");
  if (s.contains("failure") && !s["failure"].is_null()) {
    e.failure = r.text(s, "failure");
    if (e.failure.empty()) r.fail("failure", "empty (null when the scenario was scored)");
  }
  if (s.contains("scored_from_s")) {
    const json& from = s["scored_from_s"];
    if (from.is_string() && from.get<std::string>() == "all") {
      e.scored_from_s = -std::numeric_limits<double>::infinity();
    } else {
      e.scored_from_s = r.num(s, "scored_from_s");
    }
  }
  if (s.contains("table")) e.table = r.text(s, "table");
  return e;
}

}  // namespace

std::string format_metric(double v) {
  if (std::isnan(v)) return "-";
  char buf[32];
  const double a = std::abs(v);
  if (a >= 100) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
  } else if (a >= 10) {
    std::snprintf(buf, sizeof buf, "%.1f", v);
  } else {
    std::snprintf(buf, sizeof buf, "%.2f", v);
  }
  return buf;
}

namespace {

// pads every column to its widest cell; the first `left` columns (and the last, when last_left)
// are left-aligned; a rule under the header and before each row index in `rules`
std::string format_table(const std::vector<std::vector<std::string>>& rows, std::size_t left,
                         const std::vector<std::size_t>& rules = {}, bool last_left = false) {
  std::vector<std::size_t> width;
  for (const auto& row : rows) {
    if (width.size() < row.size()) width.resize(row.size(), 0);
    for (std::size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
  }
  std::size_t total = 0;
  for (std::size_t w : width) total += w + 2;
  std::ostringstream out;
  for (std::size_t r = 0; r < rows.size(); ++r) {
    if (r == 1 || std::find(rules.begin(), rules.end(), r) != rules.end()) {
      out << std::string(total, '-') << "\n";
    }
    std::string line;
    for (std::size_t c = 0; c < rows[r].size(); ++c) {
      const std::string& cell = rows[r][c];
      const std::string fill(width[c] - cell.size(), ' ');
      const bool left_aligned = c < left || (last_left && c + 1 == width.size());
      line += left_aligned ? cell + fill : fill + cell;
      line += "  ";
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    out << line << "\n";
  }
  return out.str();
}

}  // namespace

std::vector<std::string> methods_in_order(const std::vector<ScenarioEvaluation>& evaluations) {
  std::vector<std::string> methods;
  for (const auto& e : evaluations) {
    if (std::find(methods.begin(), methods.end(), e.method) == methods.end()) methods.push_back(e.method);
  }
  return methods;
}

namespace {

// the scores of an evaluation without its truth and poses
ScenarioEvaluation light_copy(const ScenarioEvaluation& e) {
  ScenarioEvaluation light;
  light.name = e.name;
  light.method = e.method;
  light.frames = e.frames;
  light.physics = e.physics;
  light.metrics = e.metrics;
  light.us_per_frame_p50 = e.us_per_frame_p50;
  light.us_per_frame_p99 = e.us_per_frame_p99;
  light.failure = e.failure;
  light.scored_from_s = e.scored_from_s;
  light.table = e.table;
  return light;
}

}  // namespace

std::vector<ScenarioEvaluation> of_method(const std::vector<ScenarioEvaluation>& evaluations,
                                          const std::string& method) {
  std::vector<ScenarioEvaluation> out;
  for (const auto& e : evaluations) {
    if (e.method == method) out.push_back(light_copy(e));
  }
  return out;
}

std::vector<ScenarioEvaluation> of_table(const std::vector<ScenarioEvaluation>& evaluations,
                                         const std::string& table) {
  std::vector<ScenarioEvaluation> out;
  for (const auto& e : evaluations) {
    if (e.table == table) out.push_back(light_copy(e));
  }
  return out;
}

const std::vector<MetricColumn>& metric_columns() {
  static const std::vector<MetricColumn> columns = {
      {"com_rmse_cm.horizontal", "com_rmse_cm_horizontal", "COMh cm", &Metrics::com_rmse_cm_horizontal, false},
      {"com_rmse_cm.vertical", "com_rmse_cm_vertical", "COMv cm", &Metrics::com_rmse_cm_vertical, false},
      {"com_drift_cm_per_min", "com_drift_cm_per_min", "drift cm/min", &Metrics::com_drift_cm_per_min, true},
      {"linmom_rmse", "linmom_rmse", "P kg m/s", &Metrics::linmom_rmse, false},
      {"angmom_rmse", "angmom_rmse", "L kg m2/s", &Metrics::angmom_rmse, false},
      {"mpjpe_cm", "mpjpe_cm", "MPJPE cm", &Metrics::mpjpe_cm, false},
      {"joint_angle_err_deg", "joint_angle_err_deg", "angle deg", &Metrics::joint_angle_err_deg, false},
      {"hand_err_cm", "hand_err_cm", "hand cm", &Metrics::hand_err_cm, false},
      {"foot_err_cm", "foot_err_cm", "foot cm", &Metrics::foot_err_cm, false},
      {"footskate_cm_s", "footskate_cm_s", "skate cm/s", &Metrics::footskate_cm_s, false},
      {"jitter", "jitter", "jitter m/s3", &Metrics::jitter, false},
  };
  return columns;
}

ScenarioEvaluation failed_evaluation(const std::string& name, const std::string& method,
                                     const std::string& reason) {
  ScenarioEvaluation e;
  e.name = name;
  e.method = method;
  e.failure = reason.empty() ? "failed (no reason given)" : reason;
  e.physics.newton_residual_pct_bw = kNaN;
  e.physics.euler_residual_pct = kNaN;
  for (const MetricColumn& c : metric_columns()) e.metrics.*c.field = kNaN;
  e.us_per_frame_p50 = e.us_per_frame_p99 = kNaN;
  return e;
}

Metrics score_from(const BodyModel& body, const std::vector<TruthRecord>& truth,
                   const std::vector<PoseRecord>& poses, double from_s) {
  return score_from(body, body, truth, poses, from_s);
}

Metrics score_from(const BodyModel& truth_body, const BodyModel& pose_body,
                   const std::vector<TruthRecord>& truth, const std::vector<PoseRecord>& poses,
                   double from_s) {
  std::vector<PoseRecord> scored;
  scored.reserve(poses.size());
  for (const PoseRecord& p : poses) {
    if (p.t >= from_s) scored.push_back(p);
  }
  if (scored.empty() && !poses.empty()) {
    throw std::invalid_argument("score_from: no pose at or after t = " + std::to_string(from_s) +
                                " s (the last is at " + std::to_string(poses.back().t) + " s)");
  }
  return score_poses(truth_body, pose_body, truth, scored);
}

std::string mean_label(const EvaluationSummary& s) {
  if (s.failed == 0) return "mean (" + std::to_string(s.scenarios) + ")";
  return "mean (" + std::to_string(s.scenarios - s.failed) + " of " + std::to_string(s.scenarios) +
         "; " + std::to_string(s.failed) + " failed)";
}

EvaluationSummary summarize(const std::vector<ScenarioEvaluation>& evaluations) {
  EvaluationSummary s;
  s.scenarios = static_cast<int>(evaluations.size());
  for (const auto& e : evaluations) {
    s.failed += e.failure.empty() ? 0 : 1;
    s.fell += e.physics.fell ? 1 : 0;
  }
  if (evaluations.empty()) return s;
  if (s.failed == s.scenarios) {
    s.newton_residual_pct_bw = s.euler_residual_pct = kNaN;
    for (const MetricColumn& c : metric_columns()) s.metrics.*c.field = kNaN;
    s.us_per_frame_p50 = s.us_per_frame_p99 = kNaN;
    return s;
  }
  const double n = static_cast<double>(s.scenarios - s.failed);
  for (const auto& e : evaluations) {
    if (!e.failure.empty()) continue;
    s.frames += e.frames;
    s.newton_residual_pct_bw += e.physics.newton_residual_pct_bw / n;
    s.euler_residual_pct += e.physics.euler_residual_pct / n;
    for (const MetricColumn& c : metric_columns()) s.metrics.*c.field += e.metrics.*c.field / n;
    s.us_per_frame_p50 += e.us_per_frame_p50 / n;
    s.us_per_frame_p99 += e.us_per_frame_p99 / n;
  }
  s.metrics.frames = s.frames;
  return s;
}

nlohmann::json evaluation_json(const std::vector<ScenarioEvaluation>& evaluations) {
  json scenarios = json::array();
  for (const auto& e : evaluations) scenarios.push_back(scenario_json(e, e.session));
  json out = {{"scenarios", scenarios}, {"summary", summary_json(summarize(evaluations))}};
  const auto methods = methods_in_order(evaluations);
  if (methods.size() > 1) {
    json by_method = json::object();
    for (const auto& m : methods) by_method[m] = summary_json(summarize(of_method(evaluations, m)));
    out["summary_by_method"] = by_method;
  }
  json tables = json::object();
  for (const std::string& table : table_names()) {
    const std::vector<ScenarioEvaluation> in_table = of_table(evaluations, table);
    if (in_table.empty()) continue;
    json by_method = json::object();
    for (const auto& m : methods_in_order(in_table)) {
      by_method[m] = summary_json(summarize(of_method(in_table, m)));
    }
    tables[table] = {{"title", table_title(table)},
                     {"scenarios", summarize(of_method(in_table, in_table.front().method)).scenarios},
                     {"summary_by_method", by_method}};
  }
  if (!tables.empty()) out["tables"] = tables;
  return out;
}

std::vector<ScenarioEvaluation> evaluations_from_json(const nlohmann::json& json_in,
                                                      const std::string& file) {
  if (!json_in.is_object()) throw std::runtime_error(file + ": not a JSON object");
  const auto it = json_in.find("scenarios");
  if (it == json_in.end()) throw std::runtime_error(file + ": scenarios: missing");
  if (!it->is_array()) throw std::runtime_error(file + ": scenarios: not an array");
  std::vector<ScenarioEvaluation> out;
  for (std::size_t i = 0; i < it->size(); ++i) out.push_back(scenario_from_json((*it)[i], file, i));
  return out;
}

void write_evaluation_json(const std::filesystem::path& path,
                           const std::vector<ScenarioEvaluation>& evaluations) {
  const fs::path dir = fs::absolute(path).parent_path();
  std::vector<ScenarioEvaluation> relative = evaluations;
  for (auto& e : relative) {
    if (!e.session.empty()) e.session = fs::absolute(e.session).lexically_relative(dir);
  }
  json out = evaluation_json(relative);
  // through a temporary file: a failed write leaves the earlier evaluation.json
  replace_file(path, out.dump(2) + "\n");
}

std::vector<ScenarioEvaluation> read_evaluation_json(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::ifstream f(path);
  if (!f) throw std::runtime_error(file + ": cannot open");
  std::stringstream buffer;
  buffer << f.rdbuf();
  const std::string text = buffer.str();
  json parsed;
  try {
    parsed = json::parse(text);
  } catch (const json::parse_error& e) {
    const std::size_t byte = std::min<std::size_t>(e.byte, text.size());
    const long line = 1 + std::count(text.begin(), text.begin() + static_cast<long>(byte), '\n');
    throw std::runtime_error(file + ":" + std::to_string(line) + ": not valid JSON (" + e.what() + ")");
  }
  std::vector<ScenarioEvaluation> out = evaluations_from_json(parsed, file);
  const fs::path dir = path.parent_path();
  for (auto& e : out) {
    if (!e.session.empty() && e.session.is_relative()) e.session = (dir / e.session).lexically_normal();
  }
  return out;
}

std::vector<ScenarioEvaluation> merge_evaluations(
    const std::vector<std::vector<ScenarioEvaluation>>& shards) {
  std::vector<ScenarioEvaluation> out;
  std::set<std::pair<std::string, std::string>> seen;
  for (const auto& shard : shards) {
    for (const auto& e : shard) {
      if (!seen.insert({e.name, e.method}).second) {
        throw std::invalid_argument("scenario " + e.name +
                                    (e.method.empty() ? "" : " (method " + e.method + ")") +
                                    " appears in more than one shard");
      }
      out.push_back(e);
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    return std::tie(a.name, a.method) < std::tie(b.name, b.method);
  });
  return out;
}

std::string metrics_table(const std::vector<ScenarioEvaluation>& evaluations) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> header = {"scenario", "method", "frames", "newton %", "fell"};
  for (const MetricColumn& c : metric_columns()) header.push_back(c.header);
  header.push_back("p50 us");
  header.push_back("p99 us");
  header.push_back("status");
  rows.push_back(header);
  auto add = [&](const std::string& name, const std::string& method, int frames, double newton,
                 const std::string& fell, const Metrics& m, double p50, double p99,
                 const std::string& status) {
    std::vector<std::string> row = {name, method, std::to_string(frames), format_metric(newton), fell};
    for (const MetricColumn& c : metric_columns()) row.push_back(format_metric(m.*c.field));
    row.push_back(format_metric(p50));
    row.push_back(format_metric(p99));
    row.push_back(status);
    rows.push_back(row);
  };
  for (const auto& e : evaluations) {
    add(e.name, e.method, e.frames, e.physics.newton_residual_pct_bw, e.physics.fell ? "YES" : "no",
        e.metrics, e.us_per_frame_p50, e.us_per_frame_p99,
        e.failure.empty() ? "ok" : "FAILED: " + e.failure);
  }
  const std::size_t rule = rows.size();
  const auto methods = methods_in_order(evaluations);
  for (const auto& method : methods) {
    const EvaluationSummary s = summarize(of_method(evaluations, method));
    add(mean_label(s), method, s.frames, s.newton_residual_pct_bw, std::to_string(s.fell), s.metrics,
        s.us_per_frame_p50, s.us_per_frame_p99, s.failed == 0 ? "ok" : std::to_string(s.failed) + " FAILED");
  }
  // the status column is the last: left-aligned text after the numbers
  return format_table(rows, 2, {rule}, true);
}

std::vector<CompareRow> compare_rows(const std::vector<ScenarioEvaluation>& evaluations) {
  std::vector<CompareRow> rows;
  for (const auto& method : methods_in_order(evaluations)) {
    const EvaluationSummary s = summarize(of_method(evaluations, method));
    rows.push_back({method, s.scenarios, s.failed, s.metrics, s.us_per_frame_p50, s.us_per_frame_p99});
  }
  return rows;
}

std::vector<std::vector<std::size_t>> best_rows(const std::vector<CompareRow>& rows) {
  std::vector<std::vector<double>> columns;
  for (const MetricColumn& c : metric_columns()) {
    std::vector<double> v;
    for (const auto& r : rows) v.push_back(c.absolute ? std::abs(r.metrics.*c.field) : r.metrics.*c.field);
    columns.push_back(v);
  }
  std::vector<double> p50, p99;
  for (const auto& r : rows) {
    p50.push_back(r.us_per_frame_p50);
    p99.push_back(r.us_per_frame_p99);
  }
  columns.push_back(p50);
  columns.push_back(p99);
  // a mean over fewer survivors is not comparable: only the rows with the fewest failures compete
  int fewest_failed = std::numeric_limits<int>::max();
  for (const auto& r : rows) fewest_failed = std::min(fewest_failed, r.failed);
  for (auto& v : columns) {
    for (std::size_t i = 0; i < rows.size(); ++i) {
      if (rows[i].failed > fewest_failed) v[i] = kNaN;
    }
  }
  std::vector<std::vector<std::size_t>> best;
  for (const auto& v : columns) {
    double lowest = std::numeric_limits<double>::infinity();
    for (double x : v) {
      if (!std::isnan(x)) lowest = std::min(lowest, x);
    }
    std::vector<std::size_t> rows_at_best;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!std::isnan(v[i]) && v[i] == lowest) rows_at_best.push_back(i);
    }
    best.push_back(rows_at_best);
  }
  return best;
}

std::string compare_table(const std::vector<CompareRow>& rows) {
  std::vector<std::vector<std::string>> cells;
  std::vector<std::string> header = {"method", "failed"};
  for (const MetricColumn& c : metric_columns()) header.push_back(c.header);
  header.push_back("p50 us");
  header.push_back("p99 us");
  cells.push_back(header);
  const auto best = best_rows(rows);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    std::vector<double> values;
    for (const MetricColumn& c : metric_columns()) values.push_back(rows[r].metrics.*c.field);
    values.push_back(rows[r].us_per_frame_p50);
    values.push_back(rows[r].us_per_frame_p99);
    std::vector<std::string> row = {rows[r].method,
                                    std::to_string(rows[r].failed) + "/" + std::to_string(rows[r].scenarios)};
    for (std::size_t c = 0; c < values.size(); ++c) {
      const bool is_best = std::find(best[c].begin(), best[c].end(), r) != best[c].end();
      row.push_back(format_metric(values[c]) + (is_best ? "*" : " "));
    }
    cells.push_back(row);
  }
  return format_table(cells, 1) +
         "* best in its column among the methods with the fewest failed scenarios; failed "
         "scenarios are counted (failed/scenarios), never averaged\n";
}

const std::vector<std::string>& table_names() {
  static const std::vector<std::string> names = {"eval", "real_heldout", "cv_train"};
  return names;
}

std::string table_title(const std::string& table) {
  if (table == "eval") return "scenarios/eval, shipped models";
  if (table == "real_heldout") return "scenarios/real/heldout, shipped models";
  if (table == "cv_train") return "two-fold cross-validation on scenarios/train + scenarios/real/train";
  return table;
}

std::string tables_table(const std::vector<ScenarioEvaluation>& evaluations) {
  std::vector<std::vector<std::string>> cells;
  std::vector<std::string> header = {"table", "method", "scenarios", "failed"};
  for (const MetricColumn& c : metric_columns()) header.push_back(c.header);
  cells.push_back(header);
  std::vector<std::size_t> rules;
  for (const std::string& table : table_names()) {
    const std::vector<ScenarioEvaluation> in_table = of_table(evaluations, table);
    if (in_table.empty()) continue;
    if (cells.size() > 1) rules.push_back(cells.size());
    for (const CompareRow& r : compare_rows(in_table)) {
      std::vector<std::string> row = {table, r.method, std::to_string(r.scenarios), std::to_string(r.failed)};
      for (const MetricColumn& c : metric_columns()) row.push_back(format_metric(r.metrics.*c.field));
      cells.push_back(row);
    }
  }
  std::string text = format_table(cells, 2, rules);
  std::string legend;
  for (const std::string& table : table_names()) legend += "  " + table + ": " + table_title(table) + "\n";
  return text + "means over the scored scenarios; failed ones counted, not averaged\n" + legend;
}

}  // namespace forcecap::app
