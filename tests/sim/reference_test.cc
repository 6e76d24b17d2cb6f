#include "sim/body_variation.h"
#include "sim/reference.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include <gtest/gtest.h>

#include "recon/body/kinematics.h"
#include "recon/contract/board_geometry.h"
#include "recon/contract/samples.h"
#include "sim/bvh.h"
#include "sim/reference_pose.h"
#include "tests/test_scratch.h"

namespace forcecap {
namespace {

const char* kHead = R"(name: t
seed: 5
subject: {height: 1.75, mass: 70, sex: male}
calibration: 1.0
)";

Scenario scenario(const std::string& motion, std::uint64_t seed = 5) {
  Scenario s = parse_scenario(std::string(kHead) + "motion:\n" + motion, "t.yaml");
  s.seed = seed;
  return s;
}

// the world corners of a flat foot's sole
std::vector<Eigen::Vector2d> sole_corners(const BodyModel& model, const BodyData& data, const char* side,
                                          double half_width) {
  const Eigen::Vector3d heel = site_position(model, data, model.site((std::string(side) + "heel").c_str()));
  const Eigen::Vector3d toe = site_position(model, data, model.site((std::string(side) + "toe").c_str()));
  const Eigen::Vector2d along = (toe - heel).head<2>().normalized();
  const Eigen::Vector2d across(-along.y(), along.x());
  return {heel.head<2>() + half_width * across, heel.head<2>() - half_width * across,
          toe.head<2>() + half_width * across, toe.head<2>() - half_width * across};
}

double cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
}

