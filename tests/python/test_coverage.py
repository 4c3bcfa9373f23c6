# SPDX-License-Identifier: BSD-3-Clause
"""The rest of the bound API, each against an independent computation (numpy, finite differences) or its defining
property: time scaling, the symmetric Jacobian, RMRC step and loop, the PowerCube closed-form IK, the screw coupling
and feed profile, axis misalignment, marker fitting, the redundant slave's null space."""
import math

import numpy as np
import pytest

import coopkin
from conftest import ROBOTS, random_q


def rot_error(Ra, Rb):
    """Rotation vector of Rb Ra^T (the base-frame angular error that takes Ra to Rb)."""
    R = Rb @ Ra.T
    angle = math.acos(max(-1.0, min(1.0, (np.trace(R) - 1) / 2)))
    if angle < 1e-12:
        return np.zeros(3)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / (2 * math.sin(angle))
    return angle * w


def test_slave_velocity_acceleration_target_residual(cell, cell_states):
    m, s = cell_states
    g = coopkin.closing_grasp(cell, m, s)
    assert np.abs(coopkin.constraint_residual(cell, m, s, g)).max() < 1e-12
    T1 = coopkin.forward_kinematics(cell.slave, s.q)
    assert np.abs(coopkin.slave_target(cell, m, g) - T1).max() < 1e-12
    r = coopkin.slave_rates(cell, m, s, g)
    v = coopkin.slave_velocity(cell, m, s, g)
    a = coopkin.slave_acceleration(cell, m, s, g)
    np.testing.assert_array_equal(r.qdot, v.qdot)  # the C++ contract: both levels as the separate calls
    np.testing.assert_array_equal(r.qddot, a.qddot)
    # finite differences: moving the master along qdot for h and the slave along the solved qdot keeps the grasp
    h = 1e-6
    m2 = coopkin.ArmState(np.asarray(m.q) + h * np.asarray(m.qdot))
    s2 = coopkin.ArmState(np.asarray(s.q) + h * v.qdot)
    assert np.abs(coopkin.constraint_residual(cell, m2, s2, g)).max() < 1e-10


def test_redundant_slave_null_space_input():
    model = coopkin.load_urdf_model(str(ROBOTS / "two_arm_cell.urdf"))
    pair = model.pair(("left_base_link", "left_flange"), ("right_link_0", "right_flange"))
    m = coopkin.ArmState([0.3, -1.2, 1.4, -1.7, -1.6, 0.2], np.full(6, 0.1))
    s = coopkin.ArmState([0.4, 0.7, -0.3, -1.3, 0.2, 0.9, 0.1])
    g = coopkin.closing_grasp(pair, m, s)
    z = np.array([0.3, -0.2, 0.1, 0.0, 0.2, -0.1, 0.05])
    base = coopkin.slave_velocity(pair, m, s, g)
    withz = coopkin.slave_velocity(pair, m, s, g, z=z)
    J = coopkin.jacobian(pair.slave, s.q)
    N = np.eye(7) - np.linalg.pinv(J) @ J
    np.testing.assert_allclose(withz.qdot - base.qdot, N @ z, atol=1e-12)  # z enters through the null space only
    np.testing.assert_allclose(J @ withz.qdot, J @ base.qdot, atol=1e-12)


def test_time_scaling(cell, cell_states):
    m, s = cell_states
    g = coopkin.closing_grasp(cell, m, s)
    t = coopkin.slave_time_scaling(cell, m, s, g, 1.0)
    assert t.status.usable and t.max_scale > 0
    np.testing.assert_allclose(t.qdot_nominal, coopkin.slave_velocity(cell, m, s, g).qdot, atol=1e-12)
    # at max_scale the slave's speed reaches its limit on the limiting joint (speed scales with s)
    j = t.limiting_joint
    limit = cell.slave.joint(j).limits.velocity
    if t.limiting_kind == coopkin.Limit.velocity:
        assert abs(abs(t.qdot_nominal[j]) * t.max_scale - limit) < 1e-9 * limit
    assert coopkin.slave_time_scaling(cell, m, s, g, -1.0).status == coopkin.Status.invalid_input


