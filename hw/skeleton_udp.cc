#include "hw/skeleton_udp.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace forcecap {
namespace {

using nlohmann::json;

constexpr int kMaxDatagramsPerRead = 1024;
// an arrival stamp older than this (a stepped wall clock) is replaced by the read time
constexpr double kMaxArrivalAgeS = 60.0;

// the kernel's arrival stamp of a datagram (SO_TIMESTAMPNS, CLOCK_REALTIME) on CLOCK_MONOTONIC, so
// that a receiver late to read still sees when each packet came; the read time without one
double arrival_time(msghdr& msg) {
  const double mono_now = clock_now_s(CLOCK_MONOTONIC);
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level != SOL_SOCKET || c->cmsg_type != SCM_TIMESTAMPNS) continue;
    timespec ts{};
    std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
    const double real = static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
    const double t = real + monotonic_minus_realtime_s();
    if (t <= mono_now + 1e-3 && t >= mono_now - kMaxArrivalAgeS) return std::min(t, mono_now);
  }
  return mono_now;
}

std::string number_text(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// a finite number (integer or floating) or false
bool read_number(const json& j, double* out) {
  if (!j.is_number()) return false;
  *out = j.get<double>();
  return std::isfinite(*out);
}

// one joint's {"pos": [x, y, z], "conf": c}; empty on success, else the reason
std::string parse_joint(const json& j, Eigen::Vector3d* pos, double* conf) {
  if (!j.is_object()) return "is not an object";
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it.key() != "pos" && it.key() != "conf") return "unknown key '" + it.key() + "'";
  }
  const auto p = j.find("pos");
  if (p == j.end()) return "has no pos";
  if (!p->is_array() || p->size() != 3) return "pos is not [x, y, z]";
  for (int k = 0; k < 3; ++k) {
    if (!read_number((*p)[k], &(*pos)[k])) return "pos[" + std::to_string(k) + "] is not a finite number";
    if (std::abs((*pos)[k]) > kMaxTrackerPositionM) {
      return "pos[" + std::to_string(k) + "] " + number_text((*pos)[k]) + " m is more than " +
             number_text(kMaxTrackerPositionM) + " m from the origin";
    }
  }
  const auto c = j.find("conf");
  if (c == j.end()) return "has no conf";
  if (!read_number(*c, conf)) return "conf is not a finite number";
  if (*conf < 0 || *conf > 1) return "conf " + number_text(*conf) + " outside 0..1";
  return "";
}

SkeletonPacketResult fail(std::string reason) {
  SkeletonPacketResult r;
  r.reason = std::move(reason);
  return r;
}

}  // namespace

SkeletonPacketResult parse_skeleton_packet(std::string_view bytes) {
  if (bytes.size() > kMaxSkeletonPacketBytes) {
    return fail("packet of " + std::to_string(bytes.size()) + " bytes is over the " +
                std::to_string(kMaxSkeletonPacketBytes) + "-byte limit");
  }
  // one JSON line: a single trailing newline (or CR LF) is allowed
  if (!bytes.empty() && bytes.back() == '\n') bytes.remove_suffix(1);
  if (!bytes.empty() && bytes.back() == '\r') bytes.remove_suffix(1);
  if (bytes.find('\n') != std::string_view::npos) return fail("more than one line in one packet");
  json j;
  try {
    j = json::parse(bytes.begin(), bytes.end());
  } catch (const json::exception& e) {
    return fail(std::string("not JSON: ") + e.what());
  }
  if (!j.is_object()) return fail("not a JSON object");
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    if (k != "version" && k != "time" && k != "frame" && k != "joints") {
      return fail("unknown key '" + k + "'");
    }
  }
  const auto version = j.find("version");
  if (version == j.end()) return fail("no version");
  if (!version->is_number_integer() || version->get<long long>() != kSkeletonPacketVersion) {
    return fail("version " + version->dump() + " is not " + std::to_string(kSkeletonPacketVersion));
  }
  SkeletonPacketResult r;
  const auto time = j.find("time");
  if (time == j.end()) return fail("no time");
  if (!read_number(*time, &r.sample.t)) return fail("time is not a finite number");
  if (const auto frame = j.find("frame"); frame != j.end()) {
    if (!frame->is_string() || frame->get<std::string>() != "world_z_up") {
      return fail("frame " + frame->dump() + " is not \"world_z_up\"");
    }
  }
  const auto joints = j.find("joints");
  if (joints == j.end()) return fail("no joints");
  if (!joints->is_object()) return fail("joints is not an object");
  const auto& names = skeleton_joint_names();
  for (auto it = joints->begin(); it != joints->end(); ++it) {
    bool known = false;
    for (const char* n : names) known = known || it.key() == n;
    if (!known) return fail("unknown joint '" + it.key() + "'");
  }
  for (int i = 0; i < kNumSkeletonJoints; ++i) {
    const auto jt = joints->find(names[i]);
    if (jt == joints->end()) return fail(std::string("joint '") + names[i] + "' missing");
    const std::string why = parse_joint(*jt, &r.sample.pos[i], &r.sample.confidence[i]);
    if (!why.empty()) return fail(std::string("joint '") + names[i] + "': " + why);
  }
  r.ok = true;
  return r;
}

