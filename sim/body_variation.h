// Body variation: the simulated subject is not the body the reconstruction assumes. Per scenario,
// seeded, the rig's person gets their own segment lengths, masses and COM positions, foot length,
// a Move sphere held off the palm centre, and boards placed slightly off their calibrated pose.
// The reconstruction still gets only height, mass and sex and the calibrated (nominal) boards.
// Sizes, draws and sources: docs/rig.md, "Body variation".
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "recon/body/humanoid.h"
#include "recon/contract/samples.h"
#include "recon/contract/session.h"

namespace forcecap {

// The sizes of the variation (the scenario's `variation:` block). Each size is the largest
// deviation a draw may take; draws are normal with a standard deviation of half the size,
// truncated at the size (two standard deviations) by redrawing.
struct BodyVariationConfig {
  bool enabled = true;  // on in every suite unless a scenario says `variation: off`
  double segment_length = 0.05;  // relative, every segment but the foot, and the hip and shoulder widths
  double mass = 0.15;            // relative, every segment's mass share (the total is kept)
  double com = 0.03;             // COM position along the segment, fraction of its length
  double foot_length = 0.05;     // relative (the ankle height, foot width and heel follow it)
  double hand_offset = 0.02;     // m, each axis of the Move sphere's offset from the palm centre
  double board_position = 0.01;  // m, each board's x and y against its calibrated pose
  double board_yaw_deg = 2.0;    // degrees, each board's heading against its calibrated pose
};

// One draw: what the simulated person and rig are, against what the reconstruction is told.
struct BodyVariation {
  HumanoidVariation body;                        // identity when the variation is off
  std::array<Eigen::Vector3d, 2> move_offset{};  // sphere centre - palm centre, hand body frame, m
  std::array<BoardPose, kNumBoards> boards{};    // where the plates really are
};

// Draws the variation of a scenario from its seed, on a random stream of its own (no other draw of
// the run shifts). With config.enabled false: the identity body, zero offsets and the nominal
// boards. Board draws whose plates would overlap are redrawn. Throws std::invalid_argument for a
// negative or non-finite size, or when no non-overlapping board placement is found.
BodyVariation draw_body_variation(const BodyVariationConfig& config, std::uint64_t seed,
                                  const std::array<BoardPose, kNumBoards>& nominal_boards);

// The simulated person's body: make_humanoid(subject) when the variation is off (bit-identical to
// the body the reconstruction builds), make_humanoid(subject, variation.body) when it is on.
Humanoid varied_humanoid(const Subject& subject, const BodyVariationConfig& config,
                         const BodyVariation& variation);

}  // namespace forcecap
