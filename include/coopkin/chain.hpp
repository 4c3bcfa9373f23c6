// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file chain.hpp
/// The serial-chain model: joints with URDF origin semantics, a tool transform, and joint limits.
/// A Chain is immutable once built (Pinocchio's Model idea): algorithms take it by const reference, so one chain
/// can serve many threads. Storage is fixed-size (std::array) for compile-time N and std::vector for Eigen::Dynamic.

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "config.hpp"
#include "constants.hpp"
#include "detail/so3.hpp"
#include "types.hpp"

namespace coopkin {

/// URDF roll-pitch-yaw: R = Rz(yaw) * Ry(pitch) * Rx(roll), fixed axes of the parent frame.
/// \param roll, pitch, yaw the angles [rad], finite
/// \return parent_R_child, 3 x 3
template <typename Scalar>
Matrix3<Scalar> rpy_to_rotation(Scalar roll, Scalar pitch, Scalar yaw) noexcept {
  return (Eigen::AngleAxis<Scalar>(yaw, Vector3<Scalar>::UnitZ()) *
          Eigen::AngleAxis<Scalar>(pitch, Vector3<Scalar>::UnitY()) *
          Eigen::AngleAxis<Scalar>(roll, Vector3<Scalar>::UnitX()))
      .toRotationMatrix();
}

/// Pose from a URDF origin: a translation and roll-pitch-yaw.
/// \param xyz the translation [m], finite
/// \param rpy roll, pitch, yaw [rad] (rpy_to_rotation), finite
/// \return parent_T_child
template <typename Scalar>
Pose<Scalar> make_pose(const Vector3<Scalar>& xyz, const Vector3<Scalar>& rpy) noexcept {
  Pose<Scalar> T = Pose<Scalar>::Identity();
  T.linear() = rpy_to_rotation(rpy.x(), rpy.y(), rpy.z());
  T.translation() = xyz;
  return T;
}

/// Kind of a joint: revolute (value in rad, rotation about the axis) or prismatic (value in m, along the axis).
enum class JointType : std::uint8_t { revolute, prismatic };

/// Joint limits: position [rad or m], speed [rad/s or m/s], acceleration [rad/s^2 or m/s^2].
/// Unlimited is +-infinity (URDF "continuous" joints, or unknown speed limits).
template <typename Scalar>
struct JointLimits {
  Scalar lower{-std::numeric_limits<Scalar>::infinity()};        ///< lowest position [rad or m]
  Scalar upper{std::numeric_limits<Scalar>::infinity()};         ///< highest position [rad or m], >= lower
  Scalar velocity{std::numeric_limits<Scalar>::infinity()};      ///< speed bound [rad/s or m/s], >= 0
  Scalar acceleration{std::numeric_limits<Scalar>::infinity()};  ///< acceleration bound [rad/s^2 or m/s^2], >= 0
};

/// One joint. Frame convention (URDF): the joint frame sits at `origin` expressed in the previous joint frame (the
/// chain base frame for joint 0); the joint moves its child about/along `axis`, a unit vector in the joint frame.
/// Build joints with Joint::revolute / Joint::prismatic, which normalise the axis and precompute the fast paths.
template <typename Scalar>
class Joint {
 public:
  /// A revolute joint about +z with zero origin and no limits.
  Joint() = default;

