#include "app/viewer/live_feed.h"

#include <cmath>
#include <utility>

namespace forcecap::app {

void LiveViewFeed::add_pose(const PoseRecord& pose) {
  const std::lock_guard<std::mutex> lock(mutex_);
  poses_.push_back(pose);
}

void LiveViewFeed::add_board(const BoardSample& sample) {
  const std::lock_guard<std::mutex> lock(mutex_);
  boards_.push_back(sample);
}

void LiveViewFeed::set_calibration(const Calibration& calibration) {
  const std::lock_guard<std::mutex> lock(mutex_);
  calibration_ = calibration;
}

void LiveViewFeed::finish(const std::string& error) {
  const std::lock_guard<std::mutex> lock(mutex_);
  finished_ = true;
  error_ = error;
}

bool LiveViewFeed::drain(ViewerData& data) {
  std::optional<Calibration> calibration;
  bool open = true;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    taken_poses_.swap(poses_);
    taken_boards_.swap(boards_);
    calibration.swap(calibration_);
    open = !finished_;
    if (!open) data.ended_note = error_.empty() ? "the live session ended" : "the live session stopped: " + error_;
  }
  if (calibration && !data.calibrated) {
    // the samples drawn so far were read before the calibration: tare them now
    data.calibration = std::move(*calibration);
    data.calibrated = true;
    for (int b = 0; b < kNumBoards; ++b) {
      for (BoardSample& s : data.boards[b]) s.load = tared_load(data.calibration, b, s.load);
    }
  }
  for (BoardSample& s : taken_boards_) {
    if (s.board < 0 || s.board >= kNumBoards || !std::isfinite(s.t)) {
      ++dropped_;
      continue;
    }
    std::vector<BoardSample>& board = data.boards[static_cast<std::size_t>(s.board)];
    // board_loads_at searches by time: a board's samples stay in time order
    if (!board.empty() && s.t < board.back().t) {
      ++dropped_;
      continue;
    }
    if (data.calibrated) s.load = tared_load(data.calibration, s.board, s.load);
    board.push_back(s);
  }
  for (PoseRecord& p : taken_poses_) data.poses.push_back(std::move(p));
  taken_poses_.clear();
  taken_boards_.clear();
  return open;
}

}  // namespace forcecap::app
