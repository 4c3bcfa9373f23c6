// SPDX-License-Identifier: BSD-3-Clause
// coopkin::instances, one group per file (built in parallel): float, Eigen::Dynamic sizes. The lists are in
// include/coopkin/detail/instances.hpp; the headers declare them extern in every file that links this library.
#define COOPKIN_DEFINE_INSTANCES
#include "coopkin/coopkin.hpp"
#include "coopkin/detail/instances.hpp"
#include "coopkin/models/powercube.hpp"
#include "coopkin/models/powercube_ik.hpp"

namespace coopkin {
COOPKIN_INSTANCES_COOPERATION(, float, Eigen::Dynamic, Eigen::Dynamic)
COOPKIN_INSTANCES_TIME_SCALING(, float, Eigen::Dynamic, Eigen::Dynamic)
COOPKIN_INSTANCES_DUAL_TASK(, float, Eigen::Dynamic, Eigen::Dynamic)
COOPKIN_INSTANCES_IK(, float, Eigen::Dynamic)
COOPKIN_INSTANCES_RMRC(, float, Eigen::Dynamic)
}  // namespace coopkin