  /// Revolute joint: `origin` = parent_T_joint (the URDF origin element), `axis` in the joint frame (normalised here; a
  /// zero or non-finite axis makes the joint invalid), limits in rad, rad/s, rad/s^2.
  static Joint revolute(const Pose<Scalar>& origin, const Vector3<Scalar>& axis,
                        const JointLimits<Scalar>& limits = {}) {
    return Joint(JointType::revolute, origin.linear(), origin.translation(), axis, limits);
  }
  /// Prismatic joint: as revolute, with limits in m, m/s, m/s^2.
  static Joint prismatic(const Pose<Scalar>& origin, const Vector3<Scalar>& axis,
                         const JointLimits<Scalar>& limits = {}) {
    return Joint(JointType::prismatic, origin.linear(), origin.translation(), axis, limits);
  }
  /// General constructor from a rotation and translation (origin of the joint frame in the parent joint frame).
  Joint(JointType type, const Matrix3<Scalar>& origin_rotation, const Vector3<Scalar>& origin_translation,
        const Vector3<Scalar>& axis, const JointLimits<Scalar>& limits)
      : origin_rotation_(origin_rotation),
        origin_translation_(origin_translation),
        axis_(axis),
        limits_(limits),
        type_(type) {
    using std::sqrt;
    // Scale by the largest component before normalising, so that a huge finite axis (|a| ~ 1e200) neither
    // overflows to a zero axis nor a tiny one underflows.
    const Scalar amax = detail::all_finite(axis) ? axis.cwiseAbs().maxCoeff() : Scalar(0);
    const Scalar n = amax > Scalar(0) ? (axis / amax).norm() : Scalar(0);
    if (n > Scalar(0)) axis_ = (axis / amax) / n;
    axis_index_ = -1;  // general axis unless it snaps to a coordinate axis below
    axis_sign_ = 1;
    const Scalar snap = Constants<Scalar>::axis_snap();
    for (int k = 0; k < 3; ++k) {
      if ((axis_ - Vector3<Scalar>::Unit(k)).norm() <= snap) {
        axis_index_ = static_cast<std::int8_t>(k);
        axis_sign_ = 1;
      } else if ((axis_ + Vector3<Scalar>::Unit(k)).norm() <= snap) {
        axis_index_ = static_cast<std::int8_t>(k);
        axis_sign_ = -1;
      }
    }
    if (axis_index_ >= 0) axis_ = Scalar(axis_sign_) * Vector3<Scalar>::Unit(axis_index_);
    origin_is_pure_translation_ = (origin_rotation_ - Matrix3<Scalar>::Identity()).cwiseAbs().maxCoeff() == Scalar(0);
    // A range needs a finite side to hold any finite position: lower = upper = +inf (or -inf) is invalid.
    const Scalar inf = std::numeric_limits<Scalar>::infinity();
    const bool range_holds_a_value = !(limits_.lower == inf) && !(limits_.upper == -inf);
    valid_ = n > Scalar(0) && range_holds_a_value && detail::all_finite(axis) &&
             detail::is_rotation(origin_rotation_) && detail::all_finite(origin_translation_) &&
             !(limits_.lower > limits_.upper) && !(limits_.velocity < Scalar(0)) &&
             !(limits_.acceleration < Scalar(0)) && limits_.lower == limits_.lower && limits_.upper == limits_.upper &&
             limits_.velocity == limits_.velocity && limits_.acceleration == limits_.acceleration;
    // Accepted near-rotations (6-digit URDF origins) are made exactly rigid: a product of many of them would
    // otherwise drift out of SO(3) (7 such joints: |R^T R - I| = 4e-6, beyond what the solves accept).
    if (valid_) {
      origin_rotation_ = detail::orthonormalized<Scalar>(origin_rotation_);
      origin_is_pure_translation_ = (origin_rotation_ - Matrix3<Scalar>::Identity()).cwiseAbs().maxCoeff() == Scalar(0);
    }
  }

  /// Revolute or prismatic.
  JointType type() const noexcept { return type_; }
  /// Rotation of the joint frame in the parent joint frame.
  const Matrix3<Scalar>& origin_rotation() const noexcept { return origin_rotation_; }
  /// Origin of the joint frame in the parent joint frame [m].
  const Vector3<Scalar>& origin_translation() const noexcept { return origin_translation_; }
  /// parent_T_joint at zero joint value.
  Pose<Scalar> origin() const noexcept {
    Pose<Scalar> T = Pose<Scalar>::Identity();
    T.linear() = origin_rotation_;
    T.translation() = origin_translation_;
    return T;
  }
  /// Unit axis in the joint frame.
  const Vector3<Scalar>& axis() const noexcept { return axis_; }
  /// Position, speed and acceleration limits.
  const JointLimits<Scalar>& limits() const noexcept { return limits_; }
  /// False when the axis is zero or non-finite, the origin is not a rotation (to orthonormal_tolerance; an accepted
  /// near-rotation is projected onto SO(3)) + finite translation, or the limits are inconsistent (lower > upper,
  /// lower = +inf or upper = -inf, negative or NaN speed/acceleration).
  bool valid() const noexcept { return valid_; }

