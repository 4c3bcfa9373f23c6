# SPDX-License-Identifier: BSD-3-Clause
"""Reference counts and memory do not grow over 10^5 calls."""
import gc
import resource
import sys

import numpy as np

import coopkin


def rss_kb():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


def test_no_growth_over_1e5_calls(cell, cell_states):
    m, s = cell_states
    g = coopkin.closing_grasp(cell, m, s)
    q = np.asarray(m.q)
    T = coopkin.forward_kinematics(cell.slave, s.q)

    def tick():
        r = coopkin.slave_rates(cell, m, s, g)
        _ = r.qdot, r.qddot, r.limits.position, r.diagnostics.residual_norm
        coopkin.jacobian(cell.master, q)
        coopkin.inverse_kinematics(cell.slave, s.q, T)
        try:
            coopkin.forward_kinematics(cell.master, [1.0])
        except ValueError:
            pass

    for _ in range(2000):  # warm up: solver objects built, allocator pools settled
        tick()
    gc.collect()
    refs = (sys.getrefcount(cell), sys.getrefcount(m), sys.getrefcount(g), sys.getrefcount(q))
    objects = len(gc.get_objects())
    before = rss_kb()
    for _ in range(100_000):
        tick()
    gc.collect()
    after = rss_kb()
    assert (sys.getrefcount(cell), sys.getrefcount(m), sys.getrefcount(g), sys.getrefcount(q)) == refs
    assert len(gc.get_objects()) <= objects + 10
    # 10^5 ticks of 4 calls each: a leak of one 6-vector per call would be 19 MB
    assert after - before < 2048, f"RSS grew by {after - before} kB"
