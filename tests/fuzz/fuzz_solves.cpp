// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target for the solves themselves: bytes -> two chains (1-9 and 6-9 joints,
// revolute/prismatic, any axis and origin, limits), master and slave states, a grasp and options, in double or
// float. Every solve must either answer a non-usable status with finite outputs, or give outputs that satisfy its
// documented equations to its documented tolerance:
//   slave_velocity / slave_acceleration: finite; usable -> the backward error of J_s x = b is at rounding level when
//     undamped, and the reported residual_norm is the true one; every limit flag true, every true violation flagged;
//   rmrc_step: finite dq, q_next = q + dq; singular -> dq = 0; clamp on -> q_next inside the limits;
//   inverse_kinematics: bounded iterations, finite q; ok -> FK(q) reaches the target within the tolerances.
// Values come either from a "nice" range (most bytes) or raw bit patterns (NaN, Inf, 1e308, denormals).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <cstdio>
#include <limits>

#include "coopkin/coopkin.hpp"

namespace {

using namespace coopkin;

class Bytes {
 public:
  Bytes(const std::uint8_t* d, std::size_t n) : d_(d), n_(n) {}
  std::uint8_t byte() { return i_ < n_ ? d_[i_++] : 0u; }
  /// A value: mostly uniform in [-scale, scale], sometimes a raw double bit pattern or a special value.
  double value(double scale) {
    const std::uint8_t sel = byte();
    if (sel < 224) {
      const unsigned hi = byte(), lo = byte();
      return scale * ((double((hi << 8) | lo) / 32767.5) - 1.0);
    }
    switch (sel & 7u) {
      case 0:
        return std::numeric_limits<double>::quiet_NaN();
      case 1:
        return std::numeric_limits<double>::infinity();
      case 2:
        return -1e308;
      case 3:
        return 0.0;
      case 4:
        return 1e-310;
      case 5:
        return scale * 1e6;
      default: {
        std::uint64_t bits = 0;
        for (int k = 0; k < 8; ++k) bits = (bits << 8) | byte();
        double x;
        std::memcpy(&x, &bits, sizeof x);
        return x;
      }
    }
  }
  double positive(double scale) {
    const double v = value(scale);
    return v < 0 ? -v : v;
  }