  /// Fast-path data: axis_index() is 0/1/2 when the axis is +-x/+-y/+-z (then axis_sign() is +-1), else -1.
  int axis_index() const noexcept { return axis_index_; }
  /// +1 or -1 along the coordinate axis of axis_index() (meaningless when that is -1).
  int axis_sign() const noexcept { return axis_sign_; }
  /// True when the origin rotation is exactly the identity (fast path).
  bool origin_is_pure_translation() const noexcept { return origin_is_pure_translation_; }

  /// The same joint in another scalar type.
  template <typename NewScalar>
  Joint<NewScalar> cast() const {
    JointLimits<NewScalar> l{NewScalar(limits_.lower), NewScalar(limits_.upper), NewScalar(limits_.velocity),
                             NewScalar(limits_.acceleration)};
    return Joint<NewScalar>(type_, origin_rotation_.template cast<NewScalar>(),
                            origin_translation_.template cast<NewScalar>(), axis_.template cast<NewScalar>(), l);
  }

 private:
  Matrix3<Scalar> origin_rotation_{Matrix3<Scalar>::Identity()};
  Vector3<Scalar> origin_translation_{Vector3<Scalar>::Zero()};
  Vector3<Scalar> axis_{Vector3<Scalar>::UnitZ()};
  JointLimits<Scalar> limits_{};
  JointType type_{JointType::revolute};
  std::int8_t axis_index_{2};
  std::int8_t axis_sign_{1};
  bool origin_is_pure_translation_{true};
  bool valid_{true};
};

namespace detail {
/// The joint names a fixed-size chain does not keep (firmware chains carry no strings).
struct NoJointNames {};
}  // namespace detail

/// A serial chain of N joints (N = Eigen::Dynamic for chains loaded at run time) with a fixed tool transform after
/// the last joint. Frames: the chain base frame is joint 0's parent; `tool` is the tool frame expressed in the last
/// joint's (moved) frame. Run-time-sized chains also keep their joints' names (load_urdf fills them from the file),
/// so a controller maps its own joint order once, with joint_index(); fixed-size chains keep none (no strings on
/// firmware).
template <typename Scalar_, int N>
class Chain {
 public:
  using Scalar = Scalar_;                           ///< float, double or an autodiff scalar
  static constexpr int joints_at_compile_time = N;  ///< N, or Eigen::Dynamic
  using JointT = Joint<Scalar>;                     ///< the joint type
  /// Joint storage: std::array for fixed N (no heap), std::vector for Eigen::Dynamic.
  using Joints = std::conditional_t<N == Eigen::Dynamic, std::vector<JointT>, std::array<JointT, (N > 0 ? N : 1)>>;
  using Configuration = JointVector<Scalar, N>;  ///< joint vector (size N)
  /// Joint names: std::vector<std::string> for Eigen::Dynamic, nothing for fixed N.
  using JointNames = std::conditional_t<N == Eigen::Dynamic, std::vector<std::string>, detail::NoJointNames>;

  static_assert(N == Eigen::Dynamic || N > 0, "a chain needs at least one joint");

  Chain() = default;

