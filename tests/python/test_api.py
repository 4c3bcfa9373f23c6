# SPDX-License-Identifier: BSD-3-Clause
"""The Python edges: array-likes in, numpy out; wrong shapes, types and NaN; statuses returned, never raised;
options as objects or keywords; readable reprs and help."""
import math

import numpy as np
import pytest

import coopkin
from conftest import ROBOTS


def test_array_likes_are_accepted(cell, cell_states):
    m, s = cell_states
    q = np.asarray(m.q)
    ref = coopkin.forward_kinematics(cell.master, q)
    for like in (list(q), tuple(q), np.asfortranarray(q),
                 np.repeat(q, 2)[::2], q.reshape(1, 6)[0]):
        np.testing.assert_array_equal(coopkin.forward_kinematics(cell.master, like), ref)
    # float32 input is converted (and rounded once): the answer is that of the rounded values
    q32 = q.astype(np.float32)
    np.testing.assert_array_equal(coopkin.forward_kinematics(cell.master, q32),
                                  coopkin.forward_kinematics(cell.master, q32.astype(np.float64)))
    # a 4x4 pose in Fortran order and as (R, p)
    T = coopkin.forward_kinematics(cell.slave, s.q)
    a = coopkin.inverse_kinematics(cell.slave, s.q + 0.01, np.asfortranarray(T))
    b = coopkin.inverse_kinematics(cell.slave, s.q + 0.01, (T[:3, :3], T[:3, 3]))
    np.testing.assert_array_equal(a.q, b.q)
    assert a.ok


@pytest.mark.parametrize("bad,kind,words", [
    ([1.0, 2.0, 3.0], ValueError, "argument 'q' must have shape (6,), got (3,)"),
    (np.zeros((6, 1)), ValueError, "argument 'q' must have shape (6,), got (6, 1)"),
    ([], ValueError, "argument 'q' must have shape (6,), got (0,)"),
    ("abcdef", TypeError, "argument 'q' must be a float array"),
    (None, TypeError, "argument 'q' must be an array, not None"),
    ([object()] * 6, TypeError, "argument 'q' must be a float array-like"),
])
def test_bad_vectors_name_the_argument(cell, bad, kind, words):
    with pytest.raises(kind) as e:
        coopkin.forward_kinematics(cell.master, bad)
    assert words in str(e.value)


def test_bad_poses_and_states(cell, cell_states):
    m, s = cell_states
    with pytest.raises(ValueError, match=r"argument 'target' must have shape \(4, 4\)"):
        coopkin.inverse_kinematics(cell.slave, s.q, np.eye(3))
    bad = np.eye(4)
    bad[3, 0] = 0.5
    with pytest.raises(ValueError, match="last row"):
        coopkin.inverse_kinematics(cell.slave, s.q, bad)
    g = coopkin.closing_grasp(cell, m, s)
    with pytest.raises(ValueError, match="argument 'slave': an ArmState of 6 joints"):
        coopkin.slave_rates(cell, m, coopkin.ArmState(np.zeros(7)), g)
    with pytest.raises(ValueError, match=r"argument 'qdot' must have shape \(6,\)"):
        coopkin.ArmState(np.zeros(6), np.zeros(5))
    with pytest.raises(TypeError):
        coopkin.slave_rates(cell, m.q, s, g)  # a bare array is not an ArmState


def test_models_refuse_nan():
    with pytest.raises(ValueError, match="argument 'axis' must be finite"):
        coopkin.Joint.revolute(np.eye(4), [0.0, math.nan, 1.0])
    with pytest.raises(ValueError, match="argument 'origin' must be finite"):
        o = np.eye(4)
        o[0, 3] = math.inf
        coopkin.Joint.revolute(o, [0, 0, 1])
    with pytest.raises(ValueError, match="at least one joint"):
        coopkin.Chain([])
    with pytest.raises(ValueError, match="not valid"):
        coopkin.Chain([coopkin.Joint.revolute(np.eye(4), [0, 0, 1], coopkin.JointLimits(lower=1.0, upper=-1.0))])
    arm = coopkin.powercube_arm()
    with pytest.raises(ValueError, match="slave needs at least 6 joints"):
        short = coopkin.Chain(arm.joints[:5])
        coopkin.CooperativePair(arm, short, np.eye(4))
    with pytest.raises(ValueError, match="slave_base"):
        nb = np.eye(4)
        nb[1, 3] = math.nan
        coopkin.CooperativePair(arm, arm, nb)


