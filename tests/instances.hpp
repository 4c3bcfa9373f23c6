// SPDX-License-Identifier: BSD-3-Clause
// The test suite's shared template instances (issue 15: compile time).
//
// Most of a test file's compile time was spent instantiating the same solves again (docs/testing.md, "Where the
// time went, and what changed"). The test targets listed in tests/CMakeLists.txt (coopkin_shared_instances) get
// this header as a forced include (-include, so it precedes every line of the file): the entities below are then
// declared `extern template` there and instantiated once, in the coopkin_test_instances library
// (tests/instances_*.cpp, one translation unit per group, built in parallel).
//
// Only targets compiled with the library's own flags may use it: test_no_malloc (EIGEN_RUNTIME_NO_MALLOC),
// test_adversarial (-UNDEBUG), no_exceptions (-fno-exceptions) and the fuzzers (coverage instrumentation) must
// instantiate the solves with their own flags and do not include it; the checks below refuse the first and third.
//
// Every list entry is an explicit instantiation without its leading keyword: the header prefixes `extern`, the
// instances_*.cpp files nothing. The functions are non-inline templates, so `extern template` suppresses their
// instantiation (only inline functions may still be instantiated, C++17 [temp.explicit]/10).
#pragma once

#if defined(EIGEN_RUNTIME_NO_MALLOC)
#error "instances.hpp: a target with EIGEN_RUNTIME_NO_MALLOC must instantiate the solves itself (see above)"
#endif
#if !defined(__cpp_exceptions)
#error "instances.hpp: a target built without exceptions must instantiate the solves itself (see above)"
#endif

#include "coopkin/coopkin.hpp"
#include "coopkin/models/powercube.hpp"
#include "coopkin/models/powercube_ik.hpp"

namespace coopkin {
namespace test_instances {
template <typename S, int N>
using Jv = JointVector<S, N>;
template <typename S, int N>
using RefJv = const Eigen::Ref<const JointVector<S, N>>&;
}  // namespace test_instances
}  // namespace coopkin

// The three levels of the solve core for one (scalar, master size, slave size).
#define COOPKIN_TI_SOLVE_SLAVE_LEVEL(X, L, S, NM, NS)                                                                  \
  X template Status detail::solve_slave<L, S, NM, NS>(                                         \
      const CooperativePair<S, NM, NS>&, test_instances::RefJv<S, NM>,                          \
      test_instances::RefJv<S, NM>, test_instances::RefJv<S, NM>,                              \
      test_instances::RefJv<S, NS>, test_instances::RefJv<S, NS>,                              \
      const Grasp<S>&, const CooperationOptions<S>&, detail::SlaveOutputs<S, NS>,              \
      detail::SlaveScratch<S, NM, NS>&, detail::NullSpaceInput<S, NS>);
#define COOPKIN_TI_SOLVE_SLAVE(X, S, NM, NS)     \
  COOPKIN_TI_SOLVE_SLAVE_LEVEL(X, 1u, S, NM, NS) \
  COOPKIN_TI_SOLVE_SLAVE_LEVEL(X, 2u, S, NM, NS) \
  COOPKIN_TI_SOLVE_SLAVE_LEVEL(X, 3u, S, NM, NS)

// Position-level solves with plain joint vectors as arguments (what the tests pass).
#define COOPKIN_TI_IK(X, S, N)                                                                                         \
  X template IkResult<S, N> inverse_kinematics<S, N, test_instances::Jv<S, N>>(     \
      const Chain<S, N>&, const Pose<S>&,                                                      \
      const Eigen::MatrixBase<test_instances::Jv<S, N>>&, const IkOptions<S>&);
#define COOPKIN_TI_SLAVE_POSITION(X, S, NM, NS)                                                                        \
  X template IkResult<S, NS>                                                                              \
  slave_position<S, NM, NS, test_instances::Jv<S, NM>, test_instances::Jv<S, NS>>( \
      const CooperativePair<S, NM, NS>&, const Eigen::MatrixBase<test_instances::Jv<S, NM>>&, \
      const Grasp<S>&, const Eigen::MatrixBase<test_instances::Jv<S, NS>>&,                   \
      const IkOptions<S>&);
