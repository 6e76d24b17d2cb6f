#include "recon/body/mjcf.h"

#include <atomic>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace forcecap {
namespace {

const char* kPendulum = R"(<mujoco model="pendulum">
  <worldbody>
    <body name="link" pos="0 0 1">
      <joint name="hinge" type="hinge" axis="0 1 0"/>
      <geom type="capsule" fromto="0 0 0 0 0 -0.5" size="0.05" mass="2"/>
    </body>
  </worldbody>
</mujoco>)";

TEST(Mjcf, CompilesAStringAndReportsErrors) {
  std::string error;
  mjModel* m = compile_mjcf(kPendulum, "pendulum.xml", &error);
  ASSERT_NE(m, nullptr) << error;
  EXPECT_EQ(m->nq, 1);
  EXPECT_NEAR(m->body_mass[1], 2.0, 1e-12);
  mj_deleteModel(m);
  // an unclosed element: null, and MuJoCo's reason
  EXPECT_EQ(compile_mjcf("<mujoco><worldbody>", "broken.xml", &error), nullptr);
  EXPECT_FALSE(error.empty());
  EXPECT_EQ(compile_mjcf("<mujoco><worldbody><body><joint type=\"nonsense\"/></body></worldbody></mujoco>",
                         "bad_joint.xml", &error),
            nullptr);
  EXPECT_NE(error.find("nonsense"), std::string::npos) << error;
}

// `forcecap evaluate --jobs N` builds models on N threads at once: every load must give the same
// model as a lone one (mj_loadXML's last-model slot is shared by the process)
TEST(Mjcf, ConcurrentLoadsAreIndependent) {
  std::atomic<int> good{0}, bad{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int k = 0; k < 25; ++k) {
        std::string error;
        mjModel* m = compile_mjcf(kPendulum, ("pendulum_" + std::to_string(t) + ".xml").c_str(), &error);
        if (m != nullptr && m->nq == 1 && m->body_mass[1] == 2.0) {
          ++good;
        } else {
          ++bad;
        }
        if (m != nullptr) mj_deleteModel(m);
      }
    });
  }
  for (std::thread& th : threads) th.join();
  EXPECT_EQ(good.load(), 100);
  EXPECT_EQ(bad.load(), 0);
}

}  // namespace
}  // namespace forcecap