def test_dual_task_jacobian_and_motion(cell, cell_states):
    m, s = cell_states
    T2 = coopkin.forward_kinematics(cell.master, m.q)
    T1 = cell.slave_base @ coopkin.forward_kinematics(cell.slave, s.q)
    o = coopkin.DualTaskOptions(alignment=T1[:3, :3].T @ T2[:3, :3])
    motion = coopkin.dual_task_motion(cell, m, s, o)
    J = coopkin.dual_task_jacobian(cell, m, s, o)
    assert J.shape == (12, 12)
    x = np.concatenate([m.qdot, s.qdot])
    np.testing.assert_allclose(J[:6] @ x, motion.absolute.twist, atol=1e-12)
    np.testing.assert_allclose(J[6:] @ x, motion.relative.twist, atol=1e-12)
    r = coopkin.dual_task_rates(cell, m, s, motion, o)
    assert r.ok, r
    np.testing.assert_allclose(J @ np.concatenate([r.master.qdot, r.slave.qdot]), J @ x, atol=1e-10)
    sc = coopkin.dual_task_time_scaling(cell, m, s, motion, 1.0, o)
    assert sc.status.usable and sc.max_scale > 0


def test_dual_task_relative_first_keeps_the_grasp(cell, cell_states, rng):
    """At the master's wrist singularity (q5 = 0) the relative task first meets the relative rows exactly (J_r qdot
    against the command, with numpy) while the absolute ones give way; the weighted solve gives way on both; away
    from it both priorities give the same rates."""
    m, s = cell_states
    qm = np.array(m.q)
    qm[4] = 0.0
    ms = coopkin.ArmState(qm, np.zeros(6))
    ss = coopkin.ArmState(s.q, np.zeros(6))
    T2 = coopkin.forward_kinematics(cell.master, qm)
    T1 = cell.slave_base @ coopkin.forward_kinematics(cell.slave, s.q)
    o = coopkin.DualTaskOptions(alignment=T1[:3, :3].T @ T2[:3, :3], check_limits=False)
    assert o.priority == coopkin.DualTaskPriority.weighted
    motion = coopkin.dual_task_motion(cell, ms, ss, o)
    motion.absolute.twist = rng.uniform(-0.2, 0.2, 6)
    motion.relative.twist = rng.uniform(-0.05, 0.05, 6)
    J = coopkin.dual_task_jacobian(cell, ms, ss, o)
    weighted = coopkin.dual_task_rates(cell, ms, ss, motion, o)
    o.priority = coopkin.DualTaskPriority.relative_first
    first = coopkin.dual_task_rates(cell, ms, ss, motion, o)
    assert first.status in (coopkin.Status.damped, coopkin.Status.singular), first
    assert first.relative_status == coopkin.Status.ok
    assert weighted.relative_status != coopkin.Status.ok
    x_first = np.concatenate([first.master.qdot, first.slave.qdot])
    x_weighted = np.concatenate([weighted.master.qdot, weighted.slave.qdot])
    np.testing.assert_allclose(J[6:] @ x_first, motion.relative.twist, atol=1e-12)
    assert np.linalg.norm(J[6:] @ x_weighted - motion.relative.twist) > 1e-4
    assert np.linalg.norm(J[:6] @ x_first - motion.absolute.twist) > 1e-4
    assert abs(first.relative_residual_norm - np.linalg.norm(J[6:] @ x_first - motion.relative.twist)) < 1e-12
    assert abs(first.absolute_residual_norm - np.linalg.norm(J[:6] @ x_first - motion.absolute.twist)) < 1e-12
    # Away from the singularity: the same answer.
    ms = coopkin.ArmState(m.q, np.zeros(6))
    motion = coopkin.dual_task_motion(cell, ms, ss, o)
    motion.absolute.twist = rng.uniform(-0.2, 0.2, 6)
    a = coopkin.dual_task_rates(cell, ms, ss, motion, o)
    o.priority = coopkin.DualTaskPriority.weighted
    b = coopkin.dual_task_rates(cell, ms, ss, motion, o)
    assert a.ok and b.ok, (a, b)
    np.testing.assert_allclose(a.master.qdot, b.master.qdot, atol=1e-12)
    np.testing.assert_allclose(a.slave.qdot, b.slave.qdot, atol=1e-12)


