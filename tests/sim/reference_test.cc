#include "sim/reference.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "recon/body/kinematics.h"
#include "recon/contract/samples.h"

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

TEST(Reference, EverySuiteScenarioBuilds) {
  for (const char* suite : {"ci", "eval", "train"}) {
    for (const auto& file : list_suite(std::filesystem::path(FORCECAP_SOURCE_DATA_DIR) / "scenarios" / suite)) {
      const Scenario s = load_scenario(file);
      try {
        const ReferenceMotion r = make_reference(s, make_humanoid(s.subject));
        EXPECT_NEAR(r.duration(), s.duration(), 0.006) << file;
      } catch (const ScenarioError& e) {
        ADD_FAILURE() << e.what();
      }
    }
  }
}

}  // namespace
}  // namespace forcecap
