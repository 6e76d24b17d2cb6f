#include "recon/body/humanoid.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include "recon/contract/data_paths.h"
#include "tests/test_scratch.h"

namespace forcecap {
namespace {

// every MuJoCo warning raised while a test runs
std::vector<std::string>& warnings() {
  static std::vector<std::string> list;
  return list;
}
void record_warning(const char* msg) { warnings().emplace_back(msg); }

// records MuJoCo's warnings into warnings() for one scope, from empty, and unhooks at its end
// (an ASSERT's early return too), so no later test of the program reports into this one's list
class RecordMujocoWarnings {
 public:
  RecordMujocoWarnings() {
    warnings().clear();
    mju_user_warning = record_warning;
  }
  RecordMujocoWarnings(const RecordMujocoWarnings&) = delete;
  RecordMujocoWarnings& operator=(const RecordMujocoWarnings&) = delete;
  ~RecordMujocoWarnings() { mju_user_warning = nullptr; }
};

// compiles an MJCF string through a virtual file system; the compiler message goes to error
mjModel* load(const std::string& xml, std::string& error) {
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  EXPECT_EQ(mj_makeEmptyFileVFS(vfs.get(), "h.xml", static_cast<int>(xml.size())), 0);
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), "h.xml")], xml.data(), xml.size());
  char buffer[1024] = "";
  mjModel* m = mj_loadXML("h.xml", vfs.get(), buffer, sizeof(buffer));
  mj_deleteVFS(vfs.get());
  error = buffer;
  return m;
}

struct Compiled {
  explicit Compiled(const Humanoid& h) {
    std::string error;
    m = load(standalone_mjcf(h), error);
    if (m == nullptr) throw std::runtime_error(error);
    compile_message = error;
    d = mj_makeData(m);
    mj_kinematics(m, d);
  }
  ~Compiled() {
    mj_deleteData(d);
    mj_deleteModel(m);
  }
  int body(const char* name) const { return mj_name2id(m, mjOBJ_BODY, name); }
  mjModel* m = nullptr;
  mjData* d = nullptr;
  std::string compile_message;
};

// de Leva Table 4 typed again by hand: mass %, length mm, COM % from the proximal end point
struct HandRow {
  double mass_pct, length_mm, com_pct;
};
const std::map<std::string, HandRow>& hand_table(Sex sex) {
  static const std::map<std::string, HandRow> male = {
      {"head", {6.94, 203.3, 59.76}},       {"upper_trunk", {15.96, 242.1, 29.99}},
      {"middle_trunk", {16.33, 215.5, 45.02}}, {"lower_trunk", {11.17, 145.7, 61.15}},
      {"upper_arm", {2.71, 281.7, 57.72}},  {"forearm", {1.62, 268.9, 45.74}},
      {"hand", {0.61, 86.2, 79.00}},        {"thigh", {14.16, 422.2, 40.95}},
      {"shank", {4.33, 434.0, 44.59}},      {"foot", {1.37, 258.1, 44.15}}};
  static const std::map<std::string, HandRow> female = {
      {"head", {6.68, 200.2, 58.94}},       {"upper_trunk", {15.45, 228.0, 20.77}},
      {"middle_trunk", {14.65, 205.3, 45.12}}, {"lower_trunk", {12.47, 181.5, 49.20}},
      {"upper_arm", {2.55, 275.1, 57.54}},  {"forearm", {1.38, 264.3, 45.59}},
      {"hand", {0.56, 78.0, 74.74}},        {"thigh", {14.78, 368.5, 36.12}},
      {"shank", {4.81, 432.3, 44.16}},      {"foot", {1.29, 228.3, 40.14}}};
  return sex == Sex::kMale ? male : female;
}

const std::vector<Subject>& subjects() {
  static const std::vector<Subject> list = {
      {1.55, 50.0, Sex::kFemale}, {1.75, 70.0, Sex::kMale}, {1.95, 100.0, Sex::kMale}};
  return list;
}

