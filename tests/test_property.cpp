// SPDX-License-Identifier: BSD-3-Clause
// Randomized property suite: by default 1,000,000 cases from seed 1 (override: --seed S --count N, or
// COOPKIN_PROPERTY_SEED / COOPKIN_PROPERTY_COUNT; --case K replays one case verbosely). Every case draws its own
// generator from (seed, index), so a failure report names the one command that reproduces it.
//
// Kinds of case (shares of the count):
//  A 70%  PowerCube pair, master first: random master joints and grasp (r, theta and their rates); the slave by
//         the closed-form IK (every branch re-checked by FK), then slave_velocity and slave_acceleration.
//  S 10%  PowerCube pair, slave first, near the wrist singularity (|q5| < 2e-3): the master by closed-form IK.
//  B 15%  7-DOF arm loaded from tests/data/arm7.urdf as master and slave: the slave by slave_position (projected
//         LM), then the velocity and acceleration solves (6x7, damped least squares).
//  F  5%  PowerCube pair in float: the same solves against the double results of the same inputs.
// Checks, independent of the formulas under test:
//  - closure: residual of the solved slave configuration at rounding level (FK only);
//  - velocity and acceleration: along qm(t) = qm + t qmd + t^2/2 qmdd, the grasp's own Taylor expansion and
//    qs(t) = qs + t qsd + t^2/2 qsdd, the closure error e(t) (FK only) must have e'(0) = 0 and e''(0) = 0: central
//    first and second differences at h = 1 ms / (1 + fastest rate) and h/2, Richardson-combined, wherever the solve
//    reported ok (limit flags or not: values unclamped);
//  - status honesty: with sigma_min of the slave Jacobian from an independent SVD, ok/undamped exactly when sigma_min
//    is above the damping threshold, singular when below the singular threshold; outputs finite in every case.
// The output reports the status counts of each solve and the largest errors seen.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <Eigen/SVD>

#include "coopkin/coopkin.hpp"
#include "coopkin/models/powercube.hpp"
#include "coopkin/models/powercube_ik.hpp"
#include "coopkin/urdf.hpp"

