#include "hw/xwiimote_board.h"

#include <algorithm>
#include <cstdio>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <thread>
#include <variant>

#include <fcntl.h>
#include <linux/input.h>
#include <poll.h>
#include <time.h>
#include <unistd.h>

#include <libevdev/libevdev.h>
#include <xwiimote.h>

#include "hw/board_pairing.h"
#include "hw/board_units.h"
#include "hw/evemu_board.h"

namespace forcecap {

std::optional<std::string> uevent_value(const std::string& uevent_text, const std::string& key) {
  std::istringstream in(uevent_text);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.size() > key.size() && line.compare(0, key.size(), key) == 0 && line[key.size()] == '=') {
      return line.substr(key.size() + 1);
    }
  }
  return std::nullopt;
}

namespace {

// A sysfs attribute's text without its trailing newline, or nullopt when it cannot be read.
std::optional<std::string> read_attribute(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) return std::nullopt;
  std::ostringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  return s;
}

// The children of dir whose names start with prefix, sorted (eventN before eventM as text: there
// is one in practice).
std::vector<std::filesystem::path> children(const std::filesystem::path& dir, const std::string& prefix) {
  std::vector<std::filesystem::path> out;
  std::error_code ec;
  for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->path().filename().string().rfind(prefix, 0) == 0) out.push_back(it->path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

BoardNodes find_board_nodes(const std::filesystem::path& syspath, const std::filesystem::path& dev_dir) {
  BoardNodes n;
  const std::filesystem::path uevent = syspath / "uevent";
  if (const auto text = read_attribute(uevent)) {
    const auto uniq = uevent_value(*text, "HID_UNIQ");
    const auto address = uniq ? canonical_bt_address(*uniq) : std::nullopt;
    if (address) {
      n.address = *address;
    } else {
      n.problems.push_back(uevent.string() + ": " + (uniq ? "HID_UNIQ '" + *uniq + "' is not a Bluetooth address" : "no HID_UNIQ"));
    }
  } else {
    n.problems.push_back(uevent.string() + ": cannot read");
  }
  for (const auto& input : children(syspath / "input", "input")) {
    const auto name = read_attribute(input / "name");
    if (!name || *name != kBoardDeviceName) continue;
    const auto events = children(input, "event");
    if (!events.empty()) n.event_node = (dev_dir / "input" / events.front().filename()).string();
  }
  if (n.event_node.empty()) {
    n.problems.push_back((syspath / "input").string() + ": no input device named '" + kBoardDeviceName +
                         "' with an event node");
  }
  if (const auto raws = children(syspath / "hidraw", "hidraw"); !raws.empty()) {
    n.hidraw_node = (dev_dir / raws.front().filename()).string();
  } else {
    n.problems.push_back((syspath / "hidraw").string() + ": no hidraw node");
  }
  return n;
}

double event_time_to_monotonic(double t, double realtime_now, double monotonic_now) {
  if (std::abs(t - monotonic_now) < std::abs(t - realtime_now)) return t;
  return t - (realtime_now - monotonic_now);
}

namespace {

struct IfaceRef {
  xwii_iface* p = nullptr;
  ~IfaceRef() {
    if (p) xwii_iface_unref(p);
  }
};

}  // namespace

std::vector<BoardInfo> discover_boards() {
  xwii_monitor* mon = xwii_monitor_new(false, false);
  if (mon == nullptr) throw std::runtime_error("xwiimote: cannot create a device monitor (is udev available?)");
  std::vector<BoardInfo> out;
  while (char* path = xwii_monitor_poll(mon)) {
    const std::string syspath = path;
    std::free(path);
    IfaceRef iface;
    if (xwii_iface_new(&iface.p, syspath.c_str()) < 0) continue;  // gone meanwhile
    char* devtype = nullptr;
    if (xwii_iface_get_devtype(iface.p, &devtype) < 0 || devtype == nullptr) continue;
    const bool board = std::strcmp(devtype, "balanceboard") == 0;
    std::free(devtype);
    if (!board) continue;
    BoardInfo info;
    info.syspath = syspath;
    info.nodes = find_board_nodes(syspath);
    info.address = info.nodes.address;
    std::uint8_t capacity = 0;
    if (xwii_iface_get_battery(iface.p, &capacity) == 0) info.battery_percent = capacity;
    out.push_back(info);
  }
  xwii_monitor_unref(mon);
  return out;
}

struct XwiimoteBoardSource::Device {
  xwii_iface* iface = nullptr;
  int evdev_fd = -1;
  libevdev* evdev = nullptr;
  ~Device() {
    if (evdev) libevdev_free(evdev);
    if (evdev_fd >= 0) ::close(evdev_fd);
    if (iface) xwii_iface_unref(iface);
  }
};

XwiimoteBoardSource::XwiimoteBoardSource(std::string address, int side, std::string name)
    : address_(std::move(address)), name_(std::move(name)), side_(side), buttons_(side, false) {
  status_.detail = address_;
}

XwiimoteBoardSource::~XwiimoteBoardSource() = default;

SourceStatus XwiimoteBoardSource::status() const {
  SourceStatus s = status_;
  s.dropped += buttons_.counts().resyncs;
  return s;
}

std::vector<BoardButtonEvent> XwiimoteBoardSource::take_button_events() {
  std::vector<BoardButtonEvent> out;
  out.swap(pending_buttons_);
  return out;
}

std::vector<std::string> XwiimoteBoardSource::take_notes() {
  std::vector<std::string> notes;
  for (const BoardButtonEvent& e : take_button_events()) {
    if (!e.pressed) continue;
    char buf[64];
    std::snprintf(buf, sizeof buf, " button pressed at %.3f s", e.t);
    notes.push_back(name_ + buf);
  }
  return notes;
}

void XwiimoteBoardSource::close_device(const std::string& why) {
  dev_.reset();
  status_.connected = false;
  status_.detail = address_ + ": " + why;
}

bool XwiimoteBoardSource::try_open() {
  std::vector<BoardInfo> boards;
  try {
    boards = discover_boards();
  } catch (const std::runtime_error& e) {
    status_.detail = address_ + ": " + e.what();
    return false;
  }
  const auto it = std::find_if(boards.begin(), boards.end(), [&](const BoardInfo& b) { return b.address == address_; });
  if (it == boards.end()) {
    status_.detail = address_ + ": not connected";
    return false;
  }
  auto dev = std::make_unique<Device>();
  if (int rc = xwii_iface_new(&dev->iface, it->syspath.c_str()); rc < 0) {
    status_.detail = it->syspath + ": xwiimote cannot open the device: " + std::strerror(-rc);
    return false;
  }
  // hotplug notifications (the interface closed by the kernel) come as XWII_EVENT_WATCH
  xwii_iface_watch(dev->iface, true);
  if (int rc = xwii_iface_open(dev->iface, XWII_IFACE_BALANCE_BOARD); rc < 0) {
    status_.detail = it->syspath + ": cannot open the balance-board interface: " + std::strerror(-rc) +
                     (rc == -EACCES ? " (permissions on /dev/input: docs/live.md)" : "");
    return false;
  }
  std::string button_note;
  bool evdev_monotonic = false;
  if (!it->nodes.event_node.empty()) {
    dev->evdev_fd = ::open(it->nodes.event_node.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (dev->evdev_fd < 0) {
      button_note = "; no button: " + it->nodes.event_node + ": " + std::strerror(errno);
    } else if (int rc = libevdev_new_from_fd(dev->evdev_fd, &dev->evdev); rc < 0) {
      button_note = "; no button: " + it->nodes.event_node + ": libevdev: " + std::strerror(-rc);
      ::close(dev->evdev_fd);
      dev->evdev_fd = -1;
      dev->evdev = nullptr;
    } else if (int rc2 = libevdev_set_clock_id(dev->evdev, CLOCK_MONOTONIC); rc2 < 0) {
      button_note = "; evdev times: cannot switch " + it->nodes.event_node + " to CLOCK_MONOTONIC (" +
                    std::strerror(-rc2) + "): converted";
    } else {
      evdev_monotonic = true;
    }
  } else {
    button_note = "; no button: no event node under " + it->syspath;
  }
  syspath_ = it->syspath;
  status_.battery_percent = it->battery_percent;
  status_.connected = true;
  status_.detail = address_ + button_note;
  next_battery_ = clock_now_s(CLOCK_MONOTONIC) + 30;
  // a fresh assembly for the reopened node; the resyncs counted so far stay in the status
  status_.dropped += buttons_.counts().resyncs;
  // with the evdev node open, the corners come from it through the frame assembly that reads
  // evemu recordings (last values, missing axes, SYN_DROPPED, time going back); xwiimote's own
  // corner events are then drained and not used
  corners_from_evdev_ = dev->evdev != nullptr;
  evdev_monotonic_ = evdev_monotonic;
  buttons_ = BoardFrameAssembler(side_, corners_from_evdev_);
  dev_ = std::move(dev);
  return true;
}

ReadResult XwiimoteBoardSource::drain_xwii(std::vector<LiveSample>& out) {
  for (;;) {
    xwii_event ev{};
    const int rc = xwii_iface_dispatch(dev_->iface, &ev, sizeof ev);
    if (rc == -EAGAIN) return ReadResult::kOk;
    if (rc < 0) {
      close_device(std::string("xwiimote: ") + std::strerror(-rc));
      return ReadResult::kDisconnected;
    }
    if (ev.type == XWII_EVENT_WATCH) {
      if ((xwii_iface_opened(dev_->iface) & XWII_IFACE_BALANCE_BOARD) == 0) {
        close_device("the balance-board interface was closed (the board went away)");
        return ReadResult::kDisconnected;
      }
      continue;
    }
    if (ev.type != XWII_EVENT_BALANCE_BOARD || corners_from_evdev_) continue;
    const double t_event = static_cast<double>(ev.time.tv_sec) + 1e-6 * static_cast<double>(ev.time.tv_usec);
    const double mono = clock_now_s(CLOCK_MONOTONIC), real = mono - monotonic_minus_realtime_s();
    BoardSample s;
    s.t = event_time_to_monotonic(t_event, real, mono);
    s.board = side_;
    // xwiimote fills abs[0..3].x from ABS_HAT0X, HAT0Y, HAT1X, HAT1Y: TR BR TL BL
    for (int c = 0; c < kNumCorners; ++c) s.load[c] = kernel_units_to_newtons(ev.v.abs[c].x);
    out.emplace_back(s);
    ++status_.samples;
  }
}

ReadResult XwiimoteBoardSource::drain_evdev(std::vector<LiveSample>& out) {
  if (dev_->evdev == nullptr) return ReadResult::kOk;
  auto feed = [&](const input_event& e) {
    double t = static_cast<double>(e.input_event_sec) + 1e-6 * static_cast<double>(e.input_event_usec);
    if (!evdev_monotonic_) {
      const double mono = clock_now_s(CLOCK_MONOTONIC);
      t = event_time_to_monotonic(t, mono - monotonic_minus_realtime_s(), mono);
    }
    const auto end = buttons_.feed({t, e.type, e.code, e.value});
    if (!end) return;
    if (end->button) pending_buttons_.push_back(*end->button);
    if (end->sample) {
      out.emplace_back(*end->sample);
      ++status_.samples;
    }
  };
  for (;;) {
    input_event e{};
    int rc = libevdev_next_event(dev_->evdev, LIBEVDEV_READ_FLAG_NORMAL, &e);
    if (rc == -EAGAIN) return ReadResult::kOk;
    if (rc == LIBEVDEV_READ_STATUS_SYNC) {
      // the kernel dropped events: the assembly discards the frame (counted), then libevdev's
      // sync events (the device's state now, ending with SYN_REPORT) are a fresh frame
      feed(e);
      input_event end{};
      end.input_event_sec = e.input_event_sec;
      end.input_event_usec = e.input_event_usec;
      end.type = EV_SYN;
      end.code = SYN_REPORT;
      feed(end);
      while ((rc = libevdev_next_event(dev_->evdev, LIBEVDEV_READ_FLAG_SYNC, &e)) == LIBEVDEV_READ_STATUS_SYNC) feed(e);
      if (rc != -EAGAIN && rc < 0) {
        close_device(std::string("evdev: ") + std::strerror(-rc));
        return ReadResult::kDisconnected;
      }
      continue;
    }
    if (rc < 0) {
      close_device(std::string("evdev: ") + std::strerror(-rc));
      return ReadResult::kDisconnected;
    }
    feed(e);
  }
}

ReadResult XwiimoteBoardSource::read(std::vector<LiveSample>& out, double timeout_s) {
  const double now = clock_now_s(CLOCK_MONOTONIC);
  if (!dev_) {
    if (now < next_open_try_ || !try_open()) {
      if (now >= next_open_try_) next_open_try_ = now + 0.5;
      // wait as asked, so that a caller polling a missing board does not spin
      const double wait = std::clamp(std::min(timeout_s, next_open_try_ - now), 0.0, 0.5);
      timespec ts{static_cast<time_t>(wait), static_cast<long>((wait - std::floor(wait)) * 1e9)};
      nanosleep(&ts, nullptr);
      return ReadResult::kDisconnected;
    }
  }
  if (now >= next_battery_) {
    std::uint8_t capacity = 0;
    if (xwii_iface_get_battery(dev_->iface, &capacity) == 0) status_.battery_percent = capacity;
    next_battery_ = now + 30;
  }
  pollfd fds[2] = {{xwii_iface_get_fd(dev_->iface), POLLIN, 0}, {dev_->evdev_fd, POLLIN, 0}};
  const int n = dev_->evdev_fd >= 0 ? 2 : 1;
  const int rc = ::poll(fds, static_cast<nfds_t>(n), static_cast<int>(std::ceil(std::max(0.0, timeout_s) * 1000)));
  if (rc < 0 && errno != EINTR) {
    close_device(std::string("poll: ") + std::strerror(errno));
    return ReadResult::kDisconnected;
  }
  if (n == 2 && (fds[1].revents & (POLLERR | POLLHUP | POLLNVAL))) {
    close_device("the evdev node went away");
    return ReadResult::kDisconnected;
  }
  if (drain_xwii(out) == ReadResult::kDisconnected) return ReadResult::kDisconnected;
  return drain_evdev(out);
}

CalibrationCheck check_board_calibration(const BoardInfo& board, double seconds_s, BoardCalibrationBlock* block) {
  if (board.nodes.hidraw_node.empty()) {
    throw std::runtime_error(board.syspath + ": no hidraw node for the calibration read");
  }
  const auto bytes = read_calibration_block_hidraw(board.nodes.hidraw_node);
  *block = parse_calibration_block(bytes);
  std::vector<TimedCorners> raw;
  std::string raw_error;
  std::thread reader([&] {
    try {
      raw = read_raw_counts_hidraw(board.nodes.hidraw_node, seconds_s);
    } catch (const std::runtime_error& e) {
      raw_error = e.what();
    }
  });
  std::vector<TimedCorners> kernel;
  XwiimoteBoardSource source(board.address, 0, "calibration check");
  const double end = clock_now_s(CLOCK_MONOTONIC) + seconds_s;
  std::vector<LiveSample> samples;
  while (clock_now_s(CLOCK_MONOTONIC) < end) {
    samples.clear();
    source.read(samples, 0.05);
    for (const LiveSample& l : samples) {
      const auto* b = std::get_if<BoardSample>(&l);
      if (b == nullptr) continue;
      TimedCorners tc;
      tc.t = b->t;
      // back to the driver's integers: newtons are units times a constant, so this is exact
      for (int c = 0; c < kNumCorners; ++c) tc.v[c] = static_cast<int>(std::lround(b->load[c] / (kKernelUnitKg * kStandardGravity)));
      kernel.push_back(tc);
    }
  }
  reader.join();
  if (!raw_error.empty()) throw std::runtime_error(raw_error);
  return check_calibration_against_kernel(*block, raw, kernel);
}

}  // namespace forcecap
