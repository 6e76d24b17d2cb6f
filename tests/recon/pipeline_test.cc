// Tests of the streaming pipeline on a short simulated session (3 s T-pose, 3 s weight shift):
// no heap allocation per frame (and with every hand source, on a session with every device), clear
// errors and flags for bad input, single-board mode, and Eq. 3 angular momentum against the rig's
// truth.
#define EIGEN_RUNTIME_NO_MALLOC
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "recon/pipeline.h"
#include "recon/reconstruct.h"
#include "tests/recon/alloc_counter.h"
#include "tests/recon/small_session.h"

namespace forcecap {
namespace {

// PipelineTest.AngularMomentumMatchesTruth: the swing's true angular momentum about y is at least
// this (kg m^2/s; measured 0.90), and Eq. 3's RMSE at most this share of the RMSE of L = 0
// (measured 0.47 about y and 0.25 about x, against 0.90 for L = 0, in the gcc release build).
constexpr double kAngularMomentumMinTruth = 0.7;
constexpr double kAngularMomentumShareOfZero = 0.7;

// the simulated session, trained models and calibration shared by every test
struct PipelineFixture {
  Session session;
  TrainedModels models;
  Calibration calibration;
};

const PipelineFixture& pipeline_fixture() {
  static const std::unique_ptr<PipelineFixture> f = [] {
    auto out = std::make_unique<PipelineFixture>();
    // small nets and a pose space from the session itself: enough to run every stage
    out->session =
        testing::weight_shift_session("pipeline_test_weight_shift", 3.0, 3.0, 0.3, 0.4, 11);
    out->models = testing::small_models(out->session);
    out->calibration = calibrate_session(out->session, ReconstructOptions{});
    return out;
  }();
  return *f;
}

// every sample of the session replayed `times` times back to back, and the frames over them
struct Replay {
  std::vector<BoardSample> boards;
  std::vector<HandSample> hands;
  std::vector<ImuSample> imu;
  std::vector<SkeletonSample> skeleton;
  std::vector<FrameInput> frames;
};

Replay make_replay(const Session& s, int times, double dt) {
  Replay r;
  const double span = std::ceil((s.boards.back().t + dt) / dt) * dt;
  for (int k = 0; k < times; ++k) {
    for (BoardSample b : s.boards) {
      b.t += k * span;
      r.boards.push_back(b);
    }
    for (HandSample h : s.hands) {
      h.t += k * span;
      r.hands.push_back(h);
    }
    for (ImuSample m : s.imu) {
      m.t += k * span;
      r.imu.push_back(m);
    }
    for (SkeletonSample k2 : s.skeleton) {
      k2.t += k * span;
      r.skeleton.push_back(k2);
    }
  }
  std::size_t nb = 0, nh = 0, ni = 0, ns = 0;
  const long frames = static_cast<long>(std::floor(times * span / dt)) - 1;
  for (long k = 1; k <= frames; ++k) {
    FrameInput in;
    in.t = static_cast<double>(k) * dt;
    const std::size_t b0 = nb, h0 = nh, i0 = ni, s0 = ns;
    while (nb < r.boards.size() && r.boards[nb].t <= in.t) ++nb;
    while (nh < r.hands.size() && r.hands[nh].t <= in.t) ++nh;
    while (ni < r.imu.size() && r.imu[ni].t <= in.t) ++ni;
    while (ns < r.skeleton.size() && r.skeleton[ns].t <= in.t) ++ns;
    in.boards = nb > b0 ? &r.boards[b0] : nullptr;
    in.board_count = static_cast<int>(nb - b0);
    in.hands = nh > h0 ? &r.hands[h0] : nullptr;
    in.hand_count = static_cast<int>(nh - h0);
    in.imu = ni > i0 ? &r.imu[i0] : nullptr;
    in.imu_count = static_cast<int>(ni - i0);
    in.skeleton = ns > s0 ? &r.skeleton[s0] : nullptr;
    in.skeleton_count = static_cast<int>(ns - s0);
    r.frames.push_back(in);
  }
  return r;
}

void expect_finite(const std::vector<PoseRecord>& poses) {
  for (const PoseRecord& p : poses) {
    ASSERT_TRUE(p.qpos.allFinite()) << "t = " << p.t;
    ASSERT_TRUE(p.com.allFinite()) << "t = " << p.t;
    ASSERT_TRUE(p.l.allFinite()) << "t = " << p.t;
  }
}

TEST(PipelineTest, MethodStrings) {
  EXPECT_EQ(parse_method("paper_ik").com, PipelineOptions::HorizontalCom::kRidge);
  EXPECT_EQ(parse_method("nets_com").com, PipelineOptions::HorizontalCom::kNets);
  EXPECT_EQ(parse_method("paper_ik+fusion_com").com, PipelineOptions::HorizontalCom::kFusion);
  const PipelineOptions o = parse_method("physics_com+no_cleanup+gauss_newton+kinect");
  EXPECT_EQ(o.com, PipelineOptions::HorizontalCom::kPhysics);
  EXPECT_FALSE(o.footskate_cleanup);
  EXPECT_EQ(o.ik, PipelineOptions::Ik::kGaussNewton);
  EXPECT_EQ(o.hands, PipelineOptions::Hands::kKinect);
  EXPECT_FALSE(parse_method("no_angmom").angular_momentum);
  EXPECT_THROW(parse_method("paper_ik+fast"), std::invalid_argument);
  EXPECT_THROW(parse_method(""), std::invalid_argument);
}

// paper_ik was named "paper" before session 17, a name that claimed the paper for a hybrid of the
// paper's IK and forcecap's COM estimators: the old word is refused alone and in a chain, and the
// message names the method string, the new word and the paper as published
TEST(PipelineTest, OldPaperWordIsRefusedNamingTheNewOnes) {
  for (const std::string method : {"paper", "paper+no_cleanup", "forcecap+paper"}) {
    try {
      parse_method(method);
      ADD_FAILURE() << method << " parsed";
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("'" + method + "'"), std::string::npos) << what;
      EXPECT_NE(what.find("'paper_ik'"), std::string::npos) << what;
      EXPECT_NE(what.find("'paper_published'"), std::string::npos) << what;
    }
  }
  // the words that begin alike are not caught by it
  EXPECT_NO_THROW(parse_method("paper_ik+no_cleanup"));
  EXPECT_NO_THROW(parse_method("paper_published"));
  // PipelineOptions{} is paper_ik: the default options carry its name
  EXPECT_EQ(PipelineOptions{}.method, "paper_ik");
  EXPECT_EQ(parse_method("paper_ik").ik, PipelineOptions{}.ik);
  EXPECT_EQ(parse_method("paper_ik").ik, PipelineOptions::Ik::kFibonacci);
}

// every word method_help() lists parses, the two vertical-COM words do what they say, and the words
// docs/algorithms.md names for parse_method are exactly the table's
std::vector<std::string> help_words() {
  std::vector<std::string> words;
  std::stringstream lines(method_help());
  std::string line;
  while (std::getline(lines, line)) {
    const std::size_t start = line.find_first_not_of(' ');
    const std::size_t colon = line.find(':');
    if (start == std::string::npos || colon == std::string::npos) continue;
    words.push_back(line.substr(start, colon - start));
  }
  return words;
}

TEST(PipelineTest, EveryHelpWordParses) {
  const std::vector<std::string> words = help_words();
  EXPECT_EQ(words.size(), 22u);
  for (const std::string& w : words) {
    EXPECT_NO_THROW(parse_method(w)) << w;
    EXPECT_NO_THROW(parse_method("paper_ik+" + w)) << w;
  }
  EXPECT_FALSE(parse_method("no_height_prior").height_prior);
  EXPECT_TRUE(parse_method("paper_ik").height_prior);
  EXPECT_FALSE(parse_method("tpose_rest").arm_rest_height);
  EXPECT_TRUE(parse_method("paper_ik").arm_rest_height);
  EXPECT_FALSE(parse_method("no_weight_bias").vertical.weight_bias);
  EXPECT_TRUE(parse_method("paper_ik").vertical.weight_bias);
  EXPECT_FALSE(parse_method("ridge_as_fitted").ridge.unit_static_gain);
  EXPECT_TRUE(parse_method("forcecap").ridge.unit_static_gain);
  EXPECT_TRUE(parse_method("no_hands").board_only.enabled);
  EXPECT_FALSE(parse_method("no_hands+no_board_pose").board_only.enabled);
  EXPECT_GT(parse_method("no_hands").board_only.ankle_weight, 0);
  EXPECT_EQ(parse_method("no_hands+no_ankle_lean").board_only.ankle_weight, 0);
}

TEST(PipelineTest, DocumentedMethodWordsAreTheTable) {
  std::ifstream file(std::filesystem::path(FORCECAP_SOURCE_DATA_DIR) / "docs" / "algorithms.md");
  ASSERT_TRUE(file) << "docs/algorithms.md";
  const std::string text((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  const std::string marker = "`parse_method` builds them from a method string";
  std::size_t begin = text.find(marker);
  ASSERT_NE(begin, std::string::npos);
  begin += marker.size();
  const std::size_t end = text.find("is the paper's COM as published", begin);
  ASSERT_NE(end, std::string::npos);
  const std::string paragraph = text.substr(begin, end - begin);
  // every backticked method string of the paragraph parses
  std::vector<std::string> documented;
  for (std::size_t open = paragraph.find('`'); open != std::string::npos;) {
    const std::size_t close = paragraph.find('`', open + 1);
    ASSERT_NE(close, std::string::npos);
    const std::string word = paragraph.substr(open + 1, close - open - 1);
    if (word != "+") documented.push_back(word);
    open = paragraph.find('`', close + 1);
  }
  ASSERT_GT(documented.size(), 10u);
  for (const std::string& w : documented) EXPECT_NO_THROW(parse_method(w)) << "docs/algorithms.md: " << w;
  // and every word of the table is documented there
  for (const std::string& w : help_words()) {
    EXPECT_NE(std::find(documented.begin(), documented.end(), w), documented.end()) << w;
  }
}

// a 3 s T-pose and a 3 s weight shift with the Move, Wiimote IMU and Kinect streams all on
Session every_device_session(const char* name, std::uint64_t seed) {
  Scenario scenario;
  scenario.name = name;
  scenario.calibration_s = 3.0;
  MotionSegment shift;
  shift.type = "weight_shift";
  shift.duration = 3.0;
  shift.params["amplitude"] = 0.3;
  shift.params["rate"] = 0.4;
  scenario.motion.push_back(shift);
  scenario.seed = seed;
  scenario.sensors.imu.enabled = true;
  scenario.sensors.kinect.enabled = true;
  return simulate_scenario(scenario);
}

// a moved PipelineModel gives the very poses of one built in place, the trained models included:
// every COM estimator's and IK's method and every hand source (the Move hands, the Wiimote IMU
// with the shipped arm nets, the Kinect skeleton), on a session with every device
TEST(PipelineTest, MovedModelGivesTheSamePoses) {
  const PipelineFixture& f = pipeline_fixture();
  const Session session = every_device_session("pipeline_test_moved_model", 12);
  ASSERT_FALSE(session.imu.empty());
  ASSERT_FALSE(session.skeleton.empty());
  const Calibration calibration = calibrate_session(session, ReconstructOptions{});
  const WiimoteArmNets arm_nets =
      load_wiimote_arm_nets(std::filesystem::path(FORCECAP_SOURCE_DATA_DIR) / "models/trained/arm_nets.json");
  for (const char* method : {"paper_ik", "fusion_com", "wiimote", "gauss_newton", "nlopt_full", "kinect"}) {
    const PipelineOptions options = parse_method(method);
    const std::optional<WiimoteArmNets> nets =
        method_needs_arm_nets(options) ? std::optional<WiimoteArmNets>(arm_nets) : std::nullopt;
    const auto build = [&] {
      return std::make_unique<PipelineModel>(session.meta.subject, calibration, f.models.com_nets,
                                             f.models.pose_space, nets, options,
                                             f.models.height_prior, f.models.com_ridge);
    };
    const std::unique_ptr<PipelineModel> in_place = build();
    std::unique_ptr<PipelineModel> source = build();
    const PipelineModel moved(std::move(*source));
    source.reset();  // nothing of the moved-from model may be left in use
    ASSERT_NE(moved.height_prior(), nullptr);
    ASSERT_NE(moved.com_ridge(), nullptr);
    EXPECT_EQ(moved.arm_nets() != nullptr, nets.has_value()) << method;
    Pipeline a(*in_place), b(moved);
    const Replay replay = make_replay(session, 1, moved.dt());
    ASSERT_GT(replay.frames.size(), 500u);
    long differing = 0;
    for (const FrameInput& in : replay.frames) {
      const PoseRecord& pa = a.step(in);
      const PoseRecord& pb = b.step(in);
      ASSERT_EQ(pa.qpos.size(), pb.qpos.size());
      for (Eigen::Index i = 0; i < pa.qpos.size(); ++i) differing += pa.qpos(i) != pb.qpos(i);
      for (int i = 0; i < 3; ++i) differing += (pa.com(i) != pb.com(i)) + (pa.l(i) != pb.l(i));
      differing += pa.flags != pb.flags;
    }
    EXPECT_EQ(differing, 0) << method;
    // and the poses moved at all: the check is not of two T-poses
    EXPECT_GT((b.pose().qpos - moved.initial_pose()).norm(), 1e-3) << method;
  }
}

// thousands of frames allocate nothing on the heap, neither by operator new nor on the C heap
// (malloc inside MuJoCo or nlopt would count): paper_ik with its default (damped
// least-squares) footskate cleanup, Gauss-Newton with and without it, the nets and the fusion COM
TEST(PipelineTest, StepAllocatesNothing) {
  const PipelineFixture& f = pipeline_fixture();
  for (const char* method : {"paper_ik", "paper_ik+no_cleanup", "gauss_newton",
                             "physics_com+no_cleanup+gauss_newton", "fusion_com+no_cleanup",
                             "nets_com+no_cleanup"}) {
    const PipelineOptions options = parse_method(method);
    const PipelineModel model(f.session.meta.subject, f.calibration, f.models.com_nets,
                              f.models.pose_space, std::nullopt, options, f.models.height_prior,
                              f.models.com_ridge);
    ASSERT_NE(model.height_prior(), nullptr);
    ASSERT_NE(model.com_ridge(), nullptr);
    Pipeline pipeline(model);
    const Replay replay = make_replay(f.session, 5, model.dt());
    ASSERT_GT(replay.frames.size(), 2500u);
    for (int k = 0; k < 10; ++k) pipeline.step(replay.frames[static_cast<std::size_t>(k)]);
    const long before = testing::allocation_count();
    const long new_before = testing::new_count();
    Eigen::internal::set_is_malloc_allowed(false);
    for (std::size_t k = 10; k < replay.frames.size(); ++k) pipeline.step(replay.frames[k]);
    Eigen::internal::set_is_malloc_allowed(true);
    // read both before any assertion, whose failure message allocates
    const long heap = testing::allocation_count() - before;
    const long news = testing::new_count() - new_before;
    EXPECT_EQ(heap, 0) << method;
    EXPECT_EQ(news, 0) << method;
    EXPECT_TRUE(pipeline.pose().qpos.allFinite()) << method;
    EXPECT_EQ(pipeline.timing_count(),
              std::min<int>(kPipelineTimingFrames, static_cast<int>(replay.frames.size())));
  }
}

// the hand sources other than Move allocate nothing per frame either: the Wiimote by the shipped
// arm nets and by the gyro-gravity baseline, the Kinect skeleton, and the Move hands with both
// other devices streaming alongside; on a session with every device on, replayed twice
TEST(PipelineTest, StepAllocatesNothingWithEveryHandSource) {
  const PipelineFixture& f = pipeline_fixture();
  const Session session = every_device_session("pipeline_test_every_device", 13);
  ASSERT_FALSE(session.hands.empty());
  ASSERT_FALSE(session.imu.empty());
  ASSERT_FALSE(session.skeleton.empty());
  const Calibration calibration = calibrate_session(session, ReconstructOptions{});
  const WiimoteArmNets arm_nets = load_wiimote_arm_nets(
      std::filesystem::path(FORCECAP_SOURCE_DATA_DIR) / "models/trained/arm_nets.json");
  for (const char* method : {"wiimote", "wiimote_gyro", "wiimote+gauss_newton", "kinect",
                             "kinect+no_cleanup", "paper_ik", "no_angmom", "nets_com+no_height_prior",
                             "forcecap", "forcecap+wiimote", "forcecap+kinect", "paper_published"}) {
    const PipelineOptions options = parse_method(method);
    const std::optional<WiimoteArmNets> nets =
        method_needs_arm_nets(options) ? std::optional<WiimoteArmNets>(arm_nets) : std::nullopt;
    const PipelineModel model(session.meta.subject, calibration, f.models.com_nets,
                              f.models.pose_space, nets, options, f.models.height_prior,
                              f.models.com_ridge);
    Pipeline pipeline(model);
    const Replay replay = make_replay(session, 2, model.dt());
    ASSERT_GT(replay.frames.size(), 1100u);
    for (int k = 0; k < 10; ++k) pipeline.step(replay.frames[static_cast<std::size_t>(k)]);
    const long before = testing::allocation_count();
    const long new_before = testing::new_count();
    Eigen::internal::set_is_malloc_allowed(false);
    long flagged_no_hands = 0;
    for (std::size_t k = 10; k < replay.frames.size(); ++k) {
      flagged_no_hands += (pipeline.step(replay.frames[k]).flags & kPoseNoHands) != 0;
    }
    Eigen::internal::set_is_malloc_allowed(true);
    const long heap = testing::allocation_count() - before;
    const long news = testing::new_count() - new_before;
    EXPECT_EQ(heap, 0) << method;
    EXPECT_EQ(news, 0) << method;
    EXPECT_TRUE(pipeline.pose().qpos.allFinite()) << method;
    // the hand source was there: most frames had hands (a source that saw nothing would flag all)
    EXPECT_LT(flagged_no_hands, static_cast<long>(replay.frames.size()) / 2) << method;
  }
}

// the default method without com_ridge.json: a clear error naming the file and the way out
TEST(PipelineTest, MissingRidgeIsAClearError) {
  const PipelineFixture& f = pipeline_fixture();
  try {
    const PipelineModel model(f.session.meta.subject, f.calibration, f.models.com_nets,
                              f.models.pose_space, std::nullopt, parse_method("paper_ik"),
                              f.models.height_prior);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("com_ridge.json"), std::string::npos) << e.what();
  }
  // the paper's nets need no ridge
  const PipelineModel nets(f.session.meta.subject, f.calibration, f.models.com_nets,
                           f.models.pose_space, std::nullopt, parse_method("nets_com"),
                           f.models.height_prior);
  EXPECT_EQ(nets.com_ridge(), nullptr);
}

TEST(PipelineTest, SessionWithoutBoardsIsAClearError) {
  Session s = pipeline_fixture().session;
  s.boards.clear();
  try {
    reconstruct_session(s, pipeline_fixture().models, ReconstructOptions{});
    FAIL() << "no error";
  } catch (const ReconstructError& e) {
    EXPECT_NE(std::string(e.what()).find("no balance-board samples"), std::string::npos) << e.what();
  }
}

TEST(PipelineTest, BoardSilentMidSessionIsFlagged) {
  Session s = pipeline_fixture().session;
  std::vector<BoardSample> kept;
  for (const BoardSample& b : s.boards)
    if (!(b.board == 0 && b.t > 4.0)) kept.push_back(b);
  s.boards = kept;
  ReconstructOptions options;
  options.pipeline = parse_method("paper_ik+no_cleanup");
  const ReconstructResult r = reconstruct_session(s, pipeline_fixture().models, options);
  expect_finite(r.poses);
  int flagged = 0, late = 0;
  for (const PoseRecord& p : r.poses) {
    if (p.t > 4.3) {
      ++late;
      if (p.flags & kPoseNoLeftBoard) ++flagged;
    }
    if (p.t < 3.9) {
      EXPECT_FALSE(p.flags & kPoseNoLeftBoard) << p.t;
    }
  }
  EXPECT_GT(late, 100);
  EXPECT_EQ(flagged, late);
}

TEST(PipelineTest, NanSamplesAreFlagged) {
  Session s = pipeline_fixture().session;
  std::vector<double> bad_times;
  long bad_boards = 0;
  for (std::size_t i = 400; i < s.boards.size(); i += 97) {
    s.boards[i].load[kBR] = std::nan("");
    bad_times.push_back(s.boards[i].t);
    ++bad_boards;
  }
  s.hands[300].left.x() = std::nan("");
  bad_times.push_back(s.hands[300].t);
  ReconstructOptions options;
  options.pipeline = parse_method("paper_ik+no_cleanup");
  const ReconstructResult r = reconstruct_session(s, pipeline_fixture().models, options);
  expect_finite(r.poses);
  const double dt = 1.0 / options.pipeline.rate_hz;
  for (double t : bad_times) {
    // the frame that closes over the sample
    const PoseRecord* hit = nullptr;
    for (const PoseRecord& p : r.poses)
      if (p.t >= t - 1e-9 && p.t < t + dt - 1e-9) hit = &p;
    ASSERT_NE(hit, nullptr) << t;
    EXPECT_TRUE(hit->flags & kPoseBadSample) << t;
  }
  EXPECT_EQ(r.dropped_samples, bad_boards);
}

// the whole load on the left board (the right one reports zero): the balance-study set-up
TEST(PipelineTest, OneBoardUnderBothFeetRuns) {
  Session s = pipeline_fixture().session;
  std::vector<BoardSample> merged;
  for (BoardSample b : s.boards) {
    if (b.board == 0) {
      for (double& c : b.load) c *= 2;
    } else {
      b.load = {0, 0, 0, 0};
    }
    merged.push_back(b);
  }
  s.boards = merged;
  ReconstructOptions options;
  options.pipeline = parse_method("physics_com+no_cleanup");
  const ReconstructResult r = reconstruct_session(s, pipeline_fixture().models, options);
  EXPECT_TRUE(r.calibration.single_board);
  expect_finite(r.poses);
  ASSERT_FALSE(r.poses.empty());
  for (const PoseRecord& p : r.poses) {
    EXPECT_TRUE(p.lcontact && p.rcontact) << p.t;
    EXPECT_LT((p.com.head<2>() - r.poses.front().com.head<2>()).norm(), 0.3) << p.t;
  }
}

// Angular momentum about the COM against the rig's truth, per axis, over the frames after the
// calibration, with the error of the trivial answer L = 0 (the truth's RMS) beside it.
struct AngularMomentumErrors {
  Eigen::Vector3d rmse = Eigen::Vector3d::Zero();       // estimate against truth, kg m^2/s
  Eigen::Vector3d truth_rms = Eigen::Vector3d::Zero();  // L = 0 against truth
  int n = 0;
  void add(const Eigen::Vector3d& estimate, const Eigen::Vector3d& truth) {
    rmse += (estimate - truth).cwiseAbs2();
    truth_rms += truth.cwiseAbs2();
    ++n;
  }
  void finish(const char* what) {
    EXPECT_GT(n, 300) << what;
    rmse = (rmse / n).cwiseSqrt();
    truth_rms = (truth_rms / n).cwiseSqrt();
    std::printf("%-34s L RMSE x %.3f y %.3f z %.3f kg m^2/s; L = 0: x %.3f y %.3f z %.3f\n", what,
                rmse.x(), rmse.y(), rmse.z(), truth_rms.x(), truth_rms.y(), truth_rms.z());
  }
};

// the truth record nearest t (truth sorted by time)
const TruthRecord& nearest_truth(const std::vector<TruthRecord>& truth, double t, std::size_t* i) {
  while (*i + 1 < truth.size() && std::abs(truth[*i + 1].t - t) <= std::abs(truth[*i].t - t)) ++*i;
  return truth[*i];
}

// Eq. 3 (the pipeline's stage and settings) on the session's own board stream, read through its
// calibration as the pipeline reads it, with the true COM and COM acceleration: what the boards
// tell of the angular momentum when the COM is known
AngularMomentumErrors eq3_with_true_com(const Session& s, double calibration_s) {
  const Calibration cal = calibrate_session(s, ReconstructOptions{});
  const PipelineOptions options = parse_method("paper_ik");
  AngularMomentumParams params = options.angular;
  params.dt = 1.0 / options.rate_hz;
  AngularMomentum am(params, cal.mass_kg > 0 ? cal.mass_kg : s.meta.subject.mass);
  ResampleParams rp = options.resample;
  rp.rate_hz = options.rate_hz;
  const double mass = s.meta.subject.mass;
  AngularMomentumErrors e;
  std::size_t i = 0, j = 0;
  const double t_end = s.truth.back().t - 0.05;
  for (const ResampledFrame& frame : resample_stream(rp, s.boards, calibration_s, t_end)) {
    const TaredFrame tared = tare_frame(cal, frame);
    // the frame spans (t - dt, t]: the midpoint rule takes its mean COM and mean acceleration
    const TruthRecord& before = nearest_truth(s.truth, frame.t - params.dt, &j);
    const TruthRecord& now = nearest_truth(s.truth, frame.t, &i);
    if (std::abs(now.t - frame.t) > 0.005 || !(now.t > before.t)) continue;
    AngularMomentumInput in;
    in.cop = tared.cop;
    in.fz = tared.fz;
    in.com = 0.5 * (now.com + before.com);
    in.com_acc = (now.p - before.p) / (mass * (now.t - before.t));
    am.step(in);
    e.add(am.state().l_out, now.l);
  }
  e.finish("Eq. 3 with the true COM");
  return e;
}

// the pipeline's angular momentum (poses' l) with the shipped models
AngularMomentumErrors pipeline_angular_momentum(const Session& s, double calibration_s,
                                                const char* method) {
  static const TrainedModels shipped =
      load_trained_models(std::filesystem::path(FORCECAP_SOURCE_DATA_DIR) / "models" / "trained");
  ReconstructOptions options;
  options.pipeline = parse_method(method);
  const ReconstructResult r = reconstruct_session(s, shipped, options);
  AngularMomentumErrors e;
  std::size_t i = 0;
  for (const PoseRecord& p : r.poses) {
    if (p.t < calibration_s) continue;
    const TruthRecord& tr = nearest_truth(s.truth, p.t, &i);
    if (std::abs(tr.t - p.t) > 0.005) continue;
    e.add(p.l, tr.l);
  }
  e.finish((std::string("pipeline, ") + method).c_str());
  return e;
}

// Both arms swinging forward and back together (60 degrees at 1 Hz) carry angular momentum about
// the lateral axis (y), which the boards see as the COP moving fore and aft under a still COM.
// With the true COM, Eq. 3 on the simulated board stream must recover it better than L = 0, and
// about the other axes (none in the truth) it must add less than the swing's own size. The
// vertical axis is not the boards' to tell: they measure no shear. The pipeline's own L, whose COM
// is estimated, is printed beside it and not asserted: on this swing paper_ik's is worse
// than L = 0 about y (measured 1.03 against 0.90) and the nets' adds 0.5 about x (a 1 cm
// horizontal COM error is a 7 N m torque bias, docs/architecture.md); issue 11 reports it, and
// pipeline_regression_test.cc lists it among the known losses per ci scenario.
TEST(PipelineTest, AngularMomentumMatchesTruth) {
  Scenario scenario;
  scenario.name = "pipeline_test_arm_swing";
  scenario.calibration_s = 2.0;
  MotionSegment swing;
  swing.type = "arm_swing";
  swing.duration = 4.0;
  swing.params["amplitude"] = 60;
  swing.params["rate"] = 1.0;
  swing.text["phase"] = "both";
  scenario.motion.push_back(swing);
  scenario.seed = 13;
  const Session session = simulate_scenario(scenario);
  ASSERT_FALSE(session.meta.physics.fell) << session.meta.physics.failure;
  const AngularMomentumErrors e = eq3_with_true_com(session, scenario.calibration_s);
  // the swing's angular momentum is about y: the test asks a question with an answer
  EXPECT_GT(e.truth_rms.y(), kAngularMomentumMinTruth);
  EXPECT_GT(e.truth_rms.y(), 10 * e.truth_rms.x());
  EXPECT_LT(e.rmse.y(), kAngularMomentumShareOfZero * e.truth_rms.y());
  EXPECT_LT(e.rmse.x(), kAngularMomentumShareOfZero * e.truth_rms.y());
  for (const char* method : {"paper_ik+no_cleanup", "nets_com+no_cleanup"})
    pipeline_angular_momentum(session, scenario.calibration_s, method);
}

}  // namespace
}  // namespace forcecap