#define COOPKIN_TI_RMRC_STEP(X, S, N)                                                                                  \
  X template RmrcStep<S, N> rmrc_step<S, N, test_instances::Jv<S, N>>(              \
      const Chain<S, N>&, const Eigen::MatrixBase<test_instances::Jv<S, N>>&,                 \
      const Vector6<S>&, const RmrcOptions<S>&);

// Limit-aware time scaling (time_scaling.hpp) with a plain slave joint vector.
#define COOPKIN_TI_TIME_SCALING(X, S, NM, NS)                                                                          \
  X template TimeScaling<S, NS> slave_time_scaling<S, NM, NS, test_instances::Jv<S, NS>>(                             \
      const CooperativePair<S, NM, NS>&, const ArmState<S, NM>&,                                                      \
      const Eigen::MatrixBase<test_instances::Jv<S, NS>>&, const Grasp<S>&, S, const CooperationOptions<S>&);

// The PowerCube model and its closed-form IK.
#define COOPKIN_TI_POWERCUBE(X, S)                                                                                     \
  X template Chain<S, 6> models::powercube6<S>();                                               \
  X template CooperativePair<S, 6, 6> models::powercube_cell<S>();                              \
  X template IkResult<S, 6> models::powercube_ik_nearest<S>(                                   \
      const Chain<S, 6>&, const Pose<S>&, const Vector6<S>&);                       \
  X template models::PowerCubeIkAll<S> models::powercube_ik_all<S>(                            \
      const Chain<S, 6>&, const Pose<S>&, const Vector6<S>&);

// The groups, one translation unit each (tests/instances_<group>.cpp). Listed: what at least two test files
// instantiate (an instance one file uses saves nothing here; measured with clang -ftime-trace, docs/testing.md).
#define COOPKIN_TI_GROUP_FIXED_DOUBLE(X)     \
  COOPKIN_TI_SOLVE_SLAVE(X, double, 6, 6)    \
  COOPKIN_TI_SOLVE_SLAVE(X, double, 6, 7)    \
  COOPKIN_TI_SOLVE_SLAVE(X, double, 7, 7)    \
  COOPKIN_TI_SOLVE_SLAVE(X, double, 7, 6)    \
  COOPKIN_TI_IK(X, double, 6)                \
  COOPKIN_TI_IK(X, double, 7)                \
  COOPKIN_TI_SLAVE_POSITION(X, double, 6, 6) \
  COOPKIN_TI_RMRC_STEP(X, double, 6)         \
  COOPKIN_TI_TIME_SCALING(X, double, 6, 6)   \
  COOPKIN_TI_TIME_SCALING(X, double, 6, 7)   \
  COOPKIN_TI_POWERCUBE(X, double)
#define COOPKIN_TI_GROUP_FIXED_FLOAT(X)   \
  COOPKIN_TI_SOLVE_SLAVE(X, float, 6, 6)  \
  COOPKIN_TI_IK(X, float, 6)              \
  COOPKIN_TI_RMRC_STEP(X, float, 6)       \
  COOPKIN_TI_TIME_SCALING(X, float, 6, 6) \
  COOPKIN_TI_TIME_SCALING(X, float, 6, 7) \
  COOPKIN_TI_POWERCUBE(X, float)
#define COOPKIN_TI_GROUP_DYNAMIC(X)                     \
  COOPKIN_TI_SOLVE_SLAVE(X, double, -1, -1)             \
  COOPKIN_TI_SOLVE_SLAVE_LEVEL(X, 1u, double, 6, -1)    \
  COOPKIN_TI_SOLVE_SLAVE_LEVEL(X, 1u, float, -1, -1)    \
  COOPKIN_TI_RMRC_STEP(X, double, -1)                   \
  COOPKIN_TI_TIME_SCALING(X, double, -1, -1)            \
  COOPKIN_TI_TIME_SCALING(X, float, -1, -1)

#ifndef COOPKIN_TEST_INSTANCES_DEFINE
namespace coopkin {
COOPKIN_TI_GROUP_FIXED_DOUBLE(extern)
COOPKIN_TI_GROUP_FIXED_FLOAT(extern)
COOPKIN_TI_GROUP_DYNAMIC(extern)
}  // namespace coopkin
#endif