TEST(Humanoid, TotalMassIsTheSubjectMass) {
  for (const Subject& s : subjects()) {
    const Humanoid h = make_humanoid(s);
    const Compiled c(h);
    const double model_mass = c.m->body_subtreemass[c.body("pelvis")];
    EXPECT_NEAR(model_mass, s.mass, 1e-3 * s.mass) << s.height;
    double sum = 0;
    for (const Segment& seg : h.segments) sum += seg.mass;
    EXPECT_NEAR(sum, s.mass, 1e-9 * s.mass);
    EXPECT_EQ(h.segments.size(), 16u);
  }
}

TEST(Humanoid, StandingHeightAndSoleLevel) {
  for (const Subject& s : subjects()) {
    const Humanoid h = make_humanoid(s);
    const Compiled c(h);
    EXPECT_NEAR(c.d->qpos[2], h.standing_root_height, 1e-12);
    const int head = mj_name2id(c.m, mjOBJ_GEOM, "head_geom");
    ASSERT_GE(head, 0);
    ASSERT_EQ(c.m->geom_type[head], mjGEOM_SPHERE);
    const double top = c.d->geom_xpos[3 * head + 2] + c.m->geom_size[3 * head];
    for (const char* foot : {"lfoot_geom", "rfoot_geom"}) {
      const int g = mj_name2id(c.m, mjOBJ_GEOM, foot);
      ASSERT_GE(g, 0);
      ASSERT_EQ(c.m->geom_type[g], mjGEOM_BOX);
      // lowest corner of the box: centre minus the z extent of the rotated half sizes
      double extent = 0;
      for (int j = 0; j < 3; ++j) {
        extent += std::abs(c.d->geom_xmat[9 * g + 6 + j]) * c.m->geom_size[3 * g + j];
      }
      const double sole = c.d->geom_xpos[3 * g + 2] - extent;
      EXPECT_NEAR(sole, 0.0, 1e-3) << foot;
      EXPECT_NEAR(top - sole, s.height, 0.01 * s.height);
    }
  }
}

TEST(Humanoid, SegmentMassesAndComsMatchTheTable) {
  // each body and the de Leva segment it carries
  struct Map {
    const char* body;
    const char* segment;
  };
  const std::vector<Map> bodies = {
      {"pelvis", "lower_trunk"}, {"abdomen", "middle_trunk"}, {"thorax", "upper_trunk"},
      {"head", "head"},          {"lupperarm", "upper_arm"},  {"rupperarm", "upper_arm"},
      {"lforearm", "forearm"},   {"rforearm", "forearm"},     {"lhand", "hand"},
      {"rhand", "hand"},         {"lthigh", "thigh"},         {"rthigh", "thigh"},
      {"lshank", "shank"},       {"rshank", "shank"},         {"lfoot", "foot"},
      {"rfoot", "foot"}};
  for (const Subject& s : subjects()) {
    const auto& table = hand_table(s.sex);
    const double stature_mm = s.sex == Sex::kMale ? 1741.0 : 1735.0;
    double pct = 0;
    for (const Map& b : bodies) pct += table.at(b.segment).mass_pct;
    const Humanoid h = make_humanoid(s);
    const Compiled c(h);
    for (const Map& b : bodies) {
      const HandRow& row = table.at(b.segment);
      const int id = c.body(b.body);
      ASSERT_GE(id, 0) << b.body;
      EXPECT_NEAR(c.m->body_mass[id], row.mass_pct / pct * s.mass, 1e-9) << b.body;
      const double length = row.length_mm / stature_mm * s.height;
      const double cm = row.com_pct / 100.0;
      const mjtNum* ipos = c.m->body_ipos + 3 * id;
      const std::string seg = b.segment;
      if (seg == "foot") {
        // heel 0.25 foot length behind the ankle, COM at cm of the length from the heel
        EXPECT_NEAR(ipos[0], (cm - 0.25) * length, 1e-4) << b.body;
        EXPECT_NEAR(ipos[1], 0.0, 1e-12);
      } else if (seg == "head" || seg.find("trunk") != std::string::npos) {
        // measured down from the upper end point, body origin at the lower end
        EXPECT_NEAR(ipos[2], (1 - cm) * length, 1e-4) << b.body;
      } else {
        EXPECT_NEAR(ipos[2], -cm * length, 1e-4) << b.body;
      }
    }
  }
}

