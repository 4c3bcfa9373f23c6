// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file detail/instances.hpp
/// The precompiled instances (target coopkin::instances, built with -DCOOPKIN_BUILD_INSTANCES=ON): double and
/// float; chains of Eigen::Dynamic, 6 and 7 joints; pairs (Dynamic, Dynamic), (6, 6), (6, 7), (7, 6), (7, 7). Linking
/// coopkin::instances defines COOPKIN_EXTERN_INSTANCES: each header then declares its entries `extern template`
/// (at its end), so a consumer's file compiles none of these solves and the linker takes them from the library.
/// Other sizes, scalars and argument types are instantiated in the consumer as usual (header-only). The library's
/// sources (src/instances_*.cpp) define COOPKIN_DEFINE_INSTANCES and expand the same lists without `extern`.
///
/// Each list takes X (`extern` or nothing) and the sizes; every entry is an explicit instantiation without its
/// leading keyword. The functions are non-inline templates, so `extern template` suppresses their instantiation
/// (C++17 [temp.explicit]/10).

#if defined(COOPKIN_EXTERN_INSTANCES) && !defined(COOPKIN_DEFINE_INSTANCES)
#if defined(EIGEN_RUNTIME_NO_MALLOC) && !defined(COOPKIN_INSTANCES_GUARDED)
#error \
    "coopkin::instances was compiled without EIGEN_RUNTIME_NO_MALLOC: a target that defines it must not link \
coopkin::instances (its solves would not be checked)"
#endif
#endif

#include "../types.hpp"

#define COOPKIN_INSTANCES_REF_(S, N) const Eigen::Ref<const JointVector<S, N>>&

// ---- cooperation.hpp: the slave solve core (three levels) and the calls on a pair ----------------------------------
#define COOPKIN_INSTANCES_SOLVE_SLAVE_(X, L, S, NM, NS)                                                             \
  X template Status detail::solve_slave<L, S, NM, NS>(                                                              \
      const CooperativePair<S, NM, NS>&, COOPKIN_INSTANCES_REF_(S, NM), COOPKIN_INSTANCES_REF_(S, NM),              \
      COOPKIN_INSTANCES_REF_(S, NM), COOPKIN_INSTANCES_REF_(S, NS), COOPKIN_INSTANCES_REF_(S, NS), const Grasp<S>&, \
      const CooperationOptions<S>&, detail::SlaveOutputs<S, NS>, detail::SlaveScratch<S, NM, NS>&,                  \
      detail::NullSpaceInput<S, NS>);
#define COOPKIN_INSTANCES_COOPERATION(X, S, NM, NS)                                                                    \
  COOPKIN_INSTANCES_SOLVE_SLAVE_(X, 1u, S, NM, NS)                                                                     \
  COOPKIN_INSTANCES_SOLVE_SLAVE_(X, 2u, S, NM, NS)                                                                     \
  COOPKIN_INSTANCES_SOLVE_SLAVE_(X, 3u, S, NM, NS)                                                                     \
  X template VelocityResult<S, NS> slave_velocity<S, NM, NS>(const CooperativePair<S, NM, NS>&,                        \
                                                             const ArmState<S, NM>&, const ArmState<S, NS>&,           \
                                                             const Grasp<S>&, const CooperationOptions<S>&);           \
  X template VelocityResult<S, NS> slave_velocity<S, NM, NS>(                                                          \
      const CooperativePair<S, NM, NS>&, const ArmState<S, NM>&, const ArmState<S, NS>&, const Grasp<S>&,              \
      const JointVector<S, NS>&, const CooperationOptions<S>&);                                                        \
  X template AccelerationResult<S, NS> slave_acceleration<S, NM, NS>(const CooperativePair<S, NM, NS>&,                \
                                                                     const ArmState<S, NM>&, const ArmState<S, NS>&,   \
                                                                     const Grasp<S>&, const CooperationOptions<S>&);   \
  X template SlaveRatesResult<S, NS> slave_rates<S, NM, NS>(const CooperativePair<S, NM, NS>&, const ArmState<S, NM>&, \
                                                            const ArmState<S, NS>&, const Grasp<S>&,                   \
                                                            const CooperationOptions<S>&);                             \
  X template SlaveRatesResult<S, NS> slave_rates<S, NM, NS>(                                                           \
      const CooperativePair<S, NM, NS>&, const ArmState<S, NM>&, const ArmState<S, NS>&, const Grasp<S>&,              \
      const JointVector<S, NS>&, const JointVector<S, NS>&, const CooperationOptions<S>&);                             \
  X template IkResult<S, NS> slave_position<S, NM, NS>(const CooperativePair<S, NM, NS>&, const ArmState<S, NM>&,      \
                                                       const ArmState<S, NS>&, const Grasp<S>&, const IkOptions<S>&);  \
  X template Pose<S> slave_target<S, NM, NS>(const CooperativePair<S, NM, NS>&, const ArmState<S, NM>&,                \
                                             const Grasp<S>&);                                                         \
  X template Grasp<S> closing_grasp<S, NM, NS>(const CooperativePair<S, NM, NS>&, const ArmState<S, NM>&,              \
                                               const ArmState<S, NS>&, const Vector3<S>&);                             \
  X template Vector6<S> constraint_residual<S, NM, NS>(const CooperativePair<S, NM, NS>&, const ArmState<S, NM>&,      \
                                                       const ArmState<S, NS>&, const Grasp<S>&);

