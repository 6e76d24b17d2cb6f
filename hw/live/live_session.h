// The live session (`forcecap live`): a thread per SampleSource, two bounded lock-free queues per
// thread (the pipeline's and the recorder's), the pipeline consumer (calibration first, then
// frames through the same frame assembly as reconstruct_session), the recorder writing a format-2
// session as it goes, poses out over UDP, a status line (docs/live_session.md).
#pragma once

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "hw/import_session.h"
#include "hw/live/live_clock.h"
#include "hw/sample_source.h"
#include "recon/reconstruct.h"

namespace forcecap {

struct LiveOptions {
  // The method (pipeline) and the calibration's settings, as for forcecap reconstruct.
  ReconstructOptions reconstruct;
  // The recording's metadata: the subject, the boards present and their placement, the devices
  // (the streams the sources deliver). The consumer adds the calibration period and the notes.
  SessionMeta meta;
  // Where the calibration comes from: the session's own (a replayed session: calibrate_session
  // over its period, once the board data passes its end), or detected in the board stream
  // (detect_calibration on the boards so far, accepted once the data runs settle_window_s past the
  // window's end).
  enum class Calibrate { kSessionPeriod, kDetect };
  Calibrate calibrate = Calibrate::kDetect;
  CalibrationDetectParams detect;
  double settle_window_s = 1.0;
  // Record into this directory (empty: no recording).
  std::filesystem::path record_dir;
  // Send poses to 127.0.0.1:udp_port (0: none).
  int udp_port = 0;
  // Items per queue (each source has one for the pipeline and one for the recorder).
  std::size_t queue_capacity = 4096;
  // A source's read() waits at most this for a sample, s.
  double read_timeout_s = 0.05;
  // With a clock (not a fast replay), every sample up to now - settle_s is taken to have arrived:
  // a device's events reach the host within a few milliseconds, and a board reports only on
  // change, so the frames cannot wait for its next report.
  double settle_s = 0.03;
  // Print the status line to status_out about twice a second.
  bool status_line = false;
  std::FILE* status_out = stderr;
  // Set from another thread (e.g. a signal handler's flag) to end a session with devices.
  const std::atomic<bool>* stop = nullptr;
  // Called on the consumer thread after each pose (the UDP stream is sent before it).
  std::function<void(const PoseRecord&)> on_pose;
  // Called on the consumer thread with each board sample as it takes it from the pipeline's
  // queues (before the calibration too), and once with the calibration when it is found: what
  // the live view (forcecap live --view) draws the loads, COPs and reactions from. Like on_pose,
  // each must return at once: the pipeline waits for it.
  std::function<void(const BoardSample&)> on_board;
  std::function<void(const Calibration&)> on_calibration;
  // Keep every pose in LiveResult::poses.
  bool keep_poses = true;
};

struct LiveSourceReport {
  std::string name;
  long emitted = 0;        // samples the source delivered
  long queue_dropped = 0;  // of them, samples the pipeline's queue had no room for
  SourceStatus status;     // the source's last status
  std::string error;       // what its read() threw, if it did
};

struct LiveResult {
  std::vector<PoseRecord> poses;  // every pose when LiveOptions::keep_poses
  long frames = 0;                // poses made, kept or not
  long flagged = 0;               // of them, poses with a flag set
  bool calibrated = false;
  Calibration calibration;
  SessionMeta meta;  // as recorded at the end: the calibration period, the notes in warnings
  std::vector<LiveSourceReport> sources;
  long recorded = 0;      // samples written to the recording
  long unrecordable = 0;  // samples the session format cannot hold (non-finite or backwards time)
  // latency of each pose from its frame time (the newest sample it can hold) to the pose, ms of
  // wall time, once the consumer has caught up with the frames backed up behind the calibration;
  // empty in a fast replay
  std::vector<float> latency_ms;
  // the recording's notes: disconnects and reconnects, unrecordable samples, mass warnings
  std::vector<std::string> notes;
  long udp_sent = 0, udp_failed = 0;
};

// Runs the session until every source has ended (a replay's end, or options.stop). Throws
// ReconstructError when no calibration was found before the sources ended (the recording, if
// any, is complete and finished first), SessionError when the recording cannot be written, and
// std::runtime_error for a UDP socket that cannot be made. The clock is started here (a replay's
// t0 is now); the sources may pace themselves by it.
LiveResult run_live(std::vector<std::unique_ptr<SampleSource>> sources, const TrainedModels& models,
                    const LiveOptions& options, LiveClock& clock);

}  // namespace forcecap
