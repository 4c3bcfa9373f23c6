// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file pair.hpp
/// Two serial chains in master/slave mode and the slave base pose in the master base frame.
///
/// Frames (paper notation): the master base O2 is the reference frame. The slave base O1 sits at
/// B = O2_T_O1 (`slave_base`). T2 is the master tool frame, T1 the slave tool frame.

#include "chain.hpp"
#include "detail/so3.hpp"
#include "types.hpp"

namespace coopkin {

/// Two chains in master/slave mode and the slave base pose O2_T_O1 in the master base frame (the reference frame).
/// Construct as CooperativePair<S, NM, NS>{master, slave, slave_base}.
template <typename Scalar_, int NM, int NS>
class CooperativePair {
 public:
  using Scalar = Scalar_;            ///< the scalar of both chains
  using Master = Chain<Scalar, NM>;  ///< master chain type (base frame O2)
  using Slave = Chain<Scalar, NS>;   ///< slave chain type (base frame O1)
  static_assert(NS == Eigen::Dynamic || NS >= 6, "the slave needs at least 6 joints to follow a 6-D constraint");

  /// Two default chains at a coincident base (valid only for fixed sizes).
  CooperativePair() = default;
  /// master (base O2 = reference frame), slave (base O1), slave_base = O2_T_O1. Check valid() after building.
  CooperativePair(const Master& master, const Slave& slave, const Pose<Scalar>& slave_base)
      : master_(master),
        slave_(slave),
        base_rotation_(slave_base.linear()),
        base_translation_(slave_base.translation()) {
    if (detail::is_rotation(base_rotation_)) base_rotation_ = detail::orthonormalized<Scalar>(base_rotation_);
    valid_ = master_.valid() && slave_.valid() && slave_.size() >= 6 && detail::is_rotation(base_rotation_) &&
             detail::all_finite(base_translation_);
  }

  /// The master chain (base frame O2).
  const Master& master() const noexcept { return master_; }
  /// The slave chain (base frame O1).
  const Slave& slave() const noexcept { return slave_; }
  /// O2_T_O1: the slave base frame in the master base (reference) frame.
  Pose<Scalar> slave_base() const noexcept {
    Pose<Scalar> T = Pose<Scalar>::Identity();
    T.linear() = base_rotation_;
    T.translation() = base_translation_;
    return T;
  }
  /// O2_R_O1.
  const Matrix3<Scalar>& slave_base_rotation() const noexcept { return base_rotation_; }
  /// Origin of O1 in O2 [m].
  const Vector3<Scalar>& slave_base_translation() const noexcept { return base_translation_; }
  /// Both chains valid, the slave has >= 6 joints, and the base pose is a finite rigid transform (decided once, at
  /// construction: a pair is immutable).
  bool valid() const noexcept { return valid_; }

  /// The same pair in another scalar type.
  template <typename NewScalar>
  CooperativePair<NewScalar, NM, NS> cast() const {
    return CooperativePair<NewScalar, NM, NS>(master_.template cast<NewScalar>(), slave_.template cast<NewScalar>(),
                                              slave_base().template cast<NewScalar>());
  }

 private:
  Master master_{};
  Slave slave_{};
  Matrix3<Scalar> base_rotation_{Matrix3<Scalar>::Identity()};
  Vector3<Scalar> base_translation_{Vector3<Scalar>::Zero()};
  bool valid_{NM != Eigen::Dynamic && NS != Eigen::Dynamic && NS >= 6};  ///< default chains are valid for fixed sizes
};

}  // namespace coopkin