// signed distance of p inside the convex hull of the points (negative outside)
double inside_margin(std::vector<Eigen::Vector2d> pts, const Eigen::Vector2d& p) {
  std::sort(pts.begin(), pts.end(), [](const auto& a, const auto& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  std::vector<Eigen::Vector2d> hull;
  for (int pass = 0; pass < 2; ++pass) {
    const std::size_t base = hull.size();
    for (const auto& q : pts) {
      while (hull.size() >= base + 2 && cross(hull[hull.size() - 2], hull.back(), q) <= 0) hull.pop_back();
      hull.push_back(q);
    }
    hull.pop_back();
    std::reverse(pts.begin(), pts.end());
  }
  double margin = 1e9;
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Eigen::Vector2d a = hull[i], b = hull[(i + 1) % hull.size()];
    margin = std::min(margin, cross(a, b, p) / (b - a).norm());
  }
  return margin;
}

struct Fixture {
  explicit Fixture(const Scenario& s)
      : humanoid(make_humanoid(s.subject)), ref(make_reference(s, humanoid)), model(humanoid), data(model) {}
  Humanoid humanoid;
  ReferenceMotion ref;
  BodyModel model;
  BodyData data;
};

TEST(Reference, StanceFeetStayOnTheirBoardsThroughSquatAndWeightShift) {
  const Scenario s = scenario(
      "  - {type: squat, duration: 5, depth: 0.25, rate: 0.4}\n"
      "  - {type: weight_shift, duration: 4, amplitude: 0.35, rate: 0.5}\n");
  Fixture f(s);
  ASSERT_EQ(f.ref.qpos.size(), static_cast<std::size_t>(std::lround(s.duration() / 0.01)) + 1);
  const char* sides[2] = {"lfoot", "rfoot"};
  double worst = 0, worst_tilt = 0, deepest = 0;
  for (std::size_t k = 0; k < f.ref.qpos.size(); ++k) {
    set_state(f.model, f.data, f.ref.qpos[k]);
    for (int b = 0; b < 2; ++b) {
      ASSERT_TRUE(f.ref.support[k][static_cast<std::size_t>(b)]);
      const int site = f.model.site(sides[b]);
      const BoardPose& board = s.boards[static_cast<std::size_t>(b)];
      const Eigen::Vector3d target(board.x, board.y, kBoardSurfaceHeight);
      worst = std::max(worst, (site_position(f.model, f.data, site) - target).norm());
      worst_tilt = std::max(worst_tilt, std::acos(std::min(1.0, f.data.d->site_xmat[9 * site + 8])));
    }
    deepest = std::max(deepest, f.humanoid.standing_root_height + kBoardSurfaceHeight - f.ref.qpos[k](2));
  }
  EXPECT_LT(worst, 1e-3);
  EXPECT_LT(worst_tilt, 1e-3);
  // the squat really goes down by its depth (on top of the standing knee bend)
  EXPECT_GT(deepest, 0.25);
}

TEST(Reference, ComStaysInsideTheSupportPolygon) {
  const Scenario s = scenario(
      "  - {type: squat, duration: 5, depth: 0.25, rate: 0.4}\n"
      "  - {type: weight_shift, duration: 4, amplitude: 0.3, rate: 0.5}\n"
      "  - {type: lean, duration: 4, direction: forward, amplitude: 15}\n"
      "  - {type: reach, duration: 4, height: low, side: both}\n");
  Fixture f(s);
  double worst = 1e9;
  for (std::size_t k = 0; k < f.ref.qpos.size(); ++k) {
    set_state(f.model, f.data, f.ref.qpos[k]);
    std::vector<Eigen::Vector2d> pts = sole_corners(f.model, f.data, "l", 0.5 * f.humanoid.foot_width);
    for (const auto& p : sole_corners(f.model, f.data, "r", 0.5 * f.humanoid.foot_width)) pts.push_back(p);
    worst = std::min(worst, inside_margin(pts, com(f.model, f.data).head<2>()));
  }
  EXPECT_GT(worst, 0.03) << "COM came within " << worst * 100 << " cm of the support edge";
}

TEST(Reference, OneLegStandShiftsTheComOverTheStanceFootBeforeTheLift) {
  const Scenario s = scenario("  - {type: one_leg_stand, duration: 6, side: right, lift: 0.1}\n");
  Fixture f(s);
  const int stance = f.model.site("rfoot"), lifted = f.model.site("lfoot");
  bool lifted_seen = false;
  double highest = 0;
  for (std::size_t k = 0; k < f.ref.qpos.size(); ++k) {
    set_state(f.model, f.data, f.ref.qpos[k]);
    const Eigen::Vector3d lf = site_position(f.model, f.data, lifted);
    highest = std::max(highest, lf.z() - kBoardSurfaceHeight);
    if (lf.z() > kBoardSurfaceHeight + 1e-3) {
      // whenever the foot is off its board, it is unloaded and the COM is over the stance sole
      EXPECT_FALSE(f.ref.support[k][0]) << "t = " << k * 0.01;
      EXPECT_TRUE(f.ref.support[k][1]);
      const Eigen::Vector2d off = com(f.model, f.data).head<2>() - site_position(f.model, f.data, stance).head<2>();
      EXPECT_LT(off.norm(), 0.01) << "t = " << k * 0.01;
      lifted_seen = true;
    }
  }
  EXPECT_TRUE(lifted_seen);
  EXPECT_NEAR(highest, 0.1, 1e-3);
}

TEST(Reference, StepOffPutsTheFootOnTheFloorBesideTheBoard) {
  const Scenario s = scenario("  - {type: step_off, duration: 9, side: left, direction: out}\n");
  Fixture f(s);
  const std::size_t hold = static_cast<std::size_t>(std::lround((s.calibration_s + 4.5) / 0.01));
  set_state(f.model, f.data, f.ref.qpos[hold]);
  const Eigen::Vector3d foot = site_position(f.model, f.data, f.model.site("lfoot"));
  EXPECT_NEAR(foot.z(), 0.0, 1e-3);
  // the whole sole is beyond the left plate's outer edge
  const double edge = s.boards[0].y + 0.5 * kBoardPlateSizeY;
  EXPECT_GT(foot.y() - 0.5 * f.humanoid.foot_width, edge);
  EXPECT_TRUE(f.ref.support[hold][0]);
  EXPECT_TRUE(f.ref.support[hold][1]);
  // and back on its board at the end
  set_state(f.model, f.data, f.ref.qpos.back());
  EXPECT_LT((site_position(f.model, f.data, f.model.site("lfoot")) -
             Eigen::Vector3d(s.boards[0].x, s.boards[0].y, kBoardSurfaceHeight)).norm(), 1e-3);
}

TEST(Reference, SteppingSoleClearsThePlateAndTheStepIsSmooth) {
  const Scenario s = scenario("  - {type: step_off, duration: 9, side: left, direction: out}\n");
  Fixture f(s);
  const double top = kBoardSurfaceHeight, inner_half = 0.5 * kBoardPlateSizeY;
  double lowest_over_plate = INFINITY, highest = -INFINITY, worst = 0;
  for (std::size_t k = 0; k < f.ref.qpos.size(); ++k) {
    set_state(f.model, f.data, f.ref.qpos[k]);
    const Eigen::Vector3d foot = site_position(f.model, f.data, f.model.site("lfoot"));
    highest = std::max(highest, foot.z());
    // any part of the sole above the left plate (it moves along +y, out of the board)
    if (foot.y() - 0.5 * f.humanoid.foot_width < s.boards[0].y + inner_half) {
      lowest_over_plate = std::min(lowest_over_plate, foot.z());
    }
    if (k > 0 && k + 1 < f.ref.qpos.size()) {
      const Eigen::VectorXd dd = f.ref.qpos[k + 1] - 2 * f.ref.qpos[k] + f.ref.qpos[k - 1];
      worst = std::max(worst, dd.cwiseAbs().maxCoeff());
    }
  }
  std::printf("step_off: sole over the plate at least %.4f m, highest %.4f m, second difference %.5f\n",
              lowest_over_plate, highest, worst);
  // the sole never dips below the plate top while any of it is over the plate, and the step
  // lifts it by the clearance (4 cm above the top)
  EXPECT_GT(lowest_over_plate, top - 1e-3);
  EXPECT_NEAR(highest, top + 0.04, 2e-3);
  EXPECT_LT(worst, 8e-3);
}

TEST(Reference, StartsInTPoseAndIsSmooth) {
  const Scenario s = scenario(
      "  - {type: arm_swing, duration: 3}\n"
      "  - {type: torso_twist, duration: 2}\n"
      "  - {type: lean, duration: 3, direction: left}\n"
      "  - {type: one_leg_stand, duration: 5}\n");
  Fixture f(s);
  const int lsx = f.model.qpos_index("lshoulder_x"), rsx = f.model.qpos_index("rshoulder_x");
  for (std::size_t k = 0; k <= static_cast<std::size_t>(s.calibration_s / 0.01); ++k) {
    EXPECT_NEAR(f.ref.qpos[k](lsx), M_PI / 2, 1e-9);
    EXPECT_NEAR(f.ref.qpos[k](rsx), -M_PI / 2, 1e-9);
  }
  // second differences per frame: 0.008 rad (or m) at 100 Hz is 80 rad/s^2; the largest measured
  // is 0.005 (the knee while the foot lifts), a velocity jump of 1 rad/s would show as 0.01
  double worst = 0;
  std::size_t worst_frame = 0;
  Eigen::Index worst_coordinate = 0;
  for (std::size_t k = 1; k + 1 < f.ref.qpos.size(); ++k) {
    const Eigen::VectorXd dd = f.ref.qpos[k + 1] - 2 * f.ref.qpos[k] + f.ref.qpos[k - 1];
    Eigen::Index i = 0;
    if (dd.cwiseAbs().maxCoeff(&i) > worst) worst = dd.cwiseAbs().maxCoeff(), worst_frame = k, worst_coordinate = i;
  }
  EXPECT_LT(worst, 8e-3) << "at t = " << static_cast<double>(worst_frame) * 0.01 << " s, "
                         << qpos_names(f.humanoid)[static_cast<std::size_t>(worst_coordinate)];
  // the T-pose is left: the arms come down
  EXPECT_LT(f.ref.qpos.back()(lsx), 0.5);
}

TEST(Reference, FreeformIsSeeded) {
  const std::string m = "  - {type: freeform, duration: 8}\n";
  Fixture a(scenario(m, 11)), b(scenario(m, 11)), c(scenario(m, 12));
  ASSERT_EQ(a.ref.qpos.size(), b.ref.qpos.size());
  ASSERT_EQ(a.ref.qpos.size(), c.ref.qpos.size());
  double same = 0, differ = 0;
  for (std::size_t k = 0; k < a.ref.qpos.size(); ++k) {
    same = std::max(same, (a.ref.qpos[k] - b.ref.qpos[k]).cwiseAbs().maxCoeff());
    differ = std::max(differ, (a.ref.qpos[k] - c.ref.qpos[k]).cwiseAbs().maxCoeff());
  }
  EXPECT_EQ(same, 0.0);
  EXPECT_GT(differ, 0.05);
}

TEST(Reference, InterpolatesBetweenFrames) {
  Fixture f(scenario("  - {type: squat, duration: 2}\n"));
  const ReferenceMotion& r = f.ref;
  EXPECT_TRUE(r.at(0.5).isApprox(r.qpos[50]));
  const Eigen::VectorXd mid = r.at(1.505);
  EXPECT_NEAR(mid.segment<4>(3).norm(), 1.0, 1e-12);
  EXPECT_NEAR(mid(2), 0.5 * (r.qpos[150](2) + r.qpos[151](2)), 1e-12);
  EXPECT_TRUE(r.at(1e6).isApprox(r.qpos.back()));
  EXPECT_NEAR(r.duration(), f.ref.dt * static_cast<double>(r.qpos.size() - 1), 1e-12);
}

TEST(Reference, BadSegmentNamesItsLine) {
  Scenario s = scenario("  - {type: squat, duration: 2}\n");
  s.motion[0].type = "cartwheel";
  s.motion[0].line = 42;
  const Humanoid h = make_humanoid(s.subject);
  try {
    make_reference(s, h);
    ADD_FAILURE() << "an unknown primitive was accepted";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.line(), 42);
    EXPECT_EQ(e.file(), "t.yaml");
  }
  s.motion[0].type = "squat";
  s.motion[0].params["depth"] = 3.0;
  EXPECT_THROW(make_reference(s, h), ScenarioError);
}

