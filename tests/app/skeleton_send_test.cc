// forcecap skeleton-send end to end: a skeleton.csv replayed at recorded speed into the live
// skeleton receiver over localhost.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "hw/skeleton_udp.h"
#include "recon/contract/session.h"

namespace forcecap {
namespace {

namespace fs = std::filesystem;

fs::path fresh_send_dir(const std::string& name) {
  const fs::path dir = fs::path(FORCECAP_TEST_TMP) / "skeleton_send" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

int run_send(const std::string& args, const fs::path& log) {
  return std::system((std::string(FORCECAP_BINARY) + " " + args + " > " + log.string() + " 2>&1").c_str());
}

std::string read_send(const fs::path& file) {
  std::ifstream in(file);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(SkeletonSend, ReplaysASessionIntoTheReceiverAtRecordedSpeed) {
  const fs::path dir = fresh_send_dir("replay");
  std::vector<SkeletonSample> recorded;
  for (int k = 0; k < 15; ++k) {
    SkeletonSample s;
    s.t = 2.0 + k / 30.0;
    for (int i = 0; i < kNumSkeletonJoints; ++i) {
      s.pos[i] = Eigen::Vector3d(0.01 * i, -0.02 * k, 0.1 * i + 0.25);
      s.confidence[i] = (i + k) % 2 ? 1.0 : 0.5;
    }
    recorded.push_back(s);
  }
  std::ofstream(dir / "skeleton.csv") << format_skeleton_csv(recorded, "skeleton.csv");
  SkeletonUdpOptions options;
  options.port = 0;
  SkeletonUdpSource source(options);
  // the sender runs to its end (0.47 s); its packets wait in the socket's buffer
  ASSERT_EQ(run_send("skeleton-send " + dir.string() + " --port " + std::to_string(source.port()), dir / "log"), 0)
      << read_send(dir / "log");
  EXPECT_NE(read_send(dir / "log").find("sent 15 skeleton packets"), std::string::npos) << read_send(dir / "log");
  std::vector<LiveSample> out;
  source.read(out, 0.5);
  ASSERT_EQ(out.size(), recorded.size());
  EXPECT_EQ(source.status().dropped, 0);
  for (std::size_t k = 0; k < out.size(); ++k) {
    const auto& s = std::get<SkeletonSample>(out[k]);
    // the CSV keeps 6 decimals of a position
    for (int i = 0; i < kNumSkeletonJoints; ++i) {
      EXPECT_LT((s.pos[i] - recorded[k].pos[i]).norm(), 1e-6);
      EXPECT_EQ(s.confidence[i], recorded[k].confidence[i]);
    }
    // paced at recorded speed, the sender clock maps with the recorded spacing, within the
    // sender's sleep jitter (a loaded test machine: 10 ms)
    if (k > 0) {
      EXPECT_NEAR(s.t - std::get<SkeletonSample>(out[k - 1]).t, 1.0 / 30, 0.01);
    }
  }
}

TEST(SkeletonSend, MissingFileAndBadOptionsAreErrors) {
  const fs::path dir = fresh_send_dir("errors");
  EXPECT_EQ(run_send("skeleton-send " + (dir / "nothing.csv").string(), dir / "log"), 1 << 8);
  EXPECT_NE(read_send(dir / "log").find("nothing.csv: cannot open"), std::string::npos) << read_send(dir / "log");
  EXPECT_EQ(run_send("skeleton-send " + dir.string() + " --port 0", dir / "log2"), 2 << 8);
  EXPECT_NE(read_send(dir / "log2").find("--port must be 1..65535"), std::string::npos) << read_send(dir / "log2");
}

}  // namespace
}  // namespace forcecap
