#include "sim/body_variation.h"

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "recon/body/kinematics.h"
#include "sim/scene.h"

namespace forcecap {
namespace {

const std::array<BoardPose, kNumBoards> kVariationBoards{{{0.0, 0.17, M_PI / 2}, {0.0, -0.17, -M_PI / 2}}};

BodyVariationConfig on() {
  BodyVariationConfig c;
  c.enabled = true;
  return c;
}

// SD of a normal with SD bound / 2 truncated at +-bound (2 SD): sigma sqrt(1 - 2 a phi(a) / (2 Phi(a) - 1))
double truncated_sd(double bound) {
  const double a = 2.0;
  const double phi = std::exp(-a * a / 2) / std::sqrt(2 * M_PI);
  const double mass = std::erf(a / std::sqrt(2.0));
  return bound / 2 * std::sqrt(1 - 2 * a * phi / mass);
}

// the qpos of the standing pose at qpos zero, root at its standing height
Eigen::VectorXd standing(const BodyModel& body) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(body.nq());
  q(2) = body.humanoid().standing_root_height;
  q(3) = 1;
  return q;
}

TEST(BodyVariation, VariedBodyKeepsTotalMassAndStature) {
  const Subject subject{1.68, 61.0, Sex::kFemale};
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const BodyVariation v = draw_body_variation(on(), seed, kVariationBoards);
    const Humanoid h = varied_humanoid(subject, on(), v);
    double mass = 0;
    for (const Segment& s : h.segments) mass += s.mass;
    EXPECT_NEAR(mass, subject.mass, 1e-12 * subject.mass) << "seed " << seed;
    // a second way: MuJoCo's compiled subtree mass, and the vertex and soles in its kinematics
    const BodyModel body(h);
    EXPECT_NEAR(body.mass(), subject.mass, 1e-9) << "seed " << seed;
    BodyData data(body);
    set_state(body, data, standing(body));
    const mjModel* m = body.model();
    const int head = mj_name2id(m, mjOBJ_BODY, "head");
    double head_length = 0;
    for (const Segment& s : h.segments) {
      if (s.body == "head") head_length = s.length;
    }
    const double vertex = data.d->xpos[3 * head + 2] + head_length;
    EXPECT_NEAR(vertex, subject.height, 1e-9) << "seed " << seed;
    EXPECT_NEAR(site_position(body, data, body.site("lheel")).z(), 0.0, 1e-9);
    EXPECT_NEAR(site_position(body, data, body.site("rtoe")).z(), 0.0, 1e-9);
  }
}

TEST(BodyVariation, VariedBodyDiffersFromTheNominalOne) {
  const Subject subject{1.75, 70.0, Sex::kMale};
  const Humanoid nominal = make_humanoid(subject);
  const Humanoid varied = varied_humanoid(subject, on(), draw_body_variation(on(), 3, kVariationBoards));
  ASSERT_EQ(nominal.segments.size(), varied.segments.size());
  double largest_mass = 0, largest_length = 0;
  for (std::size_t i = 0; i < nominal.segments.size(); ++i) {
    largest_mass = std::max(largest_mass, std::abs(varied.segments[i].mass / nominal.segments[i].mass - 1));
    largest_length =
        std::max(largest_length, std::abs(varied.segments[i].length / nominal.segments[i].length - 1));
  }
  // out of 10 draws of SD 7.5 % and 2.5 %, the largest is well above a tenth of that
  EXPECT_GT(largest_mass, 0.02);
  EXPECT_GT(largest_length, 0.01);
  EXPECT_NE(nominal.standing_root_height, varied.standing_root_height);
  EXPECT_EQ(qpos_names(nominal), qpos_names(varied));
}

TEST(BodyVariation, OffIsTheNominalBodyAndBoards) {
  const Subject subject{1.9, 95.0, Sex::kMale};
  BodyVariationConfig off;
  off.enabled = false;
  const BodyVariation v = draw_body_variation(off, 5, kVariationBoards);
  EXPECT_EQ(varied_humanoid(subject, off, v).body_xml, make_humanoid(subject).body_xml);
  for (int b = 0; b < kNumBoards; ++b) {
    EXPECT_EQ(v.boards[b].x, kVariationBoards[b].x);
    EXPECT_EQ(v.boards[b].y, kVariationBoards[b].y);
    EXPECT_EQ(v.boards[b].yaw, kVariationBoards[b].yaw);
    EXPECT_TRUE(v.move_offset[b].isZero(0));
  }
  // the identity variation changes no mass and (up to the rescale's rounding) no length
  const Humanoid identity = make_humanoid(subject, HumanoidVariation{});
  const Humanoid nominal = make_humanoid(subject);
  for (std::size_t i = 0; i < nominal.segments.size(); ++i) {
    EXPECT_NEAR(identity.segments[i].mass, nominal.segments[i].mass, 1e-12);
    EXPECT_NEAR(identity.segments[i].length, nominal.segments[i].length, 1e-12);
  }
}

