// Training data from sessions with truth, training of every learned part, the model files.
#include "recon/learn/training.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <stdexcept>

#include "recon/momenta/calibration.h"
#include "recon/learn/cascor.h"
#include "recon/estimators/com_horizontal_physics.h"
#include "recon/body/humanoid.h"
#include "recon/momenta/resample.h"

namespace forcecap {

namespace {

namespace fs = std::filesystem;

// nearest truth record to t, advancing *i over a time-ordered stream
const TruthRecord& nearest_truth(const std::vector<TruthRecord>& truth, double t, std::size_t* i) {
  while (*i + 1 < truth.size() && std::abs(truth[*i + 1].t - t) <= std::abs(truth[*i].t - t)) ++*i;
  return truth[*i];
}

// qpos column of each name in the session's qpos layout
std::vector<int> columns_of(const Session& s, const std::vector<std::string>& names,
                            const std::string& prefix) {
  std::vector<int> cols;
  for (const std::string& n : names) {
    const auto it = std::find(s.meta.qpos_names.begin(), s.meta.qpos_names.end(), prefix + n);
    if (it == s.meta.qpos_names.end()) {
      throw std::invalid_argument("session '" + s.meta.scenario + "': truth has no column " +
                                  prefix + n);
    }
    cols.push_back(static_cast<int>(it - s.meta.qpos_names.begin()));
  }
  return cols;
}

std::string suite_description(const TrainingSet& set) {
  std::string d;
  for (std::size_t i = 0; i < set.names.size(); ++i) {
    d += (i ? ", " : "") + set.names[i] + " (seed " + std::to_string(set.seeds[i]) + ")";
  }
  return d;
}

nlohmann::json cascor_options_json(const CascorOptions& o) {
  return {{"max_hidden", o.max_hidden},
          {"pool_size", o.pool_size},
          {"candidate_epochs", o.candidate_epochs},
          {"candidate_learning_rate", o.candidate_learning_rate},
          {"ridge", o.ridge},
          {"validation_fraction", o.validation_fraction},
          {"patience", o.patience},
          {"min_relative_gain", o.min_relative_gain},
          {"seed", o.seed}};
}

void write_text(const fs::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary);
  out << text;
  if (!out) throw ModelFileError(file, "cannot write");
}

// One pass over a session's frames, each read through the calibration once, for three training
// sets:
// - the nets' COM sequence: the loads of frame k with the true COM of frame k - 1;
// - the horizontal COM ridge's rows: the features of frame k, the ZMP filter's input built as the
//   pipeline builds it (ridge_input) but on the true COM height and its second difference (the
//   pipeline's own estimate is within 2 cm), the target the true COM of frame k;
// - the COM height prior's rows: the frames with both Move hands fresh, the latest valid Move
//   sample as the pipeline takes it.
// truth holds the truth of every frame (the ZMP filter takes the next frame's height too).
void frame_rows(const Session& s, const Calibration& cal, const std::vector<ResampledFrame>& frames,
                const std::vector<const TruthRecord*>& truth, const TrainingOptions& options, double dt,
                ComSequence* seq, ComRidgeData* rd, std::vector<HeightFeatures>* hf,
                std::vector<double>* ht) {
  const double height = s.meta.subject.height;
  const Eigen::Vector2d feet_mid = cal.feet_midpoint();
  ComHorizontalPhysicsParams pp = options.reconstruct.pipeline.physics;
  pp.dt = dt;
  ComHorizontalPhysics zmp(pp, cal.standing_cop(feet_mid));
  ComRidgeParams ridge_params = options.reconstruct.pipeline.ridge;
  ridge_params.dt = dt;
  ComRidgeFeatures ridge(ridge_params);
  std::size_t prev_ti = 0;
  std::size_t hi = 0;
  const HandSample* latest = nullptr;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const ResampledFrame& f = frames[k];
    const TruthRecord& tr = *truth[k];
    const TaredFrame tared = tare_frame(cal, f);
    seq->loads.push_back(tared.corners);
    seq->com.push_back(nearest_truth(s.truth, f.t - dt, &prev_ti).com);

    while (hi < s.hands.size() && s.hands[hi].t <= f.t + 1e-9) {
      const HandSample& h = s.hands[hi++];
      if (std::isfinite(h.t) && h.left.allFinite() && h.right.allFinite()) latest = &h;
    }
    const bool fresh = latest != nullptr && latest->left_valid && latest->right_valid &&
                       f.t - latest->t <= options.height_prior_max_age_s;

    ComHorizontalPhysicsInput pin;
    pin.cop = tared.cop;
    pin.fz = tared.fz;
    pin.com_z = tr.com.z() - kBoardSurfaceHeight;
    if (k > 0 && k + 1 < frames.size()) {
      pin.com_z_acc = (truth[k + 1]->com.z() - 2 * tr.com.z() + truth[k - 1]->com.z()) / (dt * dt);
    }
    zmp.step(pin);
    const Eigen::Vector2d hands_mid =
        fresh ? Eigen::Vector2d(0.5 * (latest->left.head<2>() + latest->right.head<2>())) : Eigen::Vector2d::Zero();
    const std::array<ComRidgeRow, 2>& rows =
        ridge.step(ridge_input(zmp.state(), tared.fz, cal.weight_n, feet_mid, fresh ? &hands_mid : nullptr));
    for (int a = 0; a < 2; ++a) {
      rd->rows[static_cast<std::size_t>(a)].push_back(rows[static_cast<std::size_t>(a)]);
      rd->targets[static_cast<std::size_t>(a)].push_back(tr.com(a) - feet_mid(a));
    }

    if (!fresh || !(height > 0)) continue;
    hf->push_back(height_prior_features(latest->left, latest->right, cal.foot_world[0].head<2>(),
                                        cal.foot_world[1].head<2>(), height));
    ht->push_back(tr.com.z() / height);
  }
}

