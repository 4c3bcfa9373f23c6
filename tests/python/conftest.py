# SPDX-License-Identifier: BSD-3-Clause
"""Shared fixtures of the Python tests (run by CTest: python3 -m pytest tests/python, PYTHONPATH=<build>/python)."""
import os
import pathlib
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
ROBOTS = ROOT / "tests" / "data" / "robots"
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

import coopkin  # noqa: E402

# (name, file, base, tip, joints): the corpus chains of tests/test_reference_kdl.cpp.
CHAINS = [
    ("ur5e", ROBOTS / "ur5e.urdf", "base_link", "flange", 6),
    ("iiwa14", ROBOTS / "iiwa14.urdf", "link_0", "flange", 7),
    ("panda", ROBOTS / "panda.urdf", "panda_link0", "panda_hand_tcp", 7),
    ("scara", ROBOTS / "scara.urdf", "base", "tool", 4),
    ("hostile6", ROBOTS / "hostile6.urdf", "base_plate", "tool", 6),
    ("hostile7", ROBOTS / "hostile7.urdf", "base", "tool", 7),
    ("prismatic7", ROBOTS / "prismatic7.urdf", "base", "tool", 7),
    ("powercube6", ROOT / "models" / "powercube6.urdf", "base_link", "tool", 6),
    ("iiwa14_generated", ROBOTS / "kuka_iiwa14_xacro_generated.urdf", "world", "iiwa_link_ee", 7),
    ("yumi_right", ROBOTS / "abb_yumi.urdf", "world", "gripper_r_base", 7),
    ("yumi_left", ROBOTS / "abb_yumi.urdf", "yumi_body", "yumi_link_7_l", 7),
    ("ur5_robotiq", ROBOTS / "ur5_robotiq_2f85.urdf", "world", "ee_link", 6),
    ("pr2_right", ROBOTS / "pr2.urdf", "base_footprint", "r_gripper_tool_frame", 8),
    ("cell_left", ROBOTS / "two_arm_cell.urdf", "left_base_link", "left_flange", 6),
    ("cell_right", ROBOTS / "two_arm_cell.urdf", "world", "right_flange", 7),
]


def random_q(chain, rng):
    """Joint values inside the limits (within +-pi where a joint has none)."""
    lo = np.maximum(chain.lower, -np.pi)
    hi = np.minimum(chain.upper, np.pi)
    return lo + (hi - lo) * rng.random(chain.size)


@pytest.fixture
def rng():
    return np.random.default_rng(20261224)


@pytest.fixture(scope="session")
def cell():
    return coopkin.powercube_cell()


@pytest.fixture(scope="session")
def cell_states():
    m = coopkin.ArmState([-0.61, 1.82, -1.13, 0.83, -0.89, -0.61], [0.1] * 6, [0.05] * 6)
    s = coopkin.ArmState([0.33, 1.29, -0.59, -0.49, -0.76, 0.37], [0.02] * 6)
    return m, s


def reference_program():
    """The C++ reference program (tests/python/cpp_reference.cpp), built by CTest's fixture."""
    p = os.environ.get("COOPKIN_PY_REFERENCE")
    return pathlib.Path(p) if p else None