TEST(BodyVariation, SameSeedSameDrawOtherSeedAnother) {
  const BodyVariation a = draw_body_variation(on(), 42, kVariationBoards);
  const BodyVariation b = draw_body_variation(on(), 42, kVariationBoards);
  const BodyVariation c = draw_body_variation(on(), 43, kVariationBoards);
  const Subject subject;
  EXPECT_EQ(varied_humanoid(subject, on(), a).body_xml, varied_humanoid(subject, on(), b).body_xml);
  EXPECT_NE(varied_humanoid(subject, on(), a).body_xml, varied_humanoid(subject, on(), c).body_xml);
  EXPECT_EQ(a.boards[0].x, b.boards[0].x);
  EXPECT_NE(a.boards[0].x, c.boards[0].x);
}

TEST(BodyVariation, DrawsStayWithinBoundsWithTheConfiguredSpread) {
  BodyVariationConfig c = on();
  c.board_position = 0.008;  // a size other than the default, to see that it is the one used
  const int n = 4000;
  std::vector<double> length, mass, com, foot, hand, board_xy, board_yaw;
  for (int seed = 0; seed < n; ++seed) {
    const BodyVariation v = draw_body_variation(c, static_cast<std::uint64_t>(seed), kVariationBoards);
    for (int i = 0; i < kNumSegmentTypes; ++i) {
      const SegmentVariation& s = v.body.segment[i];
      (std::string(segment_type_names()[i]) == "foot" ? foot : length).push_back(s.length - 1);
      mass.push_back(s.mass - 1);
      com.push_back(s.com_shift);
    }
    length.push_back(v.body.hip_width - 1);
    length.push_back(v.body.shoulder_width - 1);
    for (const Eigen::Vector3d& o : v.move_offset) {
      for (int a = 0; a < 3; ++a) hand.push_back(o(a));
    }
    for (int b = 0; b < kNumBoards; ++b) {
      board_xy.push_back(v.boards[b].x - kVariationBoards[b].x);
      board_xy.push_back(v.boards[b].y - kVariationBoards[b].y);
      board_yaw.push_back((v.boards[b].yaw - kVariationBoards[b].yaw) * 180 / M_PI);
    }
    EXPECT_FALSE(board_plates_overlap(v.boards[0], v.boards[1]));
  }
  struct Check {
    const char* name;
    const std::vector<double>& x;
    double bound;
  };
  for (const Check& k : {Check{"segment_length", length, c.segment_length}, Check{"mass", mass, c.mass},
                         Check{"com", com, c.com}, Check{"foot_length", foot, c.foot_length},
                         Check{"hand_offset", hand, c.hand_offset},
                         Check{"board_position", board_xy, c.board_position},
                         Check{"board_yaw", board_yaw, c.board_yaw_deg}}) {
    double sum = 0, sum_sq = 0, largest = 0;
    for (double x : k.x) {
      sum += x;
      sum_sq += x * x;
      largest = std::max(largest, std::abs(x));
    }
    const double mean = sum / k.x.size();
    const double sd = std::sqrt(sum_sq / k.x.size() - mean * mean);
    std::printf("%-15s n %6zu  mean %+.5f  sd %.5f (expected %.5f)  largest %.5f (bound %.5f)\n", k.name,
                k.x.size(), mean, sd, truncated_sd(k.bound), largest, k.bound);
    EXPECT_LE(largest, k.bound) << k.name;
    EXPECT_GT(largest, 0.9 * k.bound) << k.name;  // the tails are reached
    EXPECT_NEAR(sd, truncated_sd(k.bound), 0.05 * truncated_sd(k.bound)) << k.name;
    EXPECT_NEAR(mean, 0.0, 0.05 * k.bound) << k.name;
  }
}

TEST(BodyVariation, BadSizesAndFactorsAreErrors) {
  BodyVariationConfig c = on();
  c.mass = -0.1;
  EXPECT_THROW(draw_body_variation(c, 1, kVariationBoards), std::invalid_argument);
  c = on();
  c.com = std::nan("");
  EXPECT_THROW(draw_body_variation(c, 1, kVariationBoards), std::invalid_argument);
  // boards that cannot be kept apart by any draw
  c = on();
  const std::array<BoardPose, kNumBoards> touching{{{0.0, 0.158, M_PI / 2}, {0.0, -0.158, -M_PI / 2}}};
  c.board_position = 0.0;
  c.board_yaw_deg = 5.0;
  EXPECT_THROW(draw_body_variation(c, 1, touching), std::invalid_argument);
  HumanoidVariation v;
  v.segment[7].length = 2.0;
  EXPECT_THROW(make_humanoid(Subject{}, v), std::invalid_argument);
  v = HumanoidVariation{};
  v.segment[0].com_shift = 0.9;
  EXPECT_THROW(make_humanoid(Subject{}, v), std::invalid_argument);
}

}  // namespace
}  // namespace forcecap
