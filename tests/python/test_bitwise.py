# SPDX-License-Identifier: BSD-3-Clause
"""The Python module answers bit for bit as the C++ library on the same inputs (the reference program
tests/python/cpp_reference.cpp, built by the test suite, prints its results as hexadecimal floats)."""
import subprocess

import numpy as np
import pytest

import coopkin
from conftest import ROBOTS, random_q, reference_program

CELLS = [
    ("two_arm_cell", ROBOTS / "two_arm_cell.urdf", ("left_base_link", "left_flange"), ("right_link_0", "right_flange")),
    ("yumi", ROBOTS / "abb_yumi.urdf", ("yumi_body", "gripper_r_base"), ("yumi_body", "gripper_l_base")),
    ("pr2", ROBOTS / "pr2.urdf", ("torso_lift_link", "r_gripper_tool_frame"),
     ("torso_lift_link", "l_gripper_tool_frame")),
]


def hexes(a):
    return " ".join(float(x).hex() for x in np.ravel(a))


@pytest.mark.parametrize("name,path,ma,sa", CELLS, ids=[c[0] for c in CELLS])
def test_python_equals_cpp_bit_for_bit(name, path, ma, sa, rng):
    exe = reference_program()
    if exe is None or not exe.exists():
        pytest.skip("COOPKIN_PY_REFERENCE not set (run through CTest)")
    model = coopkin.load_urdf_model(str(path))
    pair = model.pair(ma, sa)
    nm, ns = pair.master.size, pair.slave.size
    ticks = []
    for _ in range(25):
        qm, qs = random_q(pair.master, rng), random_q(pair.slave, rng)
        ticks.append((qm, rng.uniform(-0.5, 0.5, nm), rng.uniform(-0.5, 0.5, nm), qs, rng.uniform(-0.5, 0.5, ns)))
    # the alignment C of the symmetric task (the slave tool turned onto the master tool at the first tick), sent to
    # the C++ side as bits: a 3x3 product rounds differently in numpy's BLAS and in Eigen
    T2 = coopkin.forward_kinematics(pair.master, ticks[0][0])
    T1 = pair.slave_base @ coopkin.forward_kinematics(pair.slave, ticks[0][3])
    alignment = T1[:3, :3].T @ T2[:3, :3]
    dopt = coopkin.DualTaskOptions(alignment=alignment)
    text = hexes(alignment) + "\n" + "\n".join(" ".join(hexes(v) for v in t) for t in ticks) + "\n"
    out = subprocess.run([str(exe), str(path), *ma, *sa], input=text, capture_output=True, text=True, check=True)
    lines = iter(out.stdout.splitlines())

    def expect(tag, values):
        line = next(lines).split()
        assert line[0] == tag
        cpp = np.array([float.fromhex(x) for x in line[1:]])
        py = np.ravel(np.asarray(values, dtype=float))
        assert cpp.shape == py.shape, tag
        same = (cpp == py) | (np.isnan(cpp) & np.isnan(py))
        assert same.all(), f"{name} {tag}: max difference {np.nanmax(np.abs(cpp - py))}"

    for qm, qdm, qddm, qs, qds in ticks:
        m, s = coopkin.ArmState(qm, qdm, qddm), coopkin.ArmState(qs, qds)
        g = coopkin.closing_grasp(pair, m, s)
        expect("fk", coopkin.forward_kinematics(pair.master, qm))
        expect("jac", coopkin.jacobian(pair.master, qm))
        r = coopkin.slave_rates(pair, m, s, g)
        expect("rates", np.concatenate([r.qdot, r.qddot]))
        expect("rates_status", [int(r.status)])
        d = coopkin.dual_task_rates(pair, m, s, coopkin.dual_task_motion(pair, m, s, dopt), dopt)
        expect("dual", np.concatenate([d.master.qdot, d.slave.qdot]))
        expect("dual_status", [int(d.status)])
        T = coopkin.forward_kinematics(pair.slave, qs)
        expect("ik", coopkin.inverse_kinematics(pair.slave, qs + 0.05, T).q)
