// coopkin: cooperative master/slave kinematics for two serial arms.
// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file config.hpp
/// Version, the one overridable assertion macro, and the Eigen modules coopkin needs.

#include <Eigen/Core>
#include <Eigen/Geometry>

#define COOPKIN_VERSION_MAJOR 0
#define COOPKIN_VERSION_MINOR 1
#define COOPKIN_VERSION_PATCH 0

/// Precondition check for programming errors (wrong sizes, out-of-range indices). Compiled out by NDEBUG, like
/// eigen_assert; define COOPKIN_ASSERT before including coopkin to route it elsewhere. Run-time conditions
/// (singular, non-finite, unreachable) are never asserted: they come back as a Status.
#ifndef COOPKIN_ASSERT
#define COOPKIN_ASSERT(x) eigen_assert(x)
#endif
