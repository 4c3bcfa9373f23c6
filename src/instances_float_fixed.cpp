// SPDX-License-Identifier: BSD-3-Clause
// coopkin::instances, one group per file (built in parallel): float, 6 and 7 joints. The lists are in
// include/coopkin/detail/instances.hpp; the headers declare them extern in every file that links this library.
#define COOPKIN_DEFINE_INSTANCES
#include "coopkin/coopkin.hpp"
#include "coopkin/detail/instances.hpp"
#include "coopkin/models/powercube.hpp"
#include "coopkin/models/powercube_ik.hpp"

namespace coopkin {
COOPKIN_INSTANCES_COOPERATION(, float, 6, 6)
COOPKIN_INSTANCES_COOPERATION(, float, 6, 7)
COOPKIN_INSTANCES_COOPERATION(, float, 7, 6)
COOPKIN_INSTANCES_COOPERATION(, float, 7, 7)
COOPKIN_INSTANCES_TIME_SCALING(, float, 6, 6)
COOPKIN_INSTANCES_TIME_SCALING(, float, 6, 7)
COOPKIN_INSTANCES_TIME_SCALING(, float, 7, 6)
COOPKIN_INSTANCES_TIME_SCALING(, float, 7, 7)
COOPKIN_INSTANCES_DUAL_TASK(, float, 6, 6)
COOPKIN_INSTANCES_DUAL_TASK(, float, 6, 7)
COOPKIN_INSTANCES_DUAL_TASK(, float, 7, 6)
COOPKIN_INSTANCES_DUAL_TASK(, float, 7, 7)
COOPKIN_INSTANCES_IK(, float, 6)
COOPKIN_INSTANCES_IK(, float, 7)
COOPKIN_INSTANCES_RMRC(, float, 6)
COOPKIN_INSTANCES_RMRC(, float, 7)
COOPKIN_INSTANCES_POWERCUBE(, float)
COOPKIN_INSTANCES_POWERCUBE_IK(, float)
}  // namespace coopkin
