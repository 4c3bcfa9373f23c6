// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file models/powercube.hpp
/// The paper's arm: a 6-DOF PowerCube modular robot (PR090, PR090, PR070, PR070, PW070 pan-tilt) assembled as an
/// anthropomorphic arm, and the paper's two-arm cell. Sources and assumptions of every number: docs/powercube.md.
///
/// Frames: the base frame origin is the shoulder point (j1 and j2 intersect there), z up. At q = 0 the arm is
/// stretched along +y: shoulder -> elbow 0.260 m, elbow -> wrist centre 0.310 m, wrist centre -> tool point
/// 0.258 m (reach 0.828 m). Axes at q = 0: j1 yaw +z, j2 shoulder pitch +x, j3 elbow pitch +x, j4 forearm roll +y,
/// j5 wrist pitch +x, j6 wrist roll +y; j4, j5, j6 intersect at the wrist centre (spherical wrist). Tool frame:
/// origin at the tool point, z along the approach direction (+y at q = 0), x along base +x at q = 0.
/// No I/O, no heap: usable in firmware.

#include "../chain.hpp"
#include "../pair.hpp"

namespace coopkin {
namespace models {

/// Link lengths [m] of the PowerCube arm (docs/powercube.md).
template <typename Scalar>
struct PowerCubeGeometry {
  static constexpr Scalar shoulder_to_elbow() noexcept { return Scalar(0.260); }  ///< L1 [m]
  static constexpr Scalar elbow_to_wrist() noexcept { return Scalar(0.310); }     ///< L2 [m]
  static constexpr Scalar wrist_to_tool() noexcept { return Scalar(0.258); }      ///< L3 [m]
  static constexpr Scalar reach() noexcept { return Scalar(0.828); }              ///< L1 + L2 + L3 [m]
};

/// The PowerCube 6-DOF arm as a Chain<Scalar, 6> (frames above). Limits: position +-266 deg (j1, j2, j4, j6),
/// +-118 deg (j3, PR070 pitch), +-107 deg (j5, PW070 tilt); speed 2.6 rad/s (j1-j4), 4.1 rad/s (j5), 2 pi rad/s
/// (j6); acceleration 1.3 rad/s^2 (j1-j4, assumed) and 16.755 rad/s^2 (PW070 wrist, its lower quoted spec); see
/// docs/powercube.md. The paper's Fig. 2 arm.
/// \return the valid 6-joint chain [m, rad, rad/s, rad/s^2]: base at the shoulder, z up, stretched along +y at q = 0
template <typename Scalar>
Chain<Scalar, 6> powercube6() {
  using G = PowerCubeGeometry<Scalar>;
  const Scalar deg = pi<Scalar> / Scalar(180);
  const Scalar two_pi = Scalar(2) * pi<Scalar>;
  auto lim = [&](Scalar range_deg, Scalar vel, Scalar acc) {
    return JointLimits<Scalar>{-range_deg * deg, range_deg * deg, vel, acc};
  };
  const Scalar a_arm = Scalar(1.3), a_wrist = Scalar(16.755);
  auto at = [](const Vector3<Scalar>& t) {
    Pose<Scalar> T = Pose<Scalar>::Identity();
    T.translation() = t;
    return T;
  };
  typename Chain<Scalar, 6>::Joints j{
      Joint<Scalar>::revolute(at(Vector3<Scalar>::Zero()), Vector3<Scalar>::UnitZ(),
                              lim(Scalar(266), Scalar(2.6), a_arm)),  // j1 PR090
      Joint<Scalar>::revolute(at(Vector3<Scalar>::Zero()), Vector3<Scalar>::UnitX(),
                              lim(Scalar(266), Scalar(2.6), a_arm)),  // j2 PR090
      Joint<Scalar>::revolute(at(Vector3<Scalar>(0, G::shoulder_to_elbow(), 0)), Vector3<Scalar>::UnitX(),
                              lim(Scalar(118), Scalar(2.6), a_arm)),  // j3
      Joint<Scalar>::revolute(at(Vector3<Scalar>(0, G::elbow_to_wrist(), 0)), Vector3<Scalar>::UnitY(),
                              lim(Scalar(266), Scalar(2.6), a_arm)),  // j4 PR070
      Joint<Scalar>::revolute(at(Vector3<Scalar>::Zero()), Vector3<Scalar>::UnitX(),
                              lim(Scalar(107), Scalar(4.1), a_wrist)),  // j5 PW070
      Joint<Scalar>::revolute(at(Vector3<Scalar>::Zero()), Vector3<Scalar>::UnitY(),
                              lim(Scalar(266), two_pi, a_wrist)),  // j6 PW070
  };
  Pose<Scalar> tool = Pose<Scalar>::Identity();
  tool.linear() = Eigen::AngleAxis<Scalar>(-pi<Scalar> / Scalar(2), Vector3<Scalar>::UnitX()).toRotationMatrix();
  tool.translation() = Vector3<Scalar>(0, G::wrist_to_tool(), 0);
  return Chain<Scalar, 6>(j, tool);
}

/// The paper's cell: master base = reference frame O2 at the origin; slave base O1 1.000 m along +y, rotated
/// 180 deg about z, so the arms face each other along y (both stretched at q = 0 would meet tool to tool at
/// y = 0.828 and 0.172). Both arms are powercube6(). The base offset is assumed (docs/powercube.md).
/// \return the valid pair [m, rad]: O2 = master base = reference frame, slave_base() = O2_T_O1
template <typename Scalar>
CooperativePair<Scalar, 6, 6> powercube_cell() {
  Pose<Scalar> base = Pose<Scalar>::Identity();
  base.linear() = Eigen::AngleAxis<Scalar>(pi<Scalar>, Vector3<Scalar>::UnitZ()).toRotationMatrix();
  base.translation() = Vector3<Scalar>(0, 1, 0);
  return CooperativePair<Scalar, 6, 6>(powercube6<Scalar>(), powercube6<Scalar>(), base);
}

}  // namespace models
}  // namespace coopkin

// Precompiled instances (coopkin::instances, detail/instances.hpp): declared here, defined in the library.
#if defined(COOPKIN_EXTERN_INSTANCES) && !defined(COOPKIN_DEFINE_INSTANCES)
#include "../detail/instances.hpp"
namespace coopkin {
COOPKIN_INSTANCES_POWERCUBE(extern, double)
COOPKIN_INSTANCES_POWERCUBE(extern, float)
}  // namespace coopkin
#endif
