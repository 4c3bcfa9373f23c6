// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file coopkin.hpp
/// Umbrella header of the core library (needs Eigen 3.4 only). The URDF loader (coopkin/urdf.hpp, needs urdfdom) is
/// separate; to_fixed<N>(chain, out) (fixed.hpp) is here.

#include "config.hpp"
#include "types.hpp"
#include "constants.hpp"
#include "status.hpp"
#include "damping.hpp"
#include "chain.hpp"
#include "fixed.hpp"
#include "kinematics.hpp"
#include "grasp.hpp"
#include "pair.hpp"
#include "state.hpp"
#include "redundancy.hpp"
#include "cooperation.hpp"
#include "time_scaling.hpp"
#include "dual_task.hpp"
#include "ik.hpp"
#include "pose_error.hpp"
#include "rmrc.hpp"
#include "screw.hpp"
#include "alignment.hpp"
#include "feedback.hpp"
#include "models/powercube.hpp"
#include "models/powercube_ik.hpp"
#include "workspace.hpp"
#include "solvers.hpp"