// Wiimote arm sequences of a session: true arm angles on the frame clock and that hand's IMU
// samples
void arm_sequences(const Session& s, const std::vector<ResampledFrame>& frames,
                   const std::vector<const TruthRecord*>& truth, double dt, std::vector<ArmSequence>* arms) {
  for (int hand = 0; hand < 2; ++hand) {
    ArmSequence arm;
    arm.hand = hand;
    arm.dt = dt;
    for (const ImuSample& m : s.imu)
      if (m.hand == hand && std::isfinite(m.t) && m.accel.allFinite() && m.gyro.allFinite())
        arm.imu.push_back(m);
    if (arm.imu.empty()) continue;
    std::vector<std::string> names;
    for (const char* n : arm_joint_names(hand)) names.emplace_back(n);
    const std::vector<int> cols = columns_of(s, names, "q_");
    arm.t0 = frames.empty() ? 0 : frames.front().t;
    for (const TruthRecord* t : truth) {
      const TruthRecord& tr = *t;
      ArmAngles q;
      for (int j = 0; j < kArmJoints; ++j) q(j) = tr.qpos(cols[static_cast<std::size_t>(j)]);
      arm.q.push_back(q);
      arm.pose.push_back(tr.qpos);
    }
    arms->push_back(std::move(arm));
  }
}

// the resampled frames of a session over the span that has truth, on the pipeline's clock
std::vector<ResampledFrame> truth_span_frames(const Session& s, const TrainingOptions& options) {
  const double rate = options.reconstruct.pipeline.rate_hz;
  const double dt = 1.0 / rate;
  double t_first = std::numeric_limits<double>::infinity();
  for (const BoardSample& b : s.boards)
    if (std::isfinite(b.t)) t_first = std::min(t_first, b.t);
  const long k0 = static_cast<long>(std::ceil(t_first / dt - 1e-9));
  const long k1 = static_cast<long>(std::floor(s.truth.back().t / dt + 1e-9));
  ResampleParams rp = options.reconstruct.pipeline.resample;
  rp.rate_hz = rate;
  return resample_stream(rp, s.boards, static_cast<double>(k0) * dt, static_cast<double>(k1) * dt);
}

// Wiimote arm nets, when both hands have IMU data
void train_arm_nets(const TrainingSet& set, const TrainingOptions& options, const std::string& suite,
                    const std::function<void(const std::string&)>& say, TrainedSet* out,
                    ArmTrainReport* arm_report) {
  bool both = false;
  for (int hand = 0; hand < 2; ++hand) {
    bool any = false;
    for (const ArmSequence& a : set.arms) any = any || a.hand == hand;
    both = hand == 0 ? any : both && any;
  }
  if (!options.train_arm_nets || !both) return;
  say("Wiimote arm nets: " + std::to_string(set.arms.size()) + " sequences");
  ArmTrainOptions ao = options.arms;
  ao.cascor.description = "Wiimote arm net (correction of the gyro-gravity baseline), trained on " +
                          suite + " less every " + std::to_string(ao.validation_every) +
                          "th session per hand (held out to choose the gain)";
  out->arm_nets = train_wiimote_arm_nets(set.arms, 1.0 / options.reconstruct.pipeline.rate_hz, ao,
                                         arm_report);
  std::string gains;
  for (std::size_t i = 0; i < ao.gains.size(); ++i)
    gains += (i ? ", " : "") + std::to_string(ao.gains[i]) + ": " +
             std::to_string(100 * arm_report->validation_hand_error_m[i]) + " cm";
  say("Wiimote arm nets: " + std::to_string(out->arm_nets->net[0].n_hidden()) + " / " +
      std::to_string(out->arm_nets->net[1].n_hidden()) +
      " hidden units; held-out hand error by gain: " + gains + "; gain " +
      std::to_string(arm_report->gain));
}