  /// Build from joints and a tool pose (tool frame in the last joint frame).
  explicit Chain(const Joints& joints, const Pose<Scalar>& tool = Pose<Scalar>::Identity())
      : joints_(joints), tool_rotation_(tool.linear()), tool_translation_(tool.translation()) {
    valid_ = size() > 0 && detail::is_rotation(tool_rotation_) && detail::all_finite(tool_translation_);
    if (valid_) tool_rotation_ = detail::orthonormalized<Scalar>(tool_rotation_);
    if constexpr (N == Eigen::Dynamic) names_.resize(joints_.size());
    for (int i = 0; i < size(); ++i) valid_ = valid_ && joints_[static_cast<std::size_t>(i)].valid();
    using std::abs;
    reach_ = tool_translation_.norm();
    for (const JointT& j : joints_) {
      reach_ += j.origin_translation().norm();
      if (j.type() == JointType::prismatic) {
        const Scalar lo = abs(j.limits().lower), hi = abs(j.limits().upper);
        reach_ += lo > hi ? lo : hi;
      }
    }
    // Plain floating-point chains only: an autodiff chain takes the general inverse (the same numbers).
    if constexpr (std::is_floating_point<Scalar>::value) {
      if (valid_) detect_spherical_wrist();
    }
  }

  /// Build a run-time-sized chain from joints, a tool pose and one name per joint (what load_urdf does). The chain
  /// is invalid when the count of names differs from the count of joints, or a name is empty or repeated.
  template <int M = N, std::enable_if_t<M == Eigen::Dynamic, int> = 0>
  Chain(const Joints& joints, const Pose<Scalar>& tool, JointNames names) : Chain(joints, tool) {
    const bool counted = names.size() == joints_.size();
    bool distinct = counted;
    for (std::size_t i = 0; distinct && i < names.size(); ++i) {
      distinct = !names[i].empty();
      for (std::size_t k = 0; distinct && k < i; ++k) distinct = names[k] != names[i];
    }
    valid_ = valid_ && distinct;
    if (counted) names_ = std::move(names);
  }

  /// Number of joints.
  int size() const noexcept { return static_cast<int>(joints_.size()); }
  /// Name of joint i ("" when the chain was built without names). Run-time-sized chains only.
  template <int M = N, std::enable_if_t<M == Eigen::Dynamic, int> = 0>
  const std::string& joint_name(int i) const noexcept {
    COOPKIN_ASSERT(i >= 0 && i < size());
    return names_[static_cast<std::size_t>(i)];
  }
  /// All joint names, base to tip (one per joint; "" where none was given). Run-time-sized chains only.
  template <int M = N, std::enable_if_t<M == Eigen::Dynamic, int> = 0>
  const JointNames& joint_names() const noexcept {
    return names_;
  }
  /// Index of the joint named `name`, -1 when no joint has that name (an empty name is never found). Run-time-sized
  /// chains only; a linear search, meant for configure time (build the controller's index map once).
  template <int M = N, std::enable_if_t<M == Eigen::Dynamic, int> = 0>
  int joint_index(std::string_view name) const noexcept {
    if (name.empty()) return -1;
    for (std::size_t i = 0; i < names_.size(); ++i)
      if (names_[i] == name) return static_cast<int>(i);
    return -1;
  }
  /// Joint i (0 <= i < size(), asserted in debug builds).
  const JointT& joint(int i) const noexcept {
    COOPKIN_ASSERT(i >= 0 && i < size());
    return joints_[static_cast<std::size_t>(i)];
  }
  /// All joints, base to tip.
  const Joints& joints() const noexcept { return joints_; }
  /// Rotation of the tool frame in the last joint frame.
  const Matrix3<Scalar>& tool_rotation() const noexcept { return tool_rotation_; }
  /// Tool origin in the last joint frame [m].
  const Vector3<Scalar>& tool_translation() const noexcept { return tool_translation_; }
  /// lastjoint_T_tool.
  Pose<Scalar> tool() const noexcept {
    Pose<Scalar> T = Pose<Scalar>::Identity();
    T.linear() = tool_rotation_;
    T.translation() = tool_translation_;
    return T;
  }
  /// False when any joint is invalid (see Joint::valid) or the tool pose is not a finite rigid transform. Every
  /// solve checks this flag and answers Status::invalid_input for an invalid chain.
  bool valid() const noexcept { return valid_; }
  /// Upper bound [m] on the distance of the tool origin from the base origin over all joint values within the
  /// limits: the sum of the link offsets (joint origins and tool) plus the prismatic travel. Infinite for an
  /// unlimited prismatic joint. inverse_kinematics answers Status::unreachable at once for targets beyond it.
  Scalar reach() const noexcept { return reach_; }
  /// Index of the first invalid joint, size() if only the tool is invalid, -1 when the chain is valid.
  int first_invalid_joint() const noexcept {
    for (int i = 0; i < size(); ++i)
      if (!joint(i).valid()) return i;
    return valid_ ? -1 : size();
  }

