// Test helpers shared by the pipeline tests: a short simulated weight-shift session (T-pose, then
// the shift) and small horizontal COM nets and a pose space trained on it, enough to run every
// stage of the pipeline in seconds.
#pragma once

#include <cstdint>

#include "recon/reconstruct.h"
#include "recon/learn/training.h"
#include "sim/rig.h"
#include "sim/scenario.h"

namespace forcecap::testing {

// Simulates `calibration_s` of T-pose and a weight shift of `duration_s` on the default rig.
inline Session weight_shift_session(const char* name, double calibration_s, double duration_s,
                                    double amplitude, double rate, std::uint64_t seed) {
  Scenario scenario;
  scenario.name = name;
  scenario.calibration_s = calibration_s;
  MotionSegment shift;
  shift.type = "weight_shift";
  shift.duration = duration_s;
  shift.params["amplitude"] = amplitude;
  shift.params["rate"] = rate;
  scenario.motion.push_back(shift);
  scenario.seed = seed;
  return simulate_scenario(scenario);
}

// Two-unit horizontal COM nets, a pose space and a COM height prior trained on the session itself
// (no arm nets).
inline TrainedModels small_models(const Session& session) {
  TrainingOptions options;
  options.com.cascor.max_hidden = 2;
  options.com.cascor.pool_size = 2;
  options.com.cascor.candidate_epochs = 40;
  options.train_arm_nets = false;
  const TrainedSet trained = train_models(build_training_set({session}, options), options);
  TrainedModels models;
  models.com_nets = trained.com_nets;
  models.pose_space = trained.pose_space;
  models.height_prior = trained.height_prior;
  models.com_ridge = trained.com_ridge;
  return models;
}

}  // namespace forcecap::testing
