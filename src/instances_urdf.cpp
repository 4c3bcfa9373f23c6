// SPDX-License-Identifier: BSD-3-Clause
// coopkin::instances, the URDF loader's one compiled copy (built when urdfdom is found). A target linking the
// library gets COOPKIN_EXTERN_URDF, and coopkin/urdf.hpp then declares its entry points only.
#define COOPKIN_DEFINE_INSTANCES
#include "coopkin/urdf.hpp"