def test_statuses_are_returned_not_raised(cell, cell_states):
    m, s = cell_states
    g = coopkin.closing_grasp(cell, m, s)
    nan_state = coopkin.ArmState(np.full(6, math.nan))
    r = coopkin.slave_rates(cell, nan_state, s, g)
    assert r.status == coopkin.Status.non_finite_input and not r.ok
    assert np.all(np.isfinite(r.qdot)) and np.all(np.isfinite(r.qddot))
    huge = coopkin.ArmState(np.full(6, 1e300), np.full(6, 1e300), np.full(6, 1e300))
    r = coopkin.slave_rates(cell, huge, s, g)
    assert not r.ok and np.all(np.isfinite(r.qdot))
    # a singular slave (the elbow stretched) is a status
    straight = coopkin.ArmState(np.zeros(6))
    r = coopkin.slave_velocity(cell, m, straight, coopkin.closing_grasp(cell, m, straight))
    assert r.status in (coopkin.Status.singular, coopkin.Status.damped)
    assert not r.ok
    # an open chain is not ok (closure tolerance)
    far = coopkin.ArmState(np.asarray(s.q) + 0.2, s.qdot)
    r = coopkin.slave_rates(cell, m, far, g)
    assert not r.closed and not r.ok and r.diagnostics.closure_position > 1e-3
    # options out of range: invalid_input, as in C++
    for kw in ({"limit_horizon": -1.0}, {"limit_horizon": math.nan}, {"pose_gain": -1.0}):
        assert coopkin.slave_rates(cell, m, s, g, **kw).status == coopkin.Status.invalid_input, kw
    o = coopkin.CooperationOptions(limit_horizon=-1.0)
    assert not o.valid()
    assert coopkin.slave_rates(cell, m, s, g, options=o).status == coopkin.Status.invalid_input
    ik = coopkin.IkOptions(max_iterations=-1)
    assert not ik.valid()
    T = coopkin.forward_kinematics(cell.slave, s.q)
    assert coopkin.inverse_kinematics(cell.slave, s.q, T, ik).status == coopkin.Status.invalid_input
    far_pose = np.eye(4)
    far_pose[0, 3] = 10.0
    assert coopkin.inverse_kinematics(cell.slave, s.q, far_pose).status == coopkin.Status.unreachable


def test_options_by_keyword_and_object(cell, cell_states):
    m, s = cell_states
    g = coopkin.closing_grasp(cell, m, s)
    o = coopkin.CooperationOptions(pose_gain=3.0, check_limits=False)
    o.damping.max_damping = 0.05  # nested options are edited in place
    assert o.damping.max_damping == 0.05 and o.pose_gain == 3.0
    a = coopkin.slave_rates(cell, m, s, g, options=o)
    b = coopkin.slave_rates(cell, m, s, g, pose_gain=3.0, check_limits=False,
                            damping=coopkin.DampingOptions(max_damping=0.05))
    np.testing.assert_array_equal(a.qdot, b.qdot)
    with pytest.raises(TypeError, match="unknown option 'pose_gian'"):
        coopkin.slave_rates(cell, m, s, g, pose_gian=1.0)
    with pytest.raises(TypeError, match="CooperationOptions: unknown option 'x'"):
        coopkin.CooperationOptions(x=1)
    with pytest.raises(TypeError, match="argument 'options' must be a coopkin.CooperationOptions"):
        coopkin.slave_rates(cell, m, s, g, options=coopkin.IkOptions())
    assert "pose_gain=3.0" in repr(o)