TEST(Reference, BvhClipDrivesTheUpperBodyWithTheFeetOnTheBoards) {
  const Scenario s =
      load_scenario(std::filesystem::path(FORCECAP_SOURCE_DATA_DIR) / "scenarios/train/train_bvh_arms.yaml");
  Fixture f(s);
  const int lsx = f.model.qpos_index("lshoulder_x");
  const std::size_t begin = static_cast<std::size_t>(std::lround((s.calibration_s + 2.5) / 0.01));
  const std::size_t end = static_cast<std::size_t>(std::lround((s.calibration_s + 5.8) / 0.01));
  double lo = 1e9, hi = -1e9, worst = 0;
  for (std::size_t k = begin; k < end; ++k) {
    lo = std::min(lo, f.ref.qpos[k](lsx));
    hi = std::max(hi, f.ref.qpos[k](lsx));
    set_state(f.model, f.data, f.ref.qpos[k]);
    for (int b = 0; b < 2; ++b) {
      ASSERT_TRUE(f.ref.support[k][static_cast<std::size_t>(b)]);
      const BoardPose& board = s.boards[static_cast<std::size_t>(b)];
      worst = std::max(worst, (site_position(f.model, f.data, f.model.site(b == 0 ? "lfoot" : "rfoot")) -
                               Eigen::Vector3d(board.x, board.y, kBoardSurfaceHeight)).norm());
    }
  }
  // the clip holds the arms 30 degrees below horizontal and waves them by 15 degrees
  EXPECT_GT(lo, 0.2);
  EXPECT_GT(hi - lo, 0.3);
  EXPECT_LT(worst, 1e-3);
  // one note for the one bvh segment: where it is, and the forward axis the retargeting chose
  ASSERT_EQ(f.ref.notes.size(), 1u);
  EXPECT_NE(f.ref.notes[0].find("train_bvh_arms.yaml:"), std::string::npos) << f.ref.notes[0];
  EXPECT_NE(f.ref.notes[0].find("forward"), std::string::npos) << f.ref.notes[0];
  EXPECT_NE(f.ref.notes[0].find("reference rest"), std::string::npos) << f.ref.notes[0];
}

TEST(Reference, MissingBvhFileNamesTheSegmentLine) {
  Scenario s = scenario("  - {type: bvh, duration: 2, file: none.bvh, map: none.map}\n");
  try {
    make_reference(s, make_humanoid(s.subject));
    ADD_FAILURE() << "a missing clip was accepted";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.line(), 6);
    EXPECT_NE(e.reason().find("none.bvh"), std::string::npos) << e.what();
  }
}

// Every scenario of every suite, the real clips too, builds its reference for the body and boards
// the rig simulates (the varied person, sim/rig.cc).
TEST(Reference, EverySuiteScenarioBuilds) {
  for (const char* suite : {"ci", "eval", "train", "real/train", "real/heldout", "real/partial"}) {
    for (const auto& file : list_suite(std::filesystem::path(FORCECAP_SOURCE_DATA_DIR) / "scenarios" / suite)) {
      const Scenario s = load_scenario(file);
      try {
        const BodyVariation v = draw_body_variation(s.variation, s.seed, s.boards);
        Scenario physical = s;
        physical.boards = v.boards;
        const ReferenceMotion r = make_reference(physical, varied_humanoid(s.subject, s.variation, v));
        EXPECT_NEAR(r.duration(), s.duration(), 0.006) << file;
      } catch (const ScenarioError& e) {
        ADD_FAILURE() << e.what();
      }
    }
  }
}


// ---- the pose solver: a turned and tilted pelvis, turned feet, and what it says when it cannot

using reference::Pose;
using reference::PoseSolver;
using reference::Stage;

constexpr double kRefDeg = M_PI / 180.0;

// heading of a site's x axis about +z, and how far its z axis is from vertical
double site_yaw(const BodyData& data, int site) {
  return std::atan2(data.d->site_xmat[9 * site + 3], data.d->site_xmat[9 * site]);
}
double site_tilt(const BodyData& data, int site) {
  return std::acos(std::min(1.0, data.d->site_xmat[9 * site + 8]));
}

Eigen::Quaterniond rpy(double roll, double pitch, double yaw) {
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
}

struct SolverFixture {
  explicit SolverFixture(const Scenario& s)
      : scenario(s), humanoid(make_humanoid(s.subject)), stage(scenario, humanoid), solver(humanoid),
        model(humanoid), data(model) {}
  Scenario scenario;
  Humanoid humanoid;
  Stage stage;
  PoseSolver solver;
  BodyModel model;
  BodyData data;
};

TEST(PoseSolver, PelvisTurned40AndTiltedOverPlantedFeetIsReached) {
  SolverFixture f(scenario("  - {type: quiet_stand, duration: 2}\n"));
  const int feet[2] = {f.model.site("lfoot"), f.model.site("rfoot")};
  // (yaw, roll, pitch), degrees: the pelvis turned +-40 and bent 30 forward (the trunk with it) or
  // tipped 20 back, or turned and tilted 20 to the side of the turn, or tilted 30 to either side
  // unturned (the spine keeping the trunk upright against a tilt); the feet flat facing +x.
  // Turned 40 and tilted 30 to the side is out of reach (ExplainsAHipAngleOutOfReach).
  const std::vector<Eigen::Vector3d> poses = {{40, 0, 30}, {-40, 0, 30}, {40, 0, -20}, {-40, 0, -20},
                                              {40, 20, 0}, {-40, -20, 0}, {0, 30, 0},   {0, -30, 0}};
  for (const Eigen::Vector3d& asked : poses) {
    {
      const double yaw = asked(0);
      const Eigen::Vector2d tilt(asked(1), asked(2));
      Pose p = f.stage.neutral();
      p.pelvis_rpy = Eigen::Vector3d(tilt.x(), tilt.y(), yaw) * kRefDeg;
      f.stage.add(p, "lumbar_x", -0.55 * tilt.x() * kRefDeg);
      f.stage.add(p, "thoracic_x", -0.45 * tilt.x() * kRefDeg);
      Eigen::VectorXd q = f.solver.initial();
      const double error = f.solver.solve(p, q);
      const std::string what = "yaw " + std::to_string(yaw) + ", roll " + std::to_string(tilt.x()) + ", pitch " +
                               std::to_string(tilt.y()) + ": ";
      EXPECT_LT(error, reference::kFootTolerance) << what << f.solver.explain(p, q);
      set_state(f.model, f.data, q);
      // the pelvis body's world orientation (MuJoCo's, not the qpos we wrote) is the one asked for
      const mjtNum* xq = f.data.d->xquat + 4 * f.model.root_body();
      const Eigen::Quaterniond got(xq[0], xq[1], xq[2], xq[3]);
      EXPECT_LT(got.angularDistance(rpy(p.pelvis_rpy.x(), p.pelvis_rpy.y(), p.pelvis_rpy.z())), 1e-9) << what;
      for (int b = 0; b < 2; ++b) {
        const Eigen::Vector3d board = f.stage.board_foot(b);
        EXPECT_LT((site_position(f.model, f.data, feet[b]) - board).norm(), reference::kFootTolerance) << what;
        EXPECT_LT(std::abs(site_yaw(f.data, feet[b])), 1e-3) << what;
        EXPECT_LT(site_tilt(f.data, feet[b]), 1e-3) << what;
      }
      // and the COM is over the point asked
      EXPECT_LT((com(f.model, f.data).head<2>() - p.com).norm(), 1e-4) << what;
    }
  }
}

