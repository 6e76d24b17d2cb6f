// Throughput of the session files on a 60 s session with every stream: the two boards with the
// measured report timing and noise (sim/sensor_models.h), Move hands at 60 Hz, both Wiimote IMUs at
// 100 Hz, the Kinect skeleton at 30 Hz, truth and poses at 100 Hz with the full humanoid qpos. The
// session is synthetic and seeded, so every run writes the same bytes. items_per_second is rows
// per CPU second over all streams; bytes_per_second counts the files' bytes. The CSV number
// benchmarks time the shortest round-trip formatting and the parsing of one field.
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <benchmark/benchmark.h>

#include "recon/contract/csv.h"
#include "recon/body/humanoid.h"
#include "recon/contract/samples.h"
#include "recon/contract/session.h"
#include "sim/sensor_config.h"
#include "sim/sensor_models.h"

namespace forcecap {
namespace {

constexpr double kDurationS = 60.0;
constexpr double kTwoPi = 6.283185307179586;

Session make_session(std::uint64_t seed) {
  const Humanoid humanoid = make_humanoid(Subject{});
  Session s;
  s.meta.subject = humanoid.subject;
  s.meta.boards = {{{0.0, 0.17, kTwoPi / 4}, {0.0, -0.17, -kTwoPi / 4}}};
  s.meta.devices = {"boards", "hands", "imu", "skeleton"};
  s.meta.scenario = "bench_session";
  s.meta.seed = seed;
  s.meta.qpos_names = qpos_names(humanoid);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const auto jitter = [&](double sd) {
    return Eigen::Vector3d(sd * noise(rng), sd * noise(rng), sd * noise(rng));
  };

  // boards: ideal loads of a 70 kg subject shifting weight, sampled at 1 kHz by the board model
  const double weight = humanoid.subject.mass * 9.81;
  const BoardNoiseConfig cfg;
  BoardSampler left(cfg, 0, derive_seed(seed, 1));
  BoardSampler right(cfg, 1, derive_seed(seed, 2));
  std::vector<BoardSample> lb, rb;
  for (int k = 1; k <= static_cast<int>(kDurationS * 1000); ++k) {
    const double t = 1e-3 * k;
    const double share = 0.5 + 0.2 * std::sin(kTwoPi * 0.25 * t);
    const double fore = 0.05 * std::sin(kTwoPi * 0.2 * t);
    const auto corners = [&](double total) {
      return std::array<double, kNumCorners>{total * (0.25 + fore), total * (0.25 - fore),
                                             total * (0.25 + fore), total * (0.25 - fore)};
    };
    left.observe(t, corners(weight * share), &lb);
    right.observe(t, corners(weight * (1 - share)), &rb);
  }
  left.finish(&lb);
  right.finish(&rb);
  std::size_t i = 0, j = 0;
  while (i < lb.size() || j < rb.size()) {
    if (j == rb.size() || (i < lb.size() && lb[i].t <= rb[j].t)) {
      s.boards.push_back(lb[i++]);
    } else {
      s.boards.push_back(rb[j++]);
    }
  }

  // hands, IMU, skeleton: smooth motion with sensor-sized noise
  for (int k = 1; k <= static_cast<int>(kDurationS * 60); ++k) {
    HandSample h;
    h.t = k / 60.0;
    const double swing = 0.2 * std::sin(kTwoPi * 0.8 * h.t);
    h.left = Eigen::Vector3d(swing, 0.25, 0.9) + jitter(0.002);
    h.right = Eigen::Vector3d(-swing, -0.25, 0.9) + jitter(0.002);
    s.hands.push_back(h);
  }
  for (int k = 1; k <= static_cast<int>(kDurationS * 100); ++k) {
    for (int hand = 0; hand < 2; ++hand) {
      ImuSample m;
      m.t = k / 100.0;
      m.hand = hand;
      m.accel = Eigen::Vector3d(9.81, 0, 0) + jitter(0.05);
      m.gyro = Eigen::Vector3d(0, 2.0 * std::cos(kTwoPi * 0.8 * m.t), 0) + jitter(0.005);
      s.imu.push_back(m);
    }
  }
  for (int k = 1; k <= static_cast<int>(kDurationS * 30); ++k) {
    SkeletonSample sk;
    sk.t = k / 30.0;
    for (int joint = 0; joint < kNumSkeletonJoints; ++joint) {
      sk.pos[joint] = Eigen::Vector3d(0.0, 0.1 * (joint % 3 - 1), 0.1 * joint) + jitter(0.02);
      sk.confidence[joint] = 0.9;
    }
    s.skeleton.push_back(sk);
  }

  // truth and poses at 100 Hz: every hinge moving
  const int nq = static_cast<int>(s.meta.qpos_names.size());
  for (int k = 0; k < static_cast<int>(kDurationS * 100); ++k) {
    TruthRecord r;
    r.t = k / 100.0;
    r.qpos = Eigen::VectorXd::Zero(nq);
    r.qpos[2] = humanoid.standing_root_height;
    r.qpos[3] = 1.0;
    for (int q = 7; q < nq; ++q) r.qpos[q] = 0.3 * std::sin(kTwoPi * 0.3 * r.t + q);
    r.com = Eigen::Vector3d(0.01 * std::sin(kTwoPi * 0.2 * r.t), 0.0, 0.95);
    r.p = jitter(1.0);
    r.l = jitter(1.0);
    const std::size_t hand_row =
        std::min(static_cast<std::size_t>(k) * 60 / 100, s.hands.size() - 1);
    r.lhand = s.hands[hand_row].left;
    r.rhand = s.hands[hand_row].right;
    r.lfoot = Eigen::Vector3d(0, 0.1, 0.053);
    r.rfoot = Eigen::Vector3d(0, -0.1, 0.053);
    r.lgrf = Eigen::Vector3d(0, 0, weight / 2);
    r.rgrf = Eigen::Vector3d(0, 0, weight / 2);
    r.lcontact = r.rcontact = true;
    s.truth.push_back(r);
    PoseRecord p;
    p.t = r.t;
    p.qpos = r.qpos;
    p.com = r.com;
    p.p = r.p;
    p.l = r.l;
    p.lfoot = r.lfoot;
    p.rfoot = r.rfoot;
    p.lcontact = p.rcontact = true;
    s.poses.push_back(p);
  }
  return s;
}

const Session& session() {
  static const Session s = make_session(17);
  return s;
}

std::int64_t rows(const Session& s) {
  return static_cast<std::int64_t>(s.boards.size() + s.hands.size() + s.imu.size() +
                                   s.skeleton.size() + s.truth.size() + s.poses.size());
}

std::int64_t directory_bytes(const std::filesystem::path& dir) {
  std::int64_t bytes = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    bytes += static_cast<std::int64_t>(entry.file_size());
  }
  return bytes;
}

std::filesystem::path scratch_dir() {
  return std::filesystem::temp_directory_path() /
         ("forcecap_session_bench_" + std::to_string(static_cast<long>(getpid())));
}

void BM_WriteSession(benchmark::State& state) {
  const Session& s = session();
  const std::filesystem::path dir = scratch_dir();
  for (auto _ : state) write_session(dir, s);
  state.SetItemsProcessed(state.iterations() * rows(s));
  state.SetBytesProcessed(state.iterations() * directory_bytes(dir));
  state.counters["rows"] = static_cast<double>(rows(s));
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_WriteSession)->Unit(benchmark::kMillisecond);

void BM_ReadSession(benchmark::State& state) {
  const Session& s = session();
  const std::filesystem::path dir = scratch_dir();
  write_session(dir, s);
  for (auto _ : state) {
    Session read = read_session(dir);
    benchmark::DoNotOptimize(read.boards.data());
  }
  state.SetItemsProcessed(state.iterations() * rows(s));
  state.SetBytesProcessed(state.iterations() * directory_bytes(dir));
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_ReadSession)->Unit(benchmark::kMillisecond);

// one stream formatted and parsed in memory, without the disk
void BM_FormatBoardsCsv(benchmark::State& state) {
  const Session& s = session();
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string text = format_boards_csv(s.boards, "boards.csv");
    bytes = text.size();
    benchmark::DoNotOptimize(text.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.boards.size()));
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(bytes));
}
BENCHMARK(BM_FormatBoardsCsv)->Unit(benchmark::kMillisecond);