def test_results_read_as_in_cpp(cell, cell_states):
    m, s = cell_states
    g = coopkin.closing_grasp(cell, m, s)
    r = coopkin.slave_rates(cell, m, s, g)
    assert isinstance(r.qdot, np.ndarray) and r.qdot.shape == (6,) and r.qdot.dtype == np.float64
    assert not r.qdot.flags.writeable  # a view of the result, read-only
    assert r.status == coopkin.Status.ok and r.status.usable and r.status.name == "ok"
    assert r.limits.position.dtype == np.bool_ and r.limits.none() and r.limits.count == 0 and r.limits.first == -1
    assert "SlaveRatesResult(status=ok, ok=True" in repr(r)
    assert "residual_norm" in repr(r.diagnostics)
    assert r.diagnostics.residual_norm < 1e-12
    # flags: a tight speed limit on one joint
    fast = coopkin.ArmState(m.q, np.asarray(m.qdot) * 40, m.qddot)
    rf = coopkin.slave_rates(cell, fast, s, g)
    assert rf.limits.any() and rf.limits.velocity.any() and not rf.ok
    assert rf.limits[rf.limits.first] != "none" and "velocity" in rf.limits[rf.limits.first]


def test_help_explains_frames_and_units():
    doc = coopkin.slave_velocity.__doc__
    assert "slave_velocity(pair: " in doc and "grasp" in doc and "master" in doc
    assert "O2" in coopkin.slave_rates.__doc__ and "rad" in coopkin.slave_rates.__doc__
    assert "base frame" in coopkin.jacobian.__doc__


def test_urdf_errors_carry_the_message(tmp_path):
    with pytest.raises(coopkin.UrdfError, match="cannot open file"):
        coopkin.load_urdf(str(tmp_path / "missing.urdf"), "a", "b")
    bad = tmp_path / "bad.urdf"
    bad.write_text('<robot name="r"><link name="a"/><link name="b"/>'
                   '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
                   '<axis xyz="0 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>')
    with pytest.raises(coopkin.UrdfError) as e:
        coopkin.load_urdf(str(bad), "a", "b")
    assert "j" in str(e.value)
    assert issubclass(coopkin.UrdfError, ValueError)
    with pytest.raises(coopkin.UrdfError, match="nope"):
        coopkin.load_urdf(str(ROBOTS / "ur5e.urdf"), "base_link", "nope")


def test_cell_model_and_joint_names():
    model = coopkin.load_urdf_model(str(ROBOTS / "two_arm_cell.urdf"))
    assert model.has_link("left_flange") and model.root_link == "world"
    pair = model.pair(coopkin.ArmLinks("left_base_link", "left_flange"), ("right_link_0", "right_flange"))
    assert pair.master.size == 6 and pair.slave.size == 7
    c = pair.slave
    assert c.joint_index(c.joint_names[3]) == 3 and c.joint_index("nope") == -1
    with pytest.raises(TypeError, match="argument 'master' must be a coopkin.ArmLinks"):
        model.pair("left_base_link", ("right_link_0", "right_flange"))


def test_sizes_1_and_33_joints(rng):
    one = coopkin.Chain([coopkin.Joint.revolute(np.eye(4), [0, 0, 1])], tool=coopkin.make_pose([1, 0, 0], [0, 0, 0]))
    T = coopkin.forward_kinematics(one, [math.pi / 2])
    np.testing.assert_allclose(T[:3, 3], [0, 1, 0], atol=1e-15)
    step = coopkin.make_pose([0, 0, 0.05], [0.1, 0, 0])
    joints = [coopkin.Joint.revolute(step, [0, 1, 0] if k % 2 else [0, 0, 1]) for k in range(33)]
    long = coopkin.Chain(joints)
    pair = coopkin.CooperativePair(long, long, coopkin.make_pose([0.5, 0, 0], [0, 0, math.pi]))
    m = coopkin.ArmState(rng.uniform(-0.5, 0.5, 33), rng.uniform(-0.1, 0.1, 33))
    s = coopkin.ArmState(rng.uniform(-0.5, 0.5, 33))
    g = coopkin.closing_grasp(pair, m, s)
    r = coopkin.slave_rates(pair, m, s, g)
    assert r.qdot.shape == (33,) and np.all(np.isfinite(r.qdot))
    assert r.status in (coopkin.Status.ok, coopkin.Status.damped)
    J = coopkin.jacobian(long, s.q)
    tw = J @ r.qdot
    assert np.abs(tw - J @ r.qdot).max() == 0


