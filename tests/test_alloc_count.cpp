// SPDX-License-Identifier: BSD-3-Clause
// Zero heap allocations, counted: this binary replaces the global operator new/delete and interposes malloc,
// calloc, realloc and free (forwarding to glibc's __libc_* entry points), then calls every real-time function in
// loops for both scalars and both the fast and the singular (SVD) paths. In addition to EIGEN_RUNTIME_NO_MALLOC
// (test_no_malloc), this also catches allocations outside Eigen (std containers, exceptions, iostreams).
#include <atomic>
#include <limits>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <vector>

#include "coopkin/coopkin.hpp"

extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);
extern "C" void __libc_free(void*);

namespace {
std::atomic<long> g_allocs{0};
std::atomic<bool> g_counting{false};
void note() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocs.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" void* malloc(std::size_t n) {
  note();
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t a, std::size_t b) {
  note();
  return __libc_calloc(a, b);
}
extern "C" void* realloc(void* p, std::size_t n) {
  note();
  return __libc_realloc(p, n);
}
extern "C" void free(void* p) { __libc_free(p); }

void* operator new(std::size_t n) {
  note();
  if (void* p = __libc_malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, std::align_val_t a) {
  note();
  void* p = nullptr;
  if (posix_memalign(&p, static_cast<std::size_t>(a), n ? n : 1) != 0) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t n, std::align_val_t a) { return operator new(n, a); }
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { __libc_free(p); }

namespace {
int failures = 0, passes = 0;

template <typename S, typename F>
void expect_no_alloc(const char* what, F&& f) {
  g_allocs = 0;
  g_counting = true;
  for (int rep = 0; rep < 100; ++rep) f();
  g_counting = false;
  const long n = g_allocs.load();
  if (n != 0) {
    ++failures;
    std::printf("FAILED %s<%s>: %ld allocations in 100 calls\n", what, sizeof(S) == 8 ? "double" : "float", n);
  } else {
    ++passes;
  }
}

template <typename S>
void run() {
  using namespace coopkin;
  using Q = Eigen::Matrix<S, 6, 1>;
  const auto cell = models::powercube_cell<S>();
  Q qm, qs, qd, qdd;
  qm << S(-0.613556), S(1.82229), S(-1.12872), S(0.833694), S(-0.890901), S(-0.605725);
  qs << S(0.329947), S(1.29054), S(-0.588701), S(-0.487702), S(-0.763439), S(0.365961);
  qd.setConstant(S(0.1));
  qdd.setConstant(S(-0.2));
  Q qsing = qs;
  qsing(4) = S(0);
  Grasp<S> g;
  g.r = Eigen::Matrix<S, 3, 1>(0, 0, S(0.05));
  g.theta_dot = S(3.14);
  CooperationOptions<S> co;
  co.pose_gain = S(20);
  co.accel_stiffness = S(100);
  co.accel_damping = S(20);
  const Pose<S> T = forward_kinematics(cell.slave(), qs);
  Eigen::Matrix<S, 6, 1> e;
  e << S(0.004), S(-0.002), S(0.001), S(0.01), S(0.02), S(-0.01);
  const ScrewCoupling<S> screw(S(0.002));
  const ScrewFeedProfile<S> feed(screw, g, S(0.01), S(0.001), S(0.5));
  Eigen::Matrix<S, 3, 4> body, meas;
  body << S(0.033), S(-0.02), S(0.01), S(0.0), S(-0.034), S(0.03), S(0.02), S(-0.03), S(-0.004), S(0.01), S(0.04),
      S(0.02);
  for (int i = 0; i < 4; ++i) meas.col(i) = T * Eigen::Matrix<S, 3, 1>(body.col(i));
  S sink = 0;
  expect_no_alloc<S>("forward_kinematics", [&] { sink += forward_kinematics(cell.master(), qm).translation().sum(); });
  expect_no_alloc<S>("jacobian", [&] { sink += jacobian(cell.master(), qm).sum(); });
  expect_no_alloc<S>("pose_and_jacobian", [&] { sink += pose_and_jacobian(cell.master(), qm).jacobian.sum(); });
  expect_no_alloc<S>("jacobian_dot_times_qdot", [&] { sink += jacobian_dot_times_qdot(cell.master(), qm, qd).sum(); });
  expect_no_alloc<S>("slave_target", [&] { sink += slave_target(cell, qm, g).translation().sum(); });
  expect_no_alloc<S>("constraint_residual", [&] { sink += constraint_residual(cell, qm, qs, g).sum(); });
  expect_no_alloc<S>("slave_velocity", [&] { sink += slave_velocity(cell, qm, qd, qs, g, co).qdot.sum(); });
  expect_no_alloc<S>("slave_velocity (singular)", [&] { sink += slave_velocity(cell, qm, qd, qsing, g, co).qdot.sum(); });
  expect_no_alloc<S>("slave_acceleration", [&] { sink += slave_acceleration(cell, qm, qd, qdd, qs, qd, g, co).qddot.sum(); });
  expect_no_alloc<S>("slave_acceleration (singular)",
                     [&] { sink += slave_acceleration(cell, qm, qd, qdd, qsing, qd, g, co).qddot.sum(); });
  const ArmState<S, 6> ms(qm, qd, qdd), ss(qs, qd), ssing(qsing, qd);
  expect_no_alloc<S>("slave_rates", [&] { sink += slave_rates(cell, ms, ss, g, co).qddot.sum(); });
  expect_no_alloc<S>("slave_rates (singular)", [&] { sink += slave_rates(cell, ms, ssing, g, co).qddot.sum(); });
  expect_no_alloc<S>("slave_time_scaling", [&] { sink += slave_time_scaling(cell, ms, qs, g, S(0.7), co).max_scale; });
  expect_no_alloc<S>("slave_time_scaling (singular)",
                     [&] { sink += slave_time_scaling(cell, ms, qsing, g, S(0.7), co).qdot_nominal.sum(); });
  expect_no_alloc<S>("powercube_ik_nearest (far reference)",
                     [&] { sink += models::powercube_ik_nearest(cell.slave(), T, Q(qs + Q::Constant(S(2)))).q.sum(); });
  expect_no_alloc<S>("inverse_kinematics", [&] { sink += inverse_kinematics(cell.slave(), T, Q(qs + qd)).q.sum(); });
  expect_no_alloc<S>("slave_position", [&] { sink += slave_position(cell, qm, g, qs).q.sum(); });
  IkOptions<S> never;  // a tolerance never met: every restart runs, bounded by the total
  never.position_tolerance = std::numeric_limits<S>::min();
  never.max_total_iterations = 60;
  expect_no_alloc<S>("inverse_kinematics (restarts)",
                     [&] { sink += inverse_kinematics(cell.slave(), T, Q::Zero().eval(), never).q.sum(); });
  expect_no_alloc<S>("powercube_ik_nearest", [&] { sink += models::powercube_ik_nearest(cell.slave(), T, qs).q.sum(); });
  expect_no_alloc<S>("powercube_ik_all", [&] { sink += S(models::powercube_ik_all(cell.slave(), T, qs).count); });
  expect_no_alloc<S>("rmrc_step", [&] { sink += rmrc_step(cell.master(), qm, e).dq.sum(); });
  expect_no_alloc<S>("rmrc_loop", [&] {
    sink += S(rmrc_loop(cell.master(), qm, [&](const Q& q) { return pose_error(forward_kinematics(cell.master(), q), T); }).count);
  });
  expect_no_alloc<S>("screw feed profile", [&] { sink += feed.grasp(S(3)).theta; });
  expect_no_alloc<S>("axis_misalignment", [&] { sink += axis_misalignment(T, T).offset; });
  expect_no_alloc<S>("body_pose_from_markers", [&] { sink += body_pose_from_markers(body, meas).rms_error; });
  if (!(sink == sink)) std::printf("(sink NaN)\n");
}
}  // namespace

int main() {
  // The counter itself works: a std::vector and a dynamic-size Eigen vector allocate.
  g_allocs = 0;
  g_counting = true;
  {
    std::vector<int> v(10);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(50);
    if (v.size() + std::size_t(x.size()) == 0) std::printf("?");
  }
  g_counting = false;
  if (g_allocs.load() < 2) {
    std::printf("FAILED: the allocation counter missed allocations (%ld)\n", g_allocs.load());
    ++failures;
  } else {
    ++passes;
  }
  run<double>();
  run<float>();
  std::printf("alloc_count: %d passed, %d failed\n", passes, failures);
  return failures == 0 ? 0 : 1;
}
