# SPDX-License-Identifier: BSD-3-Clause
"""coopkin: kinematics of two cooperating robot arms.

Master/slave (the slave solved from the master so that the closed chain through the held parts never breaks) and
the symmetric formulation, on chains loaded from URDF at run time. Arrays are numpy float64; poses are 4x4
homogeneous matrices; twists are [linear; angular]. Statuses are returned (``result.status``, ``result.ok``), never
raised; a malformed argument raises ValueError or TypeError naming it, a malformed URDF raises coopkin.UrdfError.
See docs/python.md.
"""
from ._coopkin import *  # noqa: F401,F403
from ._coopkin import __version__  # noqa: F401
from . import replay  # noqa: F401,E402  (recordings for the viewer, docs/viewer.md)
