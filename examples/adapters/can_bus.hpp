// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file can_bus.hpp
/// The one CAN bus interface of the adapters: SimulatedBus (sim_powercube.hpp) and SocketCanBus (socketcan.hpp)
/// implement it with the same signatures, so a driver (powercube_arm.hpp) or a program written against CanBus runs
/// unchanged on the simulator and on a real bus.

#include <string>

#include "powercube_can.hpp"

namespace coopkin {
namespace adapters {
namespace powercube {

class CanBus {
 public:
  virtual ~CanBus() = default;
  /// Send one standard data frame. False (error() says why) when the frame cannot be sent: dlc > 8, an identifier
  /// beyond 11 bits, a closed or failed transport.
  virtual bool send(const CanFrame& f) = 0;
  /// Wait up to timeout_ms (0: do not wait) for the next received frame. False on timeout (error() empty) or on a
  /// transport failure (error() set). A simulated bus answers at once: its replies are queued when the frame that
  /// asks for them is sent, so a timeout there means that no reply is coming.
  virtual bool receive(CanFrame& f, int timeout_ms) = 0;
  /// The last failure, empty when the last receive() timed out or nothing failed yet.
  const std::string& error() const noexcept { return error_; }
  /// Send what an encoder built; an encoder's refusal (a bad module id) is never put on the bus: false, and
  /// refused() counts it.
  bool send(const Encoded& e) {
    if (!e.ok()) {
      ++refused_;
      error_ = std::string("encoder refused the frame: ") + to_string(e.error);
      return false;
    }
    return send(e.frame);
  }
  /// Encoder refusals handed to send(const Encoded&).
  long refused() const noexcept { return refused_; }

 protected:
  CanBus() = default;
  CanBus(const CanBus&) = default;
  CanBus& operator=(const CanBus&) = default;
  std::string error_;  ///< what error() returns; implementations set it

 private:
  long refused_{0};
};

}  // namespace powercube
}  // namespace adapters
}  // namespace coopkin