def test_rmrc_step_and_loop(rng):
    arm = coopkin.load_urdf(str(ROBOTS / "ur5e.urdf"), "base_link", "flange")
    q_goal = random_q(arm, rng) * 0.5
    goal = coopkin.forward_kinematics(arm, q_goal)

    def error(q):
        T = coopkin.forward_kinematics(arm, q)
        return np.concatenate([goal[:3, 3] - T[:3, 3], rot_error(T[:3, :3], goal[:3, :3])])

    q0 = q_goal + 0.05
    step = coopkin.rmrc_step(arm, q0, error(q0), max_joint_step=0.01)
    assert np.abs(step.dq).max() <= 0.01 + 1e-15 and step.status.usable
    np.testing.assert_allclose(step.q_next, q0 + step.dq, atol=1e-15)
    loop = coopkin.rmrc_loop(arm, q0, error, max_iterations=50)
    assert loop.ok, loop
    assert np.linalg.norm(error(loop.q)[:3]) < 5e-5
    assert loop.history.shape == (loop.count, 2) and loop.history[-1, 0] <= loop.history[0, 0]
    calls = []

    def failing(q):
        calls.append(1)
        raise RuntimeError("tracker lost")

    with pytest.raises(RuntimeError, match="tracker lost"):
        coopkin.rmrc_loop(arm, q0, failing)
    assert len(calls) == 1


def test_powercube_closed_form_ik(cell, cell_states):
    arm = coopkin.powercube_arm()
    _, s = cell_states
    T = coopkin.forward_kinematics(arm, s.q)
    res = coopkin.powercube_ik_all(arm, T, s.q)
    assert res.ok and 1 <= res.count <= 8
    for sol in res.solutions:
        np.testing.assert_allclose(coopkin.forward_kinematics(arm, sol.q), T, atol=1e-10)
    near = coopkin.powercube_ik_nearest(arm, T, s.q)
    assert near.ok and np.abs(near.q - np.asarray(s.q)).max() < 1e-9
    far = np.eye(4)
    far[0, 3] = 5.0
    assert coopkin.powercube_ik_all(arm, far).status == coopkin.Status.unreachable
    with pytest.raises(ValueError, match="6-joint chain"):
        coopkin.powercube_ik_all(coopkin.load_urdf(str(ROBOTS / "iiwa14.urdf"), "link_0", "flange"), T)


def test_screw_coupling_and_feed():
    c = coopkin.ScrewCoupling(0.002)
    assert c.valid() and abs(c.spin_rate(0.001) - 2 * math.pi * 0.001 / 0.002) < 1e-12
    assert abs(c.turns(0.01) - 5.0) < 1e-12
    assert not coopkin.ScrewCoupling(-1.0).valid() and coopkin.ScrewCoupling(math.nan).status != coopkin.Status.ok
    start = coopkin.Grasp(r=[0, 0, 0.012])
    p = coopkin.ScrewFeedProfile(c, start, 0.010, 0.001, 0.5)
    assert p.valid()
    end = p.grasp(p.duration)
    assert abs(p.fed(p.duration) - 0.010) < 1e-12
    assert abs((start.theta - end.theta) / (2 * math.pi) - 5.0) < 1e-9  # feed / pitch turns
    mid = p.grasp(p.duration / 2)
    assert abs(abs(mid.theta_dot) - c.spin_rate(abs(mid.r_dot[2]))) < 1e-9  # eq 18 at every instant