TEST(Humanoid, InertiaFromRadiiOfGyration) {
  // male thigh: r = 32.9 / 32.9 / 14.9 % of 422.2 mm at 1741 mm stature
  const Subject s{1.75, 70.0, Sex::kMale};
  const Compiled c(make_humanoid(s));
  const int thigh = c.body("lthigh");
  const double m = c.m->body_mass[thigh];
  const double length = 422.2 / 1741.0 * 1.75;
  // the compiler may reorder principal axes; compare the sorted moments
  std::vector<double> got(c.m->body_inertia + 3 * thigh, c.m->body_inertia + 3 * thigh + 3);
  std::sort(got.begin(), got.end());
  const double big = m * std::pow(0.329 * length, 2);
  const double small = m * std::pow(0.149 * length, 2);
  EXPECT_NEAR(got[0], small, 1e-4 * small);
  EXPECT_NEAR(got[1], big, 1e-4 * big);
  EXPECT_NEAR(got[2], big, 1e-4 * big);
}

TEST(Humanoid, CompilesWithoutWarningsAndSimulatesStably) {
  const RecordMujocoWarnings recording;
  for (const Subject& s : subjects()) {
    const Humanoid h = make_humanoid(s);
    const Compiled c(h);
    EXPECT_EQ(c.compile_message, "");
    // no gravity, no contact: damping and limits may only remove kinetic energy
    c.m->opt.timestep = 0.002;
    c.m->opt.gravity[2] = 0;
    std::mt19937_64 rng(7);
    std::normal_distribution<double> normal(0.0, 1.0);
    for (int i = 0; i < c.m->nv; ++i) c.d->qvel[i] = normal(rng);
    auto kinetic = [&]() {
      std::vector<mjtNum> mv(c.m->nv);
      mj_forward(c.m, c.d);
      mj_mulM(c.m, c.d, mv.data(), c.d->qvel);
      double e = 0;
      for (int i = 0; i < c.m->nv; ++i) e += 0.5 * mv[i] * c.d->qvel[i];
      return e;
    };
    const double e0 = kinetic();
    for (int step = 0; step < 500; ++step) mj_step(c.m, c.d);
    const double e1 = kinetic();
    EXPECT_TRUE(std::isfinite(e1));
    EXPECT_LT(e1, e0) << s.height;
  }
  EXPECT_TRUE(warnings().empty()) << warnings().front();
}

TEST(Humanoid, PassiveFallOnAFloorNeverGainsEnergy) {
  const RecordMujocoWarnings recording;
  const Humanoid h = make_humanoid({1.75, 70.0, Sex::kMale});
  for (const double timestep : {0.001, 0.002}) {
    // the standalone body on a plane, gravity on, no actuators: it must collapse without gaining
    // energy, standing first on the two foot boxes only
    const std::string xml = "<mujoco><compiler angle=\"radian\"/><option timestep=\"" +
                            std::to_string(timestep) +
                            "\"><flag energy=\"enable\"/></option><worldbody>"
                            "<geom name=\"floor\" type=\"plane\" size=\"5 5 0.1\"/>" +
                            h.body_xml + "</worldbody></mujoco>";
    std::string error;
    mjModel* m = load(xml, error);
    ASSERT_NE(m, nullptr) << error;
    mjData* d = mj_makeData(m);
    mj_forward(m, d);
    const double e0 = d->energy[0] + d->energy[1];
    double e_max = e0;
    int foot_contacts = 0;
    for (int step = 0; step < static_cast<int>(1.0 / timestep); ++step) {
      mj_step(m, d);
      e_max = std::max(e_max, d->energy[0] + d->energy[1]);
      if (step == static_cast<int>(0.05 / timestep)) {
        for (int c = 0; c < d->ncon; ++c) {
          const std::string g1 = mj_id2name(m, mjOBJ_GEOM, d->contact[c].geom1);
          const std::string g2 = mj_id2name(m, mjOBJ_GEOM, d->contact[c].geom2);
          EXPECT_EQ(g1, "floor");
          if (g2 == "lfoot_geom" || g2 == "rfoot_geom") ++foot_contacts;
        }
      }
    }
    std::printf("timestep %.3f: energy %.3f J at start, max %.3f J, %d foot contacts\n", timestep, e0,
                e_max, foot_contacts);
    EXPECT_TRUE(std::isfinite(d->energy[0] + d->energy[1]));
    EXPECT_LT(e_max - e0, 0.05);
    EXPECT_GE(foot_contacts, 8);
    mj_deleteData(d);
    mj_deleteModel(m);
  }
  EXPECT_TRUE(warnings().empty()) << warnings().front();
}

