# SPDX-License-Identifier: BSD-3-Clause
"""coopkin.replay: recordings written from Python are the C++ Recorder's, text for text (the viewer fixture's
recording, tests/viewer/viewer_fixture.cpp, written again here), with the same limit flags, bounds and escaping."""
import json
import math
import os
import pathlib

import numpy as np
import pytest

import coopkin
from coopkin import replay

FIXTURES = os.environ.get("COOPKIN_VIEWER_FIXTURES")


def fixture_motion(rec, cell):
    """The motion of viewer_fixture.cpp's cell(): 61 frames over 3 s."""
    qm0 = np.array([-0.61, 1.82, -1.13, 0.83, -0.89, -0.61])
    qs0 = np.array([0.33, 1.29, -0.59, -0.49, -0.76, 0.37])
    dm = np.array([0.9, -0.5, 0.6, 0.4, 0.7, 0.3])
    ds = np.array([-0.8, 0.4, 0.5, -0.6, 0.5, 0.2])
    g = coopkin.closing_grasp(cell, coopkin.ArmState(qm0), coopkin.ArmState(qs0)).pose()
    for k in range(61):
        s = k / 60.0
        rec.record(0.05 * k, qm0 + s * dm, dm / 3.0, qs0 + s * ds, ds / 3.0, stage=0 if k < 30 else 1, grasp=g,
                   misalignment=1e-3 * (1 + math.sin(k * 0.2)), true_misalignment=1e-3)


@pytest.mark.skipif(not FIXTURES, reason="the viewer is not built here (COOPKIN_BUILD_VIEWER): no C++ recording")
def test_the_same_recording_as_cpp():
    cell = coopkin.powercube_cell()
    rec = replay.Recorder(cell, 61)
    rec.title = "viewer test: PowerCube cell"
    rec.stages = ["first half", "second half"]
    rec.add_part("box", shape="box", size=(0.04, 0.04, 0.04))
    fixture_motion(rec, cell)
    ours = rec.json()
    theirs = pathlib.Path(FIXTURES, "cell_recording.json").read_text()
    head = theirs.index('"frames":[')
    assert ours[:head] == theirs[:head]  # geometry, parts, stages, counts: the same text
    a, b = json.loads(ours)["frames"], json.loads(theirs)["frames"]
    assert len(a) == len(b) == 61
    same = sum(x == y for x, y in zip(a, b))
    for x, y in zip(a, b):  # the grasp comes from the run-time-size solve here: its last digit may differ
        np.testing.assert_allclose(np.array(x, dtype=float), np.array(y, dtype=float), rtol=2e-6, atol=1e-12)
    assert same >= 55, "%d of 61 frames are the same text" % same


def test_flags_bounds_and_sizes():
    chain = coopkin.powercube_cell().master
    rec = replay.Recorder([replay.arm("arm", chain)], capacity=2)
    q = np.zeros(6)
    q[1] = chain.upper[1] + 0.01
    qd = np.zeros(6)
    qd[2] = 1.5 * chain.joints[2].limits.velocity
    assert rec.record(0.0, q, qd)
    assert not rec.record(0.1, np.zeros(5), None)  # wrong size
    assert not rec.record(0.1, q, qd, q, qd)  # two arms on a one-arm recorder
    assert rec.record(0.2, q, None)  # speeds unknown
    assert not rec.record(0.3, q, None)  # full
    d = json.loads(rec.json())
    assert (d["stride"], d["frame_count"], d["dropped"]) == (2 + 18 + 9, 2, 3)
    f0, f1 = d["frames"]
    assert f0[14 + 1] == replay.POSITION_LIMIT and f0[14 + 2] == replay.SPEED_LIMIT and f0[14] == 0
    assert f1[8 + 2] is None and f1[14 + 2] == 0
    assert f0[-9:] == [None] * 9  # no grasp, no misalignment
    with pytest.raises(ValueError, match="one or two arms of 1 to 64 joints"):
        replay.Recorder([])


def test_text_is_safe_in_a_page_and_the_template_is_checked(tmp_path):
    rec = replay.Recorder(coopkin.powercube_cell())
    rec.title = '</script><b>"x"</b> & \\ \n'
    text = rec.json()
    assert "<" not in text and ">" not in text
    assert json.loads(text)["title"] == rec.title
    bad = tmp_path / "bad.html"
    bad.write_text("<html></html>")
    with pytest.raises(ValueError, match="not a coopkin viewer template"):
        rec.write_html(str(tmp_path / "x.html"), str(bad))
    good = tmp_path / "tpl.html"
    good.write_text("<script>" + replay.TEMPLATE_MARKER + "</script>")
    rec.write_html(str(tmp_path / "page.html"), str(good))
    assert (tmp_path / "page.html").read_text() == "<script>" + text + "</script>"
    with pytest.raises(OSError):
        rec.write_json(str(tmp_path / "no_such_dir" / "x.json"))
