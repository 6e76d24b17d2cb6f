#include "sim/board_statics.h"

#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "recon/contract/board_geometry.h"
#include "sim/scene.h"

namespace forcecap {
namespace {

constexpr double kG = 9.81;
constexpr double kBoxHalf = 0.04, kBoxHalfHeight = 0.05;

struct Box {
  int board;
  Eigen::Vector2d at;  // board frame
  double mass;
};

const std::array<BoardPose, kNumBoards> kBoards{{{0.02, 0.28, 0.0}, {-0.03, -0.30, 0.2}}};

// boards plus free boxes resting at known board-frame points
ModelPtr box_scene(const std::vector<Box>& boxes) {
  std::ostringstream s;
  s.precision(17);
  s << "<mujoco><option timestep=\"0.001\" gravity=\"0 0 -9.81\" noslip_iterations=\"5\"/><worldbody>\n"
    << boards_mjcf(kBoards);
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const Box& b = boxes[i];
    const Eigen::Vector3d w = board_to_world(kBoards[b.board], {b.at.x(), b.at.y(), 0});
    s << "<body name=\"box" << i << "\" pos=\"" << w.x() << ' ' << w.y() << ' '
      << kBoardSurfaceHeight + kBoxHalfHeight << "\"><freejoint/><geom type=\"box\" size=\""
      << kBoxHalf << ' ' << kBoxHalf << ' ' << kBoxHalfHeight << "\" mass=\"" << b.mass
      << "\" friction=\"1.1 0.005 0.0001\" solref=\"0.005 1\" solimp=\"0.95 0.99 0.001\"/></body>\n";
  }
  s << "</worldbody></mujoco>\n";
  return compile_mjcf(s.str());
}

void settle(const mjModel* m, mjData* d, double seconds) {
  const int steps = static_cast<int>(seconds / m->opt.timestep);
  for (int i = 0; i < steps; ++i) mj_step(m, d);
  mj_forward(m, d);
}

TEST(BoardStatics, RestingMassesGiveStaticCornerLoads) {
  const std::vector<Box> boxes = {{0, {0.12, 0.05}, 20.0},
                                  {0, {-0.10, -0.06}, 35.0},
                                  {0, {0.0, 0.0}, 12.5},
                                  {1, {-0.15, 0.07}, 50.0}};
  ModelPtr m = box_scene(boxes);
  DataPtr d(mj_makeData(m.get()));
  settle(m.get(), d.get(), 2.0);
  const BoardStaticsModel statics = make_board_statics(m.get(), kBoards);
  std::array<BoardReading, kNumBoards> reading;
  read_boards(statics, m.get(), d.get(), &reading);

  for (int b = 0; b < kNumBoards; ++b) {
    // statics a second way: weight and mass-weighted resting point
    double weight = 0;
    Eigen::Vector2d moment = Eigen::Vector2d::Zero();
    for (const Box& box : boxes) {
      if (box.board != b) continue;
      weight += box.mass * kG;
      moment += box.mass * kG * box.at;
    }
    const Eigen::Vector2d rest = moment / weight;
    const auto expected = corner_loads_from_cop(weight, rest);
    for (int c = 0; c < kNumCorners; ++c) EXPECT_NEAR(reading[b].corners[c], expected[c], 0.1);
    EXPECT_NEAR(total_load(reading[b].corners), reading[b].vertical, 1e-9);
    EXPECT_NEAR(reading[b].vertical, weight, 0.1);
    Eigen::Vector2d cop;
    ASSERT_TRUE(board_cop(reading[b].corners, &cop));
    EXPECT_NEAR(cop.x(), rest.x(), 1e-4);
    EXPECT_NEAR(cop.y(), rest.y(), 1e-4);
    EXPECT_NEAR(reading[b].cop.x(), rest.x(), 1e-4);
    EXPECT_NEAR(reading[b].cop.y(), rest.y(), 1e-4);
    EXPECT_NEAR(reading[b].force.head<2>().norm(), 0.0, 0.05);
    EXPECT_GE(reading[b].contacts, 4);
  }
}

TEST(BoardStatics, HorizontalPushShiftsTheMeasuredCopByTheCellDepth) {
  const double mass = 40.0, push = 30.0;
  ModelPtr m = box_scene({{0, {0.05, -0.02}, mass}});
  DataPtr d(mj_makeData(m.get()));
  // push along the board's x axis at the box's centre of mass; friction holds the box
  const Eigen::Vector3d dir = board_rotation(kBoards[0]) * Eigen::Vector3d::UnitX();
  const int body = mj_name2id(m.get(), mjOBJ_BODY, "box0");
  for (int k = 0; k < 3; ++k) d->xfrc_applied[6 * body + k] = push * dir(k);
  settle(m.get(), d.get(), 2.0);
  const BoardStaticsModel statics = make_board_statics(m.get(), kBoards, 0.02);
  std::array<BoardReading, kNumBoards> reading;
  read_boards(statics, m.get(), d.get(), &reading);

  // tipping moment of the push about the surface and about the cell plane, a second way
  const Eigen::Vector3d com(d->xipos[3 * body], d->xipos[3 * body + 1], d->xipos[3 * body + 2]);
  const Eigen::Vector3d at = world_to_board(kBoards[0], com);
  const double height = com.z() - kBoardSurfaceHeight;
  const double weight = mass * kG;
  EXPECT_NEAR(reading[0].cop.x(), at.x() + push * height / weight, 1e-4);
  EXPECT_NEAR(reading[0].measured_cop.x(), at.x() + push * (height + 0.02) / weight, 1e-4);
  EXPECT_NEAR(reading[0].measured_cop.y(), at.y(), 1e-4);
  EXPECT_NEAR(reading[0].force.dot(dir), -push, 0.05);
  EXPECT_NEAR(reading[0].vertical, weight, 0.1);
  EXPECT_NEAR(total_load(reading[0].corners), reading[0].vertical, 1e-9);
  EXPECT_EQ(reading[1].contacts, 0);
  EXPECT_EQ(total_load(reading[1].corners), 0.0);
}

TEST(BoardStatics, TreeWrenchBalancesWeightAboutTheCom) {
  ModelPtr m = box_scene({{1, {0.08, 0.03}, 25.0}});
  DataPtr d(mj_makeData(m.get()));
  settle(m.get(), d.get(), 2.0);
  const int body = mj_name2id(m.get(), mjOBJ_BODY, "box0");
  const Eigen::Vector3d com(d->xipos[3 * body], d->xipos[3 * body + 1], d->xipos[3 * body + 2]);
  const ContactWrench w = tree_contact_wrench(m.get(), d.get(), body, com);
  EXPECT_NEAR(w.force.z(), 25.0 * kG, 0.1);
  EXPECT_NEAR(w.force.head<2>().norm(), 0.0, 0.05);
  EXPECT_NEAR(w.moment.norm(), 0.0, 0.01);
}

TEST(BoardStatics, MissingPlatesAndOverlappingBoardsAreRejected) {
  ModelPtr m = compile_mjcf("<mujoco><worldbody><geom type=\"plane\" size=\"1 1 1\"/></worldbody></mujoco>");
  EXPECT_THROW(make_board_statics(m.get(), kBoards), std::invalid_argument);
  EXPECT_THROW(boards_mjcf({{{0, 0.15, 0}, {0, -0.15, 0}}}), std::invalid_argument);
  EXPECT_NO_THROW(boards_mjcf({{{0, 0.26, 0}, {0, -0.26, 0}}}));
}

}  // namespace
}  // namespace forcecap