TEST(Humanoid, JointNamesAndOrderFollowTheHeader) {
  const std::vector<std::string> expected = {
      "lumbar_x",    "lumbar_y",    "lumbar_z",    "thoracic_x",  "thoracic_y", "thoracic_z",
      "neck_x",      "neck_y",      "neck_z",      "lshoulder_x", "lshoulder_y", "lshoulder_z",
      "lelbow",      "rshoulder_x", "rshoulder_y", "rshoulder_z", "relbow",     "lhip_x",
      "lhip_y",      "lhip_z",      "lknee",       "lankle_x",    "lankle_y",   "rhip_x",
      "rhip_y",      "rhip_z",      "rknee",       "rankle_x",    "rankle_y"};
  const Humanoid h = make_humanoid({});
  const Compiled c(h);
  ASSERT_EQ(h.joints.size(), expected.size());
  ASSERT_EQ(c.m->njnt, static_cast<int>(expected.size()) + 1);
  EXPECT_STREQ(mj_id2name(c.m, mjOBJ_JOINT, 0), "root");
  EXPECT_EQ(c.m->nq, 7 + static_cast<int>(expected.size()));
  const std::vector<std::string> names = qpos_names(h);
  ASSERT_EQ(names.size(), expected.size() + 7);
  EXPECT_EQ(names[0], "root_x");
  EXPECT_EQ(names[6], "root_qz");
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(h.joints[i].name, expected[i]);
    EXPECT_EQ(names[7 + i], "q_" + expected[i]);
    const int id = static_cast<int>(i) + 1;
    EXPECT_EQ(mj_id2name(c.m, mjOBJ_JOINT, id), expected[i]);
    EXPECT_EQ(c.m->jnt_qposadr[id], 7 + static_cast<int>(i));
    EXPECT_EQ(mj_id2name(c.m, mjOBJ_BODY, c.m->jnt_bodyid[id]), h.joints[i].body);
    // the axis is the world axis named by the suffix at qpos zero (single hinges turn about y)
    const char last = expected[i].back();
    const int axis = last == 'x' ? 0 : last == 'z' ? 2 : 1;
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(c.d->xaxis[3 * id + k], k == axis ? 1.0 : 0.0, 1e-12) << expected[i];
    }
    // qpos zero lies strictly inside human limits, which the MJCF carries
    EXPECT_LT(h.joints[i].lower, 0.0) << expected[i];
    EXPECT_GT(h.joints[i].upper, 0.0) << expected[i];
    EXPECT_EQ(c.m->jnt_limited[id], 1);
    EXPECT_NEAR(c.m->jnt_range[2 * id], h.joints[i].lower, 1e-9);
    EXPECT_NEAR(c.m->jnt_range[2 * id + 1], h.joints[i].upper, 1e-9);
    EXPECT_GT(c.m->dof_armature[c.m->jnt_dofadr[id]], 0.0);
    EXPECT_GT(h.joints[i].max_torque, 0.0);
  }
}

