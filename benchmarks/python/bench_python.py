#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""The Python module's cost over the C++ library (issue targets: one slave_rates call <= 1.5 us over C++; a batch of
10^4 within 1.3x of the same loop in C++), and PyKDL's composition of the same job from Python.
  PYTHONPATH=<build>/python /usr/bin/python3 benchmarks/python/bench_python.py <build>/benchmarks/bench_python_cpp
Medians of 15 repetitions; docs/benchmarks.md ("Python") records the figures."""
import pathlib
import statistics
import subprocess
import sys
import time

import numpy as np
import PyKDL as kdl

import coopkin

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "python"))
import kdl_ref  # noqa: E402

exe = sys.argv[1]
path = ROOT / "tests" / "data" / "robots" / "two_arm_cell.urdf"
ma, sa = ("left_base_link", "left_flange"), ("right_link_0", "right_flange")
pair = coopkin.load_urdf_model(str(path)).pair(ma, sa)
nm, ns = pair.master.size, pair.slave.size
rng = np.random.default_rng(1)
N = 10_000
Qm = np.array([0.3, -1.2, 1.4, -1.7, -1.6, 0.2]) + rng.uniform(-0.05, 0.05, (N, nm))
Qs = np.array([0.4, 0.7, -0.3, -1.3, 0.2, 0.9, 0.1]) + rng.uniform(-0.05, 0.05, (N, ns))
Qdm, Qddm, Qds = rng.uniform(-0.3, 0.3, (N, nm)), rng.uniform(-0.3, 0.3, (N, nm)), rng.uniform(-0.3, 0.3, (N, ns))
m, s = coopkin.ArmState(Qm[0], Qdm[0], Qddm[0]), coopkin.ArmState(Qs[0], Qds[0])
g = coopkin.closing_grasp(pair, m, s)


def median_time(fn, n, reps=15):
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        ts.append((time.perf_counter() - t0) / n)
    return statistics.median(ts)


py_single = median_time(lambda: coopkin.slave_rates(pair, m, s, g), 20000)
py_batch = median_time(lambda: coopkin.slave_rates_batch(pair, Qm, Qdm, Qddm, Qs, Qds, g), 1)

rows = np.hstack([Qm, Qdm, Qddm, Qs, Qds])
text = "\n".join(" ".join(float(x).hex() for x in r) for r in rows) + "\n"
out = subprocess.run([exe, str(path), *ma, *sa], input=text, capture_output=True, text=True, check=True).stdout
cpp = dict(line.split()[:2] for line in out.splitlines())
cpp_single, cpp_batch = float(cpp["single_ns"]) * 1e-9, float(cpp["batch_ns"]) * 1e-9

# PyKDL's composition of the same job (rigid grasp, slave velocity and acceleration) from Python.
km, _ = kdl_ref.kdl_chain(str(path), *ma)
ks, _ = kdl_ref.kdl_chain(str(path), "world", sa[1])
fk_m, fk_s = kdl.ChainFkSolverPos_recursive(km), kdl.ChainFkSolverPos_recursive(ks)
jac_m, jac_s = kdl.ChainJntToJacSolver(km), kdl.ChainJntToJacSolver(ks)
jd_m, jd_s = kdl.ChainJntToJacDotSolver(km), kdl.ChainJntToJacDotSolver(ks)
qm_k, qdm_k, qddm_k, qs_k, qds_k = (kdl_ref._jnt(v) for v in (Qm[0], Qdm[0], Qddm[0], Qs[0], Qds[0]))
Jm, Js = kdl.Jacobian(nm), kdl.Jacobian(ns)
F2, F1 = kdl.Frame(), kdl.Frame()
t_m, t_s = kdl.Twist(), kdl.Twist()


def pykdl_job():
    fk_m.JntToCart(qm_k, F2)
    fk_s.JntToCart(qs_k, F1)
    jac_m.JntToJac(qm_k, Jm)
    jac_s.JntToJac(qs_k, Js)
    jd_m.JntToJacDot(kdl.JntArrayVel(qm_k, qdm_k), t_m)
    jd_s.JntToJacDot(kdl.JntArrayVel(qs_k, qds_k), t_s)
    A = np.array([[Jm[r, c] for c in range(nm)] for r in range(6)])
    B = np.array([[Js[r, c] for c in range(ns)] for r in range(6)])
    t2 = A @ Qdm[0]
    a2 = A @ Qddm[0] + np.array([t_m.vel[0], t_m.vel[1], t_m.vel[2], t_m.rot[0], t_m.rot[1], t_m.rot[2]])
    r = np.array([F1.p[i] for i in range(3)]) - np.array([F2.p[i] for i in range(3)])
    v1 = np.concatenate([t2[:3] + np.cross(t2[3:], r), t2[3:]])
    a1 = np.concatenate([a2[:3] + np.cross(a2[3:], r) + np.cross(t2[3:], np.cross(t2[3:], r)), a2[3:]])
    Bp = np.linalg.pinv(B)
    bs = np.array([t_s.vel[0], t_s.vel[1], t_s.vel[2], t_s.rot[0], t_s.rot[1], t_s.rot[2]])
    return Bp @ v1, Bp @ (a1 - bs)


kdl_single = median_time(pykdl_job, 2000)
print(f"slave_rates 6+7 (two_arm_cell), one call: Python {py_single * 1e6:.2f} us, C++ {cpp_single * 1e6:.2f} us, "
      f"overhead {(py_single - cpp_single) * 1e6:.2f} us (target <= 1.5 us)")
print(f"PyKDL composition of the same job from Python: {kdl_single * 1e6:.1f} us "
      f"({kdl_single / py_single:.0f}x coopkin's Python call)")
print(f"batch of {N}: Python {py_batch * 1e3:.2f} ms, C++ loop {cpp_batch * 1e3:.2f} ms, "
      f"ratio {py_batch / cpp_batch:.2f} (target <= 1.3)")
