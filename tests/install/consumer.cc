// Builds a humanoid and corner loads through the installed headers and libraries, and checks them.
#include <cmath>
#include <cstdio>

#include "recon/contract/board_geometry.h"
#include "recon/body/humanoid.h"

int main() {
  const forcecap::Humanoid h = forcecap::make_humanoid(forcecap::Subject{1.80, 80.0, forcecap::Sex::kMale});
  double mass = 0;
  for (const auto& s : h.segments) mass += s.mass;
  const auto load = forcecap::corner_loads_from_cop(700.0, Eigen::Vector2d(0.05, -0.02));
  const double total = forcecap::total_load(load);
  std::printf("consumer: %zu joints, mass %.3f kg, corner total %.3f N\n", h.joints.size(), mass, total);
  return (std::abs(mass - 80.0) < 0.08 && std::abs(total - 700.0) < 1e-9) ? 0 : 1;
}