TEST(Humanoid, LeftAndRightMirror) {
  const Humanoid h = make_humanoid({1.8, 80.0, Sex::kMale});
  const Compiled c(h);
  for (std::size_t i = 0; i < h.joints.size(); ++i) {
    const std::string& name = h.joints[i].name;
    if (name[0] != 'l' || name.rfind("lumbar", 0) == 0) continue;
    std::string mirrored = name;
    mirrored[0] = 'r';
    const auto right = std::find_if(h.joints.begin(), h.joints.end(),
                                    [&](const HumanoidJoint& j) { return j.name == mirrored; });
    ASSERT_NE(right, h.joints.end()) << name;
    const bool y_axis = name.back() != 'x' && name.back() != 'z';
    EXPECT_NEAR(right->lower, y_axis ? h.joints[i].lower : -h.joints[i].upper, 1e-12) << name;
    EXPECT_NEAR(right->upper, y_axis ? h.joints[i].upper : -h.joints[i].lower, 1e-12) << name;
    EXPECT_EQ(right->max_torque, h.joints[i].max_torque);
  }
  // sites mirror in y at qpos zero
  const std::vector<std::pair<const char*, const char*>> pairs = {
      {"kin_", "shoulder"}, {"kin_", "elbow"}, {"kin_", "hand"}, {"kin_", "hip"},
      {"kin_", "knee"},     {"kin_", "foot"},  {"", "heel"},     {"", "toe"},
      {"", "foot"},         {"", "hand_move"}, {"", "hand_imu"}};
  for (const auto& [prefix, suffix] : pairs) {
    const std::string left_name = std::string(prefix).append("l").append(suffix);
    const std::string right_name = std::string(prefix).append("r").append(suffix);
    const char* left = left_name.c_str();
    const char* right = right_name.c_str();
    const int a = mj_name2id(c.m, mjOBJ_SITE, left);
    const int b = mj_name2id(c.m, mjOBJ_SITE, right);
    ASSERT_GE(a, 0) << left;
    ASSERT_GE(b, 0) << right;
    EXPECT_NEAR(c.d->site_xpos[3 * a], c.d->site_xpos[3 * b], 1e-12);
    EXPECT_NEAR(c.d->site_xpos[3 * a + 1], -c.d->site_xpos[3 * b + 1], 1e-12);
    EXPECT_NEAR(c.d->site_xpos[3 * a + 2], c.d->site_xpos[3 * b + 2], 1e-12);
    EXPECT_GT(c.d->site_xpos[3 * a + 1], 0.0) << left;
  }
  EXPECT_NEAR(c.d->site_xpos[3 * mj_name2id(c.m, mjOBJ_SITE, "kin_lhip") + 1], h.lateral_foot_offset,
              1e-12);
}

TEST(Humanoid, EverySiteOfTheHeaderExists) {
  const Humanoid h = make_humanoid({1.6, 55.0, Sex::kFemale});
  const Compiled c(h);
  std::vector<std::string> sites = {"lhand_move", "rhand_move", "lhand_imu", "rhand_imu", "lheel",
                                    "ltoe",       "rheel",      "rtoe",      "lfoot",     "rfoot"};
  for (const char* joint : {"head", "neck", "torso", "lshoulder", "rshoulder", "lelbow", "relbow",
                            "lhand", "rhand", "lhip", "rhip", "lknee", "rknee", "lfoot", "rfoot"}) {
    sites.push_back(std::string("kin_") + joint);
  }
  for (const std::string& name : sites) EXPECT_GE(mj_name2id(c.m, mjOBJ_SITE, name.c_str()), 0) << name;
  auto pos = [&](const char* name) {
    const int id = mj_name2id(c.m, mjOBJ_SITE, name);
    return Eigen::Vector3d(c.d->site_xpos[3 * id], c.d->site_xpos[3 * id + 1], c.d->site_xpos[3 * id + 2]);
  };
  // heel, toe and foot centre sit on the sole, a foot length apart, the centre between them
  for (const char* side : {"l", "r"}) {
    const std::string s = side;
    const Eigen::Vector3d heel = pos((s + "heel").c_str());
    const Eigen::Vector3d toe = pos((s + "toe").c_str());
    const Eigen::Vector3d centre = pos((s + "foot").c_str());
    EXPECT_NEAR(heel.z(), 0.0, 1e-9);
    EXPECT_NEAR(toe.z(), 0.0, 1e-9);
    EXPECT_NEAR((toe - heel).norm(), h.foot_length, 1e-9);
    EXPECT_NEAR((centre - 0.5 * (heel + toe)).norm(), 0.0, 1e-9);
    EXPECT_GT(toe.x(), heel.x());
  }
  // the IMU frame: x distal (down), y forward, z = x cross y at qpos zero
  const int imu = mj_name2id(c.m, mjOBJ_SITE, "lhand_imu");
  const mjtNum* r = c.d->site_xmat + 9 * imu;
  EXPECT_NEAR(r[6], -1.0, 1e-9);  // world z of the site x axis
  EXPECT_NEAR(r[1], 1.0, 1e-9);   // world x of the site y axis
  EXPECT_NEAR(r[5], -1.0, 1e-9);  // world y of the site z axis
  // the Move sphere is below the wrist, above the fingertips
  EXPECT_LT(pos("lhand_move").z(), pos("kin_lelbow").z());
  EXPECT_GT(pos("kin_head").z(), pos("kin_neck").z());
  EXPECT_GT(pos("kin_neck").z(), pos("kin_torso").z());
  EXPECT_GT(pos("kin_torso").z(), pos("kin_lhip").z());
}