// COM height prior; returns each session's error when it is left out of the fit
nlohmann::json train_height_prior(const TrainingSet& set, const TrainingOptions& options,
                                  const std::string& suite,
                                  const std::function<void(const std::string&)>& say, TrainedSet* out) {
  std::vector<HeightFeatures> hx;
  std::vector<double> hy;
  for (std::size_t i = 0; i < set.height_features.size(); ++i) {
    hx.insert(hx.end(), set.height_features[i].begin(), set.height_features[i].end());
    hy.insert(hy.end(), set.height_targets[i].begin(), set.height_targets[i].end());
  }
  nlohmann::json held_out = nlohmann::json::object();
  if (hx.size() < static_cast<std::size_t>(4 * kHeightPriorFeatures)) return held_out;
  say("COM height prior: " + std::to_string(hx.size()) + " frames with Move hands");
  out->height_prior = fit_height_prior(hx, hy, options.height_prior_ridge);
  out->height_prior->description = "COM height prior from the Move hands, trained on " + suite;
  for (std::size_t i = 0; i < set.height_features.size() && set.height_features.size() > 1; ++i) {
    if (set.height_features[i].empty()) continue;
    std::vector<HeightFeatures> lx;
    std::vector<double> ly;
    for (std::size_t j = 0; j < set.height_features.size(); ++j) {
      if (j == i) continue;
      lx.insert(lx.end(), set.height_features[j].begin(), set.height_features[j].end());
      ly.insert(ly.end(), set.height_targets[j].begin(), set.height_targets[j].end());
    }
    if (lx.size() < static_cast<std::size_t>(kHeightPriorFeatures)) continue;
    const HeightPrior loo = fit_height_prior(lx, ly, options.height_prior_ridge);
    double sq = 0;
    for (std::size_t r = 0; r < set.height_features[i].size(); ++r) {
      const double e = loo.predict(set.height_features[i][r], 1.0) - set.height_targets[i][r];
      sq += e * e;
    }
    // as a fraction of the subject's height
    held_out[set.names[i]] = std::sqrt(sq / static_cast<double>(set.height_features[i].size()));
  }
  say("COM height prior: training residual " + std::to_string(100 * out->height_prior->residual_rms) +
      " % of body height");
  return held_out;
}

// every session's ridge rows but those of session `skip`
ComRidgeData merged_ridge_rows(const TrainingSet& set, std::size_t skip) {
  ComRidgeData d;
  for (std::size_t i = 0; i < set.com_ridge.size(); ++i) {
    if (i == skip) continue;
    for (std::size_t a = 0; a < 2; ++a) {
      d.rows[a].insert(d.rows[a].end(), set.com_ridge[i].rows[a].begin(), set.com_ridge[i].rows[a].end());
      d.targets[a].insert(d.targets[a].end(), set.com_ridge[i].targets[a].begin(),
                          set.com_ridge[i].targets[a].end());
    }
  }
  return d;
}

// horizontal COM ridge; returns each session's error when it is left out of the fit
nlohmann::json train_com_ridge(const TrainingSet& set, const TrainingOptions& options,
                               const std::string& suite,
                               const std::function<void(const std::string&)>& say, TrainedSet* out) {
  nlohmann::json ridge_held_out = nlohmann::json::object();
  const ComRidgeData all = merged_ridge_rows(set, set.com_ridge.size());
  say("horizontal COM ridge: " + std::to_string(all.rows[0].size()) + " frames");
  out->com_ridge = fit_com_ridge(all, options.com_ridge_ridge, options.com_ridge_unit_static_gain);
  out->com_ridge.description = "horizontal COM ridge, trained on " + suite;
  for (std::size_t i = 0; i < set.com_ridge.size() && set.com_ridge.size() > 1; ++i) {
    const ComRidgeData rest = merged_ridge_rows(set, i);
    if (rest.rows[0].size() < static_cast<std::size_t>(kComRidgeFeatures)) continue;
    const ComRidge held_out = fit_com_ridge(rest, options.com_ridge_ridge, options.com_ridge_unit_static_gain);
    ridge_held_out[set.names[i]] = com_ridge_rms(held_out, set.com_ridge[i]);
  }
  say("horizontal COM ridge: training residual " + std::to_string(100 * out->com_ridge.residual_rms) + " cm");
  return ridge_held_out;
}