TEST(PoseSolver, FeetTurnToTheirHeadings) {
  SolverFixture f(scenario("  - {type: quiet_stand, duration: 2}\n"));
  Pose p = f.stage.neutral();
  p.foot_yaw = {25 * kRefDeg, -30 * kRefDeg};
  p.pelvis_rpy.z() = -5 * kRefDeg;
  Eigen::VectorXd q = f.solver.initial();
  EXPECT_LT(f.solver.solve(p, q), reference::kFootTolerance) << f.solver.explain(p, q);
  set_state(f.model, f.data, q);
  const int feet[2] = {f.model.site("lfoot"), f.model.site("rfoot")};
  for (int b = 0; b < 2; ++b) {
    EXPECT_LT((site_position(f.model, f.data, feet[b]) - f.stage.board_foot(b)).norm(), reference::kFootTolerance);
    EXPECT_NEAR(site_yaw(f.data, feet[b]), p.foot_yaw[static_cast<std::size_t>(b)], 1e-4);
    EXPECT_LT(site_tilt(f.data, feet[b]), 1e-3);
  }
}

// the sole's corners, turned to heading a about its centre on the board centre, in the board frame
std::array<Eigen::Vector2d, 4> sole_in_board(const Humanoid& h, const BoardPose& board, double a) {
  const Eigen::Matrix3d r = board_rotation(board);
  const Eigen::Vector2d along(std::cos(a), std::sin(a)), across(-std::sin(a), std::cos(a));
  std::array<Eigen::Vector2d, 4> out;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d w = (i & 1 ? 0.5 : -0.5) * h.foot_length * along + (i & 2 ? 0.5 : -0.5) * h.foot_width * across;
    out[static_cast<std::size_t>(i)] = r.topLeftCorner<2, 2>().transpose() * w;
  }
  return out;
}

TEST(PoseSolver, FootHeadingIsBoundedByThePlate) {
  // boards turned long side left-right and a tall subject: a foot turned far enough runs out of plate
  Scenario s = parse_scenario(
      "name: t\nsubject: {height: 1.9, mass: 85, sex: male}\n"
      "boards:\n  left: {x: 0, y: 0.3, yaw: 0}\n  right: {x: 0, y: -0.3, yaw: 0}\n"
      "motion:\n  - {type: quiet_stand, duration: 2}\n", "t.yaml");
  SolverFixture f(s);
  const double half[2] = {0.5 * kBoardPlateSizeX, 0.5 * kBoardPlateSizeY};
  const auto worst_margin = [&](int b, double a) {  // smallest distance inside the plate edges
    double m = 1e9;
    for (const Eigen::Vector2d& c : sole_in_board(f.humanoid, f.scenario.boards[static_cast<std::size_t>(b)], a))
      m = std::min({m, half[0] - std::abs(c.x()), half[1] - std::abs(c.y())});
    return m;
  };
  for (int b = 0; b < 2; ++b) {
    const std::array<double, 2>& range = f.stage.foot_yaw_range(b);
    std::printf("board %d: foot heading %.1f .. %.1f deg, margin facing +x %.4f m\n", b, range[0] / kRefDeg,
                range[1] / kRefDeg, worst_margin(b, 0));
    ASSERT_GT(worst_margin(b, 0), 0.01) << "the test needs a foot that fits facing +x";
    ASSERT_GT(range[1], 5 * kRefDeg);
    ASSERT_LT(range[1], 80 * kRefDeg) << "the plate does not bound this foot: the test needs a tighter fit";
    EXPECT_NEAR(range[0], -range[1], 1e-12);  // the plate is symmetric
    for (const double a : range) {
      EXPECT_GE(worst_margin(b, a), 0.01 - 1e-9);
      EXPECT_LT(worst_margin(b, a + (a > 0 ? 1 : -1) * kRefDeg), 0.01);
    }
    // the clamp is the identity well inside, ends on the bounds and never leaves the range
    EXPECT_EQ(f.stage.bound_foot_yaw(b, 0.0), 0.0);
    EXPECT_EQ(f.stage.bound_foot_yaw(b, 0.5 * range[1]), 0.5 * range[1]);
    EXPECT_EQ(f.stage.bound_foot_yaw(b, 3.0), range[1]);
    EXPECT_EQ(f.stage.bound_foot_yaw(b, -3.0), range[0]);
    double last = -10;
    for (double a = -2.0; a <= 2.0; a += 0.001) {
      const double y = f.stage.bound_foot_yaw(b, a);
      EXPECT_GE(y, range[0]);
      EXPECT_LE(y, range[1]);
      EXPECT_GE(y, last);  // monotone
      last = y;
    }
  }
}

TEST(PoseSolver, ExplainsAPelvisYawOutOfReach) {
  SolverFixture f(scenario("  - {type: quiet_stand, duration: 2}\n"));
  Pose p = f.stage.neutral();
  p.pelvis_rpy.z() = 80 * kRefDeg;
  Eigen::VectorXd q = f.solver.initial();
  ASSERT_GT(f.solver.solve(p, q), reference::kFootTolerance);
  const std::string why = f.solver.explain(p, q);
  EXPECT_NE(why.find("the pelvis yaw is out of reach (80.0 deg"), std::string::npos) << why;
  EXPECT_NE(why.find("lhip_z would need"), std::string::npos) << why;
  EXPECT_NE(why.find("its limit is -45.0 deg"), std::string::npos) << why;
}

TEST(PoseSolver, ExplainsAHipAngleOutOfReach) {
  SolverFixture f(scenario("  - {type: quiet_stand, duration: 2}\n"));
  Pose p = f.stage.neutral();
  // the pelvis turned 40 degrees and tilted 30 to the side over both feet, the spine keeping the
  // trunk upright: the high side's hip would adduct past its 30 degrees
  p.pelvis_rpy = Eigen::Vector3d(30, 0, 40) * kRefDeg;
  f.stage.add(p, "lumbar_x", -0.55 * 30 * kRefDeg);
  f.stage.add(p, "thoracic_x", -0.45 * 30 * kRefDeg);
  Eigen::VectorXd q = f.solver.initial();
  ASSERT_GT(f.solver.solve(p, q), reference::kFootTolerance);
  const std::string why = f.solver.explain(p, q);
  std::printf("%s\n", why.c_str());
  EXPECT_EQ(why.rfind("the left foot misses its target by ", 0), 0u) << why;
  EXPECT_NE(why.find("a leg joint angle is out of reach: lhip_x would need -3"), std::string::npos) << why;
  EXPECT_NE(why.find("its limit is -30.0 deg"), std::string::npos) << why;
  EXPECT_EQ(why.find("pelvis yaw"), std::string::npos) << why;
}