namespace {
using namespace coopkin;
using V3 = Eigen::Vector3d;
using V6 = Eigen::Matrix<double, 6, 1>;
using V7 = Eigen::Matrix<double, 7, 1>;

// ---- deterministic per-case randomness ---------------------------------------------------------------------------
struct Rng {
  std::uint64_t s;
  std::uint64_t next() {  // splitmix64
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform(double lo, double hi) { return lo + (hi - lo) * double(next() >> 11) * (1.0 / 9007199254740992.0); }
  template <int N>
  Eigen::Matrix<double, N, 1> vec(int n, double scale) {
    Eigen::Matrix<double, N, 1> v(n);
    for (int i = 0; i < n; ++i) v(i) = uniform(-scale, scale);
    return v;
  }
  template <int N>
  Eigen::Matrix<double, N, 1> in_limits(const Chain<double, N>& c, double margin = 0.02) {
    Eigen::Matrix<double, N, 1> q(c.size());
    for (int i = 0; i < c.size(); ++i) {
      const auto& l = c.joint(i).limits();
      const double lo = std::isfinite(l.lower) ? l.lower : -M_PI, hi = std::isfinite(l.upper) ? l.upper : M_PI;
      q(i) = uniform(lo + margin, hi - margin);
    }
    return q;
  }
};
Rng case_rng(std::uint64_t seed, std::uint64_t index) {
  Rng r{seed * 0x2545F4914F6CDD1Dull ^ (index + 1) * 0x9E3779B97F4A7C15ull};
  r.next();
  return r;
}

Grasp<double> random_grasp(Rng& rng) {
  Grasp<double> g;
  g.r = rng.vec<3>(3, 0.1);
  g.r_dot = rng.vec<3>(3, 0.05);
  g.r_ddot = rng.vec<3>(3, 0.1);
  g.theta = rng.uniform(-M_PI, M_PI);
  g.theta_dot = rng.uniform(-1, 1);
  g.theta_ddot = rng.uniform(-1, 1);
  return g;
}

// ---- bookkeeping -------------------------------------------------------------------------------------------------
struct Counts {
  long n[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  long limited = 0;  // results with a limit flag (any status)
  void add(Status s) { ++n[static_cast<int>(s)]; }
  template <int N>
  void add(Status s, const JointFlags<N>& f) {
    add(s);
    if (f.any()) ++limited;
  }
  long total() const {
    long t = 0;
    for (long x : n) t += x;
    return t;
  }
};
struct Report {
  long cases = 0, failures = 0;
  long velocity_checked = 0, acceleration_checked = 0, branches_checked = 0, float_checked = 0;
  double max_closure = 0, max_branch = 0, max_velocity = 0, max_acceleration = 0, max_float = 0;
  Counts position, velocity, acceleration;
  bool verbose = false;
  std::uint64_t seed = 1;
  void fail(std::uint64_t index, const char* kind, const std::string& what) {
    if (++failures <= 20)
      std::printf("FAILED case %" PRIu64 " (kind %s): %s   [replay: test_property --seed %" PRIu64 " --case %" PRIu64
                  "]\n",
                  index, kind, what.c_str(), seed, index);
  }
};
std::string fmt(const char* f, double a, double b = 0) {
  char buf[160];
  std::snprintf(buf, sizeof buf, f, a, b);
  return buf;
}

// ---- the independent checks --------------------------------------------------------------------------------------
/// Closure error [p_target - p_slave; log(R_target R_slave^T)] in O2, from forward_kinematics only.
template <int NM, int NS, typename DM, typename DS>
V6 closure(const CooperativePair<double, NM, NS>& pair, const DM& qm, const DS& qs, const Grasp<double>& g) {
  const Pose<double> T2 = forward_kinematics(pair.master(), qm);
  const Pose<double> T1 = pair.slave_base() * forward_kinematics(pair.slave(), qs);
  const Eigen::Matrix3d Rt = T2.linear() * relative_rotation(g.theta);
  V6 e;
  e.head<3>() = T2.translation() + T2.linear() * g.r - T1.translation();
  e.tail<3>() =
      Eigen::AngleAxisd(Rt * T1.linear().transpose()).angle() * Eigen::AngleAxisd(Rt * T1.linear().transpose()).axis();
  return e;
}

Grasp<double> grasp_at(const Grasp<double>& g, double t) {
  Grasp<double> o = g;
  o.r = g.r + t * g.r_dot + 0.5 * t * t * g.r_ddot;
  o.theta = g.theta + t * g.theta_dot + 0.5 * t * t * g.theta_ddot;
  return o;
}

/// Velocity and acceleration consistency along the second-order trajectories (see the file comment). Returns the
/// relative errors of e'(0) and e''(0).
template <int NM, int NS>
std::pair<double, double> trajectory_errors(const CooperativePair<double, NM, NS>& pair,
                                            const Eigen::Matrix<double, NM, 1>& qm,
                                            const Eigen::Matrix<double, NM, 1>& qmd,
                                            const Eigen::Matrix<double, NM, 1>& qmdd,
                                            const Eigen::Matrix<double, NS, 1>& qs,
                                            const Eigen::Matrix<double, NS, 1>& qsd,
                                            const Eigen::Matrix<double, NS, 1>& qsdd, const Grasp<double>& g) {
  // Step: 1 ms, shortened so that no joint moves more than ~1 mrad in it (fast joints near a singularity would
  // otherwise dominate the O(h^2) truncation error).
  using std::sqrt;
  const double rate = std::max({qmd.cwiseAbs().maxCoeff(), qsd.cwiseAbs().maxCoeff(), sqrt(qmdd.cwiseAbs().maxCoeff()),
                                sqrt(qsdd.cwiseAbs().maxCoeff()), std::abs(g.theta_dot), sqrt(std::abs(g.theta_ddot))});
  const double h = 1e-3 / (1 + rate);
  // Central first and second differences at h and h/2, Richardson-combined: the O(h^2) truncation cancels, leaving
  // O(h^4) (measured: the plain differences at 1 ms reached 2e-4 relative on fast 7-DOF cases, all truncation).
  auto diffs = [&](double step, V6& d1, V6& d2) {
    V6 e[3];
    for (int k = 0; k < 3; ++k) {
      const double t = (k - 1) * step;
      const Eigen::Matrix<double, NM, 1> a = qm + t * qmd + 0.5 * t * t * qmdd;
      const Eigen::Matrix<double, NS, 1> b = qs + t * qsd + 0.5 * t * t * qsdd;
      e[k] = closure(pair, a, b, grasp_at(g, t));
    }
    d1 = (e[2] - e[0]) / (2 * step);
    d2 = (e[2] - 2 * e[1] + e[0]) / (step * step);
  };
  V6 a1, a2, b1, b2;
  diffs(h, a1, a2);
  diffs(h / 2, b1, b2);
  const V6 d1 = (4 * b1 - a1) / 3, d2 = (4 * b2 - a2) / 3;
  // Scales: the slave tool twist and acceleration magnitudes (from the master side, FK only).
  const V6 tw = tool_twist(pair.slave(), qs, qsd);
  const double sv = 1 + tw.norm();
  const double sa = 1 + tool_acceleration(pair.slave(), qs, qsd, qsdd).norm() + tw.squaredNorm();
  return {d1.norm() / sv, d2.norm() / sa};
}

template <typename J>
double sigma_min_svd(const J& jac) {
  const Eigen::MatrixXd m = jac;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(m);
  return svd.singularValues().minCoeff();
}

/// Status honesty of a velocity-level solve against an independent sigma_min.
template <typename R>
void check_status(Report& rep, std::uint64_t idx, const char* kind, const R& res, double sigma,
                  const DampingOptions<double>& d, const char* what) {
  const double t = d.damping_threshold, s = d.singular_threshold;
  const bool damped = res.diagnostics.damping > 0 || res.status == Status::singular || res.status == Status::damped;
  if (sigma > t * (1 + 1e-9) && damped)
    rep.fail(idx, kind, std::string(what) + fmt(": damped although sigma_min %.6g > threshold %.3g", sigma, t));
  if (sigma < t * (1 - 1e-9) && !damped)
    rep.fail(idx, kind, std::string(what) + fmt(": undamped although sigma_min %.6g < threshold %.3g", sigma, t));
  if (sigma < s * (1 - 1e-9) && res.status != Status::singular)
    rep.fail(idx, kind, std::string(what) + fmt(": not singular although sigma_min %.6g < %.3g", sigma, s));
}

constexpr double kClosureTol = 1e-10;      // [m, rad] residual of a solved slave configuration
constexpr double kBranchTol = 1e-12;       // [m, rad] FK of every closed-form branch against the target
constexpr double kVelocityTol = 1e-8;      // relative, e'(0) (Richardson differences)
constexpr double kAccelerationTol = 1e-4;  // relative, e''(0)
constexpr double kFloatTol = 1e-4;         // relative x min(1, sigma_min), float against double

/// After the slave joints are known: the velocity and acceleration solves and every check on them.
template <int NM, int NS>
void check_rates(Report& rep, std::uint64_t idx, const char* kind, const CooperativePair<double, NM, NS>& pair,
                 const Eigen::Matrix<double, NM, 1>& qm, const Eigen::Matrix<double, NS, 1>& qs, const Grasp<double>& g,
                 Rng& rng) {
  const int nm = pair.master().size();
  const Eigen::Matrix<double, NM, 1> qmd = rng.vec<NM>(nm, 0.5), qmdd = rng.vec<NM>(nm, 1.0);
  const CooperationOptions<double> opt;
  const auto v = slave_velocity(pair, ArmState(qm, qmd), ArmState(qs), g, opt);
  rep.velocity.add(v.status, v.limits);
  if (!v.qdot.allFinite() || !std::isfinite(v.diagnostics.residual_norm)) rep.fail(idx, kind, "velocity not finite");
  const double sigma = sigma_min_svd(jacobian(pair.slave(), qs));
  check_status(rep, idx, kind, v, sigma, opt.damping, "slave_velocity");
  const auto a = slave_acceleration(pair, ArmState(qm, qmd, qmdd), ArmState(qs, v.qdot), g, opt);
  rep.acceleration.add(a.status, a.limits);
  if (!a.qddot.allFinite()) rep.fail(idx, kind, "acceleration not finite");
  check_status(rep, idx, kind, a, sigma, opt.damping, "slave_acceleration");
  // Limit flags are a separate fact: an ok status means exact whatever the flags say (and a damped solution over
  // a limit must still say damped: check_status above).
  const bool exact_v = v.status == Status::ok && v.diagnostics.damping == 0;
  const bool exact_a = a.status == Status::ok && a.diagnostics.damping == 0;
  if (!exact_v) return;
  const auto err = trajectory_errors(pair, qm, qmd, qmdd, qs, v.qdot, a.qddot, g);
  ++rep.velocity_checked;
  if (err.first > rep.max_velocity) rep.max_velocity = err.first;
  if (err.first > kVelocityTol)
    rep.fail(idx, kind, fmt("velocity: e'(0) relative %.3g > %.1g", err.first, kVelocityTol));
  if (!exact_a) return;
  ++rep.acceleration_checked;
  if (err.second > rep.max_acceleration) rep.max_acceleration = err.second;
  if (err.second > kAccelerationTol)
    rep.fail(idx, kind, fmt("acceleration: e''(0) relative %.3g > %.1g", err.second, kAccelerationTol));
}

/// Every closed-form branch of the PowerCube IK reproduces the target.
void check_branches(Report& rep, std::uint64_t idx, const char* kind, const Chain<double, 6>& arm,
                    const Pose<double>& target, const models::PowerCubeIkResult<double>& all) {
  for (int b = 0; b < all.count; ++b) {
    const Pose<double> T = forward_kinematics(arm, all.solutions[std::size_t(b)].q);
    const double e = std::max((T.translation() - target.translation()).norm(),
                              Eigen::AngleAxisd(T.linear() * target.linear().transpose()).angle());
    ++rep.branches_checked;
    if (e > rep.max_branch) rep.max_branch = e;
    if (!(e <= kBranchTol)) rep.fail(idx, kind, fmt("closed-form branch %.0f off by %.3g", b, e));
  }
  for (const auto& s : all.solutions)
    if (!s.q.allFinite()) rep.fail(idx, kind, "closed-form solution not finite");
}

void record_closure(Report& rep, std::uint64_t idx, const char* kind, const V6& e) {
  const double c = std::max(e.head<3>().norm(), e.tail<3>().norm());
  if (c > rep.max_closure) rep.max_closure = c;
  if (!(c <= kClosureTol)) rep.fail(idx, kind, fmt("closure residual %.3g > %.1g", c, kClosureTol));
}

// ---- the kinds ---------------------------------------------------------------------------------------------------
/// The slave base pose that closes the chain for (qm, qs, g): B = T2 [R(theta), r] T1^-1 (O2_T_O1). A consistent
/// configuration for any joints, so the cases cover the whole joint space instead of the paper's cell only.
template <int NM, int NS>
Pose<double> closing_base(const Chain<double, NM>& master, const Chain<double, NS>& slave,
                          const Eigen::Matrix<double, NM, 1>& qm, const Eigen::Matrix<double, NS, 1>& qs,
                          const Grasp<double>& g) {
  Pose<double> G = Pose<double>::Identity();
  G.linear() = relative_rotation(g.theta);
  G.translation() = g.r;
  return forward_kinematics(master, qm) * G * forward_kinematics(slave, qs).inverse();
}

/// Kind A (and S with a near-singular wrist): PowerCube pair with the closing base; the closed-form IK must
/// reproduce the generating slave joints among its branches, every branch must reproduce the target.
void case_powercube(Report& rep, std::uint64_t idx, const CooperativePair<double, 6, 6>& cell, Rng& rng,
                    bool near_singular) {
  const char* kind = near_singular ? "S" : "A";
  const V6 qm = rng.in_limits(cell.master());
  V6 qs = rng.in_limits(cell.slave());
  if (near_singular) qs(4) = rng.uniform(-2e-3, 2e-3);  // wrist near its singularity
  const Grasp<double> g = random_grasp(rng);
  const CooperativePair<double, 6, 6> pair(cell.master(), cell.slave(),
                                           closing_base(cell.master(), cell.slave(), qm, qs, g));
  const Pose<double> target = slave_target(pair, ArmState(qm), g);
  const auto all = models::powercube_ik_all(pair.slave(), target, qs);
  check_branches(rep, idx, kind, pair.slave(), target, all);
  const auto ik = models::powercube_ik_nearest(pair.slave(), target, qs);
  rep.position.add(ik.status);
  if (!ik.q.allFinite() || !ik.residual.allFinite()) rep.fail(idx, kind, "IK output not finite");
  if (ik.status == Status::ok) {
    // Nearest to the generating configuration is the generating configuration (2 pi equivalents folded).
    double d = 0;
    for (int i = 0; i < 6; ++i) d = std::max(d, std::abs(std::remainder(ik.q(i) - qs(i), 2 * M_PI)));
    if (d > 1e-6) rep.fail(idx, kind, fmt("closed-form nearest branch is %.3g rad from the generating joints", d));
  } else if (!near_singular && ik.status != Status::singular) {
    rep.fail(idx, kind, std::string("closed-form IK of a reachable in-limit pose: ") + to_string(ik.status));
  }
  if (!usable(ik.status) && ik.status != Status::singular) return;
  record_closure(rep, idx, kind, closure(pair, qm, ik.q, g));
  check_rates(rep, idx, kind, pair, qm, ik.q, g, rng);
}

/// Kind U: the paper's cell as is, master first: most random master poses put the nut out of the slave's reach.
void case_cell_unconstrained(Report& rep, std::uint64_t idx, const CooperativePair<double, 6, 6>& cell, Rng& rng) {
  const V6 qm = rng.in_limits(cell.master());
  const Grasp<double> g = random_grasp(rng);
  const Pose<double> target = slave_target(cell, ArmState(qm), g);
  const auto all = models::powercube_ik_all(cell.slave(), target, V6(rng.in_limits(cell.slave())));
  check_branches(rep, idx, "U", cell.slave(), target, all);
  const auto ik = models::powercube_ik_nearest(cell.slave(), target, V6(rng.in_limits(cell.slave())));
  rep.position.add(ik.status);
  if (!ik.q.allFinite() || !ik.residual.allFinite() || !std::isfinite(ik.diagnostics.residual_norm))
    rep.fail(idx, "U", "IK output not finite");
  if (ik.status != Status::ok) return;
  record_closure(rep, idx, "U", closure(cell, qm, ik.q, g));
  check_rates(rep, idx, "U", cell, qm, ik.q, g, rng);
}

/// Kind B: the 7-DOF URDF arm as master and slave with the closing base; slave_position (projected LM) from a
/// perturbed seed must close the chain.
void case_arm7(Report& rep, std::uint64_t idx, const Chain<double, 7>& arm, Rng& rng) {
  const V7 qm = rng.in_limits(arm), qs = rng.in_limits(arm, 0.1);
  Grasp<double> g = random_grasp(rng);
  const CooperativePair<double, 7, 7> pair(arm, arm, closing_base(arm, arm, qm, qs, g));
  const V7 seed = qs + rng.vec<7>(7, 0.05);
  IkOptions<double> opt;
  opt.max_iterations = 60;
  const auto ik = slave_position(pair, ArmState(qm), ArmState(seed), g, opt);
  rep.position.add(ik.status);
  if (!ik.q.allFinite() || !ik.residual.allFinite() || !std::isfinite(ik.diagnostics.residual_norm))
    rep.fail(idx, "B", "IK output not finite");
  if (ik.diagnostics.iterations > opt.max_total_iterations) rep.fail(idx, "B", "IK iteration bound exceeded");
  if (ik.status != Status::ok) return;
  record_closure(rep, idx, "B", closure(pair, qm, ik.q, g));
  check_rates(rep, idx, "B", pair, qm, V7(ik.q), g, rng);
}

/// Kind F: float against double on the same inputs (PowerCube pair with the closing base).
void case_float(Report& rep, std::uint64_t idx, const CooperativePair<double, 6, 6>& cell, Rng& rng) {
  const V6 qm = rng.in_limits(cell.master()), qs = rng.in_limits(cell.slave());
  const Grasp<double> g = random_grasp(rng);
  const CooperativePair<double, 6, 6> pair(cell.master(), cell.slave(),
                                           closing_base(cell.master(), cell.slave(), qm, qs, g));
  const CooperativePair<float, 6, 6> pair_f = pair.cast<float>();
  const V6 qmd = rng.vec<6>(6, 0.5), qmdd = rng.vec<6>(6, 1.0);
  const auto v = slave_velocity(pair, ArmState(qm, qmd), ArmState(qs), g);
  const auto a = slave_acceleration(pair, ArmState(qm, qmd, qmdd), ArmState(qs, v.qdot), g);
  const Grasp<float> gf = g.cast<float>();
  const Eigen::Matrix<float, 6, 1> qmf = qm.cast<float>(), qsf = qs.cast<float>();
  const auto vf =
      slave_velocity(pair_f, ArmState(qmf, Eigen::Matrix<float, 6, 1>(qmd.cast<float>())), ArmState(qsf), gf);
  const auto af = slave_acceleration(
      pair_f,
      ArmState(qmf, Eigen::Matrix<float, 6, 1>(qmd.cast<float>()), Eigen::Matrix<float, 6, 1>(qmdd.cast<float>())),
      ArmState(qsf, Eigen::Matrix<float, 6, 1>(v.qdot.cast<float>())), gf);
  if (!vf.qdot.allFinite() || !af.qddot.allFinite()) rep.fail(idx, "F", "float output not finite");
  // Every float closed-form branch reproduces the float target.
  const Pose<float> tf = slave_target(pair_f, ArmState(qmf), gf);
  const auto allf = models::powercube_ik_all(pair_f.slave(), tf, qsf);
  for (int b = 0; b < allf.count; ++b) {
    const Pose<float> T = forward_kinematics(pair_f.slave(), allf.solutions[std::size_t(b)].q);
    if (!((T.translation() - tf.translation()).norm() <= 5e-5f)) rep.fail(idx, "F", "float closed-form branch off");
  }
  const double sigma = sigma_min_svd(jacobian(pair.slave(), qs));
  const auto exact = [](Status st, double damping) { return st == Status::ok && damping == 0; };
  if (sigma < 0.05 || !exact(v.status, v.diagnostics.damping) || !exact(a.status, a.diagnostics.damping) ||
      !exact(vf.status, vf.diagnostics.damping) || !exact(af.status, af.diagnostics.damping))
    return;  // float vs double only where both are undamped and well-conditioned
  const double ev =
      (vf.qdot.cast<double>() - v.qdot).cwiseAbs().maxCoeff() / std::max(1.0, v.qdot.cwiseAbs().maxCoeff());
  const double ea =
      (af.qddot.cast<double>() - a.qddot).cwiseAbs().maxCoeff() / std::max(1.0, a.qddot.cwiseAbs().maxCoeff());
  const double e = std::max(ev, ea) * std::min(1.0, sigma);  // error grows as 1/sigma: compare the scaled value
  ++rep.float_checked;
  if (e > rep.max_float) rep.max_float = e;
  if (e > kFloatTol) rep.fail(idx, "F", fmt("float vs double %.3g (sigma_min %.3g)", e, sigma));
}

void print_counts(const char* name, const Counts& c) {
  std::printf("  %-20s", name);
  for (int s = 0; s < 8; ++s)
    if (c.n[s]) std::printf(" %s %ld,", to_string(static_cast<Status>(s)), c.n[s]);
  std::printf(" (total %ld; %ld with a limit flag)\n", c.total(), c.limited);
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t seed = 1, count = 1000000, only = ~0ull;
  if (const char* e = std::getenv("COOPKIN_PROPERTY_SEED")) seed = std::strtoull(e, nullptr, 10);
  if (const char* e = std::getenv("COOPKIN_PROPERTY_COUNT")) count = std::strtoull(e, nullptr, 10);
  std::string urdf_path = COOPKIN_TEST_DATA_DIR "/arm7.urdf";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--seed" && has_value)
      seed = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--count" && has_value)
      count = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--case" && has_value)
      only = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--urdf" && has_value)
      urdf_path = argv[++i];
    else {
      std::printf("usage: test_property [--seed S] [--count N] [--case K] [--urdf arm7.urdf]\n");
      return 2;
    }
  }
  const CooperativePair<double, 6, 6> cube = models::powercube_cell<double>();
  const Chain<double, 7> arm7 = to_fixed<7>(load_urdf(urdf_path, "world", "tcp"));

