#include "recon/contract/session.h"

#include <algorithm>
#include <array>
#include <optional>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <sstream>

#include "recon/contract/session_csv.h"

namespace forcecap {

namespace fs = std::filesystem;
using namespace session_detail;

namespace {

// ---------------------------------------------------------------------------------------------
// files

std::string read_file(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw SessionError(path.string(), 0, "not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SessionError(path.string(), 0, std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw SessionError(path.string(), 0, "read failed");
  return text.str();
}

void write_file(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) {
    throw SessionError(path.string(), 0, std::string("cannot open for writing: ") +
                                             std::strerror(errno));
  }
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.close();
  if (!out) throw SessionError(path.string(), 0, "write failed");
}

void write_meta_file(const fs::path& dir, const SessionMeta& meta) {
  replace_file(dir / kMetaFile, format_session_json(meta));
}

void make_dir(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw SessionError(dir.string(), 0, "cannot create session directory: " + ec.message());
  }
}

// Removes a stream file left from an earlier session in the same directory.
void remove_stale(const fs::path& path) {
  std::error_code ec;
  fs::remove(path, ec);
  if (ec) throw SessionError(path.string(), 0, "cannot remove stale file: " + ec.message());
}

bool listed(const SessionMeta& meta, Stream stream) {
  if (stream >= kTruth) return false;
  return std::find(meta.devices.begin(), meta.devices.end(), kDeviceNames[stream]) !=
         meta.devices.end();
}

}  // namespace

// one file is a set of one: the same temporary, rename and clean-up
void replace_file(const fs::path& path, const std::string& text) { replace_files({{path, text}}); }

void replace_files(const std::vector<std::pair<fs::path, std::string>>& files) {
  std::vector<fs::path> written;
  auto remove_written = [&written] {
    std::error_code ignored;
    for (const fs::path& tmp : written) fs::remove(tmp, ignored);
  };
  for (const auto& [path, text] : files) {
    const fs::path tmp = path.string() + ".tmp";
    try {
      write_file(tmp, text);
    } catch (const SessionError&) {
      std::error_code ignored;
      fs::remove(tmp, ignored);
      remove_written();
      throw;
    }
    written.push_back(tmp);
  }
  for (std::size_t i = 0; i < files.size(); ++i) {
    std::error_code ec;
    fs::rename(written[i], files[i].first, ec);
    if (ec) {
      // the temporaries not yet renamed go; the files renamed before stay replaced (a rename
      // needs no space, so this takes a permission change or a removed directory mid-way)
      std::error_code ignored;
      for (std::size_t j = i; j < written.size(); ++j) fs::remove(written[j], ignored);
      throw SessionError(files[i].first.string(), 0, "cannot replace: " + ec.message());
    }
  }
}

// ---------------------------------------------------------------------------------------------
// whole sessions

void write_session(const fs::path& dir, const Session& session) {
  const SessionMeta& meta = session.meta;
  const std::vector<std::string>& q = meta.qpos_names;
  // every file formatted (and so checked) before any is touched
  const std::string meta_text = format_session_json(meta);
  std::array<std::optional<std::string>, kNumStreams> texts;
  auto format = [&](Stream stream, bool non_empty, auto&& format_stream) {
    const std::string path = (dir / kStreamFiles[stream]).string();
    if (non_empty || listed(meta, stream)) texts[stream] = format_stream(path);
  };
  format(kBoards, !session.boards.empty(),
         [&](const std::string& p) { return format_boards_csv(session.boards, p); });
  format(kHands, !session.hands.empty(),
         [&](const std::string& p) { return format_hands_csv(session.hands, p); });
  format(kImu, !session.imu.empty(),
         [&](const std::string& p) { return format_imu_csv(session.imu, p); });
  format(kSkeleton, !session.skeleton.empty(),
         [&](const std::string& p) { return format_skeleton_csv(session.skeleton, p); });
  format(kTruth, !session.truth.empty(),
         [&](const std::string& p) { return format_truth_csv(session.truth, q, p); });
  format(kPoses, !session.poses.empty(),
         [&](const std::string& p) { return format_poses_csv(session.poses, q, p); });

  make_dir(dir);
  // a stream's file is written when it has data or is a listed device; every file is written
  // beside its place before any is renamed in, so a failed write (a full disk) changes nothing
  std::vector<std::pair<fs::path, std::string>> files = {{dir / kMetaFile, meta_text}};
  for (int i = 0; i < kNumStreams; ++i) {
    if (texts[i]) files.emplace_back(dir / kStreamFiles[i], *texts[i]);
  }
  replace_files(files);
  for (int i = 0; i < kNumStreams; ++i) {
    if (!texts[i]) remove_stale(dir / kStreamFiles[i]);
  }
}