TEST(PoseSolver, ExplainsAFootOutOfReach) {
  SolverFixture f(scenario("  - {type: quiet_stand, duration: 2}\n"));
  Pose p = f.stage.neutral();
  p.foot[0] += Eigen::Vector3d(0, 1.2, 0.3);  // a swing foot asked 1.2 m out to the side
  p.bearing[0] = 0;
  p.com = f.stage.board_foot(1).head<2>();
  Eigen::VectorXd q = f.solver.initial();
  ASSERT_GT(f.solver.solve(p, q), reference::kFootTolerance);
  const std::string why = f.solver.explain(p, q);
  EXPECT_NE(why.find("the left foot misses its target"), std::string::npos) << why;
  EXPECT_NE(why.find("out of the foot's reach"), std::string::npos) << why;
  // the leg length, hip to ankle, is the thigh and shank lengths of the model
  double thigh_and_shank = 0;
  for (const Segment& seg : f.humanoid.segments)
    if (seg.body == "lthigh" || seg.body == "lshank") thigh_and_shank += seg.length;
  char leg[64];
  std::snprintf(leg, sizeof leg, "the leg is %.3f m long", thigh_and_shank);
  EXPECT_NE(why.find(leg), std::string::npos) << why;
  // the far foot is named first, and what it asks is more than the leg
  const std::size_t asked = why.find("its ankle is asked to be ");
  ASSERT_NE(asked, std::string::npos) << why;
  EXPECT_GT(std::stod(why.substr(asked + 25)), thigh_and_shank) << why;
  EXPECT_EQ(why.rfind("the left foot", 0), 0u) << why;
}

// ---- BVH clips written here on the skeleton of scenarios/clips/arms_sway.bvh (cmu31 joints, Y up,
// metres, rest pose standing): the pelvis turns and tilts over planted feet, the feet turn

// the hierarchy of arms_sway.bvh, and its channel layout (a parse with one frame of zeros)
struct Skeleton {
  Skeleton() {
    std::ifstream in(std::filesystem::path(FORCECAP_SOURCE_DATA_DIR) / "scenarios/clips/arms_sway.bvh");
    std::stringstream text;
    text << in.rdbuf();
    header = text.str().substr(0, text.str().find("MOTION"));
    int channels = 0;
    for (std::size_t at = header.find("CHANNELS"); at != std::string::npos; at = header.find("CHANNELS", at + 1))
      channels += std::stoi(header.substr(at + 8));
    std::string zeros;
    for (int i = 0; i < channels; ++i) zeros += "0 ";
    layout = parse_bvh(header + "MOTION\nFrames: 1\nFrame Time: 0.0333333\n" + zeros + "\n", "layout");
  }
  std::string header;
  BvhClip layout;
};

// One frame's channels: the root's position and world rotation, and a local rotation per joint.
struct ClipFrame {
  Eigen::Vector3d root_position{0, 0.95, 0};
  Eigen::Quaterniond root = Eigen::Quaterniond::Identity();  // in the file's axes (Y up)
  std::map<std::string, Eigen::Quaterniond> local;
};

// Writes a 30 fps clip of `seconds` whose frame at time t is frame(t), next to a scenario playing
// it whole with the cmu31 map (and the segment's other keys, `extra`, such as ", smooth_s: 0.04");
// returns the scenario.
Scenario clip_scenario(const std::string& name, double seconds, const std::function<ClipFrame(double)>& frame,
                       const std::string& extra = "") {
  static const Skeleton skeleton;
  const BvhClip& layout = skeleton.layout;
  const double dt = 1.0 / 30;
  const int n = static_cast<int>(std::lround(seconds / dt)) + 1;
  std::ostringstream out;
  out << skeleton.header << "MOTION\nFrames: " << n << "\nFrame Time: " << dt << "\n";
  out.precision(8);
  for (int k = 0; k < n; ++k) {
    const ClipFrame c = frame(k * dt);
    Eigen::VectorXd row = Eigen::VectorXd::Zero(layout.num_channels());
    for (std::size_t j = 0; j < layout.joints.size(); ++j) {
      const BvhJoint& joint = layout.joints[j];
      if (joint.channels.empty()) continue;
      Eigen::Quaterniond r = Eigen::Quaterniond::Identity();
      if (j == 0) {
        r = c.root;
      } else if (auto it = c.local.find(joint.name); it != c.local.end()) {
        r = it->second;
      }
      // every joint of this skeleton rotates Z, X, Y as written: R = Rz Rx Ry
      const Eigen::Vector3d zxy = r.toRotationMatrix().eulerAngles(2, 0, 1) / kRefDeg;
      for (std::size_t i = 0; i < joint.channels.size(); ++i) {
        double v = 0;
        switch (joint.channels[i]) {
          case BvhChannel::kXposition: v = c.root_position.x(); break;
          case BvhChannel::kYposition: v = c.root_position.y(); break;
          case BvhChannel::kZposition: v = c.root_position.z(); break;
          case BvhChannel::kZrotation: v = zxy(0); break;
          case BvhChannel::kXrotation: v = zxy(1); break;
          case BvhChannel::kYrotation: v = zxy(2); break;
        }
        row(joint.first_channel + static_cast<int>(i)) = v;
      }
    }
    for (Eigen::Index i = 0; i < row.size(); ++i) out << (i ? " " : "") << row(i);
    out << "\n";
  }
  // the test's own folder in the build tree (tests/test_scratch.h), not the machine's /tmp
  const std::filesystem::path dir = testing::test_scratch_dir("reference_bvh", false);
  const std::filesystem::path clip = dir / (name + ".bvh");
  std::ofstream(clip) << out.str();
  const std::string text = std::string(kHead) + "motion:\n  - {type: bvh, file: " + clip.string() + ", map: " +
                           (std::filesystem::path(FORCECAP_SOURCE_DATA_DIR) / "models/bvh/cmu31.map").string() +
                           extra + "}\n";
  return parse_scenario(text, dir / (name + ".yaml"));
}

// smooth 0 -> 1 over [0, 1] s, then held
double ramp(double t) {
  const double u = std::clamp(t, 0.0, 1.0);
  return u * u * (3 - 2 * u);
}

// the root turned by yaw (about the file's up axis) after a forward bend or side tilt, the thighs
// turned back so that the legs (and so the feet) keep their world orientation
ClipFrame pelvis_over_planted_feet(double yaw_deg, double bend_deg, double tilt_deg, double t) {
  ClipFrame c;
  const double w = ramp(t);
  // file axes: y up, and this skeleton faces +z with its left hip at +x
  c.root = Eigen::AngleAxisd(w * yaw_deg * kRefDeg, Eigen::Vector3d::UnitY()) *
           Eigen::AngleAxisd(w * bend_deg * kRefDeg, Eigen::Vector3d::UnitX()) *
           Eigen::AngleAxisd(-w * tilt_deg * kRefDeg, Eigen::Vector3d::UnitZ());
  c.local["LeftUpLeg"] = c.root.inverse();
  c.local["RightUpLeg"] = c.root.inverse();
  return c;
}

// pelvis yaw (rad) of a reference frame
double pelvis_yaw(const Eigen::VectorXd& q) {
  const Eigen::Quaterniond r(q(3), q(4), q(5), q(6));
  const Eigen::Vector3d x = r * Eigen::Vector3d::UnitX();
  return std::atan2(x.y(), x.x());
}

