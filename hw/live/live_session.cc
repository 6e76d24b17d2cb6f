// The live session (hw/live/live_session.h): device threads, the recorder thread, the pipeline
// consumer on the calling thread.
#include "hw/live/live_session.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <optional>
#include <thread>
#include <type_traits>

#include <nlohmann/json.hpp>

#include "hw/live/pose_stream.h"
#include "hw/live/replay_source.h"
#include "hw/live/spsc_queue.h"
#include "hw/live/status_line.h"
#include "recon/framer.h"

namespace forcecap {

namespace {

using std::chrono::steady_clock;

// a source's state, written by its thread (release) after the samples it concerns were pushed,
// read by the consumers (acquire) before they drain the queues
enum SourceState : int { kRunning = 0, kDisconnected = 1, kEnded = 2 };

struct SourceSlot {
  SourceSlot(std::unique_ptr<SampleSource> s, std::size_t capacity)
      : source(std::move(s)), name(source->name()), pipeline(capacity), recorder(capacity) {}
  std::unique_ptr<SampleSource> source;
  std::string name;
  SpscQueue<LiveSample> pipeline;  // may drop (counted) when the pipeline falls behind
  SpscQueue<LiveSample> recorder;  // never drops: the device thread waits for room
  std::atomic<int> state{kRunning};
  std::atomic<long> emitted{0};
  std::atomic<long> queue_dropped{0};
  // the source's status and events, copied by its own thread (a SampleSource is used by one
  // thread only); read by the consumer for the status line and the notes
  std::mutex mutex;
  SourceStatus status;
  std::vector<std::string> events;
  std::string error;
};

// the user's stop, or the consumer's when it failed
bool stopping(const LiveOptions& o, const std::atomic<bool>& abort) {
  return abort.load(std::memory_order_relaxed) ||
         (o.stop != nullptr && o.stop->load(std::memory_order_relaxed));
}

std::string at_time(const char* what, double t) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s at %.3f s", what, t);
  return buf;
}

// one device thread: read, push every sample to both queues, note disconnects and reconnects
// (`lossless`: a fast replay, where nothing waits on the clock, waits for the pipeline's queue too
// instead of dropping: the poses are then the direct path's whatever the recording's length)
void device_loop(SourceSlot& slot, const LiveOptions& o, const std::atomic<bool>& abort, bool lossless) {
  std::vector<LiveSample> buf;
  bool connected = true;
  double last_t = std::numeric_limits<double>::quiet_NaN();
  while (!stopping(o, abort)) {
    buf.clear();
    ReadResult r = ReadResult::kEnded;
    try {
      r = slot.source->read(buf, o.read_timeout_s);
    } catch (const std::exception& e) {
      const std::lock_guard<std::mutex> lock(slot.mutex);
      slot.error = e.what();
    }
    if (!buf.empty() && !connected) {
      connected = true;
      const std::lock_guard<std::mutex> lock(slot.mutex);
      slot.events.push_back(slot.name + " " + at_time("reconnected", sample_time(buf.front())));
    }
    for (const LiveSample& s : buf) {
      // the recording must get every sample: wait for the recorder, which only writes files
      while (!slot.recorder.try_push(s)) std::this_thread::sleep_for(std::chrono::microseconds(200));
      bool pushed = slot.pipeline.try_push(s);
      while (!pushed && lossless && !stopping(o, abort)) {
        std::this_thread::sleep_for(std::chrono::microseconds(200));
        pushed = slot.pipeline.try_push(s);
      }
      if (!pushed) slot.queue_dropped.fetch_add(1, std::memory_order_relaxed);
      slot.emitted.fetch_add(1, std::memory_order_relaxed);
    }
    if (!buf.empty()) {
      last_t = sample_time(buf.back());
      slot.state.store(kRunning, std::memory_order_release);
    }
    {
      const std::lock_guard<std::mutex> lock(slot.mutex);
      slot.status = slot.source->status();
      for (std::string& n : slot.source->take_notes()) slot.events.push_back(std::move(n));
      if (r == ReadResult::kDisconnected && connected) {
        slot.events.push_back(slot.name + " " + at_time("disconnected", last_t));
      }
    }
    if (r == ReadResult::kDisconnected) {
      if (connected) slot.state.store(kDisconnected, std::memory_order_release);
      connected = false;
      // the source retries its device on the next read; do not spin when it returns at once
      std::this_thread::sleep_for(std::chrono::duration<double>(o.read_timeout_s));
    }
    if (r == ReadResult::kEnded) break;
  }
  slot.state.store(kEnded, std::memory_order_release);
}

// drains source i's queue into `merge` (anything with push(int, sample) and frontiers());
// returns whether it had anything and whether the source has ended
template <class Merge>
bool drain(SourceSlot& slot, SpscQueue<LiveSample>& queue, int i, Merge& merge, bool* ended) {
  // the state first: every sample pushed before an end or a disconnect is then in the queue
  const int state = slot.state.load(std::memory_order_acquire);
  bool got = false;
  LiveSample s;
  while (queue.try_pop(&s)) {
    std::visit([&](const auto& v) { merge.push(i, v); }, s);
    got = true;
  }
  merge.set_idle(i, state != kRunning);
  *ended = state == kEnded;
  return got;
}

// the recorder thread's state and loop
struct RecorderRun {
  SessionRecorder* recorder = nullptr;
  SessionMeta meta;          // the recording's session.json as started
  std::size_t notes = 0;     // the sources' events in session.json so far
  long recorded = 0, unrecordable = 0;
  std::string first_unrecordable;
  std::string error;  // a write failure: the rest is drained and not written
};

// a MergedStreams with the Framer's push / set_idle interface
struct RecorderMerge {
  explicit RecorderMerge(int n) : merged(n) {}
  template <class S>
  void push(int i, const S& s) {
    merged.push(i, s);
  }
  void set_idle(int i, bool idle) { merged.frontiers().set_idle(i, idle); }
  MergedStreams merged;
};

// the sources' events (a disconnect, a reconnect, a board's button press) into session.json as they
// come, not only at the end: a recorder killed later keeps them (finish writes them all again,
// with the end's own notes). Each pass counts the events under the locks and copies them only when
// there are new ones (rare: a note per disconnect or button press)
void write_new_notes(std::vector<std::unique_ptr<SourceSlot>>& slots, RecorderRun* run) {
  std::size_t count = 0;
  for (auto& slot : slots) {
    const std::lock_guard<std::mutex> lock(slot->mutex);
    count += slot->events.size();
  }
  if (count <= run->notes) return;
  std::vector<std::string> events;
  for (auto& slot : slots) {
    const std::lock_guard<std::mutex> lock(slot->mutex);
    events.insert(events.end(), slot->events.begin(), slot->events.end());
  }
  SessionMeta meta = run->meta;
  meta.warnings.insert(meta.warnings.end(), events.begin(), events.end());
  run->recorder->write_meta(meta);
  run->notes = events.size();
}

void recorder_loop(std::vector<std::unique_ptr<SourceSlot>>& slots, const LiveOptions& o,
                   const LiveClock& clock, RecorderRun* run) {
  RecorderMerge merge(static_cast<int>(slots.size()));
  auto write = [&](const auto& s) {
    if (!run->error.empty()) return;
    try {
      run->recorder->add(s);
      ++run->recorded;
    } catch (const SessionError& e) {
      // a row the format cannot hold (a non-finite or backwards time) is counted; a write
      // failure stops the recording (the files keep what was flushed)
      if (e.line() > 0) {
        if (run->unrecordable++ == 0) run->first_unrecordable = e.what();
      } else {
        run->error = e.what();
        std::fprintf(stderr, "live: the recording stopped: %s (the reconstruction goes on)\n", e.what());
      }
    } catch (const std::exception& e) {
      run->error = e.what();
      std::fprintf(stderr, "live: the recording stopped: %s (the reconstruction goes on)\n", e.what());
    }
  };
  for (;;) {
    bool all_ended = true, got = false;
    for (std::size_t i = 0; i < slots.size(); ++i) {
      bool ended = false;
      got |= drain(*slots[i], slots[i]->recorder, static_cast<int>(i), merge, &ended);
      all_ended &= ended;
    }
    if (!clock.fast()) merge.merged.frontiers().set_known_until(clock.now() - o.settle_s);
    merge.merged.release(write);
    if (run->error.empty()) {
      try {
        run->recorder->flush_if_due();
        write_new_notes(slots, run);
      } catch (const std::exception& e) {
        run->error = e.what();
        std::fprintf(stderr, "live: the recording stopped: %s (the reconstruction goes on)\n", e.what());
      }
    }
    if (all_ended) break;
    if (!got) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

// the Framer fed by drain(), keeping the span of the samples' times for the status line and
// handing the board samples to LiveOptions::on_board
struct FramerFeed {
  FramerFeed(Framer& f, const std::function<void(const BoardSample&)>& board) : framer(f), on_board(board) {}
  template <class S>
  void push(int i, const S& s) {
    if (std::isfinite(s.t)) first = std::min(first, s.t), latest = std::max(latest, s.t);
    if constexpr (std::is_same_v<S, BoardSample>) {
      if (on_board) on_board(s);
    }
    framer.push(i, s);
  }
  void set_idle(int i, bool idle) { framer.set_idle(i, idle); }
  Framer& framer;
  const std::function<void(const BoardSample&)>& on_board;
  double first = std::numeric_limits<double>::infinity();
  double latest = -std::numeric_limits<double>::infinity();
};

bool has_calibration_json(const std::string& text) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  return !j.is_discarded() && j.is_object() && !j.empty();
}

// the pipeline consumer: calibration, then frames
class Consumer {
 public:
  Consumer(std::vector<std::unique_ptr<SourceSlot>>& slots, const TrainedModels& models,
           const LiveOptions& o, const LiveClock& clock, LiveResult* result)
      : slots_(slots), models_(models), o_(o), clock_(clock), result_(result),
        framer_(o.reconstruct.pipeline.rate_hz, static_cast<int>(slots.size())), feed_(framer_, o.on_board) {
    if (o.udp_port > 0) udp_.emplace(o.udp_port);
  }

  void run();
  long udp_sent() const { return udp_ ? udp_->sent() : 0; }
  long udp_failed() const { return udp_ ? udp_->failed() : 0; }

 private:
  void try_calibrate(bool all_ended);
  void step_frames();
  void status(bool final);

  std::vector<std::unique_ptr<SourceSlot>>& slots_;
  const TrainedModels& models_;
  const LiveOptions& o_;
  const LiveClock& clock_;
  LiveResult* result_;
  Framer framer_;
  FramerFeed feed_;
  std::optional<PoseUdpSender> udp_;
  std::optional<PipelineModel> model_;
  std::unique_ptr<Pipeline> pipeline_;
  bool caught_up_ = false;         // the backlog after the calibration is framed
  double next_try_ = -std::numeric_limits<double>::infinity();
  long frames_ = 0;
  std::uint32_t last_flags_ = 0;
  steady_clock::time_point last_status_ = steady_clock::now();
  std::vector<long> last_emitted_;
  bool status_shown_ = false;
};

void Consumer::run() {
  last_emitted_.assign(slots_.size(), 0);
  for (;;) {
    bool all_ended = true, got = false;
    for (std::size_t i = 0; i < slots_.size(); ++i) {
      bool ended = false;
      got |= drain(*slots_[i], slots_[i]->pipeline, static_cast<int>(i), feed_, &ended);
      all_ended &= ended;
    }
    if (!clock_.fast()) framer_.set_known_until(clock_.now() - o_.settle_s);
    if (!pipeline_) try_calibrate(all_ended);
    if (pipeline_) step_frames();
    status(false);
    if (all_ended && (!pipeline_ || framer_.finished())) break;
    if (!got) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  status(true);
  if (!pipeline_) {
    throw ReconstructError("live session: no calibration found before the sources ended (" +
                           std::string(o_.calibrate == LiveOptions::Calibrate::kDetect
                                           ? "nobody stood still on the boards for a second"
                                           : "the board data does not reach the end of the session's calibration period") +
                           ")");
  }
}

void Consumer::try_calibrate(bool all_ended) {
  const std::deque<BoardSample>& pending = framer_.pending_boards();
  double t0 = std::numeric_limits<double>::infinity(), latest = -t0;
  for (const BoardSample& s : pending) {
    if (!std::isfinite(s.t)) continue;
    t0 = std::min(t0, s.t);
    latest = std::max(latest, s.t);
  }
  if (!std::isfinite(t0)) return;
  // a try every quarter second of board data, and once at the end
  if (!all_ended && latest < next_try_) return;
  next_try_ = latest + 0.25;
  Session session;
  session.meta = result_->meta;
  session.boards.assign(pending.begin(), pending.end());
  const ReconstructOptions& ro = o_.reconstruct;
  if (o_.calibrate == LiveOptions::Calibrate::kSessionPeriod) {
    // the session's period: ready once the board data passes its end (calibrate_session then
    // sees the same samples as on the whole session)
    const SessionMeta& m = session.meta;
    const bool own_json = ro.use_session_calibration && has_calibration_json(m.calibration_json);
    const double end = m.calibration_end_s ? *m.calibration_end_s : t0 + ro.calibration_end_s;
    if (!own_json && !all_ended && !(latest > end + 0.05)) return;
  } else {
    CalibrationWindow w;
    try {
      w = detect_calibration(session.boards, session.meta.board_present, o_.detect);
    } catch (const std::runtime_error& e) {
      if (all_ended) {
        throw ReconstructError(std::string("live session: no calibration found in the board data: ") + e.what() +
                               " (for a recording: forcecap import it with --calibration, then replay the session)");
      }
      return;
    }
    // the window settles when the data runs on past it
    if (!all_ended && latest < w.end_s + o_.settle_window_s) return;
    result_->meta.calibration_start_s = w.start_s;
    result_->meta.calibration_end_s = w.end_s;
    session.meta = result_->meta;
  }
  result_->calibration = calibrate_session(session, ro);
  SessionModelInputs in = session_model_inputs(result_->meta, result_->calibration, ro.pipeline);
  for (std::string& w : in.warnings) result_->notes.push_back(std::move(w));
  model_.emplace(in.subject, result_->calibration, models_.com_nets, models_.pose_space, models_.arm_nets,
                 in.pipeline, models_.height_prior, models_.com_ridge);
  pipeline_ = std::make_unique<Pipeline>(*model_);
  result_->calibrated = true;
  if (o_.on_calibration) o_.on_calibration(result_->calibration);
  if (udp_) udp_->send(pose_header_json(in.pipeline.rate_hz, qpos_names(model_->humanoid())));
}

void Consumer::step_frames() {
  FrameInput in;
  int stepped = 0;
  while (framer_.next(&in)) {
    ++stepped;
    const PoseRecord& pose = pipeline_->step(in);
    ++frames_;
    last_flags_ = pose.flags;
    // the backlog framed after the calibration is not live: latency counts once the consumer
    // has caught up with the clock
    std::optional<double> latency_ms;
    if (!clock_.fast() && caught_up_) {
      latency_ms = 1000 * (clock_.now() - in.t) / clock_.speed();
      result_->latency_ms.push_back(static_cast<float>(*latency_ms));
    }
    if (udp_) udp_->send(pose_json(pose, latency_ms));
    ++result_->frames;
    if (pose.flags != kPoseOk) ++result_->flagged;
    if (o_.keep_poses) result_->poses.push_back(pose);
    if (o_.on_pose) o_.on_pose(pose);
  }
  // caught up: a pass found at most two frames ready, those the clock made since the last pass
  if (stepped <= 2) caught_up_ = true;
}

void Consumer::status(bool final) {
  const auto now = steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - last_status_).count();
  if (!o_.status_line || (!final && elapsed < 0.5)) return;
  StatusSnapshot snap;
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    SourceSlot& s = *slots_[i];
    SourceLine line;
    line.name = s.name;
    {
      const std::lock_guard<std::mutex> lock(s.mutex);
      line.status = s.status;
    }
    const long emitted = s.emitted.load(std::memory_order_relaxed);
    line.rate_hz = elapsed > 0 ? static_cast<double>(emitted - last_emitted_[i]) / elapsed : 0;
    last_emitted_[i] = emitted;
    line.queue_dropped = s.queue_dropped.load(std::memory_order_relaxed);
    line.ended = s.state.load(std::memory_order_acquire) == kEnded;
    if (s.state.load(std::memory_order_acquire) == kDisconnected) line.status.connected = false;
    snap.sources.push_back(std::move(line));
  }
  snap.frames = frames_;
  snap.data_s = std::isfinite(feed_.first) ? feed_.latest - feed_.first : 0;
  snap.calibrated = pipeline_ != nullptr;
  snap.flags = last_flags_;
  if (!result_->latency_ms.empty()) {
    snap.have_latency = true;
    snap.latency_p50_ms = percentile(result_->latency_ms, 50);
    snap.latency_p99_ms = percentile(result_->latency_ms, 99);
  }
  const bool tty = isatty(fileno(o_.status_out)) != 0;
  const std::string text = format_status(snap);
  // a terminal gets one line rewritten in place; a pipe or a log one line per refresh
  if (tty) {
    std::fprintf(o_.status_out, "\r%s\x1b[K%s", text.c_str(), final ? "\n" : "");
  } else {
    std::fprintf(o_.status_out, "%s\n", text.c_str());
  }
  std::fflush(o_.status_out);
  status_shown_ = true;
  last_status_ = now;
}

}  // namespace

