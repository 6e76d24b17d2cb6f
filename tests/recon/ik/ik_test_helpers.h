// Shared by the IK tests (tests/recon/ik/ik_objective_test.cc, ik_test.cc): the humanoid's hinge
// names and the Eq. 6 targets read from the body at a pose. Its definitions are inline: several
// files of one test program include it.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "recon/body/humanoid.h"
#include "recon/body/kinematics.h"
#include "recon/ik/ik_objective.h"

namespace forcecap {

// hinge names of the humanoid, in qpos order
inline std::vector<std::string> hinge_names(const Humanoid& h) {
  std::vector<std::string> names;
  for (const HumanoidJoint& j : h.joints) names.push_back(j.name);
  return names;
}

// targets read from the body at q with the previous pose q_prev, one frame step dt before
inline IkTargets targets_of(const BodyModel& model, const Eigen::VectorXd& q,
                            const Eigen::VectorXd& q_prev, double dt) {
  BodyData data(model);
  Eigen::VectorXd v(model.nv());
  qpos_difference(model, q, q_prev, v);
  set_state(model, data, q, v / dt);
  IkTargets t;
  t.dt = dt;
  t.com = com(model, data);
  t.linear_momentum = linear_momentum(model, data);
  t.angular_momentum = angular_momentum(model, data);
  for (int s = 0; s < kIkSiteCount; ++s) {
    t.sites[s] = site_position(model, data, model.site(kIkSiteNames[s]));
  }
  return t;
}

}  // namespace forcecap