// ---- time_scaling.hpp --------------------------------------------------------------------------------------------
#define COOPKIN_INSTANCES_TIME_SCALING(X, S, NM, NS)                                                                \
  X template TimeScalingResult<S, NS> slave_time_scaling<S, NM, NS>(const CooperativePair<S, NM, NS>&,              \
                                                                    const ArmState<S, NM>&, const ArmState<S, NS>&, \
                                                                    const Grasp<S>&, S, const CooperationOptions<S>&);

// ---- dual_task.hpp: the symmetric solve core and its calls --------------------------------------------------------
#define COOPKIN_INSTANCES_DUAL_TASK(X, S, NM, NS)                                                                     \
  X template Status detail::dual_task_solve<S, NM, NS>(                                                               \
      const CooperativePair<S, NM, NS>&, const ArmState<S, NM>&, const ArmState<S, NS>&, const DualTaskMotion<S>&,    \
      const DualTaskOptions<S>&, DualTaskRatesResult<S, NM, NS>&, detail::DualScratch<S, NM, NS>&);                   \
  X template DualTaskRatesResult<S, NM, NS> dual_task_rates<S, NM, NS>(                                               \
      const CooperativePair<S, NM, NS>&, const ArmState<S, NM>&, const ArmState<S, NS>&, const DualTaskMotion<S>&,    \
      const DualTaskOptions<S>&);                                                                                     \
  X template DualTaskMotion<S> dual_task_motion<S, NM, NS>(const CooperativePair<S, NM, NS>&, const ArmState<S, NM>&, \
                                                           const ArmState<S, NS>&, const DualTaskOptions<S>&);        \
  X template DualTaskJacobian<S, NM, NS> dual_task_jacobian<S, NM, NS>(                                               \
      const CooperativePair<S, NM, NS>&, const ArmState<S, NM>&, const ArmState<S, NS>&, const DualTaskOptions<S>&);  \
  X template DualTaskScalingResult<S, NM, NS> dual_task_time_scaling<S, NM, NS>(                                      \
      const CooperativePair<S, NM, NS>&, const ArmState<S, NM>&, const ArmState<S, NS>&, const DualTaskMotion<S>&, S, \
      const DualTaskOptions<S>&);

// ---- ik.hpp and rmrc.hpp: one chain, joint vectors of the chain's own type ----------------------------------------
#define COOPKIN_INSTANCES_IK(X, S, N)                                                                       \
  X template Status detail::ik_solve<S, N, JointVector<S, N>>(                                              \
      const Chain<S, N>&, const Pose<S>&, const Eigen::MatrixBase<JointVector<S, N>>&, const IkOptions<S>&, \
      IkResult<S, N>&, detail::IkScratch<S, N>&);                                                           \
  X template IkResult<S, N> inverse_kinematics<S, N, JointVector<S, N>>(                                    \
      const Chain<S, N>&, const Eigen::MatrixBase<JointVector<S, N>>&, const Pose<S>&, const IkOptions<S>&);
