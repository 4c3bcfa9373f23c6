# SPDX-License-Identifier: BSD-3-Clause
"""Independent references for the Python tests: URDF read with xml.etree (not urdfdom, not coopkin's loader) into
PyKDL chains, and PyKDL's FK, Jacobian and Jdot qdot as numpy arrays."""
import math
import xml.etree.ElementTree as ET

import numpy as np
import PyKDL as kdl


def _floats(text, default):
    return [float(x) for x in text.split()] if text is not None else list(default)


def _origin(el):
    o = el.find("origin")
    xyz = _floats(o.get("xyz") if o is not None else None, (0, 0, 0))
    rpy = _floats(o.get("rpy") if o is not None else None, (0, 0, 0))
    return kdl.Frame(kdl.Rotation.RPY(*rpy), kdl.Vector(*xyz))


def kdl_chain(path, base, tip):
    """The KDL chain from link `base` to link `tip` of a URDF file (fixed joints folded into segments), and the
    names of its moving joints. Only downward paths (base an ancestor of tip), as the corpus' arms are."""
    root = ET.parse(path).getroot()
    by_child = {}
    for j in root.findall("joint"):  # direct children: <transmission> holds <joint> elements too
        by_child[j.find("child").get("link")] = j
    path_joints = []
    link = tip
    while link != base:
        if link not in by_child:
            raise ValueError(f"{tip} is not below {base} in {path}")
        j = by_child[link]
        path_joints.append(j)
        link = j.find("parent").get("link")
    path_joints.reverse()
    chain = kdl.Chain()
    names = []
    for j in path_joints:
        jtype = j.get("type")
        chain.addSegment(kdl.Segment(kdl.Joint(kdl.Joint.Fixed), _origin(j)))
        if jtype == "fixed":
            continue
        if jtype not in ("revolute", "continuous", "prismatic"):
            raise ValueError(f"joint {j.get('name')}: type {jtype} not handled by the reference")
        ax = j.find("axis")
        a = np.array(_floats(ax.get("xyz") if ax is not None else None, (1, 0, 0)))
        a = a / np.linalg.norm(a)
        kind = kdl.Joint.TransAxis if jtype == "prismatic" else kdl.Joint.RotAxis
        joint = kdl.Joint(j.get("name"), kdl.Vector(0, 0, 0), kdl.Vector(*a), kind)
        chain.addSegment(kdl.Segment(j.get("name") + "_seg", joint, kdl.Frame.Identity()))
        names.append(j.get("name"))
    return chain, names


def _jnt(q):
    a = kdl.JntArray(len(q))
    for i, v in enumerate(q):
        a[i] = float(v)
    return a


def fk(chain, q):
    f = kdl.Frame()
    kdl.ChainFkSolverPos_recursive(chain).JntToCart(_jnt(q), f)
    T = np.eye(4)
    for r in range(3):
        for c in range(3):
            T[r, c] = f.M[r, c]
        T[r, 3] = f.p[r]
    return T


def jacobian(chain, q):
    J = kdl.Jacobian(chain.getNrOfJoints())
    kdl.ChainJntToJacSolver(chain).JntToJac(_jnt(q), J)
    return np.array([[J[r, c] for c in range(J.columns())] for r in range(6)])


def jdot_qdot(chain, q, qdot):
    t = kdl.Twist()
    solver = kdl.ChainJntToJacDotSolver(chain)
    solver.setRepresentation(kdl.ChainJntToJacDotSolver.HYBRID)
    solver.JntToJacDot(kdl.JntArrayVel(_jnt(q), _jnt(qdot)), t)
    return np.array([t.vel[0], t.vel[1], t.vel[2], t.rot[0], t.rot[1], t.rot[2]])


def skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def rotation_error(Ra, Rb):
    c = (np.trace(Ra.T @ Rb) - 1.0) / 2.0
    return math.acos(max(-1.0, min(1.0, c)))
