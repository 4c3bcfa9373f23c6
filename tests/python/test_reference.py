# SPDX-License-Identifier: BSD-3-Clause
"""coopkin from Python against PyKDL (an independent implementation), on the robot corpus: FK, Jacobian, Jdot qdot,
and the slave rates composed from PyKDL quantities. The chains come from coopkin's loader; the references from the
same files read by kdl_ref.py (xml.etree, not urdfdom)."""
import numpy as np
import pytest

import coopkin
import kdl_ref
from conftest import CHAINS, ROBOTS, random_q

ERRORS = {}  # worst errors, printed at the end (pytest -s) for the closing note


def record(key, value):
    ERRORS[key] = max(ERRORS.get(key, 0.0), value)


@pytest.fixture(scope="module", autouse=True)
def report():
    yield
    for k in sorted(ERRORS):
        print(f"\n  worst {k}: {ERRORS[k]:.2e}", end="")


@pytest.mark.parametrize("name,path,base,tip,n", CHAINS, ids=[c[0] for c in CHAINS])
def test_chain_against_pykdl(name, path, base, tip, n, rng):
    chain = coopkin.load_urdf(str(path), base, tip)
    kc, names = kdl_ref.kdl_chain(str(path), base, tip)
    assert chain.size == n == kc.getNrOfJoints()
    assert chain.joint_names == names
    for _ in range(20):
        q = random_q(chain, rng)
        qd = rng.uniform(-1.0, 1.0, n)
        T, Tk = coopkin.forward_kinematics(chain, q), kdl_ref.fk(kc, q)
        J, Jk = coopkin.jacobian(chain, q), kdl_ref.jacobian(kc, q)
        b, bk = coopkin.jacobian_dot_times_qdot(chain, q, qd), kdl_ref.jdot_qdot(kc, q, qd)
        scale = 1.0 + np.abs(Tk[:3, 3]).max()
        e_fk = np.abs(T - Tk).max() / scale
        e_j = np.abs(J - Jk).max() / (1.0 + np.abs(Jk).max())
        e_b = np.abs(b - bk).max() / (1.0 + np.abs(bk).max())
        record("FK (relative)", e_fk)
        record("J (relative)", e_j)
        record("Jdot qdot (relative)", e_b)
        assert e_fk < 1e-13, name
        assert e_j < 1e-13, name
        assert e_b < 1e-12, name
        # The twist and the acceleration at qddot = 0 are J qdot and Jdot qdot.
        np.testing.assert_allclose(coopkin.tool_twist(chain, q, qd), Jk @ qd, rtol=0, atol=1e-12 * (1 + abs(Jk).max()))
        np.testing.assert_allclose(coopkin.tool_acceleration(chain, q, qd, np.zeros(n)), bk, rtol=0,
                                   atol=1e-12 * (1 + abs(bk).max()))


PAIRS = [  # (label, master chain, slave chain, slave base in the master base)
    ("ur5e_iiwa14", CHAINS[0], CHAINS[1]),
    ("iiwa14_ur5e", CHAINS[1], CHAINS[0]),
    ("powercube", CHAINS[7], CHAINS[7]),
    ("yumi", CHAINS[9], CHAINS[10]),
    ("hostile6_prismatic7", CHAINS[4], CHAINS[6]),
    ("cell", CHAINS[13], CHAINS[14]),
]


def composed_slave_rates(km, ks, Tb, qm, qdm, qddm, qs, qds):
    """What the slave must do to hold a rigid grasp, composed from PyKDL quantities: the slave tool moves with the
    master tool (T1 rigidly attached to T2), so in O2 v1 = v2 + w2 x r, a1 = a2 + alpha2 x r + w2 x (w2 x r), with
    r = p1 - p2; then in O1 the slave's J qdot = v1 and J qddot + Jdot qdot = a1."""
    T2 = kdl_ref.fk(km, qm)
    T1 = Tb @ kdl_ref.fk(ks, qs)
    Jm = kdl_ref.jacobian(km, qm)
    t2 = Jm @ qdm
    a2 = Jm @ qddm + kdl_ref.jdot_qdot(km, qm, qdm)
    r = T1[:3, 3] - T2[:3, 3]
    w2, al2 = t2[3:], a2[3:]
    v1 = np.concatenate([t2[:3] + np.cross(w2, r), w2])
    acc1 = np.concatenate([a2[:3] + np.cross(al2, r) + np.cross(w2, np.cross(w2, r)), al2])
    Rb = Tb[:3, :3]
    to_o1 = lambda x: np.concatenate([Rb.T @ x[:3], Rb.T @ x[3:]])  # noqa: E731
    Js = kdl_ref.jacobian(ks, qs)
    return to_o1(v1), to_o1(acc1), Js, kdl_ref.jdot_qdot(ks, qs, qds)