TEST(Humanoid, TorquesScaleWithMassTimesHeight) {
  const Humanoid a = make_humanoid({1.75, 70.0, Sex::kMale});
  const Humanoid b = make_humanoid({1.95, 100.0, Sex::kMale});
  for (std::size_t i = 0; i < a.joints.size(); ++i) {
    EXPECT_NEAR(b.joints[i].max_torque / a.joints[i].max_torque, (1.95 * 100.0) / (1.75 * 70.0), 1e-12);
  }
  for (const HumanoidJoint& j : a.joints) {
    if (j.name == "lhip_y" || j.name == "lknee") {
      EXPECT_GT(j.max_torque / 70.0, 2.0) << j.name;
      EXPECT_LT(j.max_torque / 70.0, 3.0) << j.name;
    }
  }
}

TEST(Humanoid, BadSubjectThrows) {
  EXPECT_THROW(make_humanoid({1.0, 70.0, Sex::kMale}), std::invalid_argument);
  EXPECT_THROW(make_humanoid({2.5, 70.0, Sex::kMale}), std::invalid_argument);
  EXPECT_THROW(make_humanoid({1.75, 20.0, Sex::kFemale}), std::invalid_argument);
  EXPECT_THROW(make_humanoid({1.75, 200.0, Sex::kMale}), std::invalid_argument);
  EXPECT_THROW(make_humanoid({std::nan(""), 70.0, Sex::kMale}), std::invalid_argument);
  EXPECT_THROW(make_humanoid({1.75, std::nan(""), Sex::kMale}), std::invalid_argument);
}

// a copy of the table with one line replaced, under a scratch data directory
class MalformedTable : public ::testing::Test {
 protected:
  void write_with_line(int line, const std::string& replacement) {
    namespace fs = std::filesystem;
    // this test's own data directory (tests/test_scratch.h): the four tests run in parallel
    const fs::path root = testing::test_scratch_dir("humanoid_table");
    const fs::path dir = root / "models" / "anthropometry";
    fs::create_directories(dir);
    std::ifstream in(fs::path(FORCECAP_SOURCE_DATA_DIR) / "models/anthropometry/deleva1996.csv");
    std::ofstream out(dir / "deleva1996.csv");
    std::string text;
    for (int n = 1; std::getline(in, text); ++n) out << (n == line ? replacement : text) << "\n";
    setenv("FORCECAP_DATA_DIR", root.c_str(), 1);
  }
  void TearDown() override { unsetenv("FORCECAP_DATA_DIR"); }

  std::string message() {
    try {
      make_humanoid({});
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  }
};

TEST_F(MalformedTable, BadNumberNamesFileAndLine) {
  write_with_line(7, "male,middle_trunk,XYPH,OMPH,16.33,215.5,0.12378,forty,48.2,38.3,46.8");
  const std::string m = message();
  EXPECT_NE(m.find("deleva1996.csv:7:"), std::string::npos) << m;
  EXPECT_NE(m.find("com_pct"), std::string::npos) << m;
}

TEST_F(MalformedTable, MissingFieldNamesFileAndLine) {
  write_with_line(10, "male,forearm,EJC,WJC,1.62,268.9");
  const std::string m = message();
  EXPECT_NE(m.find("deleva1996.csv:10:"), std::string::npos) << m;
  EXPECT_NE(m.find("11 fields"), std::string::npos) << m;
}

TEST_F(MalformedTable, InconsistentLengthIsRejected) {
  write_with_line(12, "male,thigh,HJC,KJC,14.16,422.2,0.30000,40.95,32.9,32.9,14.9");
  const std::string m = message();
  EXPECT_NE(m.find("deleva1996.csv:12:"), std::string::npos) << m;
}

TEST_F(MalformedTable, MissingSegmentIsRejected) {
  write_with_line(14, "# removed");
  const std::string m = message();
  EXPECT_NE(m.find("missing segment 'foot'"), std::string::npos) << m;
}

}  // namespace
}  // namespace forcecap