void BM_ParseBoardsCsv(benchmark::State& state) {
  const Session& s = session();
  const std::string text = format_boards_csv(s.boards, "boards.csv");
  for (auto _ : state) {
    std::vector<BoardSample> parsed = parse_boards_csv(text, "boards.csv", nullptr);
    benchmark::DoNotOptimize(parsed.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.boards.size()));
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(text.size()));
}
BENCHMARK(BM_ParseBoardsCsv)->Unit(benchmark::kMillisecond);

void BM_FormatTruthCsv(benchmark::State& state) {
  const Session& s = session();
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string text = format_truth_csv(s.truth, s.meta.qpos_names, "truth.csv");
    bytes = text.size();
    benchmark::DoNotOptimize(text.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.truth.size()));
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(bytes));
}
BENCHMARK(BM_FormatTruthCsv)->Unit(benchmark::kMillisecond);

void BM_ParseTruthCsv(benchmark::State& state) {
  const Session& s = session();
  const std::string text = format_truth_csv(s.truth, s.meta.qpos_names, "truth.csv");
  for (auto _ : state) {
    std::vector<TruthRecord> parsed = parse_truth_csv(text, "truth.csv", s.meta.qpos_names);
    benchmark::DoNotOptimize(parsed.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.truth.size()));
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(text.size()));
}
BENCHMARK(BM_ParseTruthCsv)->Unit(benchmark::kMillisecond);

// the numbers of the session's board and truth rows, as they are written
std::vector<double> session_numbers() {
  const Session& s = session();
  std::vector<double> v;
  for (const BoardSample& b : s.boards) {
    v.push_back(b.t);
    for (const double load : b.load) v.push_back(load);
  }
  for (const TruthRecord& r : s.truth) {
    for (Eigen::Index q = 0; q < r.qpos.size(); ++q) v.push_back(r.qpos[q]);
  }
  return v;
}

void BM_AppendDouble(benchmark::State& state) {
  const std::vector<double> numbers = session_numbers();
  std::string out;
  out.reserve(32 * 1024);
  std::size_t i = 0;
  for (auto _ : state) {
    if (out.size() > 30 * 1024) out.clear();
    append_double(out, numbers[i]);
    out.push_back(',');
    i = i + 1 == numbers.size() ? 0 : i + 1;
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["ns_per_number"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * 1e-9,
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_AppendDouble);

void BM_CsvReadNumber(benchmark::State& state) {
  const std::vector<double> numbers = session_numbers();
  // one column of the same numbers, read field by field
  std::string text = "x\n";
  for (const double v : numbers) {
    append_double(text, v);
    text.push_back('\n');
  }
  double sum = 0;
  std::int64_t read = 0;
  for (auto _ : state) {
    CsvReader reader(text, "numbers.csv", {"x"});
    while (reader.next()) sum += reader.number(0);
    read += static_cast<std::int64_t>(numbers.size());
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(read);
  state.counters["ns_per_number"] = benchmark::Counter(
      static_cast<double>(read) * 1e-9, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_CsvReadNumber)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace forcecap