std::string format_skeleton_packet(const SkeletonSample& sample) {
  std::string s = "{\"version\":" + std::to_string(kSkeletonPacketVersion) +
                  ",\"time\":" + number_text(sample.t) + ",\"frame\":\"world_z_up\",\"joints\":{";
  const auto& names = skeleton_joint_names();
  for (int i = 0; i < kNumSkeletonJoints; ++i) {
    if (i > 0) s += ',';
    s += std::string("\"") + names[i] + "\":{\"pos\":[" + number_text(sample.pos[i].x()) + ',' +
         number_text(sample.pos[i].y()) + ',' + number_text(sample.pos[i].z()) +
         "],\"conf\":" + number_text(sample.confidence[i]) + '}';
  }
  s += "}}\n";
  return s;
}

SenderClockMap::SenderClockMap(double window_s) : window_s_(window_s) {}

double SenderClockMap::map(double sender_t, double arrival_t) {
  const double diff = arrival_t - sender_t;
  // sliding-window minimum: the deque's differences increase from front to back
  while (!recent_.empty() && recent_.back().second >= diff) recent_.pop_back();
  recent_.emplace_back(arrival_t, diff);
  while (recent_.front().first < arrival_t - window_s_) recent_.pop_front();
  const double mapped = std::max(sender_t + recent_.front().second, last_mapped_);
  last_mapped_ = mapped;
  return mapped;
}

void SenderClockMap::reset() {
  // the sender's new clock starts a new offset; the mapped times still never decrease (two packets
  // microseconds apart, one on each side of a restart, could otherwise swap by the arrival
  // stamps' conversion to CLOCK_MONOTONIC, which is measured afresh for every datagram)
  recent_.clear();
}

void transform_skeleton(const SkeletonTransform& transform, SkeletonSample& sample) {
  for (auto& p : sample.pos) p = transform.rotation * p + transform.translation;
}


SkeletonUdpSource::SkeletonUdpSource(const SkeletonUdpOptions& options)
    : options_(options), buffer_(kMaxSkeletonPacketBytes + 1) {
  const std::string where = "skeleton stream udp 127.0.0.1:" + std::to_string(options.port);
  if (options.port < 0 || options.port > 65535) {
    throw std::runtime_error(where + ": port outside 0..65535");
  }
  fd_ = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw std::runtime_error(where + ": socket: " + std::strerror(errno));
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(options.port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const std::string why = std::strerror(errno);
    close(fd_);
    throw std::runtime_error(where + ": bind: " + why);
  }
  const int one = 1;
  if (setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one) != 0) {
    const std::string why = std::strerror(errno);
    close(fd_);
    throw std::runtime_error(where + ": SO_TIMESTAMPNS: " + why);
  }
  socklen_t len = sizeof addr;
  if (getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len) != 0) {
    const std::string why = std::strerror(errno);
    close(fd_);
    throw std::runtime_error(where + ": getsockname: " + why);
  }
  port_ = ntohs(addr.sin_port);
}

SkeletonUdpSource::~SkeletonUdpSource() {
  if (fd_ >= 0) close(fd_);
}

std::string SkeletonUdpSource::name() const { return "skeleton udp:" + std::to_string(port_); }

