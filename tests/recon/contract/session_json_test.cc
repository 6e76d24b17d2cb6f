// session.json (recon/contract/session_json.cc).
#include "recon/contract/session.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "recon/body/humanoid.h"
#include "tests/recon/contract/contract_test_util.h"

namespace forcecap {
namespace {

namespace fs = std::filesystem;
using contract_test::error_of;
using contract_test::expect_same_meta;
using contract_test::fresh_dir;
using contract_test::full_meta;

TEST(SessionJson, NonFiniteMetadataRoundTrips) {
  const fs::path dir = fresh_dir("meta_nonfinite");
  Session s;
  s.meta.physics.newton_residual_pct_bw = std::numeric_limits<double>::quiet_NaN();
  s.meta.physics.euler_residual_pct = std::numeric_limits<double>::infinity();
  write_session(dir, s);
  const Session back = read_session(dir);
  EXPECT_TRUE(std::isnan(back.meta.physics.newton_residual_pct_bw));
  EXPECT_EQ(back.meta.physics.euler_residual_pct, std::numeric_limits<double>::infinity());
}

// A board pose that is not finite would make every output NaN: refused by reader and writer,
// naming the file and the field.
TEST(SessionJson, NonFiniteBoardPoseIsAnError) {
  SessionMeta m = full_meta();
  m.boards[1].yaw = -std::numeric_limits<double>::infinity();
  EXPECT_EQ(error_of([&] { format_session_json(m); }).reason(),
            "rig.boards: the right board's pose is not finite");
  std::string text = format_session_json(full_meta());
  for (const char* bad : {"\"nan\"", "\"inf\""}) {
    std::string t = text;
    const std::size_t at = t.find("\"x\": 0.1");
    ASSERT_NE(at, std::string::npos);
    t.replace(at, std::string("\"x\": 0.1").size(), std::string("\"x\": ") + bad);
    const SessionError e = error_of([&] { parse_session_json(t, "s/session.json"); });
    EXPECT_EQ(e.file(), "s/session.json");
    EXPECT_EQ(e.reason().substr(0, 32), "field 'rig.boards[0].x': not fin") << e.what();
  }
}

// What a recording knows, and nothing of the simulator's: one board, no subject, no camera,
// physics, seed, scenario, qpos names or rates of absent devices.
TEST(SessionJson, MinimalRecordingReadsWithDefaults) {
  const std::string text = R"({
    "format_version": 2, "source": "import",
    "subject": {},
    "rig": {"boards": [{"side": "right", "x": 0, "y": 0, "yaw": -1.5707963267948966}]},
    "devices": ["boards"]
  })";
  const SessionMeta m = parse_session_json(text, "m.json");
  EXPECT_EQ(m.format_version, 2);
  EXPECT_EQ(m.board_present, (std::array<bool, kNumBoards>{false, true}));
  EXPECT_DOUBLE_EQ(m.boards[1].yaw, -1.5707963267948966);
  EXPECT_FALSE(m.subject_mass_given);
  EXPECT_EQ(m.subject.height, 1.75);
  EXPECT_EQ(m.subject.sex, Sex::kMale);
  EXPECT_FALSE(m.has_rig_fields);
  EXPECT_FALSE(m.calibration_start_s.has_value());
  EXPECT_EQ(m.stance, kStanceTpose);
  EXPECT_EQ(m.qpos_names, qpos_names(make_humanoid(Subject{})));
  EXPECT_EQ(m.calibration_json, "{}");
  // written back: no simulator field, one board, no mass; and it reads back the same
  const std::string out = format_session_json(m);
  for (const char* absent : {"physics", "camera", "seed", "scenario", "\"mass\"", "\"left\"", "\"hands\""})
    EXPECT_EQ(out.find(absent), std::string::npos) << absent << "\n" << out;
  expect_same_meta(parse_session_json(out, "m.json"), m);
}

// Version 1 (what the rig wrote before version 2) still reads, and is written back as version 2
// with the same content; a version above 2 is refused with what to do.
TEST(SessionJson, VersionOneReadsAndNewerVersionIsRefused) {
  const std::string v1 = R"({"format_version": 1, "source": "sim",
    "subject": {"height": 1.7, "mass": 65.5, "sex": "female"},
    "rig": {"boards": [{"x": 0.0, "y": 0.17, "yaw": 0.0}, {"x": 0.0, "y": -0.17, "yaw": 0.0}],
            "camera": {"position": [3.0, 0.0, 1.2], "look_at": [0.0, 0.0, 1.0]}},
    "devices": ["boards", "hands"],
    "rates_hz": {"boards": 55.0, "hands": 60.0, "imu": 100.0, "skeleton": 30.0},
    "scenario": "quiet", "seed": 7, "qpos_names": ["root_x"],
    "physics": {"newton_residual_pct_bw": 0.3, "euler_residual_pct": 1.2, "fell": false,
                "foot_slid": false, "failure": ""},
    "calibration": {}})";
  const SessionMeta m = parse_session_json(v1, "v1.json");
  EXPECT_EQ(m.format_version, 1);
  EXPECT_EQ(m.subject.mass, 65.5);
  EXPECT_EQ(m.board_present, (std::array<bool, kNumBoards>{true, true}));
  EXPECT_EQ(m.boards[1].y, -0.17);
  EXPECT_TRUE(m.has_rig_fields);
  EXPECT_EQ(m.stance, kStanceTpose);
  EXPECT_EQ(m.physics.timestep_s, 0);  // a session written before the step was recorded
  EXPECT_EQ(format_session_json(m).find("timestep_s"), std::string::npos);
  SessionMeta back = parse_session_json(format_session_json(m), "v2.json");
  EXPECT_EQ(back.format_version, 2);
  back.format_version = 1;
  expect_same_meta(back, m);
  // version 1 keeps its required fields
  std::string no_physics = v1;
  no_physics.replace(no_physics.find("\"physics\""), 9, "\"physicz\"");
  EXPECT_EQ(error_of([&] { parse_session_json(no_physics, "v1.json"); }).reason(),
            "missing field 'physics'");
  std::string v3 = v1;
  v3.replace(v3.find("\"format_version\": 1"), 19, "\"format_version\": 3");
  EXPECT_EQ(error_of([&] { parse_session_json(v3, "v3.json"); }).reason(),
            "format_version 3 is newer than this forcecap reads (1..2): update forcecap, or "
            "re-import the recording with this version");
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
      {edit("\"format_version\": 2", "\"format_version\": 0"), 0, "unsupported format_version 0"},
      {edit("\"format_version\": 2", "\"format_version\": 2.5"), 0, "unsupported format_version 2.5"},
      {edit("\"stance\": \"arms_down\"", "\"stance\": \"sitting\""), 0,
       "calibration_period.stance: expected \"tpose\" or \"arms_down\""},
      {edit("\"end_s\": 1.5", "\"end_s\": 0.1"), 0, "calibration_period: end_s 0.1 is not after"},
      {edit("\"side\": \"right\"", "\"side\": \"left\""), 0, "field 'rig.boards': the left board appears twice"},
      {edit("\"devices\"", "\"device\""), 0, "missing field 'devices'"},
      {edit("\"subject\"", "\"person\""), 0, "missing field 'subject'"},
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
      {edit("\"timestep_s\": 0.0005", "\"timestep_s\": 0"), 0, "field 'physics.timestep_s': not a step (0 s)"},
      {edit("\"timestep_s\": 0.0005", "\"timestep_s\": \"nan\""), 0, "field 'physics.timestep_s': not finite (nan)"},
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