Session read_session(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw SessionError(dir.string(), 0, "session directory does not exist");
  if (!fs::is_directory(dir, ec)) throw SessionError(dir.string(), 0, "not a directory");

  Session s;
  const fs::path meta_path = dir / kMetaFile;
  if (!fs::exists(meta_path, ec)) {
    throw SessionError(meta_path.string(), 0, "missing: every session directory has session.json");
  }
  s.meta = parse_session_json(read_file(meta_path), meta_path.string());

  // absent files are empty streams unless session.json lists the device
  auto load = [&](Stream stream, auto& out, auto&& parse) {
    const fs::path path = dir / kStreamFiles[stream];
    if (!fs::exists(path, ec)) {
      if (listed(s.meta, stream)) {
        throw SessionError(path.string(), 0,
                           std::string("missing: session.json lists device '") +
                               kDeviceNames[stream] + "'");
      }
      return;
    }
    if (stream == kPoses && fs::is_regular_file(path, ec) && fs::file_size(path, ec) == 0 && !ec) {
      s.warnings.push_back({path.string(), 0,
                            "empty file ignored: an earlier run stopped before writing it; the next "
                            "reconstruct replaces it"});
      return;
    }
    out = parse(read_file(path), path.string());
  };
  std::vector<SessionWarning>* w = &s.warnings;
  const std::vector<std::string>& q = s.meta.qpos_names;
  load(kBoards, s.boards,
       [&](const std::string& t, const std::string& p) { return parse_boards_csv(t, p, w); });
  load(kHands, s.hands,
       [&](const std::string& t, const std::string& p) { return parse_hands_csv(t, p, w); });
  load(kImu, s.imu,
       [&](const std::string& t, const std::string& p) { return parse_imu_csv(t, p, w); });
  load(kSkeleton, s.skeleton,
       [&](const std::string& t, const std::string& p) { return parse_skeleton_csv(t, p, w); });
  load(kTruth, s.truth,
       [&](const std::string& t, const std::string& p) { return parse_truth_csv(t, p, q, w); });
  load(kPoses, s.poses,
       [&](const std::string& t, const std::string& p) { return parse_poses_csv(t, p, q, w); });
  return s;
}

// ---------------------------------------------------------------------------------------------
// recorder

namespace {

constexpr double kFlushInterval = 1.0;  // s, of sample time or of wall-clock time

// One open stream file of a recorder: rows go to the writer's buffer and reach the file on flush.
struct RecorderStream {
  RecorderStream(Stream stream, const fs::path& path, const std::vector<std::string>& qpos_names)
      : path(path),
        csv(columns_of(stream, qpos_names)),
        check(row_check(stream, path.string(), qpos_names.size())) {}

  fs::path path;
  std::ofstream out;
  CsvWriter csv;
  RowCheck check;
  int line = 1;
  bool any_row = false;
  double last_t = 0;   // time of the last row added
  double flush_t = 0;  // time of the last row when the stream was last flushed (or the first row)
};

}  // namespace

struct SessionRecorder::Impl {
  fs::path dir;
  std::vector<std::string> qpos_names;
  std::array<std::unique_ptr<RecorderStream>, kNumStreams> streams;
  std::chrono::steady_clock::time_point last_flush_wall;