def test_review_findings(cell, cell_states, tmp_path):
    """What a hostile review found (each a defect before its fix)."""
    m, s = cell_states
    T = coopkin.forward_kinematics(cell.slave, s.q)
    # NaN or Inf in a pose's last row is not dropped: the solve says so, a model refuses it
    for bad in (math.nan, math.inf):
        Tb = T.copy()
        Tb[3, 0] = bad
        assert coopkin.inverse_kinematics(cell.slave, s.q, Tb).status == coopkin.Status.non_finite_input
        with pytest.raises(ValueError, match="must be finite"):
            coopkin.CooperativePair(cell.master, cell.slave, Tb)
        with pytest.raises(ValueError, match="must be finite"):
            coopkin.Chain(cell.master.joints, tool=Tb)
    # a tool that is not a rigid transform
    with pytest.raises(ValueError, match="rigid transform"):
        coopkin.Chain(cell.master.joints, tool=np.diag([2.0, 2.0, 2.0, 1.0]))
    # dtypes numpy would cast silently
    for bad in (np.ones(6) * (1 + 2j), np.array(["0.5"] * 6), ["0.5"] * 6, np.ones(6, dtype=bool),
                np.array([np.datetime64("2026-01-01")] * 6), np.ma.masked_array(np.zeros(6), mask=[1, 0, 0, 0, 0, 0])):
        with pytest.raises(TypeError, match="argument 'q' must be a float array-like"):
            coopkin.forward_kinematics(cell.master, bad)
    np.testing.assert_array_equal(coopkin.forward_kinematics(cell.master, np.arange(6)),
                                  coopkin.forward_kinematics(cell.master, np.arange(6.0)))  # integers are numbers
    # property arrays are copies: writing into one fails loudly
    for arr in (s.q, s.qdot, coopkin.Grasp().r, coopkin.DualTaskOptions().alignment):
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = 1.0
    # wrong-typed options name the option; methods are not options
    g = coopkin.closing_grasp(cell, m, s)
    with pytest.raises(TypeError, match="option 'damping' takes a DampingOptions, got 0.1"):
        coopkin.slave_rates(cell, m, s, g, damping=0.1)
    with pytest.raises(TypeError, match="option 'max_iterations' takes a int, got 1.5"):
        coopkin.IkOptions(max_iterations=1.5)
    with pytest.raises(TypeError, match="unknown option 'valid'"):
        coopkin.slave_rates(cell, m, s, g, valid=1)
    with pytest.raises(TypeError, match="'names' must be a list of strings"):
        coopkin.Chain(cell.master.joints, names="abcdef")
    # paths: os.PathLike accepted, a NUL refused
    import pathlib
    assert coopkin.load_urdf(pathlib.Path(ROBOTS / "ur5e.urdf"), "base_link", "flange").size == 6
    with pytest.raises(ValueError, match="NUL"):
        coopkin.load_urdf(str(ROBOTS / "ur5e.urdf") + "\0junk", "base_link", "flange")
    with pytest.raises(ValueError, match="'rpy' must be finite"):
        coopkin.make_pose([0, 0, 0], [math.inf, 0, 0])
    # batch statuses compare with Status
    assert coopkin.Status.ok == 0 and coopkin.Status.non_finite_input == int(coopkin.Status.non_finite_input)
    assert coopkin.Status.ok != 1 and coopkin.Status.ok != "ok" and coopkin.Status.ok != coopkin.Status.damped
    assert len({coopkin.Status.ok, coopkin.Status.ok, coopkin.Status.singular}) == 2
    batch = np.array([0, 2, 0], dtype=np.uint8)
    np.testing.assert_array_equal(batch == coopkin.Status.ok, [True, False, True])
