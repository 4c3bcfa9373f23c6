# SPDX-License-Identifier: BSD-3-Clause
"""Recordings for coopkin's viewer from a Python loop: the same format, text for text, as C++'s
``coopkin::replay::Recorder`` (docs/viewer.md). World frame: the master's base O2; the grasp is T2_T_T1.

    rec = coopkin.replay.Recorder(pair)            # or Recorder([coopkin.replay.arm("arm", chain)])
    rec.record(t, qm, qdm, qs, qds, stage=1, grasp=g.pose(), misalignment=m)
    rec.write_json("run.json")                     # open it in the viewer page
    rec.write_html("run.html", template)           # template: the built coopkin-viewer.html
"""
import math

import numpy as np

FORMAT_VERSION = 1
TEMPLATE_MARKER = "/*COOPKIN_RECORDING*/"
POSITION_LIMIT = 1
SPEED_LIMIT = 2


def arm(name, chain, base=None, frame_labels=None, base_label="base", tool_label="tool"):
    """One arm as the viewer draws it: a chain (coopkin.Chain) with its base at ``base`` (4x4, world_T_base)."""
    names = [n if n else "j%d" % (i + 1) for i, n in enumerate(chain.joint_names)]
    return {
        "name": name,
        "base": np.eye(4) if base is None else np.asarray(base, dtype=float),
        "joints": list(chain.joints),
        "joint_names": names,
        "frame_labels": list(frame_labels) if frame_labels is not None else names,
        "base_label": base_label,
        "tool_label": tool_label,
        "tool": np.asarray(chain.tool, dtype=float),
    }


def _num(v, fmt):
    v = float(v)
    return fmt % v if math.isfinite(v) else "null"


def _str(v):
    """A JSON string, escaped as C++ writes it (safe inside an HTML <script> element)."""
    out = bytearray(b'"')
    for ch in str(v).encode("utf-8"):
        if ch in (0x22, 0x5C):
            out += b"\\" + bytes([ch])
        elif ch < 0x20 or ch in (0x3C, 0x3E, 0x26):
            out += b"\\u%04x" % ch
        else:
            out.append(ch)
    return (out + b'"').decode("utf-8")


def _pose(T):
    T = np.asarray(T, dtype=float)
    R = ",".join(_num(T[r, c], "%.12g") for r in range(3) for c in range(3))
    p = ",".join(_num(T[r, 3], "%.12g") for r in range(3))
    return '{"R":[%s],"p":[%s]}' % (R, p)


def _quaternion(R):
    """x, y, z, w of rotation matrix R, as Eigen's Quaternion(Matrix3) computes it."""
    t = R[0, 0] + R[1, 1] + R[2, 2]
    if t > 0:
        s = math.sqrt(t + 1.0)
        w = 0.5 * s
        s = 0.5 / s
        return ((R[2, 1] - R[1, 2]) * s, (R[0, 2] - R[2, 0]) * s, (R[1, 0] - R[0, 1]) * s, w)
    i = 0
    if R[1, 1] > R[0, 0]:
        i = 1
    if R[2, 2] > R[i, i]:
        i = 2
    j = (i + 1) % 3
    k = (j + 1) % 3
    s = math.sqrt(R[i, i] - R[j, j] - R[k, k] + 1.0)
    q = [0.0, 0.0, 0.0]
    q[i] = 0.5 * s
    s = 0.5 / s
    w = (R[k, j] - R[j, k]) * s
    q[j] = (R[j, i] + R[i, j]) * s
    q[k] = (R[k, i] + R[i, k]) * s
    return (q[0], q[1], q[2], w)