@pytest.mark.parametrize("label,mc,sc", PAIRS, ids=[p[0] for p in PAIRS])
def test_slave_rates_against_composed_pykdl(label, mc, sc, rng):
    master = coopkin.load_urdf(str(mc[1]), mc[2], mc[3])
    slave = coopkin.load_urdf(str(sc[1]), sc[2], sc[3])
    km, _ = kdl_ref.kdl_chain(str(mc[1]), mc[2], mc[3])
    ks, _ = kdl_ref.kdl_chain(str(sc[1]), sc[2], sc[3])
    Tb = coopkin.make_pose([0.9, 0.1, 0.05], [0.02, -0.03, 3.0])
    pair = coopkin.CooperativePair(master, slave, Tb)
    checked = 0
    for _ in range(30):
        qm, qs = random_q(master, rng), random_q(slave, rng)
        qdm, qddm = rng.uniform(-0.5, 0.5, master.size), rng.uniform(-0.5, 0.5, master.size)
        qds = rng.uniform(-0.5, 0.5, slave.size)
        m, s = coopkin.ArmState(qm, qdm, qddm), coopkin.ArmState(qs, qds)
        grasp = coopkin.closing_grasp(pair, m, s)
        res = coopkin.slave_rates(pair, m, s, grasp, check_limits=False)
        if res.status != coopkin.Status.ok:
            continue  # near a singularity of the slave: damped, not comparable
        assert res.ok and res.closed
        v1, a1, Js, bs = composed_slave_rates(km, ks, Tb, qm, qdm, qddm, qs, qds)
        sv = np.linalg.svd(Js, compute_uv=False)
        if sv[-1] < 0.05:
            continue
        cond = sv[0] / sv[-1]
        e_v = np.abs(Js @ res.qdot - v1).max() / (1 + np.abs(v1).max())
        e_a = np.abs(Js @ res.qddot + bs - a1).max() / (1 + np.abs(a1).max())
        record("slave J qdot vs composed twist (relative)", e_v)
        record("slave J qddot + Jdot qdot vs composed acceleration (relative)", e_a)
        assert e_v < 1e-12 * cond, label
        assert e_a < 1e-11 * cond, label
        if slave.size == 6:  # the solution itself is unique
            qd_ref = np.linalg.solve(Js, v1)
            record("slave qdot vs numpy solve of the composed twist (relative)",
                   np.abs(res.qdot - qd_ref).max() / (1 + np.abs(qd_ref).max()))
            np.testing.assert_allclose(res.qdot, qd_ref, rtol=0, atol=1e-11 * cond * (1 + np.abs(qd_ref).max()))
        else:  # minimum norm: qdot lies in the row space of J (no null-space objective by default)
            N = np.eye(slave.size) - np.linalg.pinv(Js) @ Js
            assert np.abs(N @ res.qdot).max() < 1e-10 * cond * (1 + np.abs(res.qdot).max())
        checked += 1
    assert checked >= 10, f"{label}: only {checked} well-conditioned samples"


def test_cell_slave_base_from_the_description():
    """The slave base the cell model reads from one description equals KDL's chain between the two bases."""
    path = ROBOTS / "two_arm_cell.urdf"
    model = coopkin.load_urdf_model(str(path))
    pair = model.pair(("left_base_link", "left_flange"), ("right_link_0", "right_flange"))
    Tw_l = kdl_ref.fk(kdl_ref.kdl_chain(str(path), "world", "left_base_link")[0], [])
    Tw_r = kdl_ref.fk(kdl_ref.kdl_chain(str(path), "world", "right_link_0")[0], [])
    ref = np.linalg.inv(Tw_l) @ Tw_r
    assert np.abs(pair.slave_base - ref).max() < 1e-14
    assert np.abs(model.fixed_transform("left_base_link", "right_link_0") - ref).max() < 1e-14