  RecorderStream& open(Stream stream) {
    auto& slot = streams[static_cast<std::size_t>(stream)];
    if (!slot) {
      slot = std::make_unique<RecorderStream>(stream, dir / kStreamFiles[stream], qpos_names);
      slot->out.open(slot->path, std::ios::binary | std::ios::trunc);
      if (!slot->out) {
        throw SessionError(slot->path.string(), 0,
                           std::string("cannot open for writing: ") + std::strerror(errno));
      }
      write_out(*slot);
    }
    return *slot;
  }

  void write_out(RecorderStream& s) {
    const std::string rows = s.csv.take();
    s.out.write(rows.data(), static_cast<std::streamsize>(rows.size()));
    s.out.flush();
    if (!s.out) throw SessionError(s.path.string(), 0, "write failed");
    s.flush_t = s.last_t;
  }

  void flush_all() {
    for (auto& s : streams) {
      if (s) write_out(*s);
    }
    last_flush_wall = std::chrono::steady_clock::now();
  }

  template <typename T>
  void add(Stream stream, const T& sample) {
    RecorderStream& s = open(stream);
    s.check.check(sample.t, key_of(sample), s.line + 1, qpos_size_of(sample));
    put_row(s.csv, sample);
    ++s.line;
    if (!s.any_row) s.flush_t = s.last_t = sample.t;
    s.any_row = true;
    s.last_t = std::max(s.last_t, sample.t);
    // flush when this stream's sample time or the wall clock has moved on a second
    const bool sample_due = s.last_t - s.flush_t >= kFlushInterval;
    const bool wall_due = std::chrono::steady_clock::now() - last_flush_wall >=
                          std::chrono::duration<double>(kFlushInterval);
    if (sample_due || wall_due) flush_all();
  }
};

SessionRecorder::SessionRecorder(const fs::path& dir, const SessionMeta& meta)
    : impl_(std::make_unique<Impl>()) {
  impl_->dir = dir;
  impl_->qpos_names = meta.qpos_names;
  make_dir(dir);
  write_meta_file(dir, meta);
  // a fresh recording: no stream file of an earlier session may stay behind
  for (int s = 0; s < kNumStreams; ++s) {
    if (listed(meta, static_cast<Stream>(s))) {
      impl_->open(static_cast<Stream>(s));
    } else {
      remove_stale(dir / kStreamFiles[s]);
    }
  }
  impl_->last_flush_wall = std::chrono::steady_clock::now();
}

SessionRecorder::~SessionRecorder() {
  // a recorder dropped without finish() still leaves every row it was given on disk
  try {
    impl_->flush_all();
  } catch (const SessionError&) {
    // a destructor must not throw; the rows already flushed stay readable
  }
}

void SessionRecorder::add(const BoardSample& s) { impl_->add(kBoards, s); }
void SessionRecorder::add(const HandSample& s) { impl_->add(kHands, s); }
void SessionRecorder::add(const ImuSample& s) { impl_->add(kImu, s); }
void SessionRecorder::add(const SkeletonSample& s) { impl_->add(kSkeleton, s); }
void SessionRecorder::add(const TruthRecord& s) { impl_->add(kTruth, s); }
void SessionRecorder::add(const PoseRecord& s) { impl_->add(kPoses, s); }
void SessionRecorder::flush_if_due() {
  if (std::chrono::steady_clock::now() - impl_->last_flush_wall >= std::chrono::duration<double>(kFlushInterval)) {
    impl_->flush_all();
  }
}

void SessionRecorder::write_meta(const SessionMeta& meta) { write_meta_file(impl_->dir, meta); }

void SessionRecorder::finish(const SessionMeta& meta) {
  const bool has_qpos_file = impl_->streams[kTruth] || impl_->streams[kPoses];
  if (has_qpos_file && meta.qpos_names != impl_->qpos_names) {
    throw SessionError((impl_->dir / kMetaFile).string(), 0,
                       "finish: qpos_names differ from the columns already written");
  }
  impl_->qpos_names = meta.qpos_names;
  // every listed device gets its file, even if no sample came
  for (int s = 0; s < kTruth; ++s) {
    if (listed(meta, static_cast<Stream>(s))) impl_->open(static_cast<Stream>(s));
  }
  impl_->flush_all();
  write_meta_file(impl_->dir, meta);
}

}  // namespace forcecap
