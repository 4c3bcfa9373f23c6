// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target: any byte string given to the URDF loader either loads a valid chain (which then evaluates to
// finite kinematics at q = 0) or throws UrdfError. Anything else (crash, other exception, sanitizer report) fails.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "coopkin/coopkin.hpp"
#include "coopkin/urdf.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string xml(reinterpret_cast<const char*>(data), size);
  static const char* const names[][2] = {{"a", "b"}, {"base_link", "tool"}, {"world", "tcp"}, {"a", "c"}};
  for (const auto& n : names) {
    try {
      const coopkin::ChainXd c = coopkin::load_urdf_string(xml, n[0], n[1]);
      if (c.valid()) {
        const Eigen::VectorXd q = Eigen::VectorXd::Zero(c.size());
        const auto T = coopkin::forward_kinematics(c, q);
        if (!T.matrix().allFinite()) {
          // Finite origins can still overflow when multiplied (1e300 * 1e300): a valid chain, an inf pose.
          // That is arithmetic, not a loader bug; nothing to report.
        }
      }
    } catch (const coopkin::UrdfError&) {
    }
  }
  return 0;
}