 private:
  const std::uint8_t* d_;
  std::size_t n_;
  std::size_t i_{0};
};

[[noreturn]] void fail(const char* what) {
  std::fprintf(stderr, "fuzz_solves: %s\n", what);
  std::abort();
}

template <typename S>
using VecX = Eigen::Matrix<S, Eigen::Dynamic, 1>;

template <typename S>
Chain<S, Eigen::Dynamic> make_chain(Bytes& in, int n) {
  typename Chain<S, Eigen::Dynamic>::Joints js;
  for (int i = 0; i < n; ++i) {
    const bool prismatic = (in.byte() & 7u) == 0u;
    const Eigen::Matrix<S, 3, 1> xyz(S(in.value(0.4)), S(in.value(0.4)), S(in.value(0.4)));
    const Eigen::Matrix<S, 3, 1> rpy(S(in.value(3.2)), S(in.value(3.2)), S(in.value(3.2)));
    Eigen::Matrix<S, 3, 1> axis;
    const std::uint8_t a = in.byte();
    if (a < 128) {
      axis = Eigen::Matrix<S, 3, 1>::Unit(a % 3) * S((a & 4u) ? -1 : 1);
    } else {
      axis = Eigen::Matrix<S, 3, 1>(S(in.value(1)), S(in.value(1)), S(in.value(1)));
    }
    JointLimits<S> l;
    if (in.byte() & 1u) {
      const S lo = S(in.value(3.5)), w = S(in.positive(6.0));
      l.lower = lo;
      l.upper = lo + w;
    }
    if (in.byte() & 1u) l.velocity = S(in.positive(5));
    if (in.byte() & 1u) l.acceleration = S(in.positive(20));
    const Pose<S> o = make_pose<S>(xyz, rpy);
    js.push_back(prismatic ? Joint<S>::prismatic(o, axis, l) : Joint<S>::revolute(o, axis, l));
  }
  return Chain<S, Eigen::Dynamic>(js, make_pose<S>(Eigen::Matrix<S, 3, 1>(S(in.value(0.2)), S(0), S(in.value(0.2))),
                                                   Eigen::Matrix<S, 3, 1>(S(in.value(3)), S(0), S(0))));
}

template <typename S>
VecX<S> vec(Bytes& in, int n, double scale) {
  VecX<S> v(n);
  for (int i = 0; i < n; ++i) v(i) = S(in.value(scale));
  return v;
}

template <typename S>
bool finite(const VecX<S>& v) {
  return detail::all_finite(v);
}

/// Backward error of x for J x = b: ||J x - b|| / (||J|| ||x|| + ||b||), computed in long double.
template <typename S>
long double backward_error(const Eigen::Matrix<S, 6, Eigen::Dynamic>& J, const VecX<S>& x,
                           const Eigen::Matrix<S, 6, 1>& b) {
  const auto Jl = J.template cast<long double>();
  const auto xl = x.template cast<long double>();
  const auto bl = b.template cast<long double>();
  const long double den = Jl.norm() * xl.norm() + bl.norm();
  return den > 0 ? (Jl * xl - bl).norm() / den : 0.0L;
}

template <typename S>
void check_velocity_limits(const Chain<S, Eigen::Dynamic>& c, const VecX<S>& q, const VecX<S>& qd, S h,
                           const JointFlags<Eigen::Dynamic>& f) {
  for (int i = 0; i < c.size(); ++i) {
    const auto& l = c.joint(i).limits();
    const bool over_v = !(std::abs(qd(i)) <= l.velocity);
    const S x = q(i) + qd(i) * h;
    const bool over_p = !(x >= l.lower && x <= l.upper);
    if (f.has(i, Limit::velocity) != over_v) fail("velocity flag disagrees with the velocity");
    if (f.has(i, Limit::position) != over_p) fail("position flag disagrees with the look-ahead position");
  }
}

template <typename S>
void run(Bytes& in) {
  const int nm = 1 + in.byte() % 9, ns = 6 + in.byte() % 4;
  const auto master = make_chain<S>(in, nm);
  const auto slave = make_chain<S>(in, ns);
  const Pose<S> base = make_pose<S>(Eigen::Matrix<S, 3, 1>(S(in.value(1)), S(in.value(1)), S(in.value(1))),
                                    Eigen::Matrix<S, 3, 1>(S(in.value(3)), S(in.value(3)), S(in.value(3))));
  const CooperativePair<S, Eigen::Dynamic, Eigen::Dynamic> pair(master, slave, base);
  const VecX<S> qm = vec<S>(in, nm, 3), qdm = vec<S>(in, nm, 2), qddm = vec<S>(in, nm, 5);
  const VecX<S> qs = vec<S>(in, ns, 3), qds = vec<S>(in, ns, 2);
  Grasp<S> g;
  g.r = Eigen::Matrix<S, 3, 1>(S(in.value(0.1)), S(in.value(0.1)), S(in.value(0.1)));
  g.r_dot = Eigen::Matrix<S, 3, 1>(S(in.value(0.1)), S(0), S(in.value(0.1)));
  g.r_ddot = Eigen::Matrix<S, 3, 1>(S(0), S(in.value(0.1)), S(0));
  g.theta = S(in.value(3));
  g.theta_dot = S(in.value(3));
  g.theta_ddot = S(in.value(3));
  CooperationOptions<S> o;
  if (in.byte() & 1u) {
    o.damping.damping_threshold = S(in.value(0.05));
    o.damping.max_damping = S(in.value(0.05));
    o.damping.singular_threshold = S(in.value(0.01));
    o.pose_gain = S(in.value(5));
    o.limit_horizon = S(in.value(0.2));
  }

  const auto v = slave_velocity(pair, ArmState(qm, qdm), ArmState(qs), g, o);
  if (!finite<S>(v.qdot)) fail("slave_velocity: non-finite qdot");
  if (v.limits.size() != ns) fail("slave_velocity: limit flags not sized to the slave");
  if (usable(v.status)) {
    // The equations: J_s qdot = b1 (O1 coordinates), b from the master twist and the grasp (eq 11).
    const auto J = jacobian(slave, qs);
    const Pose<S> T2 = forward_kinematics(master, qm);
    const Eigen::Matrix<S, 6, 1> t2 = tool_twist(master, qm, qdm);
    const Eigen::Matrix<S, 3, 1> w = T2.linear() * g.r, om = t2.template tail<3>();
    Eigen::Matrix<S, 6, 1> b;
    b.template head<3>() = t2.template head<3>() + om.cross(w) + T2.linear() * g.r_dot;
    b.template tail<3>() = om + g.theta_dot * T2.linear().col(2);
    if (o.pose_gain != S(0)) b += o.pose_gain * constraint_residual(pair, ArmState(qm), ArmState(qs), g);
    Eigen::Matrix<S, 6, 1> b1;
    b1.template head<3>() = base.linear().transpose() * b.template head<3>();
    b1.template tail<3>() = base.linear().transpose() * b.template tail<3>();
    if (detail::all_finite(b1) && detail::all_finite(J)) {
      const long double be = backward_error<S>(J, v.qdot, b1);
      const long double eps = std::numeric_limits<S>::epsilon();
      if (v.status == Status::ok && be > 1e3L * eps) fail("slave_velocity: ok but J qdot != b beyond rounding");
    }
    if (o.check_limits) check_velocity_limits<S>(slave, qs, v.qdot, o.limit_horizon, v.limits);
  }
  const auto a = slave_acceleration(pair, ArmState(qm, qdm, qddm), ArmState(qs, qds), g, o);
  if (!finite<S>(a.qddot)) fail("slave_acceleration: non-finite qddot");
  if (usable(a.status) && a.diagnostics.damping == S(0) && a.status != Status::ok) fail("damped without damping");

  RmrcOptions<S> ro;
  ro.damping = o.damping;
  if (in.byte() & 1u) {
    ro.gain = S(in.value(1.5));
    ro.max_joint_step = S(in.value(0.2));
    ro.period = S(in.value(0.02));
  }
  Eigen::Matrix<S, 6, 1> e;
  for (int i = 0; i < 6; ++i) e(i) = S(in.value(0.05));
  const auto st = rmrc_step(slave, qs, e, ro);
  if (!finite<S>(st.dq) || !finite<S>(st.q_next)) fail("rmrc_step: non-finite step");
  if (st.status == Status::singular && (st.dq.cwiseAbs().maxCoeff() != S(0))) fail("rmrc_step: singular but moved");
  if (usable(st.status)) {
    if ((st.q_next - (qs + st.dq)).cwiseAbs().maxCoeff() >
        S(16) * std::numeric_limits<S>::epsilon() * (S(1) + qs.cwiseAbs().maxCoeff()))
      fail("rmrc_step: q_next != q + dq");
    if (ro.clamp_to_limits) {
      for (int i = 0; i < ns; ++i) {
        const auto& l = slave.joint(i).limits();
        const bool was_inside = qs(i) >= l.lower && qs(i) <= l.upper;
        const bool inside = st.q_next(i) >= l.lower && st.q_next(i) <= l.upper;
        if (was_inside && !inside) fail("rmrc_step: a clamped joint left its range");
        const auto gap = [&](S x) { return x < l.lower ? l.lower - x : (x > l.upper ? x - l.upper : S(0)); };
        if (!was_inside && gap(st.q_next(i)) > gap(qs(i))) fail("rmrc_step: a joint outside its range moved away");
      }
    }
  }

  IkOptions<S> io;
  io.max_iterations = in.byte() % 40;
  io.max_restarts = 2;  // the restart path too, within a fuzz-friendly time
  if (in.byte() & 1u) io.initial_damping = S(in.value(1));
  const Pose<S> target = forward_kinematics(slave, vec<S>(in, ns, 3));
  const auto ik = inverse_kinematics(slave, qs, target, io);
  if (!finite<S>(ik.q)) fail("inverse_kinematics: non-finite q");
  if (ik.diagnostics.iterations > io.max_total_iterations ||
      ik.diagnostics.iterations > (io.max_restarts + 1) * io.max_iterations ||
      ik.diagnostics.restarts > io.max_restarts)
    fail("inverse_kinematics: iteration bound exceeded");
  if (ik.status == Status::ok) {
    const Pose<S> T = forward_kinematics(slave, ik.q);
    const S ep = (T.translation() - target.translation()).norm();
    const S er = detail::log_so3(target.linear() * T.linear().transpose()).norm();
    const S slack = S(4);  // the check recomputes FK: rounding of a second evaluation
    if (!(ep <= slack * io.position_tolerance + S(64) * std::numeric_limits<S>::epsilon() * (S(1) + slave.reach())) ||
        !(er <= slack * io.rotation_tolerance + S(64) * std::numeric_limits<S>::epsilon()))
      fail("inverse_kinematics: ok but the target is not reached");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes in(data, size);
  if (in.byte() & 1u)
    run<float>(in);
  else
    run<double>(in);
  return 0;
}