LiveResult run_live(std::vector<std::unique_ptr<SampleSource>> sources, const TrainedModels& models,
                    const LiveOptions& options, LiveClock& clock) {
  LiveResult result;
  result.meta = options.meta;
  std::vector<std::unique_ptr<SourceSlot>> slots;
  for (auto& s : sources) slots.push_back(std::make_unique<SourceSlot>(std::move(s), options.queue_capacity));
  // session.json is written now, rewritten at the end
  std::unique_ptr<SessionRecorder> recorder;
  if (!options.record_dir.empty()) recorder = std::make_unique<SessionRecorder>(options.record_dir, result.meta);
  Consumer consumer(slots, models, options, clock, &result);

  clock.start();
  std::atomic<bool> abort{false};
  std::vector<std::thread> threads;
  for (auto& slot : slots) threads.emplace_back(device_loop, std::ref(*slot), std::cref(options), std::cref(abort), clock.fast());
  RecorderRun rec;
  rec.recorder = recorder.get();
  rec.meta = result.meta;
  std::thread recorder_thread;
  if (recorder) recorder_thread = std::thread(recorder_loop, std::ref(slots), std::cref(options), std::cref(clock), &rec);
  else {
    // without a recording the recorder queues are drained here by nobody: give them a sink
    recorder_thread = std::thread([&] {
      for (;;) {
        bool all_ended = true;
        for (auto& slot : slots) {
          const bool ended = slot->state.load(std::memory_order_acquire) == kEnded;
          LiveSample s;
          while (slot->recorder.try_pop(&s)) {
          }
          all_ended &= ended;
        }
        if (all_ended) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
    });
  }
  std::exception_ptr failure;
  try {
    consumer.run();
  } catch (...) {
    failure = std::current_exception();
    abort.store(true);
  }
  for (std::thread& t : threads) t.join();
  recorder_thread.join();

  // the recording's notes: disconnects and reconnects, what could not be recorded
  for (auto& slot : slots) {
    LiveSourceReport r;
    r.name = slot->name;
    r.emitted = slot->emitted.load();
    r.queue_dropped = slot->queue_dropped.load();
    r.status = slot->status;
    r.error = slot->error;
    for (std::string& e : slot->events) result.notes.push_back(std::move(e));
    if (!r.error.empty()) result.notes.push_back(slot->name + ": read failed: " + r.error);
    result.sources.push_back(std::move(r));
  }
  result.recorded = rec.recorded;
  result.unrecordable = rec.unrecordable;
  if (rec.unrecordable > 0) {
    result.notes.push_back(std::to_string(rec.unrecordable) + " samples not recorded (the first: " +
                           rec.first_unrecordable + ")");
  }
  for (const std::string& n : result.notes) result.meta.warnings.push_back(n);
  result.udp_sent = consumer.udp_sent();
  result.udp_failed = consumer.udp_failed();
  if (recorder) {
    recorder->finish(result.meta);
    if (!rec.error.empty()) throw SessionError(options.record_dir.string(), 0, rec.error);
  }
  if (failure) std::rethrow_exception(failure);
  return result;
}

}  // namespace forcecap
