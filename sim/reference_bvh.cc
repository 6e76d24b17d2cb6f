// A bvh motion segment as a track of Poses (sim/reference_pose.h): the clip's upper body and pelvis
// orientation, its stance feet pinned to the boards at the clip's foot headings, its swing feet
// moved relative to where they left the ground and lifted by the board height, the COM over the
// feet that stay down.
#include "sim/reference_pose.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "recon/contract/data_paths.h"
#include "sim/bvh.h"

namespace forcecap {
namespace reference {
namespace {

double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

constexpr double kStanceGap = 0.02;  // m: a foot this much above the other one has left its board

// the heading of a site's x axis about +z, or nan when the axis is within 17 degrees of vertical
double site_heading(const BodyData& data, int site) {
  const double* r = data.d->site_xmat + 9 * site;  // row-major: r[0] = R00, r[3] = R10
  if (std::hypot(r[0], r[3]) < 0.3) return std::nan("");
  return std::atan2(r[3], r[0]);
}

// the note's words on where the clip is played from ("" from its first frame)
std::string played_from(double start_s) {
  if (!(start_s > 0)) return "";
  std::ostringstream os;
  os << "played from clip time " << std::fixed << std::setprecision(3) << start_s
     << " s (a map's `reference: frame N` counts from there; the times below count from the file's first frame); ";
  return os.str();
}

// the note's words on a clip that opens mid-motion ("" for one that opens still); start_s is where
// the segment already starts the clip
std::string opening_note(const ClipOpening& opening, double start_s) {
  if (!opening.moving()) return "";
  std::ostringstream os;
  os.precision(3);
  os << "; it opens mid-motion (the root moves at up to " << opening.peak_mps << " m/s in its first "
     << kOpeningWindowS << " s";
  if (start_s > 0) os << " from start_s";
  os << "), which the simulated person may not follow out of the previous segment: ";
  if (opening.settles_s > 0) {
    os << "start_s: " << std::fixed << std::setprecision(3) << start_s + opening.settles_s
       << " plays it from where it settles";
  } else {
    os << "its root does not settle within the clip";
  }
  return os.str();
}

}  // namespace

std::shared_ptr<const BvhTrack> bvh_track(const Stage& st, const MotionSegment& seg) {
  const Scenario& scenario = st.scenario();
  const std::filesystem::path dir = scenario.file.parent_path();
  std::vector<Eigen::VectorXd> frames;
  auto track = std::make_shared<BvhTrack>();
  track->clip = segment_word(seg, "file");
  try {
    const BvhClip clip = clip_from(load_bvh(resolve_clip_path(dir, segment_word(seg, "file"))),
                                   segment_param(seg, "start_s"));
    track->clip_start_s = clip.start_s;
    const JointMap map = load_joint_map(resolve_clip_path(dir, segment_word(seg, "map")));
    RetargetInfo info;
    frames = retarget_bvh(clip, map, st.humanoid(), kDt, &info);
    const ClipOpening opening = clip_opening(frames, kDt);
    smooth_frames(&frames, segment_param(seg, "smooth_s"));
    track->clip_s = clip.duration_s();
    track->note = scenario.file.string() + ":" + std::to_string(seg.line) + ": bvh clip " + track->clip +
                  ": " + played_from(clip.start_s) + info.describe();
    track->note += opening_note(opening, clip.start_s);
  } catch (const std::exception& e) {
    throw ScenarioError(scenario.file.string(), seg.line, std::string("bvh segment: ") + e.what());
  }
  if (frames.empty()) throw ScenarioError(scenario.file.string(), seg.line, "bvh segment: the clip has no frames");

  // sole positions and headings in the clip, and which frames are stance
  const BodyModel model(st.humanoid());
  BodyData data(model);
  const int sites[2] = {model.site("lfoot"), model.site("rfoot")};
  const int heels[2] = {model.site("lheel"), model.site("rheel")}, toes[2] = {model.site("ltoe"), model.site("rtoe")};
  const std::size_t n = frames.size();
  std::array<std::vector<Eigen::Vector3d>, 2> sole;
  std::array<std::vector<double>, 2> low;  // the lower of heel and toe
  std::array<std::vector<double>, 2> heading;
  for (const Eigen::VectorXd& q : frames) {
    set_state(model, data, q);
    for (std::size_t f = 0; f < 2; ++f) {
      sole[f].push_back(site_position(model, data, sites[f]));
      low[f].push_back(std::min(site_position(model, data, heels[f]).z(), site_position(model, data, toes[f]).z()));
      // unwrapped, relative to the first frame, held while the foot points up or down
      const double h = site_heading(data, sites[f]);
      if (heading[f].empty()) {
        heading[f].push_back(std::isnan(h) ? 0.0 : h);
      } else {
        heading[f].push_back(std::isnan(h) ? heading[f].back() : heading[f].back() + wrap(h - heading[f].back()));
      }
    }
  }
  // a foot stands while its heel or toe is within kStanceGap of the other foot's: the subject
  // stays on the boards, so a body that rises or drifts up in the clip keeps both feet down (against
  // each foot's lowest height over the clip, a wave that rose 2 cm left no foot down and fell), and
  // a raised heel is a foot on its toes, still standing
  std::array<std::vector<bool>, 2> stance;
  for (std::size_t f = 0; f < 2; ++f)
    for (std::size_t k = 0; k < n; ++k) stance[f].push_back(low[f][k] - low[1 - f][k] < kStanceGap);

  // a swing foot moves by its displacement since it last stood (or before it first stands)
  const auto anchor = [&](std::size_t f, std::size_t k) {
    for (std::size_t j = k + 1; j-- > 0;)
      if (stance[f][j]) return sole[f][j];
    for (std::size_t j = k; j < n; ++j)
      if (stance[f][j]) return sole[f][j];
    return sole[f][0];
  };
  // the COM target leaves a foot 0.6 s before it lifts, then is smoothed over 0.5 s twice
  constexpr std::size_t kLead = 60, kHalf = 25;
  std::vector<Eigen::Vector2d> com(n);
  for (std::size_t k = 0; k < n; ++k) {
    bool down[2];
    for (std::size_t f = 0; f < 2; ++f) {
      down[f] = true;
      for (std::size_t j = k; j < std::min(n, k + kLead); ++j) down[f] = down[f] && stance[f][j];
    }
    if (down[0] == down[1]) {
      com[k] = st.neutral().com;
    } else {
      com[k] = st.board_foot(down[0] ? 0 : 1).head<2>();
    }
  }
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<Eigen::Vector2d> smooth(n);
    for (std::size_t k = 0; k < n; ++k) {
      Eigen::Vector2d sum = Eigen::Vector2d::Zero();
      for (std::size_t j = k >= kHalf ? k - kHalf : 0; j <= std::min(n - 1, k + kHalf); ++j) sum += com[j];
      const std::size_t count = std::min(n - 1, k + kHalf) - (k >= kHalf ? k - kHalf : 0) + 1;
      smooth[k] = sum / static_cast<double>(count);
    }
    com = smooth;
  }

