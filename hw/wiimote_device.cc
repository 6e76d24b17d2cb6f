// The device part of WiimoteImuSource (hw/wiimote_imu.h): xwiimote discovery, opening and event
// reading. Everything it computes goes through the pure functions of wiimote_imu.cc.
#include <poll.h>
#include <xwiimote.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>
#include <string>

#include "hw/skeleton_udp.h"
#include "hw/wiimote_imu.h"

namespace forcecap {
namespace {

// a malloc'ed C string from xwiimote, freed on scope exit
struct CString {
  char* p = nullptr;
  ~CString() { std::free(p); }
};

std::string read_text_file(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

constexpr unsigned kIfaces = XWII_IFACE_CORE | XWII_IFACE_ACCEL | XWII_IFACE_MOTION_PLUS;

}  // namespace

struct WiimoteImuSource::Device {
  xwii_iface* iface = nullptr;
  std::string syspath;
  std::string address;
  ~Device() {
    if (iface) {
      xwii_iface_close(iface, kIfaces);
      xwii_iface_unref(iface);
    }
  }
};

WiimoteImuSource::WiimoteImuSource(WiimoteImuOptions options) : options_(std::move(options)) {
  if (options_.hand != 0 && options_.hand != 1) {
    throw std::runtime_error("wiimote: hand " + std::to_string(options_.hand) + " is not 0 (left) or 1 (right)");
  }
  if (!options_.address.empty()) {
    const auto a = normalize_bt_address(options_.address);
    if (!a) throw std::runtime_error("wiimote: '" + options_.address + "' is not a Bluetooth address");
    options_.address = *a;
  }
  detail_ = options_.address.empty() ? "any wiimote" : options_.address;
}

WiimoteImuSource::~WiimoteImuSource() = default;

std::string WiimoteImuSource::name() const {
  return std::string(options_.hand == 0 ? "left" : "right") + " wiimote";
}

void WiimoteImuSource::close_device(const std::string& why) {
  detail_ = (device_ ? device_->address + " (" + device_->syspath + ")" : options_.address) + ": " + why;
  device_.reset();
  pairer_.reset();
}

// one pass over the wiimotes the monitor lists; the first that fits is opened
bool WiimoteImuSource::try_open() {
  xwii_monitor* mon = xwii_monitor_new(false, false);
  if (!mon) {
    detail_ = "xwii_monitor_new failed (udev unavailable?)";
    return false;
  }
  std::string why = "no wiimote found (paired and connected over Bluetooth?)";
  while (char* raw = xwii_monitor_poll(mon)) {
    CString path{raw};
    xwii_iface* iface = nullptr;
    int r = xwii_iface_new(&iface, path.p);
    if (r < 0) {
      why = std::string(path.p) + ": xwii_iface_new: " + std::strerror(-r);
      continue;
    }
    CString devtype;
    r = xwii_iface_get_devtype(iface, &devtype.p);
    const std::string type = r < 0 || !devtype.p ? "unknown" : devtype.p;
    const auto address = hid_uniq_address(read_text_file(std::string(path.p) + "/uevent"));
    const bool wanted = type != "balanceboard" && type != "procontroller" && address &&
                        (options_.address.empty() || *address == options_.address);
    if (!wanted) {
      xwii_iface_unref(iface);
      continue;
    }
    if (!(xwii_iface_available(iface) & XWII_IFACE_MOTION_PLUS)) {
      why = *address + " (" + path.p + "): no MotionPlus (a Wiimote Plus or the MotionPlus adapter is needed)";
      xwii_iface_unref(iface);
      continue;
    }
    r = xwii_iface_open(iface, kIfaces);
    if (r < 0) {
      why = *address + " (" + path.p + "): xwii_iface_open(CORE | ACCEL | MOTION_PLUS): " + std::strerror(-r) +
            (r == -EACCES ? " (no permission on the evdev nodes: udev rule or the input group)" : "");
      xwii_iface_unref(iface);
      continue;
    }
    // raw gyro values: calibration (hw/wiimote_calibration.h) does the bias, not xwiimote
    xwii_iface_set_mp_normalization(iface, 0, 0, 0, 0);
    device_ = std::make_unique<Device>();
    device_->iface = iface;
    device_->syspath = path.p;
    device_->address = *address;
    detail_ = *address + " (" + type + ")";
    next_battery_t_ = -1e300;
    xwii_monitor_unref(mon);
    return true;
  }
  xwii_monitor_unref(mon);
  detail_ = (options_.address.empty() ? std::string() : options_.address + ": ") + why;
  return false;
}

ReadResult WiimoteImuSource::read(std::vector<LiveSample>& out, double timeout_s) {
  if (!device_) {
    const double now = monotonic_now_s();
    if (now < next_open_t_ || !try_open()) {
      next_open_t_ = std::max(next_open_t_, now + options_.reopen_interval_s);
      return ReadResult::kDisconnected;
    }
  }
  const double now = monotonic_now_s();
  if (now >= next_battery_t_) {
    std::uint8_t capacity = 0;
    if (xwii_iface_get_battery(device_->iface, &capacity) == 0) battery_ = capacity;
    next_battery_t_ = now + options_.battery_interval_s;
  }
  pollfd p{xwii_iface_get_fd(device_->iface), POLLIN, 0};
  const int wait_ms = timeout_s <= 0 ? 0 : static_cast<int>(std::ceil(timeout_s * 1000));
  if (poll(&p, 1, wait_ms) < 0 && errno != EINTR) {
    close_device(std::string("poll: ") + std::strerror(errno));
    return ReadResult::kDisconnected;
  }
  for (;;) {
    xwii_event ev{};
    const int r = xwii_iface_dispatch(device_->iface, &ev, sizeof ev);
    if (r == -EAGAIN) break;
    if (r < 0) {
      close_device(std::string("xwii_iface_dispatch: ") + std::strerror(-r));
      return ReadResult::kDisconnected;
    }
    if (ev.type == XWII_EVENT_WATCH) {
      // an interface closed under us (the device went away or lost its MotionPlus)
      if ((xwii_iface_opened(device_->iface) & (XWII_IFACE_ACCEL | XWII_IFACE_MOTION_PLUS)) !=
          (XWII_IFACE_ACCEL | XWII_IFACE_MOTION_PLUS)) {
        close_device("accelerometer or MotionPlus interface closed (disconnected)");
        return ReadResult::kDisconnected;
      }
      continue;
    }
    if (ev.type != XWII_EVENT_ACCEL && ev.type != XWII_EVENT_MOTION_PLUS) continue;
    WiimoteEvent e;
    e.kind = ev.type == XWII_EVENT_ACCEL ? WiimoteEvent::Kind::kAccel : WiimoteEvent::Kind::kMotionPlus;
    bool fallback = false;
    const double event_real = static_cast<double>(ev.time.tv_sec) + 1e-6 * static_cast<double>(ev.time.tv_usec);
    const double mono = clock_now_s(CLOCK_MONOTONIC);
    e.t = realtime_event_to_monotonic(event_real, mono - monotonic_minus_realtime_s(), mono, &fallback);
    if (fallback) ++clock_fallbacks_;
    e.value = {ev.v.abs[0].x, ev.v.abs[0].y, ev.v.abs[0].z};
    if (const auto reading = pairer_.add(e)) {
      if (options_.on_raw) options_.on_raw(*reading);
      out.emplace_back(imu_sample_from_raw(*reading, options_.hand, options_.calibration,
                                           options_.axes, options_.motion_plus_signs));
      ++samples_;
    }
  }
  return ReadResult::kOk;
}

SourceStatus WiimoteImuSource::status() const {
  SourceStatus s;
  s.connected = device_ != nullptr;
  s.battery_percent = battery_;
  s.samples = samples_;
  s.dropped = pairer_.unpaired() + pairer_.backwards();
  s.detail = detail_;
  if (clock_fallbacks_ > 0) s.detail += "; " + std::to_string(clock_fallbacks_) + " event times replaced by the read time";
  return s;
}

}  // namespace forcecap
