// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file tick_log.hpp
/// The run's log, one record per tick, in memory allocated once before the first tick: appending never allocates,
/// and a full log refuses the record (the runner then stops the run and says so) instead of growing.

#include <cstddef>
#include <exception>
#include <vector>

#include "scenario.hpp"

namespace bolt_nut {

/// One logged tick.
struct TickRecord {
  double t;                          ///< [s] end of the period
  int stage;                         ///< 0 registration, 1-5 the paper's stages
  Q qm, qs;                          ///< commanded joints for the end of the period [rad]
  Q qm_read, qs_read;                ///< joints the modules reported in their acknowledgements [rad]
  Vec3 master_marker, slave_marker;  ///< marker 0 of each tool, tracker registered into the base frame [m]
  double misalignment;               ///< measured this tick [m], NaN when a tool was not visible
  double true_misalignment;          ///< the plant's oracle [m]
  double residual;    ///< closed-chain residual (controller's model) of the cooperation layer's commands: the
                      ///< plan's master, before the adjustment layer's correction, and the slave; NaN when
                      ///< the arms are not cooperating [m or rad]
  double solve_time;  ///< the cooperation layer's solve [s], NaN when not cooperating
  bool cooperative;   ///< the cooperation layer solved the slave this tick (grasp is set)
  Pose3 grasp;        ///< T2_T_T1 the solve held at the end of the period (the viewer's grasp frame)
};

/// A log of at most capacity() records, allocated by the constructor (allocated() false when that failed).
class TickLog {
 public:
  explicit TickLog(std::size_t capacity) : asked_(capacity) {
    try {
      records_.reserve(capacity);
    } catch (const std::exception&) {  // bad_alloc, or length_error beyond max_size()
      allocated_ = false;
    }
  }
  /// The constructor could allocate the capacity asked for.
  bool allocated() const { return allocated_; }
  /// The capacity asked for [ticks].
  std::size_t asked() const { return asked_; }
  /// Append r; false (and nothing stored) when the log is full.
  bool push(const TickRecord& r) {
    if (records_.size() == records_.capacity()) return false;
    records_.push_back(r);
    return true;
  }
  std::size_t size() const { return records_.size(); }
  std::size_t capacity() const { return records_.capacity(); }
  bool empty() const { return records_.empty(); }
  const TickRecord& operator[](std::size_t i) const { return records_[i]; }
  const TickRecord& back() const { return records_.back(); }
  /// The records in order (a copy, for the report after the run).
  const std::vector<TickRecord>& records() const { return records_; }

 private:
  std::vector<TickRecord> records_;
  std::size_t asked_;
  bool allocated_ = true;
};

}  // namespace bolt_nut
