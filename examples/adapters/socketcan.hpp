// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file socketcan.hpp
/// A Linux SocketCAN transport for powercube_can.hpp frames (raw CAN_RAW socket, 11-bit identifiers). Thin: open,
/// send, receive with a timeout, and errors as messages. Linux only.

#include <cerrno>
#include <chrono>
#include <cstring>
#include <string>

#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include "can_bus.hpp"
#include "powercube_can.hpp"

namespace coopkin {
namespace adapters {
namespace powercube {

class SocketCanBus : public CanBus {
 public:
  using CanBus::send;
  SocketCanBus() = default;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;
  ~SocketCanBus() override { close(); }

  /// Open interface `ifname` (e.g. "can0", "vcan0"). False with error() set on failure.
  bool open(const std::string& ifname) {
    close();
    if (ifname.size() >= IFNAMSIZ) return fail("interface name too long: " + ifname);
    fd_ = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd_ < 0) return fail("CAN interface '" + ifname + "': socket(PF_CAN): " + std::strerror(errno));
    ifreq ifr{};
    std::strncpy(ifr.ifr_name, ifname.c_str(), IFNAMSIZ - 1);
    if (::ioctl(fd_, SIOCGIFINDEX, &ifr) < 0) return fail("no CAN interface '" + ifname + "': " + std::strerror(errno));
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) < 0)
      return fail("bind to '" + ifname + "': " + std::strerror(errno));
    return true;
  }
  void close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  bool is_open() const noexcept { return fd_ >= 0; }

  /// Send one standard data frame. Refused (false, error() set): not open, dlc > 8, or an identifier beyond 11 bits
  /// (it is not masked into another, meaningful identifier).
  bool send(const CanFrame& f) override {
    error_.clear();
    if (fd_ < 0) return fail("not open");
    if (f.dlc > 8) return fail("dlc > 8");
    if (f.id > CAN_SFF_MASK) return fail("identifier beyond 11 bits");
    can_frame cf{};
    cf.can_id = f.id & CAN_SFF_MASK;
    cf.can_dlc = f.dlc;
    std::memcpy(cf.data, f.data, f.dlc);
    // A full transmit queue (ENOBUFS: 12 frames back to back exceed the default txqueuelen of 10; raise it with
    // `ip link set can0 txqueuelen 1000`) is waited out for up to kSendWaitMs, then a failure.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(kSendWaitMs);
    for (;;) {
      if (::write(fd_, &cf, sizeof(cf)) == static_cast<ssize_t>(sizeof(cf))) return true;
      if (errno == EINTR) continue;
      if (errno != ENOBUFS && errno != EAGAIN) return fail(std::string("write: ") + std::strerror(errno));
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return fail(std::string("write: the transmit queue stayed full: ") + std::strerror(errno));
      pollfd p{fd_, POLLOUT, 0};
      ::poll(&p, 1, int(left.count()));
    }
  }
  /// Wait up to timeout_ms for a standard data frame. Extended (29-bit), remote and error frames of other nodes are
  /// skipped and counted (skipped(); more than kMaxSkipped in one call is a failure); a poll interrupted by a signal is
  /// resumed. False on timeout (error() empty) or failure (error() set).
  bool receive(CanFrame& f, int timeout_ms) override {
    error_.clear();
    if (fd_ < 0) return fail("not open");
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms > 0 ? timeout_ms : 0);
    for (int skipped_now = 0;;) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      pollfd p{fd_, POLLIN, 0};
      const int r = ::poll(&p, 1, left.count() > 0 ? int(left.count()) : 0);
      if (r == 0) return false;
      if (r < 0) {
        if (errno == EINTR) continue;
        return fail(std::string("poll: ") + std::strerror(errno));
      }
      can_frame cf{};
      if (::read(fd_, &cf, sizeof(cf)) != static_cast<ssize_t>(sizeof(cf))) {
        if (errno == EINTR) continue;
        return fail(std::string("read: ") + std::strerror(errno));
      }
      if ((cf.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) || cf.can_dlc > 8) {
        ++skipped_;  // another node's traffic: bounded by the deadline and by kMaxSkipped per call
        if (++skipped_now >= kMaxSkipped) return fail("only extended, remote or error frames on the bus");
        continue;
      }
      f.id = cf.can_id & CAN_SFF_MASK;
      f.dlc = cf.can_dlc;
      std::memcpy(f.data, cf.data, cf.can_dlc);
      return true;
    }
  }
  static constexpr int kMaxSkipped = 256;
  static constexpr int kSendWaitMs = 2;  ///< how long send() waits out a full transmit queue
  /// Frames receive() skipped (extended, remote, error frames).
  long skipped() const noexcept { return skipped_; }

 private:
  bool fail(const std::string& e) {
    error_ = e;
    return false;
  }
  int fd_{-1};
  long skipped_{0};
};

}  // namespace powercube
}  // namespace adapters
}  // namespace coopkin