TEST(ReferenceBvh, PelvisTurnsAndBendsOverPlantedFeet) {
  const Scenario s = clip_scenario("turn_bend", 2.0, [](double t) { return pelvis_over_planted_feet(40, 30, 0, t); });
  EXPECT_NEAR(s.duration(), s.calibration_s + 2.0, 1e-5);  // no duration: the whole clip
  Fixture f(s);
  const int feet[2] = {f.model.site("lfoot"), f.model.site("rfoot")};
  double worst = 0, worst_heading = 0;
  for (std::size_t k = 0; k < f.ref.qpos.size(); ++k) {
    set_state(f.model, f.data, f.ref.qpos[k]);
    for (int b = 0; b < 2; ++b) {
      const BoardPose& board = s.boards[static_cast<std::size_t>(b)];
      worst = std::max(worst, (site_position(f.model, f.data, feet[b]) -
                               Eigen::Vector3d(board.x, board.y, kBoardSurfaceHeight)).norm());
      worst_heading = std::max(worst_heading, std::abs(site_yaw(f.data, feet[b])));
    }
  }
  // the last frame: pelvis turned 40 degrees and bent 30 forward (its x axis 30 degrees below level)
  const Eigen::VectorXd& q = f.ref.qpos.back();
  const Eigen::Vector3d x = Eigen::Quaterniond(q(3), q(4), q(5), q(6)) * Eigen::Vector3d::UnitX();
  std::printf("pelvis yaw %.2f deg, bend %.2f deg; feet within %.3f mm, heading %.3f deg\n",
              pelvis_yaw(q) / kRefDeg, -std::asin(x.z()) / kRefDeg, worst * 1000, worst_heading / kRefDeg);
  EXPECT_NEAR(std::abs(pelvis_yaw(q)), 40 * kRefDeg, 1 * kRefDeg);
  EXPECT_NEAR(-std::asin(x.z()), 30 * kRefDeg, 1 * kRefDeg);
  EXPECT_LT(worst, 1e-3);
  EXPECT_LT(worst_heading, 1 * kRefDeg);
}

TEST(ReferenceBvh, FeetTurnOnTheBoardsWithTheClip) {
  // the whole body pivots 30 degrees, feet included
  const Scenario s = clip_scenario("pivot", 2.0, [](double t) {
    ClipFrame c;
    c.root = Eigen::AngleAxisd(ramp(t) * 30 * kRefDeg, Eigen::Vector3d::UnitY());
    return c;
  });
  Fixture f(s);
  const int feet[2] = {f.model.site("lfoot"), f.model.site("rfoot")};
  set_state(f.model, f.data, f.ref.qpos.back());
  const double turn = pelvis_yaw(f.ref.qpos.back());
  EXPECT_NEAR(std::abs(turn), 30 * kRefDeg, 1 * kRefDeg);
  for (int b = 0; b < 2; ++b) {
    const BoardPose& board = s.boards[static_cast<std::size_t>(b)];
    EXPECT_LT((site_position(f.model, f.data, feet[b]) - Eigen::Vector3d(board.x, board.y, kBoardSurfaceHeight)).norm(),
              1e-3);
    // the feet turn with the body: the same heading as the pelvis
    EXPECT_NEAR(site_yaw(f.data, feet[b]), turn, 1 * kRefDeg) << b;
    EXPECT_LT(site_tilt(f.data, feet[b]), 1e-3);
  }
}

TEST(ReferenceBvh, ABodyThatRisesInTheClipKeepsBothFeetDown) {
  // the whole body rises 4 cm (as on the toes): no foot lifts from the other, so both stand
  const Scenario s = clip_scenario("rise", 2.0, [](double t) {
    ClipFrame c;
    c.root_position.y() += 0.04 * ramp(t);
    return c;
  });
  Fixture f(s);
  const int feet[2] = {f.model.site("lfoot"), f.model.site("rfoot")};
  double worst = 0;
  for (std::size_t k = 0; k < f.ref.qpos.size(); ++k) {
    ASSERT_TRUE(f.ref.support[k][0] && f.ref.support[k][1]) << "t = " << static_cast<double>(k) * 0.01;
    set_state(f.model, f.data, f.ref.qpos[k]);
    for (int b = 0; b < 2; ++b) {
      const BoardPose& board = s.boards[static_cast<std::size_t>(b)];
      worst = std::max(worst, (site_position(f.model, f.data, feet[b]) -
                               Eigen::Vector3d(board.x, board.y, kBoardSurfaceHeight)).norm());
    }
  }
  EXPECT_LT(worst, 1e-3);
}

// smooth_frames on frames built here: a hinge sine comes out times the kernel's own gain
// sum_i w_i cos(w i h), exactly, away from the ends; a constant hinge stays; a root turning at a
// constant rate about a fixed axis, its quaternion's sign flipped on every third frame (q and -q
// are one rotation), comes out as its own rotation away from the ends (the symmetric average of
// such quaternions is the middle one scaled, once the signs agree); sigma 0 changes nothing.
TEST(ReferenceBvh, SmoothFramesPassesASineByTheKernelsGainAndKeepsTheRotation) {
  const double sigma = 0.04, w = 2 * M_PI * 0.5, h = reference::kDt;
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 3).normalized();
  const auto rot = [&](int k) { return Eigen::Quaterniond(Eigen::AngleAxisd(0.7 + 1.0 * k * h, axis)); };
  std::vector<Eigen::VectorXd> frames;
  for (int k = 0; k < 300; ++k) {
    Eigen::VectorXd q = Eigen::VectorXd::Zero(9);
    q.head<3>() << 0.1, -0.2, 0.9;
    const double sign = k % 3 == 0 ? -1.0 : 1.0;
    const Eigen::Quaterniond r = rot(k);
    q.segment<4>(3) << sign * r.w(), sign * r.x(), sign * r.y(), sign * r.z();
    q(7) = std::sin(w * k * h);
    q(8) = 0.3;
    frames.push_back(q);
  }
  std::vector<Eigen::VectorXd> same = frames;
  reference::smooth_frames(&same, 0);
  for (std::size_t k = 0; k < frames.size(); ++k) ASSERT_EQ(same[k], frames[k]);

  std::vector<Eigen::VectorXd> smooth = frames;
  reference::smooth_frames(&smooth, sigma);
  const int half = static_cast<int>(std::ceil(3 * sigma / h));
  double sum = 0, gain = 0;
  for (int i = -half; i <= half; ++i) sum += std::exp(-0.5 * i * i * h * h / (sigma * sigma));
  for (int i = -half; i <= half; ++i)
    gain += std::exp(-0.5 * i * i * h * h / (sigma * sigma)) / sum * std::cos(w * i * h);
  std::printf("kernel gain at 0.5 Hz %.6f (continuous Gaussian %.6f)\n", gain,
              std::exp(-0.5 * w * w * sigma * sigma));
  EXPECT_NEAR(gain, std::exp(-0.5 * w * w * sigma * sigma), 5e-4);  // the discrete, truncated kernel
  for (int k = 0; k < static_cast<int>(smooth.size()); ++k) {
    const Eigen::VectorXd& q = smooth[static_cast<std::size_t>(k)];
    const Eigen::Quaterniond got(q(3), q(4), q(5), q(6));
    ASSERT_NEAR(got.norm(), 1.0, 1e-12) << k;
    ASSERT_NEAR(q(8), 0.3, 1e-14) << k;
    ASSERT_NEAR((q.head<3>() - Eigen::Vector3d(0.1, -0.2, 0.9)).norm(), 0.0, 1e-14) << k;
    if (k >= half && k + half < static_cast<int>(smooth.size())) {
      ASSERT_NEAR(q(7), gain * std::sin(w * k * h), 1e-12) << k;
      ASSERT_NEAR(got.angularDistance(rot(k)), 0.0, 1e-9) << k;
    }
  }
}