  /// True for a 6-joint chain whose last three joints are revolute with axes through one point, the wrist centre
  /// (decided when the chain is built, to Constants::analytic_singular() [m] times 1 + the wrist's link offsets). The
  /// constraint solves then invert the Jacobian by blocks at the wrist centre (two 3x3 inverses) instead of as a whole;
  /// the result is the same.
  bool has_spherical_wrist() const noexcept { return spherical_wrist_; }
  /// The wrist centre in tool-frame coordinates [m] (constant: every wrist joint rotates about it); zero when
  /// has_spherical_wrist() is false.
  const Vector3<Scalar>& wrist_center_in_tool() const noexcept { return wrist_center_tool_; }

  /// Lower position limits [rad or m] (-inf where unlimited).
  Configuration lower_limits() const {
    return limit_vector([](const JointLimits<Scalar>& l) { return l.lower; });
  }
  /// Upper position limits [rad or m] (+inf where unlimited).
  Configuration upper_limits() const {
    return limit_vector([](const JointLimits<Scalar>& l) { return l.upper; });
  }
  /// Speed limits [rad/s or m/s].
  Configuration velocity_limits() const {
    return limit_vector([](const JointLimits<Scalar>& l) { return l.velocity; });
  }
  /// Acceleration limits [rad/s^2 or m/s^2].
  Configuration acceleration_limits() const {
    return limit_vector([](const JointLimits<Scalar>& l) { return l.acceleration; });
  }

  /// True when every q(i) is inside [lower, upper] of joint i (NaN counts as outside), for any number of joints.
  template <typename Derived>
  bool within_position_limits(const Eigen::MatrixBase<Derived>& q) const noexcept {
    COOPKIN_ASSERT(q.size() == size());
    for (int i = 0; i < size(); ++i) {
      const auto& l = joint(i).limits();
      if (!(q(i) >= l.lower && q(i) <= l.upper)) return false;
    }
    return true;
  }

  /// The same chain in another scalar type (float <-> double, or an autodiff scalar).
  template <typename NewScalar>
  Chain<NewScalar, N> cast() const {
    typename Chain<NewScalar, N>::Joints out{};
    if constexpr (N == Eigen::Dynamic) out.resize(joints_.size());
    for (std::size_t i = 0; i < joints_.size(); ++i) out[i] = joints_[i].template cast<NewScalar>();
    Pose<NewScalar> t = Pose<NewScalar>::Identity();
    t.linear() = tool_rotation_.template cast<NewScalar>();
    t.translation() = tool_translation_.template cast<NewScalar>();
    if constexpr (N == Eigen::Dynamic) {
      bool named = false;
      for (const std::string& n : names_) named = named || !n.empty();
      if (named) return Chain<NewScalar, N>(out, t, names_);
    }
    return Chain<NewScalar, N>(out, t);
  }

