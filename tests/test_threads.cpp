// SPDX-License-Identifier: BSD-3-Clause
// Thread safety: several threads share one const CooperativePair (fixed-size and run-time-sized chains) and run
// every solve concurrently; each thread's results must equal, bit for bit, the ones computed on one thread first.
// Built in every configuration; the ThreadSanitizer build (COOPKIN_SANITIZE=thread) runs it to catch data races.
#include <thread>
#include <vector>

#include "support.hpp"

namespace coopkin {
namespace test {
namespace {

constexpr int kThreads = 4;
constexpr int kCases = 400;

template <int NS>
struct Outputs {
  std::vector<Eigen::Matrix<double, NS, 1>> qdot, qddot, q_pos, q_rmrc;
  std::vector<Vec6<double>> residual;
  std::vector<int> status;
};

template <int NM, int NS>
struct Inputs {
  std::vector<Eigen::Matrix<double, NM, 1>> qm, qmd, qmdd;
  std::vector<Eigen::Matrix<double, NS, 1>> qs, qsd;
  std::vector<Grasp<double>> grasp;
};

template <int NM, int NS>
Inputs<NM, NS> make_inputs(const CooperativePair<double, NM, NS>& pair, std::uint32_t seed) {
  std::mt19937 rng(seed);
  Inputs<NM, NS> in;
  const int nm = pair.master().size(), ns = pair.slave().size();
  for (int k = 0; k < kCases; ++k) {
    in.qm.push_back(random_q(pair.master(), rng));
    in.qmd.push_back(random_vec<double, NM>(nm, rng, 0.5));
    in.qmdd.push_back(random_vec<double, NM>(nm, rng, 0.5));
    in.qs.push_back(random_q(pair.slave(), rng));
    in.qsd.push_back(random_vec<double, NS>(ns, rng, 0.5));
    Grasp<double> g;
    g.r = random_vec<double, 3>(3, rng, 0.1);
    g.r_dot = random_vec<double, 3>(3, rng, 0.01);
    g.theta = std::uniform_real_distribution<double>(-3, 3)(rng);
    g.theta_dot = 0.3;
    in.grasp.push_back(g);
  }
  return in;
}

template <int NM, int NS>
Outputs<NS> solve_all(const CooperativePair<double, NM, NS>& pair, const Inputs<NM, NS>& in) {
  Outputs<NS> out;
  for (int k = 0; k < kCases; ++k) {
    const auto v = slave_velocity(pair, ArmState(in.qm[k], in.qmd[k]), ArmState(in.qs[k]), in.grasp[k]);
    const auto a =
        slave_acceleration(pair, ArmState(in.qm[k], in.qmd[k], in.qmdd[k]), ArmState(in.qs[k], in.qsd[k]), in.grasp[k]);
    IkOptions<double> ik;
    ik.max_iterations = 30;
    const auto p = slave_position(pair, ArmState(in.qm[k]), ArmState(in.qs[k]), in.grasp[k], ik);
    const Vec6<double> e = constraint_residual(pair, ArmState(in.qm[k]), ArmState(in.qs[k]), in.grasp[k]);
    const auto r = rmrc_step(pair.slave(), in.qs[k], Vec6<double>(1e-3 * e));
    out.qdot.push_back(v.qdot);
    out.qddot.push_back(a.qddot);
    out.q_pos.push_back(p.q);
    out.q_rmrc.push_back(r.q_next);
    out.residual.push_back(e);
    out.status.push_back(int(v.status) | int(a.status) << 4 | int(p.status) << 8 | int(r.status) << 12);
  }
  return out;
}

template <int NS>
void expect_identical(const Outputs<NS>& a, const Outputs<NS>& b, int thread) {
  for (int k = 0; k < kCases; ++k) {
    ASSERT_TRUE((a.qdot[k].array() == b.qdot[k].array()).all()) << "thread " << thread << " case " << k;
    ASSERT_TRUE((a.qddot[k].array() == b.qddot[k].array()).all()) << "thread " << thread << " case " << k;
    ASSERT_TRUE((a.q_pos[k].array() == b.q_pos[k].array()).all()) << "thread " << thread << " case " << k;
    ASSERT_TRUE((a.q_rmrc[k].array() == b.q_rmrc[k].array()).all()) << "thread " << thread << " case " << k;
    ASSERT_TRUE((a.residual[k].array() == b.residual[k].array()).all()) << "thread " << thread << " case " << k;
    ASSERT_EQ(a.status[k], b.status[k]) << "thread " << thread << " case " << k;
  }
}

template <int NM, int NS>
void run_shared(const CooperativePair<double, NM, NS>& shared) {
  const Inputs<NM, NS> in = make_inputs(shared, 42);
  const Outputs<NS> reference = solve_all(shared, in);
  std::vector<Outputs<NS>> results(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&shared, &in, &results, t] { results[std::size_t(t)] = solve_all(shared, in); });
  for (auto& th : threads) th.join();
  for (int t = 0; t < kThreads; ++t) expect_identical(reference, results[std::size_t(t)], t);
}

TEST(Threads, SharedFixedSizePowerCubePair) {
  const CooperativePair<double, 6, 6> pair = models::powercube_cell<double>();
  run_shared(pair);
}

TEST(Threads, SharedRunTimeSized7DofPair) {
  // Run-time-sized chains keep their joints in a std::vector: shared read-only, never reallocated by a solve.
  const Chain<double, 7> arm = arm_7r<double>();
  typename ChainXd::Joints joints(arm.joints().begin(), arm.joints().end());
  const ChainXd dyn(joints, arm.tool());
  Pose<double> base = Pose<double>::Identity();
  base.translation() = Vec3<double>(0, 1.2, 0);
  base.linear() = Eigen::AngleAxisd(M_PI, Vec3<double>::UnitZ()).toRotationMatrix();
  const CooperativePair<double, Eigen::Dynamic, Eigen::Dynamic> pair(dyn, dyn, base);
  run_shared(pair);
}

}  // namespace
}  // namespace test
}  // namespace coopkin
