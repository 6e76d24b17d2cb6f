// The viewer's scene builder (app/viewer/viewer_scene.h), without a window: which bodies, where the
// markers are, checked against the board geometry computed the other way round.
#include "app/viewer/viewer_scene.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include "recon/contract/board_geometry.h"

namespace forcecap::app {
namespace {

class ViewerScene : public ::testing::Test {
 protected:
  void SetUp() override {
    const Humanoid h = make_humanoid(Subject{});
    data_.meta.subject = Subject{};
    data_.meta.qpos_names = qpos_names(h);
    data_.meta.boards[0] = {0.0, 0.17, 1.5707963267948966};
    data_.meta.boards[1] = {0.02, -0.17, -1.5707963267948966};
    const Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<int>(data_.meta.qpos_names.size()));
    for (int i = 0; i < 10; ++i) {
      const double t = 0.1 * i;
      PoseRecord p;
      p.t = t;
      p.qpos = q;
      p.com = Eigen::Vector3d(0.01 * i, -0.02, 0.95);
      p.flags = i == 4 ? (kPoseNoHands | kPoseOffBoards) : kPoseOk;
      data_.poses.push_back(p);
      TruthRecord r;
      r.t = t + 0.001;
      r.qpos = q;
      r.com = Eigen::Vector3d(0.01 * i + 0.005, -0.02, 0.94);
      data_.truth.push_back(r);
    }
    // each board a constant 300 N (left) and 350 N (right) at a known COP, sampled at 50 Hz
    for (int b = 0; b < kNumBoards; ++b) {
      for (int j = 0; j <= 50; ++j) {
        BoardSample s;
        s.t = 0.02 * j;
        s.board = b;
        s.load = corner_loads_from_cop(fz_[b], cop_[b]);
        data_.boards[b].push_back(s);
      }
    }
  }
  int count(const ViewerFrame& f, ViewerMarker::Kind kind, int side = -2) const {
    int n = 0;
    for (const auto& m : f.markers) n += m.kind == kind && (side == -2 || m.side == side);
    return n;
  }
  ViewerData data_;
  std::array<double, kNumBoards> fz_ = {300, 350};
  std::array<Eigen::Vector2d, kNumBoards> cop_ = {Eigen::Vector2d(0.05, -0.03), Eigen::Vector2d(-0.08, 0.04)};
};

TEST_F(ViewerScene, GhostOnlyWithTruth) {
  ViewerOptions o;
  const ViewerFrame with = build_viewer_frame(data_, 3, o);
  ASSERT_NE(with.pose, nullptr);
  ASSERT_NE(with.truth, nullptr);
  EXPECT_EQ(with.truth, &data_.truth[3].qpos) << "the truth nearest in time";
  EXPECT_TRUE(with.com_truth.has_value());

  o.show_truth = false;
  EXPECT_EQ(build_viewer_frame(data_, 3, o).truth, nullptr) << "hidden on request";
  EXPECT_TRUE(build_viewer_frame(data_, 3, o).com_truth.has_value()) << "still plotted";

  ViewerData recorded = data_;
  recorded.truth.clear();
  const ViewerFrame without = build_viewer_frame(recorded, 3, ViewerOptions{});
  EXPECT_NE(without.pose, nullptr);
  EXPECT_EQ(without.truth, nullptr);
  EXPECT_FALSE(without.com_truth.has_value());
  // the true COM marker goes with the ghost
  EXPECT_EQ(count(with, ViewerMarker::Kind::kCom), 2);
  EXPECT_EQ(count(without, ViewerMarker::Kind::kCom), 1);

  // a session not reconstructed: the truth is the body, frames are the truth's
  ViewerData truth_only = data_;
  truth_only.poses.clear();
  const ViewerFrame t = build_viewer_frame(truth_only, 2, ViewerOptions{});
  EXPECT_EQ(t.pose, nullptr);
  EXPECT_NE(t.truth, nullptr);
  EXPECT_DOUBLE_EQ(t.t, data_.truth[2].t);
}

TEST_F(ViewerScene, CopAndReactionWhereTheBoardGeometryPutsThem) {
  const ViewerFrame f = build_viewer_frame(data_, 5, ViewerOptions{});
  for (int b = 0; b < kNumBoards; ++b) {
    // the COP that made the corner loads, carried to the world by the board pose
    const Eigen::Vector3d want =
        board_to_world(data_.meta.boards[b], Eigen::Vector3d(cop_[b].x(), cop_[b].y(), kBoardSurfaceHeight));
    ASSERT_TRUE(f.cop[b].has_value());
    EXPECT_LT((*f.cop[b] - want).norm(), 1e-9) << "board " << b;
    EXPECT_NEAR(f.board_load[b], fz_[b], 1e-9);
    int arrows = 0;
    for (const auto& m : f.markers) {
      if (m.kind != ViewerMarker::Kind::kReaction || m.side != b) continue;
      ++arrows;
      EXPECT_EQ(m.type, mjGEOM_ARROW);
      EXPECT_LT((m.from - want).norm(), 1e-9);
      EXPECT_NEAR(m.to.z() - m.from.z(), fz_[b] / ViewerOptions{}.newtons_per_m, 1e-9);
    }
    EXPECT_EQ(arrows, 1);
  }
}

TEST_F(ViewerScene, BoardOutlinesJoinTheLoadCells) {
  const ViewerFrame f = build_viewer_frame(data_, 0, ViewerOptions{});
  for (int b = 0; b < kNumBoards; ++b) {
    ASSERT_EQ(count(f, ViewerMarker::Kind::kBoardOutline, b), 4);
    for (const auto& m : f.markers) {
      if (m.kind != ViewerMarker::Kind::kBoardOutline || m.side != b) continue;
      // each end is one of the board's four corners in the world
      for (const Eigen::Vector3d& end : {m.from, m.to}) {
        double best = 1e9;
        for (int c = 0; c < kNumCorners; ++c) {
          const Eigen::Vector2d p = corner_position(c);
          best = std::min(best, (board_to_world(data_.meta.boards[b], Eigen::Vector3d(p.x(), p.y(), end.z())) - end).norm());
        }
        EXPECT_LT(best, 1e-9);
      }
    }
  }
  ViewerOptions o;
  o.show_boards = false;
  EXPECT_EQ(count(build_viewer_frame(data_, 0, o), ViewerMarker::Kind::kBoardOutline), 0);
}

TEST_F(ViewerScene, ComGroundProjectionAndFlags) {
  const ViewerFrame f = build_viewer_frame(data_, 4, ViewerOptions{});
  bool found = false;
  for (const auto& m : f.markers) {
    if (m.kind == ViewerMarker::Kind::kComGround && m.type == mjGEOM_SPHERE) {
      found = true;
      EXPECT_NEAR(m.from.x(), data_.poses[4].com.x(), 1e-12);
      EXPECT_NEAR(m.from.y(), data_.poses[4].com.y(), 1e-12);
      // on the boards' top surface (visible), not at floor level inside a board
      EXPECT_GT(m.from.z(), kBoardSurfaceHeight);
      EXPECT_LT(m.from.z(), kBoardSurfaceHeight + 0.01);
    }
  }
  EXPECT_TRUE(found);
  EXPECT_EQ(f.flag_names, (std::vector<std::string>{"no_hands", "off_boards"}));
  EXPECT_TRUE(build_viewer_frame(data_, 3, ViewerOptions{}).flag_names.empty());
  EXPECT_EQ(pose_flag_names(1u << 20), (std::vector<std::string>{"bit_20"}));
  EXPECT_THROW(build_viewer_frame(data_, 10, ViewerOptions{}), std::out_of_range);
  ViewerOptions o;
  o.show_markers = false;
  const ViewerFrame bare = build_viewer_frame(data_, 4, o);
  EXPECT_EQ(count(bare, ViewerMarker::Kind::kCom) + count(bare, ViewerMarker::Kind::kCop), 0);
}

TEST(ViewerBoards, LoadsInterpolatedBetweenSamplesAndHeldOutside) {
  std::vector<BoardSample> s(2);
  s[0].t = 1.0;
  s[0].load = {10, 20, 30, 40};
  s[1].t = 1.2;
  s[1].load = {30, 20, 10, 0};
  const auto mid = board_loads_at(s, 1.05);
  EXPECT_NEAR(mid[0], 15, 1e-9);
  EXPECT_NEAR(mid[2], 25, 1e-9);
  EXPECT_NEAR(mid[3], 30, 1e-9);
  EXPECT_EQ(board_loads_at(s, 0.0), s[0].load);
  EXPECT_EQ(board_loads_at(s, 5.0), s[1].load);
  EXPECT_EQ(board_loads_at({}, 1.0), (std::array<double, kNumCorners>{}));
}

}  // namespace
}  // namespace forcecap::app