// the manifest: the training set, each file's checksum and every option that shaped them
nlohmann::json training_manifest(const TrainingSet& set, const TrainingOptions& options, const TrainedSet& out,
                                 const ArmTrainReport& arm_report, const nlohmann::json& held_out,
                                 const nlohmann::json& ridge_held_out) {
  nlohmann::json training = nlohmann::json::array();
  for (std::size_t i = 0; i < set.names.size(); ++i) {
    training.push_back({{"scenario", set.names[i]},
                        {"seed", set.seeds[i]},
                        {"frames", set.com[i].loads.size()}});
  }
  nlohmann::json files = {
      {"com_nets.json",
       {{"x", cascor_checksum(out.com_nets.net[0])}, {"y", cascor_checksum(out.com_nets.net[1])}}},
      {"com_ridge.json", com_ridge_checksum(out.com_ridge)},
      {"pose_space.json", pose_space_checksum(out.pose_space)}};
  if (out.height_prior) files["com_height_prior.json"] = height_prior_checksum(*out.height_prior);
  if (out.arm_nets) {
    files["arm_nets.json"] = {{"left", cascor_checksum(out.arm_nets->net[0])},
                              {"right", cascor_checksum(out.arm_nets->net[1])}};
  }
  const ReconstructOptions& r = options.reconstruct;
  return {
      {"format", "forcecap.trained_models"},
      {"version", 1},
      {"training_set", training},
      {"files", files},
      {"options",
       {{"rate_hz", r.pipeline.rate_hz},
        {"calibration_window_s", {r.calibration_start_s, r.calibration_end_s}},
        {"pose_examples_s", options.pose_examples_s},
        {"pose_space", {{"variance_fraction", options.pose_space.variance_fraction},
                        {"max_components", options.pose_space.max_components}}},
        {"com_nets", {{"cascor", cascor_options_json(options.com.cascor)},
                      {"feedback_passes", options.com.feedback_passes},
                      {"max_drift_m", options.com.max_drift_m}}},
        {"arm_nets", {{"trained", out.arm_nets.has_value()},
                      {"cascor", cascor_options_json(options.arms.cascor)},
                      {"validation_every", options.arms.validation_every},
                      {"gains", options.arms.gains},
                      {"max_correction_rad", options.arms.max_correction_rad},
                      {"validation_hand_error_m", arm_report.validation_hand_error_m},
                      {"gain", out.arm_nets ? out.arm_nets->gain : 0.0}}},
        {"com_height_prior", {{"trained", out.height_prior.has_value()},
                              {"ridge", options.height_prior_ridge},
                              {"max_age_s", options.height_prior_max_age_s},
                              {"held_out_rms_fraction_of_height", held_out}}},
        {"com_ridge", {{"ridge", options.com_ridge_ridge},
                       {"unit_static_gain", options.com_ridge_unit_static_gain},
                       {"cop_tau_s", r.pipeline.ridge.cop_tau_s},
                       {"missing_tau_s", r.pipeline.ridge.missing_tau_s},
                       {"held_out_rms_m", ridge_held_out}}}}}};
}

}  // namespace

