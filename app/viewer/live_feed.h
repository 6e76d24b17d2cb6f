// The live view's feed (forcecap live --view): the live session's consumer thread appends each
// pose, each board sample it takes from the pipeline's queues and the calibration once it is found;
// the window's thread drains them into its ViewerData before each drawn frame, so the window draws
// a live session with the same scene builder (build_viewer_frame) as a recorded one.
#pragma once

#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "app/viewer/viewer_scene.h"

namespace forcecap::app {

// A mutex-guarded append: a producer holds the lock for one push_back, the window for a swap of
// the pending vectors (the taring is done by the window, outside the lock), so the live threads
// never wait on the window's drawing. Unbounded: the window takes everything at every drawn frame.
class LiveViewFeed {
 public:
  // From the live session's consumer thread (LiveOptions::on_pose, on_board, on_calibration).
  void add_pose(const PoseRecord& pose);
  void add_board(const BoardSample& sample);
  void set_calibration(const Calibration& calibration);
  // The live run has ended (nothing more comes); `error` is what stopped it ("" for a normal end).
  // The window says so once it has drained everything before it (ViewerData::ended_note).
  void finish(const std::string& error = "");

  // Appends what has arrived to `data`: the poses, and the board samples per board in time order
  // (a sample with a non-finite time, one before its board's last, or one of a board outside
  // 0..1 is left out, and counted). Before the calibration the loads are kept as read
  // (data.calibrated false); when it comes, data takes it and every sample held so far is tared
  // with it, so the data holds the tared loads viewer_data reads from the recorded session.
  // Returns false once finish() was called and everything before it has been drained.
  bool drain(ViewerData& data);

  long dropped_board_samples() const { return dropped_; }  // left out by drain, window thread only

 private:
  std::mutex mutex_;
  std::vector<PoseRecord> poses_;
  std::vector<BoardSample> boards_;
  std::string error_;
  std::optional<Calibration> calibration_;
  bool finished_ = false;
  // the window's side (drain only): the vectors swapped in, reused for their capacity
  std::vector<PoseRecord> taken_poses_;
  std::vector<BoardSample> taken_boards_;
  long dropped_ = 0;
};

}  // namespace forcecap::app