def test_axis_misalignment():
    bolt = np.eye(4)
    nut = coopkin.make_pose([0.003, 0.0, 0.05], [math.pi, 0.0, 0.0])  # facing the bolt, 3 mm off its axis
    r = coopkin.axis_misalignment(bolt, nut)
    assert r.status == coopkin.Status.ok
    assert abs(r.offset - 0.003) < 1e-12 and abs(r.angle) < 1e-12
    assert r.fits(0.004) and not r.fits(0.002)
    tilted = coopkin.make_pose([0.0, 0.0, 0.05], [math.pi + 0.1, 0.0, 0.0])
    assert abs(coopkin.axis_misalignment(bolt, tilted).angle - 0.1) < 1e-12


def test_marker_fit(rng):
    P = coopkin.make_pose([0.1, -0.2, 0.3], [0.2, -0.1, 0.4])
    pts = rng.uniform(-0.1, 0.1, (3, 6))
    seen = P[:3, :3] @ pts + P[:3, 3:4]
    fit = coopkin.fit_rigid_transform(pts, seen)
    assert fit.ok and fit.points_used == 6 and fit.rms_error < 1e-12
    np.testing.assert_allclose(fit.pose, P, atol=1e-12)
    seen[:, 2] = np.nan  # a lost marker is skipped
    assert coopkin.fit_rigid_transform(pts, seen).points_used == 5
    line = np.vstack([np.linspace(0, 1, 4), np.zeros(4), np.zeros(4)])
    assert coopkin.fit_rigid_transform(line, line).status == coopkin.Status.invalid_input
    with pytest.raises(ValueError, match="at most 32 points"):
        coopkin.fit_rigid_transform(np.zeros((3, 33)), np.zeros((3, 33)))


def test_hold_limits_saturates_then_scales():
    """options.hold_limits (SNS): a 7-joint slave saturates joints and meets the task within the velocity boxes; a
    6-joint slave has no freedom and scales its whole motion by the limiting joint's ratio (numpy's own check)."""
    model = coopkin.load_urdf_model(str(ROBOTS / "two_arm_cell.urdf"))
    pair = model.pair(("left_base_link", "left_flange"), ("right_link_0", "right_flange"))
    s = coopkin.ArmState([0.4, 0.7, -0.3, -1.3, 0.2, 0.9, 0.1])
    hold = coopkin.CooperationOptions(hold_limits=True)
    assert "hold_limits=True" in repr(hold)
    speeds = np.array([pair.slave.joint(i).limits.velocity for i in range(7)])
    held = scaled = 0
    rng = np.random.default_rng(3)
    for k in range(200):  # master directions: some break the slave's speed limits, a few only where SNS can mend it
        m = coopkin.ArmState([0.3, -1.2, 1.4, -1.7, -1.6, 0.2], rng.uniform(-1, 1, 6) * (0.5, 1.0, 2.0)[k % 3])
        g = coopkin.closing_grasp(pair, m, s)
        free = coopkin.slave_velocity(pair, m, s, g)
        r = coopkin.slave_velocity(pair, m, s, g, options=hold)
        assert np.all(np.abs(r.qdot) <= speeds * (1 + 1e-12)) or r.diagnostics.task_scale < 1
        J = coopkin.jacobian(pair.slave, s.q)
        # the task part: J qdot is task_scale times the unconstrained J qdot
        np.testing.assert_allclose(J @ r.qdot, r.diagnostics.task_scale * (J @ free.qdot), atol=1e-9)
        if not free.limits.velocity.any() and r.diagnostics.task_scale == 1.0:
            np.testing.assert_allclose(r.qdot, free.qdot, atol=1e-12)
        if free.limits.velocity.any() and r.diagnostics.task_scale == 1.0:
            held += 1
            assert r.ok and not r.limits.any()
        scaled += r.diagnostics.task_scale < 1
    assert held >= 5 and scaled >= 5  # measured 13 and 74: the elbow of this SRS arm has no self-motion
    cell = coopkin.powercube_cell()
    m6 = coopkin.ArmState([-0.61, 1.82, -1.13, 0.83, -0.89, -0.61], np.full(6, 3.0))
    s6 = coopkin.ArmState([0.33, 1.29, -0.59, -0.49, -0.76, 0.37])
    g6 = coopkin.closing_grasp(cell, m6, s6)
    a = coopkin.slave_velocity(cell, m6, s6, g6)
    b = coopkin.slave_velocity(cell, m6, s6, g6, options=hold)
    v6 = np.array([cell.slave.joint(i).limits.velocity for i in range(6)])
    assert 0 < b.diagnostics.task_scale < 1 and not b.ok
    assert b.diagnostics.task_scale <= np.min(v6 / np.maximum(np.abs(a.qdot), 1e-300)) * (1 + 1e-12)
    np.testing.assert_allclose(b.qdot, b.diagnostics.task_scale * a.qdot, atol=1e-12)


