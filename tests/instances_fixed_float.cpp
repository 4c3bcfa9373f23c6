// SPDX-License-Identifier: BSD-3-Clause
// One group of the test suite's shared template instances (tests/instances.hpp).
#define COOPKIN_TEST_INSTANCES_DEFINE
#include "instances.hpp"

namespace coopkin {
COOPKIN_TI_GROUP_FIXED_FLOAT()
}  // namespace coopkin
