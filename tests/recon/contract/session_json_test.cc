// session.json (recon/contract/session_json.cc).
#include "recon/contract/session.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/recon/contract/contract_test_util.h"

namespace forcecap {
namespace {

namespace fs = std::filesystem;
using namespace contract_test;

TEST(SessionJson, NonFiniteMetadataRoundTrips) {
  const fs::path dir = fresh_dir("meta_nonfinite");
  Session s;
  s.meta.physics.newton_residual_pct_bw = std::numeric_limits<double>::quiet_NaN();
  s.meta.physics.euler_residual_pct = std::numeric_limits<double>::infinity();
  s.meta.boards[1].yaw = -std::numeric_limits<double>::infinity();
  write_session(dir, s);
  const Session back = read_session(dir);
  EXPECT_TRUE(std::isnan(back.meta.physics.newton_residual_pct_bw));
  EXPECT_EQ(back.meta.physics.euler_residual_pct, std::numeric_limits<double>::infinity());
  EXPECT_EQ(back.meta.boards[1].yaw, -std::numeric_limits<double>::infinity());
}

TEST(SessionJson, BadSessionJsonNamesTheProblem) {
  const std::string good = format_session_json(full_meta());
  auto edit = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const std::size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  struct Case {
    std::string text;
    int line;
    std::string reason_start;
  };
  const std::vector<Case> cases = {
      {edit("\"source\": \"live\",", "\"source\": \"live\""), 4, "invalid JSON: "},
      {edit("\"format_version\": 1", "\"format_version\": 2"), 0, "unsupported format_version 2"},
      {edit("\"mass\"", "\"weight\""), 0, "missing field 'subject.mass'"},
      {edit("\"seed\": 18446744073709551615", "\"seed\": -1"), 0,
       "field 'seed': expected a non-negative integer"},
      {edit("\"female\"", "\"f\""), 0, "field 'subject.sex': expected \"male\" or \"female\""},
      {edit("\"skeleton\"\n", "\"kinect\"\n"), 0, "unknown device 'kinect'"},
      {edit("\"q_lknee\"", "\"q_lhip_x\""), 0, "qpos_names: 'q_lhip_x' appears twice"},
      {edit("\"q_lknee\"", "\"q,lknee\""), 0, "qpos_names: 'q,lknee' is not [A-Za-z0-9_]+"},
      {edit("\"height\": 1.8312345678901234", "\"height\": \"tall\""), 0,
       "field 'subject.height': expected a number"},
      // found by fuzzing: nlohmann throws out_of_range, not parse_error, for a huge number
      {edit("\"height\": 1.8312345678901234", "\"height\": 1.8e78901234"), 0,
       "invalid JSON: [json.exception.out_of_range.406] number overflow"},
      {"[1, 2]", 0, "top level is not a JSON object"},
      {"", 1, "invalid JSON: "},
      {std::string(100, '[') + std::string(100, ']'), 0, "JSON nests deeper than 64 levels"},
  };
  for (const Case& c : cases) {
    const SessionError e = error_of([&] { parse_session_json(c.text, "m.json"); });
    EXPECT_EQ(e.file(), "m.json");
    EXPECT_EQ(e.line(), c.line) << e.what();
    EXPECT_EQ(e.reason().substr(0, c.reason_start.size()), c.reason_start) << e.what();
  }
  // the writer refuses what the reader would refuse
  SessionMeta m = full_meta();
  m.devices.push_back("hands");
  EXPECT_EQ(error_of([&] { format_session_json(m); }).reason(), "device 'hands' listed twice");
  m = full_meta();
  m.calibration_json = "{not json";
  EXPECT_EQ(error_of([&] { format_session_json(m); }).reason().substr(0, 33),
            "calibration_json is not valid JSO");
}

}  // namespace
}  // namespace forcecap