TrainingSet build_training_set(const std::vector<Session>& sessions, const TrainingOptions& options) {
  TrainingSet set;
  const double rate = options.reconstruct.pipeline.rate_hz;
  const double dt = 1.0 / rate;
  const Humanoid reference = make_humanoid(Subject{});
  for (const HumanoidJoint& j : reference.joints) set.joint_names.push_back(j.name);

  // every (session, truth record) pair, for the evenly spaced pose examples
  std::vector<std::pair<std::size_t, std::size_t>> pose_rows;
  std::vector<std::vector<int>> hinge_cols;
  for (std::size_t si = 0; si < sessions.size(); ++si) {
    const Session& s = sessions[si];
    if (s.truth.size() < 4) {
      throw std::invalid_argument("session '" + s.meta.scenario + "': no truth to train on");
    }
    set.names.push_back(s.meta.scenario);
    set.seeds.push_back(s.meta.seed);
    const Calibration cal = calibrate_session(s, options.reconstruct);
    const std::vector<ResampledFrame> frames = truth_span_frames(s, options);
    std::vector<const TruthRecord*> truth;
    std::size_t ti = 0;
    for (const ResampledFrame& f : frames) truth.push_back(&nearest_truth(s.truth, f.t, &ti));

    ComSequence seq;
    seq.body_weight_n = cal.weight_n;
    ComRidgeData rd;
    std::vector<HeightFeatures> hf;
    std::vector<double> ht;
    frame_rows(s, cal, frames, truth, options, dt, &seq, &rd, &hf, &ht);
    set.com.push_back(std::move(seq));
    set.com_ridge.push_back(std::move(rd));
    set.height_features.push_back(std::move(hf));
    set.height_targets.push_back(std::move(ht));

    hinge_cols.push_back(columns_of(s, set.joint_names, "q_"));
    for (std::size_t r = 0; r < s.truth.size(); ++r) pose_rows.emplace_back(si, r);
    arm_sequences(s, frames, truth, dt, &set.arms);
  }

  // pose examples: pose_examples_s worth of frames, evenly spaced over every truth frame
  const std::size_t total = pose_rows.size();
  const std::size_t wanted = std::min(
      total, static_cast<std::size_t>(std::llround(options.pose_examples_s * rate)));
  set.poses.resize(static_cast<Eigen::Index>(wanted),
                   static_cast<Eigen::Index>(set.joint_names.size()));
  for (std::size_t i = 0; i < wanted; ++i) {
    const auto [si, r] = pose_rows[i * total / wanted];
    const TruthRecord& tr = sessions[si].truth[r];
    for (std::size_t j = 0; j < set.joint_names.size(); ++j)
      set.poses(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = tr.qpos(hinge_cols[si][j]);
  }
  return set;
}

void pin_eigen_blocking() {
  Eigen::setCpuCacheSizes(kEigenBlockingCaches[0], kEigenBlockingCaches[1], kEigenBlockingCaches[2]);
}

TrainedSet train_models(const TrainingSet& set, const TrainingOptions& options,
                        const std::function<void(const std::string&)>& progress) {
  pin_eigen_blocking();
  const std::function<void(const std::string&)> say = [&](const std::string& line) {
    if (progress) progress(line);
  };
  TrainedSet out;
  const std::string suite = suite_description(set);

  // horizontal COM nets
  say("horizontal COM nets: " + std::to_string(set.com.size()) + " sequences");
  ComTrainOptions com = options.com;
  com.cascor.description = "horizontal COM net, trained on " + suite;
  out.com_nets = train_com_horizontal(set.com, com);
  say("horizontal COM nets: " + std::to_string(out.com_nets.net[0].n_hidden()) + " / " +
      std::to_string(out.com_nets.net[1].n_hidden()) + " hidden units (x / y)");

  // pose space
  PoseSpaceOptions ps = options.pose_space;
  ps.description = std::to_string(set.poses.rows()) + " example poses (" +
                   std::to_string(options.pose_examples_s) + " s) evenly spaced over " + suite;
  out.pose_space = fit_pose_space(set.poses, set.joint_names, ps);
  say("pose space: " + std::to_string(out.pose_space.n_kept()) + " of " +
      std::to_string(out.pose_space.n_dof()) + " components");

  ArmTrainReport arm_report;
  train_arm_nets(set, options, suite, say, &out, &arm_report);
  const nlohmann::json held_out = train_height_prior(set, options, suite, say, &out);
  const nlohmann::json ridge_held_out = train_com_ridge(set, options, suite, say, &out);
  out.manifest = training_manifest(set, options, out, arm_report, held_out, ridge_held_out);
  return out;
}

void write_trained_models(const TrainedSet& trained, const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw ModelFileError(dir, "cannot create directory: " + ec.message());
  save_com_horizontal_nets(trained.com_nets, dir / "com_nets.json");
  save_com_ridge(trained.com_ridge, dir / "com_ridge.json");
  save_pose_space(trained.pose_space, dir / "pose_space.json");
  if (trained.arm_nets) save_wiimote_arm_nets(*trained.arm_nets, dir / "arm_nets.json");
  if (trained.height_prior) save_height_prior(*trained.height_prior, dir / "com_height_prior.json");
  write_text(dir / "manifest.json", trained.manifest.dump(1) + "\n");
}

}  // namespace forcecap