def test_dual_task_hold_limits_keeps_both_arms_in_their_boxes():
    """DualTaskOptions.hold_limits: the symmetric solve on a 6 + 7 cell holds both arms' speed limits; the twists it
    delivers are task_scale times the unconstrained ones (numpy's own J); with relative_first it is refused."""
    model = coopkin.load_urdf_model(str(ROBOTS / "two_arm_cell.urdf"))
    pair = model.pair(("left_base_link", "left_flange"), ("right_link_0", "right_flange"))
    m = coopkin.ArmState([0.3, -1.2, 1.4, -1.7, -1.6, 0.2], np.zeros(6))
    s = coopkin.ArmState([0.4, 0.7, -0.3, -1.3, 0.2, 0.9, 0.1], np.zeros(7))
    T2 = coopkin.forward_kinematics(pair.master, m.q)
    T1 = pair.slave_base @ coopkin.forward_kinematics(pair.slave, s.q)
    free_o = coopkin.DualTaskOptions(alignment=T1[:3, :3].T @ T2[:3, :3])
    hold = coopkin.DualTaskOptions(alignment=free_o.alignment, hold_limits=True)
    assert "hold_limits=True" in repr(hold)
    J = coopkin.dual_task_jacobian(pair, m, s, free_o)
    speeds = np.array([pair.master.joint(i).limits.velocity for i in range(6)] +
                      [pair.slave.joint(i).limits.velocity for i in range(7)])
    motion = coopkin.dual_task_motion(pair, m, s, free_o)
    rng = np.random.default_rng(5)
    held = scaled = 0
    for k in range(400):
        motion.absolute.twist = rng.uniform(-1, 1, 6) * (0.1, 0.3, 1.0, 3.0)[k % 4]
        free = coopkin.dual_task_rates(pair, m, s, motion, free_o)
        r = coopkin.dual_task_rates(pair, m, s, motion, hold)
        assert r.status.usable, r
        x = np.concatenate([r.master.qdot, r.slave.qdot])
        x_free = np.concatenate([free.master.qdot, free.slave.qdot])
        assert np.all(np.abs(x) <= speeds * (1 + 1e-12))
        np.testing.assert_allclose(J @ x, r.diagnostics.task_scale * (J @ x_free), atol=1e-9)
        broke = free.master.limits.any() or free.slave.limits.any()
        if broke and r.diagnostics.task_scale == 1.0:
            held += 1
            assert r.ok, r
        scaled += r.diagnostics.task_scale < 1
        assert r.ok == (r.diagnostics.task_scale == 1.0 and r.diagnostics.acceleration_task_scale == 1.0
                        and not r.master.limits.any() and not r.slave.limits.any())
    assert held >= 3 and scaled >= 3, (held, scaled)
    hold.priority = coopkin.DualTaskPriority.relative_first
    assert coopkin.dual_task_rates(pair, m, s, motion, hold).status == coopkin.Status.invalid_input