 private:
  /// The point nearest (least squares) to the last three joint axes at q = 0, accepted as the wrist centre when it
  /// lies on all three within analytic_singular() (scaled by the chain's reach): that property does not depend on
  /// the joint values, since each wrist joint rotates about a line through it.
  void detect_spherical_wrist() noexcept {
    if (size() != 6) return;
    for (int i = 3; i < 6; ++i)
      if (joint(i).type() != JointType::revolute) return;
    // Frames from joint 3's origin frame (its rotation at 0): points and directions of the three axes.
    Matrix3<Scalar> R = Matrix3<Scalar>::Identity();
    Vector3<Scalar> p = Vector3<Scalar>::Zero();
    Vector3<Scalar> pts[3], dirs[3];
    for (int k = 0; k < 3; ++k) {
      const JointT& j = joint(3 + k);
      if (k > 0) {
        p += R * j.origin_translation();
        R = R * j.origin_rotation();
      }
      pts[k] = p;
      dirs[k] = R * j.axis();
    }
    Matrix3<Scalar> A = Matrix3<Scalar>::Zero();
    Vector3<Scalar> b = Vector3<Scalar>::Zero();
    for (int k = 0; k < 3; ++k) {
      const Matrix3<Scalar> P = Matrix3<Scalar>::Identity() - dirs[k] * dirs[k].transpose();
      A += P;
      b += P * pts[k];
    }
    // A = sum (I - d d^T) is symmetric, eigenvalues in [0, 3]; it is singular when the axes are parallel.
    using std::abs;
    const Vector3<Scalar> c0 = A.col(1).cross(A.col(2)), c1 = A.col(2).cross(A.col(0)), c2 = A.col(0).cross(A.col(1));
    const Scalar det = A.col(0).dot(c0);
    if (!(abs(det) > Scalar(1e-3))) return;  // (near-)parallel axes: no single point
    Matrix3<Scalar> Ainv;                    // rows are the cofactor cross products / det
    Ainv.row(0) = c0.transpose() / det;
    Ainv.row(1) = c1.transpose() / det;
    Ainv.row(2) = c2.transpose() / det;
    const Vector3<Scalar> c = Ainv * b;
    // Tolerance on the wrist's own scale (its link offsets from joint 3's origin), never the chain's reach: a long
    // rail or a far base must not loosen it.
    Scalar scale = Scalar(1);
    for (int k = 0; k < 3; ++k) scale += pts[k].norm();
    const Scalar tol = Constants<Scalar>::analytic_singular() * scale;
    for (int k = 0; k < 3; ++k) {
      const Vector3<Scalar> d = c - pts[k];
      if (!((d - dirs[k] * dirs[k].dot(d)).norm() <= tol)) return;
    }
    // c in the last joint's frame (after joint 5's origin), then in the tool frame.
    const Vector3<Scalar> c5 = R.transpose() * (c - p);
    wrist_center_tool_ = tool_rotation_.transpose() * (c5 - tool_translation_);
    spherical_wrist_ = detail::all_finite(wrist_center_tool_);
    if (!spherical_wrist_) wrist_center_tool_.setZero();
  }

  template <typename F>
  Configuration limit_vector(F f) const {
    Configuration v(size());
    for (int i = 0; i < size(); ++i) v(i) = f(joint(i).limits());
    return v;
  }

  Joints joints_{};
  JointNames names_{};  // one per joint for Eigen::Dynamic
  Matrix3<Scalar> tool_rotation_{Matrix3<Scalar>::Identity()};
  Vector3<Scalar> tool_translation_{Vector3<Scalar>::Zero()};
  bool valid_{N != Eigen::Dynamic};
  Scalar reach_{0};
  bool spherical_wrist_{false};
  Vector3<Scalar> wrist_center_tool_{Vector3<Scalar>::Zero()};
};

/// Chain of N joints in double.
template <int N>
using Chaind = Chain<double, N>;
/// Chain of N joints in float (firmware).
template <int N>
using Chainf = Chain<float, N>;
using ChainXd = Chain<double, Eigen::Dynamic>;  ///< run-time-sized chain in double (what load_urdf returns)
using ChainXf = Chain<float, Eigen::Dynamic>;   ///< run-time-sized chain in float

}  // namespace coopkin
