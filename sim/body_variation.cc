// Body variation draws: truncated normals from one seeded stream, in a fixed order.
#include "sim/body_variation.h"

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "sim/scene.h"
#include "sim/sensor_models.h"

namespace forcecap {

namespace {

// the run's random stream of the body variation (devices use 101..204, sim/sensor_models.cc)
constexpr std::uint64_t kBodyVariationStream = 301;
constexpr int kMaxBoardDraws = 1000;

// normal draws truncated at +-bound (SD bound / 2) by redrawing; Box-Muller on the raw 64-bit
// output, so the sequence is the same with every standard library
class TruncatedNormal {
 public:
  explicit TruncatedNormal(std::uint64_t seed) : rng_(seed) {}

  double draw(double bound) {
    if (bound == 0) return 0;
    for (;;) {
      const double x = 0.5 * bound * standard();
      if (std::abs(x) <= bound) return x;
    }
  }

 private:
  double uniform() { return (static_cast<double>(rng_() >> 11) + 0.5) * 0x1.0p-53; }  // (0, 1)
  double standard() {
    const double r = std::sqrt(-2 * std::log(uniform()));
    return r * std::cos(2 * M_PI * uniform());
  }
  std::mt19937_64 rng_;
};

void check_size(double value, const char* name) {
  if (!(value >= 0 && std::isfinite(value))) {
    throw std::invalid_argument(std::string("body variation: ") + name + " must be a finite size >= 0");
  }
}

}  // namespace

BodyVariation draw_body_variation(const BodyVariationConfig& config, std::uint64_t seed,
                                  const std::array<BoardPose, kNumBoards>& nominal_boards) {
  BodyVariation out;
  out.boards = nominal_boards;
  for (Eigen::Vector3d& o : out.move_offset) o.setZero();
  if (!config.enabled) return out;
  check_size(config.segment_length, "segment_length");
  check_size(config.mass, "mass");
  check_size(config.com, "com");
  check_size(config.foot_length, "foot_length");
  check_size(config.hand_offset, "hand_offset");
  check_size(config.board_position, "board_position");
  check_size(config.board_yaw_deg, "board_yaw");

  // fixed order: lengths, widths, masses, COM shifts, sphere offsets, boards
  TruncatedNormal rand(derive_seed(seed, kBodyVariationStream));
  const auto& names = segment_type_names();
  for (int i = 0; i < kNumSegmentTypes; ++i) {
    const bool foot = std::string(names[i]) == "foot";
    out.body.segment[i].length = 1 + rand.draw(foot ? config.foot_length : config.segment_length);
  }
  out.body.hip_width = 1 + rand.draw(config.segment_length);
  out.body.shoulder_width = 1 + rand.draw(config.segment_length);
  for (SegmentVariation& s : out.body.segment) s.mass = 1 + rand.draw(config.mass);
  for (SegmentVariation& s : out.body.segment) s.com_shift = rand.draw(config.com);
  for (Eigen::Vector3d& o : out.move_offset) {
    for (int a = 0; a < 3; ++a) o(a) = rand.draw(config.hand_offset);
  }
  // the plates cannot overlap in a real room: a placement that would is drawn again
  for (int attempt = 0;; ++attempt) {
    if (attempt == kMaxBoardDraws) {
      throw std::invalid_argument("body variation: no board placement within board_position and "
                                  "board_yaw keeps the plates apart; place the boards further apart");
    }
    for (int b = 0; b < kNumBoards; ++b) {
      out.boards[b].x = nominal_boards[b].x + rand.draw(config.board_position);
      out.boards[b].y = nominal_boards[b].y + rand.draw(config.board_position);
      out.boards[b].yaw = nominal_boards[b].yaw + rand.draw(config.board_yaw_deg) * M_PI / 180;
    }
    if (!board_plates_overlap(out.boards[0], out.boards[1])) break;
  }
  return out;
}

Humanoid varied_humanoid(const Subject& subject, const BodyVariationConfig& config,
                         const BodyVariation& variation) {
  return config.enabled ? make_humanoid(subject, variation.body) : make_humanoid(subject);
}

}  // namespace forcecap
