// SPDX-License-Identifier: BSD-3-Clause
// coopkin::instances, one group per file (built in parallel): double, Eigen::Dynamic sizes. The lists are in
// include/coopkin/detail/instances.hpp; the headers declare them extern in every file that links this library.
#define COOPKIN_DEFINE_INSTANCES
#include "coopkin/coopkin.hpp"
#include "coopkin/detail/instances.hpp"
#include "coopkin/models/powercube.hpp"
#include "coopkin/models/powercube_ik.hpp"

namespace coopkin {
COOPKIN_INSTANCES_COOPERATION(, double, Eigen::Dynamic, Eigen::Dynamic)
COOPKIN_INSTANCES_TIME_SCALING(, double, Eigen::Dynamic, Eigen::Dynamic)
COOPKIN_INSTANCES_DUAL_TASK(, double, Eigen::Dynamic, Eigen::Dynamic)
COOPKIN_INSTANCES_IK(, double, Eigen::Dynamic)
COOPKIN_INSTANCES_RMRC(, double, Eigen::Dynamic)
namespace detail {
// The ABI tag of detail/instances.hpp: this library's Eigen alignment.
extern const int COOPKIN_INSTANCES_ABI_TAG = EIGEN_MAX_ALIGN_BYTES;
}  // namespace detail
}  // namespace coopkin
