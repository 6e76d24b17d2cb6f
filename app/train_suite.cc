#include "app/train_suite.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <unistd.h>

#include "recon/contract/data_paths.h"
#include "recon/learn/training.h"
#include "sim/rig.h"
#include "sim/scenario.h"

namespace forcecap::app {

namespace {

namespace fs = std::filesystem;

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// none when the rig failed as forcecap evaluate counts it (rig_failure: a fall, a foot slid, or a
// Newton residual of 1 % of body weight or more; its truth is not a motion to learn from)
std::optional<Session> usable(Session session, const Scenario& scenario, std::mutex& print) {
  const std::string why = rig_failure(session.meta.physics);
  if (why.empty()) return session;
  std::lock_guard<std::mutex> lock(print);
  std::fprintf(stderr, "forcecap train: %s: skipped, %s\n", scenario.file.c_str(), why.c_str());
  return std::nullopt;
}

// a file's bytes ("" when it cannot be read)
std::string file_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return in ? out.str() : std::string();
}

// FNV-1a, 64 bits, continued over the bytes
std::uint64_t fnv1a(std::uint64_t h, const std::string& bytes) {
  for (const unsigned char c : bytes) h = (h ^ c) * 0x100000001b3ULL;
  return h;
}

// What a cached session was simulated from, kept beside it as kCacheKey: a hash of the bytes of
// the scenario file's text (read before it was parsed) and of the clip and joint map each bvh
// segment names, each after its length, then the files listed (for a reader; the list is not
// compared). An edited scenario (a clip's start, a segment's length) or clip keeps its name and
// seed, so those alone would hand back the old session. The rig's code is not in it.
constexpr const char* kCacheKey = "inputs.txt";

std::string cache_key(const Scenario& scenario, const std::string& text) {
  const auto add = [](std::uint64_t h, const std::string& bytes) {
    return fnv1a(fnv1a(h, std::to_string(bytes.size()) + ":"), bytes);
  };
  std::uint64_t h = add(0xcbf29ce484222325ULL, text);
  std::string files = scenario.file.string() + "\n";
  for (const MotionSegment& seg : scenario.motion) {
    for (const char* key : {"file", "map"}) {
      const auto it = seg.text.find(key);
      if (seg.type != "bvh" || it == seg.text.end()) continue;
      fs::path path;
      try {
        path = resolve_clip_path(scenario.file.parent_path(), it->second);
      } catch (const std::exception&) {
        path = it->second;  // unresolvable: its simulation names the reason
      }
      h = add(h, file_bytes(path));
      files += path.string() + "\n";
    }
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return std::string("fnv1a64 ") + hex + "\n" + files;
}

// the hash line of a key (the list of files after it is not compared)
std::string key_hash(const std::string& key) { return key.substr(0, key.find('\n')); }

// one scenario's session: from the cache when it was simulated from the same inputs (cache_key),
// else simulated
std::optional<Session> session_of(const Scenario& scenario, const std::string& text, const fs::path& cache,
                                  const std::string& head, bool live_progress, std::mutex& print) {
  const fs::path dir = cache.empty() ? fs::path() : cache / scenario.name;
  // the key reads the clip and map files too: only when there is a cache to compare it with
  const std::string key = cache.empty() ? std::string() : cache_key(scenario, text);
  if (!cache.empty() && fs::exists(dir / "session.json") &&
      key_hash(file_bytes(dir / kCacheKey)) == key_hash(key)) {
    Session cached = read_session(dir);
    if (cached.meta.scenario == scenario.name && cached.meta.seed == scenario.seed && !cached.imu.empty()) {
      {
        std::lock_guard<std::mutex> lock(print);
        std::fprintf(stderr, "%s %-28s cached\n", head.c_str(), scenario.name.c_str());
      }
      return usable(std::move(cached), scenario, print);
    }
  }
  const auto start = std::chrono::steady_clock::now();
  SimulateOptions options;
  // the running percentage on a terminal with one job only: a pipe, a log or several jobs get
  // one line per scenario
  if (live_progress) {
    options.progress = [&](double done) {
      std::fprintf(stderr, "\r%s %-28s %5.1f %%", head.c_str(), scenario.name.c_str(), 100 * done);
      std::fflush(stderr);
    };
  }
  Session session;
  try {
    session = simulate_scenario(scenario, options);
  } catch (const std::exception& e) {
    throw std::runtime_error(scenario.file.string() + ": the simulation failed: " + e.what());
  }
  {
    std::lock_guard<std::mutex> lock(print);
    if (live_progress) std::fprintf(stderr, "\r");
    // a run the rig repeated at a finer step says so (SessionMeta::notes)
    std::fprintf(stderr, "%s %-28s simulated in %.0f s%s%s%s\n", head.c_str(), scenario.name.c_str(),
                 seconds_since(start), session.meta.notes.empty() ? "" : " (", session.meta.notes.c_str(),
                 session.meta.notes.empty() ? "" : ")");
  }
  if (!cache.empty()) {
    // the key goes last: a write cut short leaves a session without it, simulated again next time
    fs::remove(dir / kCacheKey);
    write_session(dir, session);
    std::ofstream(dir / kCacheKey, std::ios::binary) << key;
  }
  return usable(std::move(session), scenario, print);
}

}  // namespace

std::vector<fs::path> default_training_suites() {
  return {data_dir() / "scenarios" / "train", data_dir() / "scenarios" / "real" / "train"};
}

std::vector<Session> training_sessions(const std::vector<fs::path>& files, const fs::path& cache, int jobs,
                                       const std::string& progress_label) {
  std::vector<std::optional<Session>> found(files.size());
  std::vector<std::string> errors(files.size());
  std::atomic<std::size_t> next{0};
  std::mutex print;
  const int threads_n = std::max(1, std::min<int>(jobs, static_cast<int>(files.size())));
  const bool live = threads_n == 1 && isatty(fileno(stderr)) != 0;
  auto worker = [&]() {
    for (std::size_t i = next++; i < files.size(); i = next++) {
      try {
        // the scenario as written, observed by the Wiimote IMUs too (its own noise settings)
        const std::string text = file_bytes(files[i]);  // before the parse, for the cache's key
        // the text the key hashes is the text parsed (an unreadable file: load_scenario's error)
        Scenario scenario = text.empty() ? load_scenario(files[i]) : parse_scenario(text, files[i]);
        scenario.sensors.imu.enabled = true;
        const std::string head = (progress_label.empty() ? "" : progress_label + " ") + "[" +
                                 std::to_string(i + 1) + "/" + std::to_string(files.size()) + "]";
        found[i] = session_of(scenario, text, cache, head, live, print);
      } catch (const ScenarioError& e) {
        errors[i] = e.file() + ":" + std::to_string(e.line()) + ": " + e.reason();
      } catch (const SessionError& e) {
        errors[i] = e.file() + ":" + std::to_string(e.line()) + ": " + e.reason();
      } catch (const std::exception& e) {
        errors[i] = e.what();
      }
    }
  };
  std::vector<std::thread> threads;
  for (int j = 0; j < threads_n; ++j) threads.emplace_back(worker);
  for (auto& t : threads) t.join();
  std::vector<Session> sessions;
  for (std::size_t i = 0; i < files.size(); ++i) {
    if (!errors[i].empty()) throw std::runtime_error(errors[i]);
    if (found[i]) sessions.push_back(std::move(*found[i]));
  }
  return sessions;
}

void train_and_write(const std::vector<Session>& sessions, const fs::path& out_dir,
                     const std::function<void(const std::string&)>& log) {
  if (sessions.empty()) throw std::runtime_error("no usable training session");
  const TrainingOptions options;
  const TrainingSet set = build_training_set(sessions, options);
  const TrainedSet trained = train_models(set, options, log);
  write_trained_models(trained, out_dir);
}

std::string cross_validation_group(const fs::path& file) {
  const std::string stem = file.stem().string();
  const auto underscore = stem.find_last_of('_');
  if (underscore == std::string::npos || underscore + 1 == stem.size()) return stem;
  const bool take = std::all_of(stem.begin() + static_cast<long>(underscore) + 1, stem.end(),
                                [](char c) { return c >= '0' && c <= '9'; });
  return take ? stem.substr(0, underscore) : stem;
}

std::array<std::vector<fs::path>, 2> cross_validation_halves(const std::vector<std::vector<fs::path>>& suites) {
  std::array<std::vector<fs::path>, 2> halves;
  for (const auto& suite : suites) {
    std::map<std::string, std::vector<fs::path>> groups;  // sorted by name
    for (const fs::path& f : suite) groups[cross_validation_group(f)].push_back(f);
    std::size_t g = 0;
    for (auto& [name, files] : groups) {
      std::sort(files.begin(), files.end());
      auto& half = halves[g++ % 2];
      half.insert(half.end(), files.begin(), files.end());
    }
  }
  return halves;
}

}  // namespace forcecap::app