  const Eigen::Index hinges = static_cast<Eigen::Index>(st.humanoid().joints.size());
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::VectorXd& q = frames[k];
    Pose p = st.neutral();
    p.hinges = q.segment(7, hinges);
    const double w = q(3), x = q(4), y = q(5), z = q(6);
    p.pelvis_rpy = Eigen::Vector3d(std::atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)),
                                   std::asin(std::clamp(2 * (w * y - z * x), -1.0, 1.0)),
                                   std::atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)));
    p.pelvis_drop = 0.02 + st.humanoid().standing_root_height - q(2);
    p.com = com[k];
    for (std::size_t f = 0; f < 2; ++f) {
      const int fi = static_cast<int>(f);
      p.foot_yaw[f] = st.bound_foot_yaw(fi, heading[f][k] - heading[f][0]);
      p.bearing[f] = stance[f][k] ? 1.0 : 0.0;
      if (stance[f][k]) continue;
      Eigen::Vector2d moved = (sole[f][k] - anchor(f, k)).head<2>();
      if (moved.norm() > 0.25) moved *= 0.25 / moved.norm();
      // lifted by its height above the standing foot, eased in from zero at the stance gap so the
      // target does not jump at lift-off and touch-down
      const double h = low[f][k] - low[1 - f][k];
      const double u = std::clamp((h - kStanceGap) / kStanceGap, 0.0, 1.0);
      p.foot[f] = st.board_foot(fi) + Eigen::Vector3d(moved.x(), moved.y(), h * u * u * (3 - 2 * u));
    }
    track->poses.push_back(std::move(p));
  }
  return track;
}

