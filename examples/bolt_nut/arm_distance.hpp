// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// \file arm_distance.hpp
/// The smallest distance between the two arms' link segments (shoulder-elbow, elbow-wrist, wrist-tool), in the
/// controller's model: the check of the Stage-1 and Stage-5 joint moves.

#include <algorithm>

#include "scenario.hpp"

namespace bolt_nut {

/// Link segments of an arm (shoulder-elbow, elbow-wrist, wrist-tool) in the reference frame.
inline void segments(const coopkin::Chain<double, 6>& arm, const Pose3& base, const Q& q, Vec3 pts[4]) {
  pts[0] = base.translation();
  // elbow = after joint 3's origin, wrist = joint 4's origin
  Pose3 acc = base;
  for (int i = 0; i < 6; ++i) {
    acc = acc * arm.joint(i).origin();
    if (i == 2) pts[1] = acc.translation();
    if (i == 3) pts[2] = acc.translation();
    acc = acc * Eigen::AngleAxisd(q(i), arm.joint(i).axis());
  }
  pts[3] = (acc * arm.tool()).translation();
}

inline double segment_distance(const Vec3& p1, const Vec3& q1, const Vec3& p2, const Vec3& q2) {
  const Vec3 d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.dot(d1), e = d2.dot(d2), f = d2.dot(r);
  double s, t;
  if (a <= 1e-12 && e <= 1e-12) return r.norm();
  if (a <= 1e-12) {
    s = 0;
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= 1e-12) {
      t = 0;
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), den = a * e - b * b;
      s = den > 1e-12 ? std::clamp((b * f - c * e) / den, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((p1 + d1 * s) - (p2 + d2 * t)).norm();
}

inline double arm_distance(const coopkin::CooperativePair<double, 6, 6>& cell, const Q& qm, const Q& qs) {
  Vec3 a[4], b[4];
  segments(cell.master(), Pose3::Identity(), qm, a);
  segments(cell.slave(), cell.slave_base(), qs, b);
  double d = 1e9;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) d = std::min(d, segment_distance(a[i], a[i + 1], b[j], b[j + 1]));
  return d;
}

}  // namespace bolt_nut
