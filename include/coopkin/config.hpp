// coopkin: cooperative master/slave kinematics for two serial arms.
// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file config.hpp
/// Version, the one overridable assertion macro, and the Eigen modules coopkin needs.

#include <Eigen/Core>
#include <Eigen/Geometry>

// The version: the one place it is written. CMake reads these three lines into project(VERSION), which feeds
// coopkinConfigVersion.cmake and coopkin.pc; a plain copy of include/ (firmware) still knows it.
#define COOPKIN_VERSION_MAJOR 0  ///< incompatible API changes
#define COOPKIN_VERSION_MINOR 3  ///< added functionality
#define COOPKIN_VERSION_PATCH 0  ///< fixes

/// Precondition check for programming errors (wrong sizes, out-of-range indices). Compiled out by NDEBUG, like
/// eigen_assert; define COOPKIN_ASSERT before including coopkin to route it elsewhere. Run-time conditions
/// (singular, non-finite, unreachable) are never asserted: they come back as a Status.
#ifndef COOPKIN_ASSERT
#define COOPKIN_ASSERT(x) eigen_assert(x)
#endif
