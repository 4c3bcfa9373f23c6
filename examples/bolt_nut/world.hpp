// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file world.hpp
/// What the controller needs from the world besides its CAN bus and its tracker: to be told that a control period
/// has passed, and, in simulation only, the truth to log. The simulated plant implements it; with real hardware the
/// world passes by itself (the controller paces its ticks) and there is no oracle.

#include "scenario.hpp"

namespace bolt_nut {

class World {
 public:
  virtual ~World() = default;
  /// One control period of dt seconds has passed; qm, qs are the joints the modules reported this tick [rad].
  virtual void period_elapsed(double dt, const Q& qm_reported, const Q& qs_reported) = 0;
  /// The simulation's oracle: the true bolt/nut axis misalignment (eq 19) [m]; NaN when there is none.
  virtual double true_misalignment() const = 0;
};

}  // namespace bolt_nut