// a right elbow bending as a 0.5 Hz sine, 40 +- 30 degrees
ClipFrame elbow_sine_half_hz(double t) {
  ClipFrame c;
  c.local["RightForeArm"] = Eigen::Quaterniond(
      Eigen::AngleAxisd((40 + 30 * std::sin(2 * M_PI * 0.5 * t)) * kRefDeg, Eigen::Vector3d::UnitY()));
  return c;
}

// A 30 fps clip is slerped to the reference's 100 Hz, so its velocities jump at every clip frame.
// A right elbow bending as a 0.5 Hz sine: unsmoothed (the default, smooth_s 0) the reference's
// largest second difference is the kinks', several times the sine's own A w^2 h^2; smoothed by a
// 40 ms Gaussian (smooth_s: 0.04) it is the sine's to 5 %, and the swing is the raw one times the
// Gaussian's gain at 0.5 Hz, exp(-(w sigma)^2 / 2) = 0.9921, to 0.3 %.
TEST(ReferenceBvh, SmoothingTakesOutTheClipFramesKinksAndKeepsTheMotion) {
  const Fixture raw(clip_scenario("elbow_raw", 6.0, elbow_sine_half_hz));
  const Fixture smooth(clip_scenario("elbow_smooth", 6.0, elbow_sine_half_hz, ", smooth_s: 0.04"));
  const int elbow = raw.model.qpos_index("relbow");
  // the clip's middle: past the fade-in from the calibration T-pose (1 s) and a blend's reach
  const auto stats = [&](const Fixture& f, double* d2_max, double* swing) {
    double lo = 1e9, hi = -1e9;
    *d2_max = 0;
    for (std::size_t k = 300; k + 1 < 600; ++k) {
      const double q = f.ref.qpos[k](elbow);
      lo = std::min(lo, q);
      hi = std::max(hi, q);
      *d2_max = std::max(*d2_max, std::abs(f.ref.qpos[k + 1](elbow) - 2 * q + f.ref.qpos[k - 1](elbow)));
    }
    *swing = hi - lo;
  };
  double d2_raw = 0, swing_raw = 0, d2_smooth = 0, swing_smooth = 0;
  stats(raw, &d2_raw, &swing_raw);
  stats(smooth, &d2_smooth, &swing_smooth);
  const double w = 2 * M_PI * 0.5, h = 0.01, sigma = 0.04;
  const double sine_d2 = 0.5 * swing_raw * w * w * h * h;  // the sine's largest second difference
  const double gain = std::exp(-0.5 * w * w * sigma * sigma);
  std::printf("elbow swing %.2f deg raw, %.2f smoothed (gain %.4f, the Gaussian's %.4f); largest second "
              "difference %.2e raw, %.2e smoothed, the sine's %.2e rad\n",
              swing_raw / kRefDeg, swing_smooth / kRefDeg, swing_smooth / swing_raw, gain, d2_raw, d2_smooth,
              sine_d2);
  EXPECT_GT(swing_raw, 50 * kRefDeg);  // the elbow does follow the clip
  EXPECT_GT(d2_raw, 2 * sine_d2);
  EXPECT_NEAR(d2_smooth, gain * sine_d2, 0.05 * sine_d2);
  EXPECT_NEAR(swing_smooth / swing_raw, gain, 0.003);
}

// start_s plays the clip from that clip time: past the fade-in from the T-pose, the reference's
// elbow at segment time u is the whole clip's at u + start_s (the 0.5 s start is clip frame 15 of
// the 30 fps clip, so both are slerps between the same clip frames; the file's frame time is
// written rounded, 0.0333333 s, which shifts the samples by 5e-7 s); an error's clip time counts
// from the clip's own start.
TEST(ReferenceBvh, AStartPlaysTheClipFromThatClipTime) {
  const Fixture whole(clip_scenario("elbow_whole", 6.0, elbow_sine_half_hz));
  const Fixture late(clip_scenario("elbow_late", 6.0, elbow_sine_half_hz, ", start_s: 0.5"));
  const int elbow = whole.model.qpos_index("relbow");
  EXPECT_EQ(late.ref.qpos.size() + 50, whole.ref.qpos.size());
  double worst = 0, moved = 0;
  for (std::size_t k = 300; k < 600; ++k) {
    worst = std::max(worst, std::abs(late.ref.qpos[k](elbow) - whole.ref.qpos[k + 50](elbow)));
    moved = std::max(moved, std::abs(late.ref.qpos[k](elbow) - whole.ref.qpos[k](elbow)));
  }
  EXPECT_LT(worst, 1e-5);
  EXPECT_GT(moved, 10 * kRefDeg);  // the shift is visible: the sine is 90 degrees of phase on
  // smoothing a started clip smooths what is played: the same shift, away from the ends (the
  // 40 ms Gaussian reaches 0.12 s)
  const Fixture whole_smooth(clip_scenario("elbow_whole_smooth", 6.0, elbow_sine_half_hz, ", smooth_s: 0.04"));
  const Fixture late_smooth(
      clip_scenario("elbow_late_smooth", 6.0, elbow_sine_half_hz, ", start_s: 0.5, smooth_s: 0.04"));
  double worst_smooth = 0;
  for (std::size_t k = 300; k < 600; ++k)
    worst_smooth =
        std::max(worst_smooth, std::abs(late_smooth.ref.qpos[k](elbow) - whole_smooth.ref.qpos[k + 50](elbow)));
  EXPECT_LT(worst_smooth, 1e-5);

  // the retargeting's joint-range check names the same clip time with the start as without it: a
  // pelvis turn to 90 degrees and back, worst at its peak, t = 1 s of the clip
  const auto refused_at = [](const std::string& name, const std::string& extra) {
    const Scenario s = clip_scenario(
        name, 2.0, [](double t) { return pelvis_over_planted_feet(90, 0, 0, 1 - std::abs(t - 1)); }, extra);
    try {
      make_reference(s, make_humanoid(s.subject));
    } catch (const ScenarioError& e) {
      const std::string why = e.reason();
      const std::size_t at = why.find("at t = ");
      if (at != std::string::npos) return std::stod(why.substr(at + 7));
      ADD_FAILURE() << why;
    }
    ADD_FAILURE() << "a 90 degree pelvis turn over planted feet was accepted";
    return -1.0;
  };
  const double from_start = refused_at("overturn_whole", ""), from_late = refused_at("overturn_late", ", start_s: 0.2");
  EXPECT_NEAR(from_start, 1.0, 0.011);
  EXPECT_NEAR(from_late, 1.0, 0.011);
}

