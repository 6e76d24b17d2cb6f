// The scenario runner: a simulated subject on two simulated boards (or one under both feet),
// tracking the scenario's reference motion, observed by the simulated devices, with ground truth
// and physics checks.
#pragma once

#include <functional>
#include <string>

#include "recon/contract/session.h"
#include "sim/scenario.h"

namespace forcecap {

// A run whose Newton residual (RMS of the momentum change against gravity and the contact forces,
// percent of body weight) reaches this is not a sound truth: its contact forces do not move the
// body as they say. forcecap evaluate does not score it and forcecap train does not learn from it.
inline constexpr double kSoundNewtonResidualPctBw = 1.0;

// At most this many halvings of the scenario's step (SimulateOptions::max_step_halvings).
inline constexpr int kMaxStepHalvings = 4;

struct SimulateOptions {
  // truth.csv rows per second; at most one per step (a rate above 1 / timestep gives one row per
  // step, so a run at a finer step writes more of them)
  double truth_rate_hz = 100;
  // called about every 1 % of a run (may be empty); a run at a finer step starts again from 0
  std::function<void(double done_fraction)> progress;
  // called once per note of the reference motion (ReferenceMotion::notes), and before each run at
  // a finer step (may be empty)
  std::function<void(const std::string& note)> note;
  // how often (0..kMaxStepHalvings) a run that stood (no fall, no slide) with a Newton residual of
  // sound_newton_residual_pct_bw or more is run again from the start at half the timestep; 0
  // runs the scenario's step alone. Each halving doubles the cost of the next run: a scenario
  // halved twice costs 1 + 2 + 4 = 7 runs at its own step.
  int max_step_halvings = 2;
  // the residual from which a run is not sound (tests lower it to reach the halvings cheaply)
  double sound_newton_residual_pct_bw = kSoundNewtonResidualPctBw;
};

// Why a run is not a motion to score or learn from (forcecap evaluate and train), or "" when it
// is: "the rig failed: <failure>" for a fall or a slide, else "the rig's Newton residual is
// 1.15 % of body weight (limit 1 %) at a 2 ms step" at or over kSoundNewtonResidualPctBw.
std::string rig_failure(const PhysicsChecks& checks);

// " at a 1 ms step" for a run whose step is known (PhysicsChecks::timestep_s > 0), else "": for
// messages about a run's residual.
std::string step_words(const PhysicsChecks& checks);

// Runs one scenario for scenario.duration() and returns the session: sensor streams from
// sim/sensor_models.h, truth records at truth_rate_hz, and meta with the physics checks (Newton and
// Euler residuals, fall, foot slide, the step it ran at; docs/rig.md "Physics checks"). A fall
// stops the run early; meta.physics.failure then says what happened and when. A run that stood
// but whose Newton residual is kSoundNewtonResidualPctBw or more (the contacts chattering at the
// scenario's timestep) is run again at half the step, up to options.max_step_halvings times; the
// session is the last run's, meta.physics.timestep_s its step, and meta.notes says which steps were
// tried with which residual (options.note is told before each new run). Falls and slides are not
// run again; when such a run's residual was that large too, meta.physics.failure says so and that
// the step may be too coarse, and a finer run that fell says which coarser steps stood. Throws ScenarioError for a bad motion
// segment and std::invalid_argument for an impossible rig (e.g. overlapping boards).
// The scenario's subject and rig differ from what the session says (scenario.variation, drawn from
// the seed; docs/rig.md "Body variation"): the physics runs the varied body on the boards' true
// poses, truth.csv is that body's truth, and meta carries the nominal subject and boards.
Session simulate_scenario(const Scenario& scenario, const SimulateOptions& options = {});

// The body simulate_scenario simulates for this scenario: the truth side's body, for scoring joint
// positions against the person's own joints.
Humanoid simulated_humanoid(const Scenario& scenario);

}  // namespace forcecap
