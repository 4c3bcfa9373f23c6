// SPDX-License-Identifier: BSD-3-Clause
// The C++ side of benchmarks/python/bench_python.py: the same slave_rates job as the Python calls, timed in C++.
//   cpp_loop URDF MASTER_BASE MASTER_TIP SLAVE_BASE SLAVE_TIP < N rows of (qm qdm qddm qs qds), hexadecimal floats
// prints "single_ns <median ns of one SlaveSolver::rates call on row 0>" and "batch_ns <median ns of the loop over
// all N rows, the rows copied into the solver's states as the Python batch does>", medians of 15 repetitions.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include <coopkin/coopkin.hpp>
#include <coopkin/urdf.hpp>

using namespace coopkin;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  if (argc != 6) return 2;
  const UrdfModel model = load_urdf_model(argv[1]);
  const auto pair = model.pair({argv[2], argv[3]}, {argv[4], argv[5]});
  const Eigen::Index nm = pair.master().size(), ns = pair.slave().size();
  std::vector<Eigen::VectorXd> rows;
  for (;;) {
    Eigen::VectorXd r(3 * nm + 2 * ns);
    bool ok = true;
    for (Eigen::Index i = 0; i < r.size() && ok; ++i) ok = std::scanf("%la", &r(i)) == 1;
    if (!ok) break;
    rows.push_back(r);
  }
  if (rows.empty()) return 3;
  SlaveSolver<double, Eigen::Dynamic, Eigen::Dynamic> solver(pair);
  ArmState<double, Eigen::Dynamic> m(nm), s(ns);
  auto load = [&](const Eigen::VectorXd& r) {
    m.q = r.segment(0, nm);
    m.qdot = r.segment(nm, nm);
    m.qddot = r.segment(2 * nm, nm);
    s.q = r.segment(3 * nm, ns);
    s.qdot = r.segment(3 * nm + ns, ns);
  };
  load(rows[0]);
  const Grasp<double> g = closing_grasp(pair, m, s);
  double sink = 0;
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  std::vector<double> single, batch;
  for (int rep = 0; rep < 15; ++rep) {
    const int n = 20000;
    auto t0 = Clock::now();
    for (int k = 0; k < n; ++k) sink += solver.rates(m, s, g).qdot(0);
    single.push_back(std::chrono::duration<double, std::nano>(Clock::now() - t0).count() / n);
    t0 = Clock::now();
    for (const auto& r : rows) {
      load(r);
      sink += solver.rates(m, s, g).qdot(0);
    }
    batch.push_back(std::chrono::duration<double, std::nano>(Clock::now() - t0).count());
    load(rows[0]);
  }
  std::printf("single_ns %.1f\nbatch_ns %.0f\nsink %g\n", median(single), median(batch), sink);
  return 0;
}