ClipOpening clip_opening(const std::vector<Eigen::VectorXd>& frames, double dt_s) {
  ClipOpening out;
  if (frames.size() < 2 || !(dt_s > 0)) return out;
  const auto speed = [&](std::size_t k) { return std::abs(frames[k + 1](2) - frames[k](2)) / dt_s; };
  const std::size_t steps = frames.size() - 1;
  const std::size_t window = std::min(steps, static_cast<std::size_t>(std::lround(kOpeningWindowS / dt_s)));
  const std::size_t hold = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(kSettledHoldS / dt_s)));
  std::size_t last_fast = 0;  // the window's last step over kOpeningMovingMps
  for (std::size_t k = 0; k < std::max<std::size_t>(window, 1); ++k) {
    const double v = speed(k);
    out.peak_mps = std::max(out.peak_mps, v);
    if (v > kOpeningMovingMps) last_fast = k;
  }
  if (!out.moving()) return out;
  for (std::size_t k = last_fast + 1; k + hold <= steps; ++k) {
    bool settled = true;
    for (std::size_t j = k; j < k + hold && settled; ++j) settled = speed(j) < kSettledMps;
    if (settled) {
      out.settles_s = static_cast<double>(k) * dt_s;
      return out;
    }
  }
  return out;
}

// Why (docs/rig.md, "Reference motions"): a clip sampled at its own frame rate (30 fps in many
// studio files) and slerped to kDt has its velocities jump at every clip frame; the controller's
// feed-forward acceleration is their difference, and through energetic clips it topples the body.
void smooth_frames(std::vector<Eigen::VectorXd>* frames, double sigma_s) {
  if (sigma_s <= 0 || frames->size() < 2) return;
  const double sigma = sigma_s / kDt;
  const int half = static_cast<int>(std::ceil(3 * sigma));
  std::vector<double> weight(static_cast<std::size_t>(2 * half + 1));
  double total = 0;
  for (int i = -half; i <= half; ++i) {
    const double w = std::exp(-0.5 * i * i / (sigma * sigma));
    weight[static_cast<std::size_t>(i + half)] = w;
    total += w;
  }
  for (double& w : weight) w /= total;
  const std::vector<Eigen::VectorXd> in = *frames;
  const int n = static_cast<int>(in.size());
  Eigen::VectorXd neighbour;
  for (int k = 0; k < n; ++k) {
    Eigen::VectorXd& out = (*frames)[static_cast<std::size_t>(k)];
    const Eigen::Vector4d own = in[static_cast<std::size_t>(k)].segment<4>(3);
    out.setZero();
    for (int i = -half; i <= half; ++i) {
      neighbour = in[static_cast<std::size_t>(std::clamp(k + i, 0, n - 1))];
      if (neighbour.segment<4>(3).dot(own) < 0) neighbour.segment<4>(3) *= -1;
      out += weight[static_cast<std::size_t>(i + half)] * neighbour;
    }
    out.segment<4>(3).normalize();
  }
}

Pose track_pose(const BvhTrack& track, double u) {
  const std::vector<Pose>& poses = track.poses;
  const double x = std::clamp(u / kDt, 0.0, static_cast<double>(poses.size() - 1));
  const std::size_t i = static_cast<std::size_t>(std::floor(x));
  if (i + 1 >= poses.size()) return poses.back();
  return blend(poses[i], poses[i + 1], x - static_cast<double>(i));
}

}  // namespace reference
}  // namespace forcecap