  Report rep;
  rep.seed = seed;
  const std::uint64_t first = only == ~0ull ? 0 : only, last = only == ~0ull ? count : only + 1;
  const auto t0 = std::chrono::steady_clock::now();
  long kinds[5] = {0, 0, 0, 0, 0};
  for (std::uint64_t idx = first; idx < last; ++idx) {
    Rng rng = case_rng(seed, idx);
    const std::uint64_t k = idx % 20;  // A: 0-12, U: 13, S: 14-15, B: 16-18, F: 19
    if (k < 13) {
      case_powercube(rep, idx, cube, rng, false);
      ++kinds[0];
    } else if (k < 14) {
      case_cell_unconstrained(rep, idx, cube, rng);
      ++kinds[1];
    } else if (k < 16) {
      case_powercube(rep, idx, cube, rng, true);
      ++kinds[2];
    } else if (k < 19) {
      case_arm7(rep, idx, arm7, rng);
      ++kinds[3];
    } else {
      case_float(rep, idx, cube, rng);
      ++kinds[4];
    }
    ++rep.cases;
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("test_property: seed %" PRIu64
              ", %ld cases (A PowerCube pair %ld, U paper's cell master-first %ld, "
              "S near-singular wrist %ld, B 7-DOF URDF pair %ld, F float %ld) in %.1f s\n",
              seed, rep.cases, kinds[0], kinds[1], kinds[2], kinds[3], kinds[4], secs);
  std::printf("status counts:\n");
  print_counts("slave position/IK", rep.position);
  print_counts("slave_velocity", rep.velocity);
  print_counts("slave_acceleration", rep.acceleration);
  std::printf(
      "checked: %ld closed-form branches (max FK error %.3g), closure max %.3g, velocity %ld (max rel %.3g), "
      "acceleration %ld (max rel %.3g), float %ld (max scaled rel %.3g)\n",
      rep.branches_checked, rep.max_branch, rep.max_closure, rep.velocity_checked, rep.max_velocity,
      rep.acceleration_checked, rep.max_acceleration, rep.float_checked, rep.max_float);
  std::printf("tolerances: branch %.0e, closure %.0e, velocity %.0e, acceleration %.0e, float %.0e\n", kBranchTol,
              kClosureTol, kVelocityTol, kAccelerationTol, kFloatTol);
  if (rep.failures) {
    std::printf("test_property: %ld FAILURES\n", rep.failures);
    return 1;
  }
  std::printf("test_property: all checks passed\n");
  return 0;
}
