#include "sim/metrics.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

namespace forcecap {

namespace {

constexpr int kEndSites = 4;  // kin_lhand, kin_rhand (palm centres), lfoot, rfoot

// hinges that share a body form one anatomical joint; its local rotation composes them in order
struct JointGroup {
  std::vector<int> qpos;
  std::vector<Eigen::Vector3d> axis;
};

std::vector<JointGroup> joint_groups(const BodyModel& body) {
  std::vector<JointGroup> groups;
  std::string last_body;
  const mjModel* m = body.model();
  for (const auto& j : body.humanoid().joints) {
    if (groups.empty() || j.body != last_body) groups.emplace_back();
    last_body = j.body;
    const int jid = mj_name2id(m, mjOBJ_JOINT, j.name.c_str());
    groups.back().qpos.push_back(m->jnt_qposadr[jid]);
    groups.back().axis.emplace_back(m->jnt_axis[3 * jid], m->jnt_axis[3 * jid + 1],
                                    m->jnt_axis[3 * jid + 2]);
  }
  return groups;
}

Eigen::Matrix3d group_rotation(const JointGroup& g, const Eigen::VectorXd& qpos) {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  for (size_t i = 0; i < g.qpos.size(); ++i) {
    r = r * Eigen::AngleAxisd(qpos(g.qpos[i]), g.axis[i]).toRotationMatrix();
  }
  return r;
}

struct FramePoints {
  std::array<Eigen::Vector3d, kNumSkeletonJoints> joints;
  std::array<Eigen::Vector3d, kEndSites> ends;
};

// where the scored points of one body are, for a qpos
class BodyPoints {
 public:
  explicit BodyPoints(const BodyModel& body) : body_(body), data_(body) {
    for (int j = 0; j < kNumSkeletonJoints; ++j) {
      joint_sites_[j] = body.site((std::string("kin_") + skeleton_joint_names()[j]).c_str());
    }
    // the hands are the palm centres (where a Move sphere is assumed, not where one was held)
    end_sites_ = {body.site("kin_lhand"), body.site("kin_rhand"), body.site("lfoot"), body.site("rfoot")};
  }
  FramePoints operator()(const Eigen::VectorXd& qpos) {
    if (qpos.size() != body_.nq()) {
      throw std::invalid_argument("score_poses: qpos has " + std::to_string(qpos.size()) +
                                  " values, the body has " + std::to_string(body_.nq()));
    }
    set_state(body_, data_, qpos);
    FramePoints fp;
    for (int j = 0; j < kNumSkeletonJoints; ++j) fp.joints[j] = site_position(body_, data_, joint_sites_[j]);
    for (int e = 0; e < kEndSites; ++e) fp.ends[e] = site_position(body_, data_, end_sites_[e]);
    return fp;
  }

