// Resampling of the event-driven balance-board stream onto the pipeline's fixed clock by window
// averaging (Audiffren & Contal, Sensors 16:1208, 2016): the value at frame k is the time-weighted
// mean of the zero-order-hold signal over [t_k - w, t_k], per board and corner. Never linear
// interpolation: interpolating a non-uniform noisy stream and then differentiating it amplifies
// the noise wherever two reports are close together.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "recon/contract/samples.h"

namespace forcecap {

// Resampler settings.
struct ResampleParams {
  // Pipeline frame rate, Hz (default 100 Hz: docs/algorithms.md).
  double rate_hz = 100.0;
  // Averaging window w in frames: w = window_frames / rate_hz. One frame keeps the latency at one
  // frame while still using every report that falls inside the frame; 3 frames measured slightly
  // worse in the whole pipeline on scenarios/train (docs/algorithms.md).
  int window_frames = 1;
  // A board with no report for longer than this is reported as silent, s. The real board sends
  // only on change, with measured gaps up to 0.73 s in quiet standing; 0.25 s is long enough that
  // ordinary gaps during motion do not trip it and short enough to flag a dead link quickly.
  double stale_s = 0.25;
};

// Largest supported window, frames.
inline constexpr int kMaxResampleWindowFrames = 64;

// One resampled frame of both boards.
struct ResampledFrame {
  double t = 0;                                                // frame time t_k, s
  std::array<std::array<double, kNumCorners>, kNumBoards> load{};  // N, window means
  std::array<bool, kNumBoards> has_data{};  // the board has ever reported
  std::array<bool, kNumBoards> fresh{};     // the board reported within stale_s of t_k
  std::array<double, kNumBoards> age{};     // t_k minus the board's last report, s (0 before any)
  std::uint32_t flags = kPoseOk;            // kPoseNoLeftBoard / kPoseNoRightBoard / kPoseBadSample
  int dropped = 0;                          // samples dropped since the previous frame
};

// Streaming window-average resampler. Samples are added in time order (per board); frame(t) is
// called with increasing frame times after every sample with timestamp <= t has been added.
// Allocates only at construction.
class BoardResampler {
 public:
  // Throws std::invalid_argument for a non-positive rate or stale time, or a window outside
  // 1..kMaxResampleWindowFrames.
  explicit BoardResampler(const ResampleParams& params = {});

  // Adds one report. A sample with a board index other than 0/1, a non-finite timestamp, a
  // timestamp earlier than that board's previous report, or any NaN, infinite or negative corner
  // load is dropped and counted; the held value is kept.
  void add(const BoardSample& sample);

  // Closes frame t (strictly greater than the previous frame time) and writes it to out. Before a
  // board's first report its loads are zero and has_data is false. Throws std::invalid_argument
  // for a non-increasing t.
  void frame(double t, ResampledFrame* out);

  // Frame period 1 / rate_hz, s.
  double frame_period() const { return 1.0 / params_.rate_hz; }
  // Samples dropped since construction.
  long dropped_total() const { return dropped_total_; }
  const ResampleParams& params() const { return params_; }

 private:
  // one frame's share of the window integral, relative to the board's reference value
  struct Partial {
    std::array<double, kNumCorners> integral{};
    double covered = 0;
  };
  struct Board {
    bool has = false;
    std::array<double, kNumCorners> held{};
    std::array<double, kNumCorners> ref{};
    double seg_t = 0;          // start of the not yet integrated stretch of the held value
    double last_sample_t = 0;  // timestamp of the last accepted report
    Partial open;              // integral since the previous frame
    std::array<Partial, kMaxResampleWindowFrames> ring{};
  };

  void integrate_to(Board* b, double t) const;

  const ResampleParams params_;
  std::array<Board, kNumBoards> boards_{};
  bool started_ = false;
  double last_frame_t_ = 0;
  long frames_ = 0;
  int dropped_since_frame_ = 0;
  long dropped_total_ = 0;
};

// Offline helper: resamples a whole time-ordered stream onto frames t0, t0 + 1/rate, ... up to
// t_end (inclusive within a microsecond). Allocates; for tools and tests.
std::vector<ResampledFrame> resample_stream(const ResampleParams& params,
                                            const std::vector<BoardSample>& samples, double t0,
                                            double t_end);

}  // namespace forcecap
