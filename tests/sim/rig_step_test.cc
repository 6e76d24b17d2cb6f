// The rig's step halving (sim/rig.h, simulate_scenario): a run that stood with a Newton residual at
// or over the limit is run again from the start at half the step. The real clip whose contacts
// chatter at 2 ms is in bvh_clips_test.cc; here the limit is lowered so that a short quiet stand,
// sound at every step, reaches every branch cheaply.
#include "sim/rig.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace forcecap {
namespace {

// a 1 s quiet stand after 1 s of calibration, at the default 2 ms step
Scenario step_test_stand() {
  Scenario s;
  s.name = "test_step_stand";
  s.file = "test_step_stand.yaml";
  s.boards = {{{0.0, 0.17, M_PI / 2}, {0.0, -0.17, -M_PI / 2}}};
  s.calibration_s = 1.0;
  s.seed = 5;
  s.timestep = 0.002;
  MotionSegment seg;
  seg.type = "quiet_stand";
  seg.duration = 1.0;
  s.motion = {seg};
  return s;
}

// With a limit under every run's residual, the stand is run at 2, 1 and 0.5 ms and the last run
// is kept; the note before each new run and the session's note name the steps and residuals of the
// coarser runs, which are those of the stand run at that step alone.
TEST(RigStep, AnUnsoundRunIsRunAgainAtHalfTheStepUpToTheLimit) {
  const Scenario scenario = step_test_stand();
  SimulateOptions options;
  options.sound_newton_residual_pct_bw = 1e-9;
  std::vector<std::string> notes;
  options.note = [&](const std::string& n) { notes.push_back(n); };
  int starts = 0;  // the progress restarts from 0 for each run
  double last = 1;
  options.progress = [&](double done) {
    if (done < last) ++starts;
    last = done;
  };
  const Session refined = simulate_scenario(scenario, options);
  EXPECT_EQ(refined.meta.physics.timestep_s, 0.0005);
  EXPECT_EQ(starts, 3);
  ASSERT_EQ(notes.size(), 2u);
  EXPECT_NE(notes[0].find("at a 2 ms step (limit 1e-09 % of body weight): the step is too coarse for this "
                          "motion's contacts; simulating again at 1 ms"),
            std::string::npos)
      << notes[0];
  EXPECT_NE(notes[1].find("simulating again at 0.5 ms"), std::string::npos) << notes[1];

  // the coarser runs' residuals, from runs at those steps alone
  SimulateOptions once;
  once.max_step_halvings = 0;
  std::vector<double> residual;
  for (const double h : {0.002, 0.001, 0.0005}) {
    Scenario at = scenario;
    at.timestep = h;
    const Session s = simulate_scenario(at, once);
    EXPECT_EQ(s.meta.physics.timestep_s, h);
    EXPECT_EQ(s.meta.notes, "");
    residual.push_back(s.meta.physics.newton_residual_pct_bw);
  }
  // and the last run is still over this limit, which the note says too
  char want[240];
  std::snprintf(want, sizeof want,
                "the rig ran at a 0.5 ms step: its Newton residual was %.3f %% of body weight at 2 ms, "
                "%.3f %% at 1 ms (limit 1e-09 %% of body weight), and is %.3f %% there, still over it",
                residual[0], residual[1], residual[2]);
  EXPECT_EQ(refined.meta.notes, want);
  EXPECT_EQ(refined.meta.physics.newton_residual_pct_bw, residual[2]);
  EXPECT_EQ(step_words(refined.meta.physics), " at a 0.5 ms step");

  // one halving allowed: the 1 ms run is kept
  options.max_step_halvings = 1;
  notes.clear();
  const Session once_halved = simulate_scenario(scenario, options);
  EXPECT_EQ(once_halved.meta.physics.timestep_s, 0.001);
  EXPECT_EQ(once_halved.meta.physics.newton_residual_pct_bw, residual[1]);
  EXPECT_EQ(notes.size(), 1u);
}

TEST(RigStep, OptionsOutOfRangeAreRefused) {
  const Scenario scenario = step_test_stand();
  for (const int halvings : {-1, kMaxStepHalvings + 1}) {
    SimulateOptions options;
    options.max_step_halvings = halvings;
    EXPECT_THROW(simulate_scenario(scenario, options), std::invalid_argument) << halvings;
  }
  SimulateOptions options;
  options.sound_newton_residual_pct_bw = 0;
  EXPECT_THROW(simulate_scenario(scenario, options), std::invalid_argument);
  EXPECT_EQ(step_words(PhysicsChecks{}), "") << "a run whose step is not known";
}

}  // namespace
}  // namespace forcecap