// clip_opening on a root height that rises 12 cm in 0.3 s as a smoothstep (peak speed 1.5 x
// 0.12 / 0.3 = 0.6 m/s) and then holds: the speed stays under 0.2 m/s from u(1 - u) < 1/12, u =
// 0.908, t = 0.2725 s. A still opening (0.1 m/s drift) and one that never settles give no start.
TEST(ReferenceBvh, ClipOpeningFindsWhereARisingOpeningSettles) {
  const auto frames_of = [](const std::function<double(double)>& z) {
    std::vector<Eigen::VectorXd> frames;
    for (int k = 0; k <= 300; ++k) {
      Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
      q(2) = z(k * 0.01);
      q(3) = 1;
      frames.push_back(q);
    }
    return frames;
  };
  const reference::ClipOpening rise = reference::clip_opening(
      frames_of([](double t) { const double u = std::min(t / 0.3, 1.0); return 0.80 + 0.12 * u * u * (3 - 2 * u); }),
      0.01);
  EXPECT_NEAR(rise.peak_mps, 0.6, 0.01);
  EXPECT_NEAR(rise.settles_s, 0.2725, 0.006);
  const reference::ClipOpening fall = reference::clip_opening(
      frames_of([](double t) { const double u = std::min(t / 0.3, 1.0); return 0.92 - 0.12 * u * u * (3 - 2 * u); }),
      0.01);
  EXPECT_EQ(fall.settles_s, rise.settles_s);
  const reference::ClipOpening drift = reference::clip_opening(frames_of([](double t) { return 0.9 + 0.1 * t; }), 0.01);
  EXPECT_NEAR(drift.peak_mps, 0.1, 1e-9);
  EXPECT_EQ(drift.settles_s, 0.0);
  const reference::ClipOpening endless = reference::clip_opening(frames_of([](double t) { return 0.5 * t; }), 0.01);
  EXPECT_TRUE(endless.moving());
  EXPECT_EQ(endless.settles_s, 0.0);
  // at 0.25 m/s the opening is not moving, however it goes on
  const reference::ClipOpening slow = reference::clip_opening(
      frames_of([](double t) { return 0.8 + 0.25 * std::min(t, 0.4); }), 0.01);
  EXPECT_NEAR(slow.peak_mps, 0.25, 1e-9);
  EXPECT_FALSE(slow.moving());
  // still for the first 0.2 s, then a fast squat at 1 s: not an opening
  const auto squat_at_1s = [](double t) { return t < 1 ? 0.9 : 0.9 - std::min(t - 1, 0.1); };
  EXPECT_FALSE(reference::clip_opening(frames_of(squat_at_1s), 0.01).moving());
  // a jolt, 0.1 s still, then the rise within the window: it settles after the rise, not in the lull
  const reference::ClipOpening late_rise = reference::clip_opening(frames_of([](double t) {
    const double jolt = t < 0.02 ? 0.5 * t : 0.01;
    const double u = std::clamp((t - 0.13) / 0.3, 0.0, 1.0);
    return 0.8 + jolt + 0.12 * u * u * (3 - 2 * u);
  }), 0.01);
  EXPECT_TRUE(late_rise.moving());
  EXPECT_NEAR(late_rise.settles_s, 0.13 + 0.2725, 0.006);
}

// A clip whose root rises 12 cm in its first 0.3 s gets a note suggesting where to start it; the
// same clip started there, or a clip that opens still, gets none.
TEST(ReferenceBvh, AClipThatOpensMidMotionIsNoted) {
  const auto rising = [](double t) {
    ClipFrame c;
    const double u = std::min(t / 0.3, 1.0);
    c.root_position.y() = 0.83 + 0.12 * u * u * (3 - 2 * u);
    return c;
  };
  const auto note_of = [](const Scenario& s) {
    const ReferenceMotion ref = make_reference(s, make_humanoid(s.subject));
    return ref.notes.empty() ? std::string() : ref.notes.back();
  };
  const std::string noted = note_of(clip_scenario("rising", 2.0, rising));
  std::printf("%s\n", noted.c_str());
  const std::size_t at = noted.find("opens mid-motion");
  ASSERT_NE(at, std::string::npos) << noted;
  const std::size_t start = noted.find("start_s: ", at);
  ASSERT_NE(start, std::string::npos) << noted;
  const double suggested = std::stod(noted.substr(start + 9));
  EXPECT_GT(suggested, 0.2);
  EXPECT_LT(suggested, 0.35);
  EXPECT_EQ(note_of(clip_scenario("rising_late", 2.0, rising, ", start_s: 0.35")).find("opens mid-motion"),
            std::string::npos);
  // started inside the rise, the suggestion is still the clip's own settling time
  const std::string inside = note_of(clip_scenario("rising_inside", 2.0, rising, ", start_s: 0.1"));
  const std::size_t again = inside.find("start_s: ", inside.find("opens mid-motion"));
  ASSERT_NE(again, std::string::npos) << inside;
  EXPECT_NEAR(std::stod(inside.substr(again + 9)), suggested, 0.011) << inside;
  EXPECT_NE(inside.find("played from clip time 0.100 s"), std::string::npos) << inside;
  EXPECT_EQ(note_of(clip_scenario("still", 2.0, [](double) { return ClipFrame{}; })).find("opens mid-motion"),
            std::string::npos);
  // a root that bobs 5 cm at 2 Hz throughout (up to 0.63 m/s) never settles, and the note says so
  const std::string bobbing = note_of(clip_scenario("bobbing", 2.0, [](double t) {
    ClipFrame c;
    c.root_position.y() = 0.9 + 0.05 * std::sin(2 * M_PI * 2 * t);
    return c;
  }));
  EXPECT_NE(bobbing.find("opens mid-motion"), std::string::npos) << bobbing;
  EXPECT_NE(bobbing.find("its root does not settle within the clip"), std::string::npos) << bobbing;
}

// A pelvis turned 90 degrees over planted feet is past the hips' axial range: the retargeting
// (which clamps the hips) turns the feet with the pelvis, away from the clip's planted feet, and
// its joint-range check refuses the clip at the clip time it happens, naming the feet. (The
// reference solver's own pelvis-yaw message, for a pose handed to it directly, is
// PoseSolver.ExplainsAPelvisYawOutOfReach.)
TEST(ReferenceBvh, APelvisYawOutOfReachNamesTheClipTime) {
  const Scenario s = clip_scenario("overturn", 2.0, [](double t) { return pelvis_over_planted_feet(90, 0, 0, t); });
  try {
    make_reference(s, make_humanoid(s.subject));
    ADD_FAILURE() << "a 90 degree pelvis turn over planted feet was accepted";
  } catch (const ScenarioError& e) {
    const std::string why = e.reason();
    std::printf("%s\n", e.what());
    EXPECT_EQ(e.line(), 6);
    // it fails on the way to 90 degrees, inside the 2 s clip
    const std::size_t at = why.find("at t = ");
    ASSERT_NE(at, std::string::npos) << why;
    const double clip_time = std::stod(why.substr(at + 7));
    EXPECT_GT(clip_time, 0.2) << why;
    EXPECT_LT(clip_time, 2.0) << why;
    EXPECT_NE(why.find("overturn.bvh"), std::string::npos) << why;
    EXPECT_NE(why.find("ankle"), std::string::npos) << why;
    EXPECT_NE(why.find("joint ranges"), std::string::npos) << why;
    EXPECT_EQ(why.find("too large for this subject"), std::string::npos) << why;
  }
}

}  // namespace
}  // namespace forcecap