 private:
  const BodyModel& body_;
  BodyData data_;
  std::array<int, kNumSkeletonJoints> joint_sites_{};
  std::array<int, kEndSites> end_sites_{};
};

}  // namespace

double rotation_angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double c = std::clamp(((a.transpose() * b).trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c);
}

Metrics score_poses(const BodyModel& body, const std::vector<TruthRecord>& truth,
                    const std::vector<PoseRecord>& poses, double max_dt_s) {
  return score_poses(body, body, truth, poses, max_dt_s);
}

Metrics score_poses(const BodyModel& truth_body, const BodyModel& pose_body,
                    const std::vector<TruthRecord>& truth, const std::vector<PoseRecord>& poses,
                    double max_dt_s) {
  if (truth.empty() || poses.empty()) throw std::invalid_argument("score_poses: no truth or no poses");
  if (truth_body.nq() != pose_body.nq()) {
    throw std::invalid_argument("score_poses: the truth body and the pose body differ in their joints");
  }
  const auto groups = joint_groups(pose_body);
  BodyPoints truth_points(truth_body);
  BodyPoints pose_points(pose_body);

  Metrics m;
  double sum_h = 0, sum_v = 0, sum_p = 0, sum_l = 0, sum_joint = 0, sum_angle = 0, sum_hand = 0,
         sum_foot = 0, sum_skate = 0, sum_jerk = 0;
  long angle_count = 0, skate_count = 0, jerk_count = 0;
  // least-squares line of the horizontal COM error against time
  double st = 0, se = 0, stt = 0, ste = 0;
  std::vector<FramePoints> recent;  // the last four reconstructed frames, for jerk and skate
  std::vector<double> recent_t;
  size_t ti = 0;
  for (const auto& pose : poses) {
    // the truth record nearest in time (both streams are sorted)
    while (ti + 1 < truth.size() && std::abs(truth[ti + 1].t - pose.t) <= std::abs(truth[ti].t - pose.t)) ++ti;
    const TruthRecord& tr = truth[ti];
    if (std::abs(tr.t - pose.t) > max_dt_s) continue;
    ++m.frames;
    const Eigen::Vector3d dc = tr.com - pose.com;
    const double eh = dc.head<2>().norm();
    sum_h += eh * eh;
    sum_v += dc.z() * dc.z();
    st += pose.t; se += eh; stt += pose.t * pose.t; ste += pose.t * eh;
    sum_p += (tr.p - pose.p).squaredNorm();
    sum_l += (tr.l - pose.l).squaredNorm();

    const FramePoints truth_pts = truth_points(tr.qpos);
    const FramePoints pose_pts = pose_points(pose.qpos);
    for (int j = 0; j < kNumSkeletonJoints; ++j) sum_joint += (truth_pts.joints[j] - pose_pts.joints[j]).norm();
    sum_hand += (truth_pts.ends[0] - pose_pts.ends[0]).norm() + (truth_pts.ends[1] - pose_pts.ends[1]).norm();
    sum_foot += (truth_pts.ends[2] - pose_pts.ends[2]).norm() + (truth_pts.ends[3] - pose_pts.ends[3]).norm();
    for (const auto& g : groups) {
      sum_angle += rotation_angle_between(group_rotation(g, tr.qpos), group_rotation(g, pose.qpos));
      ++angle_count;
    }

    if (!recent.empty()) {
      const double h = pose.t - recent_t.back();
      if (h > 0) {
        const std::array<bool, 2> loaded = {tr.lcontact, tr.rcontact};
        for (int f = 0; f < 2; ++f) {
          if (!loaded[f]) continue;
          sum_skate += (pose_pts.ends[2 + f] - recent.back().ends[2 + f]).head<2>().norm() / h;
          ++skate_count;
        }
      }
    }
    if (recent.size() == 3) {
      const double h = (pose.t - recent_t[0]) / 3.0;
      if (h > 0) {
        for (int j = 0; j < kNumSkeletonJoints; ++j) {
          const Eigen::Vector3d d3 = pose_pts.joints[j] - 3 * recent[2].joints[j] +
                                     3 * recent[1].joints[j] - recent[0].joints[j];
          sum_jerk += d3.norm() / (h * h * h);
          ++jerk_count;
        }
      }
      recent.erase(recent.begin());
      recent_t.erase(recent_t.begin());
    }
    recent.push_back(pose_pts);
    recent_t.push_back(pose.t);
  }
  if (m.frames == 0) throw std::invalid_argument("score_poses: no pose frame lies near a truth record");
  const double n = m.frames;
  m.com_rmse_cm_horizontal = 100 * std::sqrt(sum_h / n);
  m.com_rmse_cm_vertical = 100 * std::sqrt(sum_v / n);
  const double denom = n * stt - st * st;
  m.com_drift_cm_per_min = denom > 0 ? 100 * 60 * (n * ste - st * se) / denom : 0.0;
  m.linmom_rmse = std::sqrt(sum_p / n);
  m.angmom_rmse = std::sqrt(sum_l / n);
  m.mpjpe_cm = 100 * sum_joint / (n * kNumSkeletonJoints);
  m.joint_angle_err_deg = angle_count ? sum_angle / angle_count * 180 / M_PI : 0.0;
  m.hand_err_cm = 100 * sum_hand / (2 * n);
  m.foot_err_cm = 100 * sum_foot / (2 * n);
  m.footskate_cm_s = skate_count ? 100 * sum_skate / skate_count : 0.0;
  m.jitter = jerk_count ? sum_jerk / jerk_count : 0.0;
  return m;
}

std::map<std::string, double> metric_map(const Metrics& m) {
  return {{"com_rmse_cm_horizontal", m.com_rmse_cm_horizontal},
          {"com_rmse_cm_vertical", m.com_rmse_cm_vertical},
          {"com_drift_cm_per_min", m.com_drift_cm_per_min},
          {"linmom_rmse", m.linmom_rmse},
          {"angmom_rmse", m.angmom_rmse},
          {"mpjpe_cm", m.mpjpe_cm},
          {"joint_angle_err_deg", m.joint_angle_err_deg},
          {"hand_err_cm", m.hand_err_cm},
          {"foot_err_cm", m.foot_err_cm},
          {"footskate_cm_s", m.footskate_cm_s},
          {"jitter", m.jitter}};
}

}  // namespace forcecap