class Recorder:
    """One or two arms and up to ``capacity`` frames (None: no bound). ``record`` returns False, and counts the
    frame as dropped, when the recorder is full or a vector has the wrong size, as in C++."""

    def __init__(self, arms, capacity=None):
        if hasattr(arms, "master") and hasattr(arms, "slave_base"):  # a CooperativePair
            arms = [arm("master", arms.master), arm("slave", arms.slave, arms.slave_base)]
        self.arms = list(arms)
        if not 1 <= len(self.arms) <= 2 or any(not 1 <= len(a["joints"]) <= 64 for a in self.arms):
            raise ValueError("a recording holds one or two arms of 1 to 64 joints")
        self.capacity = capacity
        self.stride = 2 + sum(3 * len(a["joints"]) for a in self.arms) + 9
        self.title, self.mode, self.stages, self.parts = "", "replay", [], []
        self.frames, self.dropped = [], 0

    def add_part(self, name, shape="cylinder", arm=0, in_tool=None, size=(0.01, 0.05, 0.0), color="#c8a040"):
        """A held part in an arm's tool frame (docs/viewer.md, "parts")."""
        self.parts.append({"name": name, "shape": shape, "arm": arm, "in_tool": np.eye(4) if in_tool is None else
                           np.asarray(in_tool, dtype=float), "size": tuple(size), "color": color})

    def record(self, t, *vectors, stage=-1, grasp=None, misalignment=math.nan, true_misalignment=math.nan):
        """record(t, q, qdot) for one arm, record(t, qm, qdm, qs, qds) for two; qdot may be None (unknown)."""
        if len(vectors) != 2 * len(self.arms) or (self.capacity is not None and len(self.frames) >= self.capacity):
            self.dropped += 1
            return False
        f = [float(t), float(stage)]
        for k, a in enumerate(self.arms):
            n = len(a["joints"])
            q = np.asarray(vectors[2 * k], dtype=float).ravel()
            qd = None if vectors[2 * k + 1] is None else np.asarray(vectors[2 * k + 1], dtype=float).ravel()
            if q.size != n or (qd is not None and qd.size not in (0, n)):
                self.dropped += 1
                return False
            speeds = qd is not None and qd.size == n
            f.extend(q.tolist())
            f.extend(qd.tolist() if speeds else [math.nan] * n)
            for j in range(n):
                lim = a["joints"][j].limits
                flag = 0 if lim.lower <= q[j] <= lim.upper else POSITION_LIMIT
                if speeds and not abs(qd[j]) <= lim.velocity:
                    flag |= SPEED_LIMIT
                f.append(float(flag))
        if grasp is None:
            f.extend([math.nan] * 7)
        else:
            G = np.asarray(grasp, dtype=float)
            f.extend([G[0, 3], G[1, 3], G[2, 3], *_quaternion(G[:3, :3])])
        f.extend([float(misalignment), float(true_misalignment)])
        self.frames.append(f)
        return True

    def json(self):
        """The recording as text: what C++'s Recorder::json() writes for the same input."""
        s = ['{"format":"coopkin-replay","version":%d,"mode":%s,"title":%s,' % (FORMAT_VERSION, _str(self.mode),
                                                                               _str(self.title)),
             '"units":{"length":"m","angle":"rad","time":"s"},"arms":[']
        arms = []
        for a in self.arms:
            joints = []
            for i, j in enumerate(a["joints"]):
                lim = j.limits
                joints.append('{"name":%s,"label":%s,"type":"%s","origin":%s,"axis":[%s],"lower":%s,"upper":%s,'
                              '"velocity":%s}' % (
                                  _str(a["joint_names"][i]), _str(a["frame_labels"][i]),
                                  "revolute" if j.type.name == "revolute" else "prismatic", _pose(j.origin),
                                  ",".join(_num(v, "%.9g") for v in j.axis), _num(lim.lower, "%.9g"),
                                  _num(lim.upper, "%.9g"), _num(lim.velocity, "%.9g")))
            arms.append('{"name":%s,"base":%s,"base_label":%s,"tool":%s,"tool_label":%s,"joints":[%s]}' % (
                _str(a["name"]), _pose(a["base"]), _str(a["base_label"]), _pose(a["tool"]), _str(a["tool_label"]),
                ",".join(joints)))
        s.append(",".join(arms))
        s.append('],"parts":[')
        s.append(",".join('{"name":%s,"shape":%s,"arm":%d,"in_tool":%s,"size":[%s],"color":%s}' % (
            _str(p["name"]), _str(p["shape"]), p["arm"], _pose(p["in_tool"]),
            ",".join(_num(v, "%.9g") for v in p["size"]), _str(p["color"])) for p in self.parts))
        s.append('],"stages":[%s],' % ",".join(_str(x) for x in self.stages))
        s.append('"stride":%d,"frame_count":%d,"dropped":%d,"frames":[' % (self.stride, len(self.frames),
                                                                           self.dropped))
        rows = []
        for f in self.frames:
            out = [_num(f[0], "%.9g"), _num(f[1], "%.0f")]
            i = 2
            for a in self.arms:
                n = len(a["joints"])
                out += [_num(v, "%.7g") for v in f[i:i + n]]
                out += [_num(v, "%.4g") for v in f[i + n:i + 2 * n]]
                out += [_num(v, "%.0f") for v in f[i + 2 * n:i + 3 * n]]
                i += 3 * n
            out += [_num(v, "%.7g") for v in f[i:i + 7]]
            out += [_num(v, "%.4g") for v in f[i + 7:i + 9]]
            rows.append("[" + ",".join(out) + "]")
        s.append(",".join(rows))
        s.append("]}")
        return "".join(s)

    def write_json(self, path):
        """Write json() to path (raises OSError naming the file)."""
        with open(path, "w", encoding="utf-8") as f:
            f.write(self.json())

    def write_html(self, path, template):
        """The viewer page: the template (the built coopkin-viewer.html) with this recording in its marker's place."""
        with open(template, encoding="utf-8") as f:
            page = f.read()
        if page.count(TEMPLATE_MARKER) != 1:
            raise ValueError("%s: not a coopkin viewer template (it must hold %s once)" % (template, TEMPLATE_MARKER))
        with open(path, "w", encoding="utf-8") as f:
            f.write(page.replace(TEMPLATE_MARKER, self.json()))