void SkeletonUdpSource::take_datagram(std::string_view bytes, double arrival_t,
                                      std::vector<LiveSample>& out) {
  SkeletonPacketResult r = parse_skeleton_packet(bytes);
  if (!r.ok) {
    ++dropped_;
    last_error_ = r.reason;
    return;
  }
  const double sender_t = r.sample.t;
  if (have_last_ && sender_t < last_sender_t_ - options_.restart_s) {
    // the sender started again on a new clock
    clock_.reset();
    ++restarts_;
  } else if (have_last_ && sender_t < last_sender_t_) {
    ++dropped_;
    last_error_ = "time " + number_text(sender_t) + " is before the previous " +
                  number_text(last_sender_t_) + " (reordered packet)";
    return;
  }
  transform_skeleton(options_.transform, r.sample);
  for (const auto& p : r.sample.pos) {
    if (p.cwiseAbs().maxCoeff() > kMaxTrackerPositionM) {
      ++dropped_;
      last_error_ = "a joint is more than 10 m from the world origin after the transform";
      return;
    }
  }
  last_sender_t_ = sender_t;
  have_last_ = true;
  last_arrival_t_ = arrival_t;
  r.sample.t = clock_.map(sender_t, arrival_t);
  out.emplace_back(r.sample);
  ++samples_;
}

ReadResult SkeletonUdpSource::read(std::vector<LiveSample>& out, double timeout_s) {
  pollfd p{fd_, POLLIN, 0};
  const int wait_ms = timeout_s <= 0 ? 0 : static_cast<int>(std::ceil(timeout_s * 1000));
  const int n = poll(&p, 1, wait_ms);
  if (n < 0) {
    if (errno != EINTR) last_error_ = std::string("poll: ") + std::strerror(errno);
    return ReadResult::kOk;
  }
  if (n == 0) return ReadResult::kOk;
  // a bounded batch, so that a flooding sender cannot keep read() from returning
  for (int k = 0; k < kMaxDatagramsPerRead; ++k) {
    iovec iov{buffer_.data(), buffer_.size()};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const ssize_t got = recvmsg(fd_, &msg, MSG_TRUNC);
    if (got < 0) {
      if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
        ++dropped_;
        last_error_ = std::string("recv: ") + std::strerror(errno);
      }
      break;
    }
    const double arrival_t = arrival_time(msg);
    if (static_cast<std::size_t>(got) > kMaxSkeletonPacketBytes) {
      // MSG_TRUNC gives the datagram's real length: one over the limit is malformed
      ++dropped_;
      last_error_ = "packet of " + std::to_string(got) + " bytes is over the " +
                    std::to_string(kMaxSkeletonPacketBytes) + "-byte limit";
      continue;
    }
    take_datagram(std::string_view(buffer_.data(), static_cast<std::size_t>(got)), arrival_t, out);
  }
  return ReadResult::kOk;
}

SourceStatus SkeletonUdpSource::status() const {
  SourceStatus s;
  s.connected = monotonic_now_s() - last_arrival_t_ <= options_.silence_s;
  s.samples = samples_;
  s.dropped = dropped_;
  s.detail = "udp 127.0.0.1:" + std::to_string(port_);
  if (!last_error_.empty()) s.detail += "; last dropped: " + last_error_;
  return s;
}

}  // namespace forcecap

namespace forcecap {

SkeletonUdpSender::SkeletonUdpSender(int port) : port_(port) {
  const std::string where = "skeleton sender to udp 127.0.0.1:" + std::to_string(port);
  if (port <= 0 || port > 65535) throw std::runtime_error(where + ": port outside 1..65535");
  fd_ = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw std::runtime_error(where + ": socket: " + std::strerror(errno));
}

SkeletonUdpSender::~SkeletonUdpSender() {
  if (fd_ >= 0) close(fd_);
}

void SkeletonUdpSender::send(const SkeletonSample& sample) { send_bytes(format_skeleton_packet(sample)); }

void SkeletonUdpSender::send_bytes(std::string_view bytes) {
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port_));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const ssize_t n = sendto(fd_, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&addr), sizeof addr);
  if (n < 0 || static_cast<std::size_t>(n) != bytes.size()) {
    throw std::runtime_error("skeleton sender to udp 127.0.0.1:" + std::to_string(port_) + ": sendto: " +
                             (n < 0 ? std::strerror(errno) : "short write"));
  }
}

}  // namespace forcecap
