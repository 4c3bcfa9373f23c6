# SPDX-License-Identifier: BSD-3-Clause
"""Batches (N ticks as N x n arrays, looped in C++ without the GIL) answer as the single calls, row by row."""
import threading

import numpy as np
import pytest

import coopkin
from conftest import ROBOTS, random_q


@pytest.fixture(scope="module")
def cell_pair():
    model = coopkin.load_urdf_model(str(ROBOTS / "two_arm_cell.urdf"))
    return model.pair(("left_base_link", "left_flange"), ("right_link_0", "right_flange"))


def inputs(pair, rng, N):
    nm, ns = pair.master.size, pair.slave.size
    Qm = np.array([random_q(pair.master, rng) for _ in range(N)])
    Qs = np.array([random_q(pair.slave, rng) for _ in range(N)])
    return (Qm, rng.uniform(-0.5, 0.5, (N, nm)), rng.uniform(-0.5, 0.5, (N, nm)), Qs,
            rng.uniform(-0.5, 0.5, (N, ns)))


def test_slave_rates_batch_equals_single_calls(cell_pair, rng):
    Qm, Qdm, Qddm, Qs, Qds = inputs(cell_pair, rng, 200)
    Qs[:100] = Qs[0]  # the first half at one closed configuration, the rest open (not closed, not ok)
    m0 = coopkin.ArmState(Qm[0])
    g = coopkin.closing_grasp(cell_pair, m0, coopkin.ArmState(Qs[0]))
    Qm[:100] = Qm[0]
    Qdm[3] = np.nan  # one tick with a NaN: its status, finite outputs
    b = coopkin.slave_rates_batch(cell_pair, Qm, Qdm, Qddm, Qs, Qds, g, pose_gain=1.0)
    assert b["qdot"].shape == (200, 7) and b["status"].dtype == np.uint8
    for k in range(200):
        r = coopkin.slave_rates(cell_pair, coopkin.ArmState(Qm[k], Qdm[k], Qddm[k]), coopkin.ArmState(Qs[k], Qds[k]),
                                g, pose_gain=1.0)
        np.testing.assert_array_equal(b["qdot"][k], r.qdot)
        np.testing.assert_array_equal(b["qddot"][k], r.qddot)
        assert b["status"][k] == int(r.status) and b["closed"][k] == r.closed and b["limited"][k] == r.limits.any()
    assert b["status"][3] == int(coopkin.Status.non_finite_input) and np.isfinite(b["qdot"]).all()
    assert b["closed"][:100].sum() >= 99 and not b["closed"][100:].any()


def test_dual_task_rates_batch_equals_single_calls(cell_pair, rng):
    Qm, Qdm, _, Qs, Qds = inputs(cell_pair, rng, 50)
    m, s = coopkin.ArmState(Qm[0], Qdm[0]), coopkin.ArmState(Qs[0], Qds[0])
    T2 = coopkin.forward_kinematics(cell_pair.master, Qm[0])
    T1 = cell_pair.slave_base @ coopkin.forward_kinematics(cell_pair.slave, Qs[0])
    o = coopkin.DualTaskOptions(alignment=T1[:3, :3].T @ T2[:3, :3])
    cmd = coopkin.dual_task_motion(cell_pair, m, s, o)
    b = coopkin.dual_task_rates_batch(cell_pair, Qm, Qdm, Qs, Qds, cmd, o)
    for k in range(50):
        r = coopkin.dual_task_rates(cell_pair, coopkin.ArmState(Qm[k], Qdm[k]), coopkin.ArmState(Qs[k], Qds[k]), cmd, o)
        np.testing.assert_array_equal(b["master_qdot"][k], r.master.qdot)
        np.testing.assert_array_equal(b["slave_qddot"][k], r.slave.qddot)
        assert b["status"][k] == int(r.status) and b["closed"][k] == r.closed
    assert b["status"][0] == int(coopkin.Status.ok)


def test_kinematics_batches(cell_pair, rng):
    c = cell_pair.slave
    Q = np.array([random_q(c, rng) for _ in range(64)])
    T = coopkin.forward_kinematics_batch(c, Q)
    J = coopkin.jacobian_batch(c, np.asfortranarray(Q))
    assert T.shape == (64, 4, 4) and J.shape == (64, 6, 7)
    for k in range(64):
        np.testing.assert_array_equal(T[k], coopkin.forward_kinematics(c, Q[k]))
        np.testing.assert_array_equal(J[k], coopkin.jacobian(c, Q[k]))
    assert coopkin.forward_kinematics_batch(c, np.zeros((0, 7))).shape == (0, 4, 4)
    with pytest.raises(ValueError, match=r"argument 'q' must have shape \(N, 7\)"):
        coopkin.forward_kinematics_batch(c, np.zeros((3, 6)))
    with pytest.raises(ValueError, match=r"argument 'slave_q' must have shape \(5, 7\)"):
        z = np.zeros((5, 6))
        coopkin.slave_rates_batch(cell_pair, z, z, z, np.zeros((4, 7)), np.zeros((5, 7)), coopkin.Grasp())


def test_batches_run_in_threads_on_one_pair(cell_pair, rng):
    """The GIL is released in the loop: threads on one pair answer as one thread (each batch has its own solver)."""
    Qm, Qdm, Qddm, Qs, Qds = inputs(cell_pair, rng, 2000)
    g = coopkin.Grasp()
    ref = coopkin.slave_rates_batch(cell_pair, Qm, Qdm, Qddm, Qs, Qds, g)
    out = [None] * 4

    def work(i):
        out[i] = coopkin.slave_rates_batch(cell_pair, Qm, Qdm, Qddm, Qs, Qds, g)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for o in out:
        np.testing.assert_array_equal(o["qdot"], ref["qdot"])