#define COOPKIN_INSTANCES_RMRC(X, S, N)                                                                          \
  X template Status detail::rmrc_solve<S, N, JointVector<S, N>>(                                                 \
      const Chain<S, N>&, const Eigen::MatrixBase<JointVector<S, N>>&, const Vector6<S>&, const RmrcOptions<S>&, \
      RmrcStepResult<S, N>&, detail::RmrcScratch<S, N>&);                                                        \
  X template RmrcStepResult<S, N> rmrc_step<S, N, JointVector<S, N>>(                                            \
      const Chain<S, N>&, const Eigen::MatrixBase<JointVector<S, N>>&, const Vector6<S>&, const RmrcOptions<S>&);

// ---- models/powercube.hpp and models/powercube_ik.hpp -------------------------------------------------------------
#define COOPKIN_INSTANCES_POWERCUBE(X, S)         \
  X template Chain<S, 6> models::powercube6<S>(); \
  X template CooperativePair<S, 6, 6> models::powercube_cell<S>();
#define COOPKIN_INSTANCES_POWERCUBE_IK(X, S)                                                                        \
  X template IkResult<S, 6> models::powercube_ik_nearest<S>(const Chain<S, 6>&, const Pose<S>&, const Vector6<S>&); \
  X template models::PowerCubeIkResult<S> models::powercube_ik_all<S>(const Chain<S, 6>&, const Pose<S>&,           \
                                                                      const Vector6<S>&);

// ---- the sizes ---------------------------------------------------------------------------------------------------
#define COOPKIN_INSTANCES_FOR_PAIRS(M, X, S) \
  M(X, S, Eigen::Dynamic, Eigen::Dynamic) M(X, S, 6, 6) M(X, S, 6, 7) M(X, S, 7, 6) M(X, S, 7, 7)
#define COOPKIN_INSTANCES_FOR_CHAINS(M, X, S) M(X, S, Eigen::Dynamic) M(X, S, 6) M(X, S, 7)

// ---- the ABI check: a consumer whose Eigen alignment differs from the library's fails to link, naming it ----------
// (The test suite's guarded instances, COOPKIN_INSTANCES_GUARDED: the same sources with Eigen's allocation guard and
// the asserts on, tagged apart, so that neither kind links where the other is expected.)
#if defined(COOPKIN_INSTANCES_GUARDED)
#define COOPKIN_INSTANCES_ABI_TAG2_(a, s) instances_built_with_EIGEN_MAX_ALIGN_BYTES_##a##_STATIC_##s##_GUARDED
#else
#define COOPKIN_INSTANCES_ABI_TAG2_(a, s) instances_built_with_EIGEN_MAX_ALIGN_BYTES_##a##_STATIC_##s
#endif
#define COOPKIN_INSTANCES_ABI_TAG_(a, s) COOPKIN_INSTANCES_ABI_TAG2_(a, s)
#define COOPKIN_INSTANCES_ABI_TAG COOPKIN_INSTANCES_ABI_TAG_(EIGEN_MAX_ALIGN_BYTES, EIGEN_MAX_STATIC_ALIGN_BYTES)
namespace coopkin {
namespace detail {
extern const int COOPKIN_INSTANCES_ABI_TAG;
#if defined(COOPKIN_EXTERN_INSTANCES) && !defined(COOPKIN_DEFINE_INSTANCES)
/// Referenced from every file that uses the instances: an undefined reference to
/// instances_built_with_EIGEN_MAX_ALIGN_BYTES_<n>_STATIC_<m> means coopkin::instances was compiled with another
/// alignment (another -march, or EIGEN_MAX_ALIGN_BYTES / EIGEN_MAX_STATIC_ALIGN_BYTES set differently): build both
/// with the same flags. Not checked, and as binding: NDEBUG and a COOPKIN_ASSERT override must match too (the
/// library's solves use its own).
[[gnu::used]] static const int* const instances_abi_check = &COOPKIN_INSTANCES_ABI_TAG;
#endif
}  // namespace detail
}  // namespace coopkin
