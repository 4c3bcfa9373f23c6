// SPDX-License-Identifier: BSD-3-Clause
// coopkin::instances, one group per file (built in parallel): double, 6 and 7 joints. The lists are in
// include/coopkin/detail/instances.hpp; the headers declare them extern in every file that links this library.
#define COOPKIN_DEFINE_INSTANCES
#include "coopkin/coopkin.hpp"
#include "coopkin/detail/instances.hpp"
#include "coopkin/models/powercube.hpp"
#include "coopkin/models/powercube_ik.hpp"

namespace coopkin {
COOPKIN_INSTANCES_COOPERATION(, double, 6, 6)
COOPKIN_INSTANCES_COOPERATION(, double, 6, 7)
COOPKIN_INSTANCES_COOPERATION(, double, 7, 6)
COOPKIN_INSTANCES_COOPERATION(, double, 7, 7)
COOPKIN_INSTANCES_TIME_SCALING(, double, 6, 6)
COOPKIN_INSTANCES_TIME_SCALING(, double, 6, 7)
COOPKIN_INSTANCES_TIME_SCALING(, double, 7, 6)
COOPKIN_INSTANCES_TIME_SCALING(, double, 7, 7)
COOPKIN_INSTANCES_DUAL_TASK(, double, 6, 6)
COOPKIN_INSTANCES_DUAL_TASK(, double, 6, 7)
COOPKIN_INSTANCES_DUAL_TASK(, double, 7, 6)
COOPKIN_INSTANCES_DUAL_TASK(, double, 7, 7)
COOPKIN_INSTANCES_IK(, double, 6)
COOPKIN_INSTANCES_IK(, double, 7)
COOPKIN_INSTANCES_RMRC(, double, 6)
COOPKIN_INSTANCES_RMRC(, double, 7)
COOPKIN_INSTANCES_POWERCUBE(, double)
COOPKIN_INSTANCES_POWERCUBE_IK(, double)
}  // namespace coopkin
