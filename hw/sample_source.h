// The contract between the live devices (or their recordings) and the live session: every device
// reader in hw/ is a SampleSource that emits the same sample types the rig and the recorded
// sessions carry (recon/contract/samples.h), so `forcecap live` runs exactly the code the rig
// measured. A reader is a pure frame assembly fed either by the device or by a recording; the
// device part only moves bytes (docs/live.md).
#pragma once

#include <time.h>

#include <string>
#include <variant>
#include <vector>

#include "recon/contract/samples.h"

namespace forcecap {

// Every live sample's time is seconds on the host's CLOCK_MONOTONIC (the kernel's evdev events
// are switched to it with libevdev_set_clock_id / the xwiimote event times converted), so that the
// boards, the hand tracker and the skeleton stream share one clock. A replayed recording keeps the
// recording's own times.
using LiveSample = std::variant<BoardSample, HandSample, ImuSample, SkeletonSample>;

// A clock's time now, s (CLOCK_MONOTONIC, CLOCK_REALTIME, ...).
double clock_now_s(clockid_t id);
// CLOCK_MONOTONIC now, s: the live samples' clock.
double monotonic_now_s();
// CLOCK_MONOTONIC minus CLOCK_REALTIME now, s: what moves a kernel's CLOCK_REALTIME stamp (an evdev
// event, a datagram's arrival) onto the live samples' clock. The realtime read is bracketed by two
// monotonic reads and the tightest of four tries is kept: two reads taken apart, a thread preempted
// between them on a loaded machine would put the offset off by the preemption (milliseconds).
double monotonic_minus_realtime_s();

// What a source says about itself, for the status line and the recording's notes.
struct SourceStatus {
  bool connected = false;
  int battery_percent = -1;      // -1: unknown (not reported by this device)
  long samples = 0;              // samples emitted so far
  long dropped = 0;              // malformed or lost input the source counted (e.g. SYN_DROPPED, bad packets)
  std::string detail;            // e.g. the board's Bluetooth address, the camera's device path
};

enum class ReadResult {
  kOk,            // zero or more samples appended
  kDisconnected,  // the device went away; later calls try to reopen it (kOk again once it is back)
  kEnded,         // a recording's end: no more samples will come
};

class SampleSource {
 public:
  virtual ~SampleSource() = default;
  // A name for the status line and messages, e.g. "left board", "right wiimote", "skeleton udp:7001".
  virtual std::string name() const = 0;
  // Appends what the device delivered, waiting at most timeout_s for the first sample. Never
  // throws for device faults (they are kDisconnected and counted); throws std::runtime_error only
  // for a programming or set-up error named in what().
  virtual ReadResult read(std::vector<LiveSample>& out, double timeout_s) = 0;
  virtual SourceStatus status() const = 0;
  // Events since the last call worth a note in the recording, e.g. "left board button pressed at
  // 12.345 s" (a marker a lab sets during a trial). Called from the source's own thread.
  virtual std::vector<std::string> take_notes() { return {}; }
};

}  // namespace forcecap
