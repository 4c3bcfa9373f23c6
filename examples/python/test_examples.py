# SPDX-License-Identifier: BSD-3-Clause
"""The Python examples run (headless) and draw their plots."""
import pathlib
import subprocess
import sys

import pytest

HERE = pathlib.Path(__file__).resolve().parent


@pytest.mark.parametrize("script,plot", [("dual_arm_carry.py", "dual_arm_carry.png"),
                                         ("bolt_nut_feed.py", "bolt_nut_feed.png")])
def test_example_runs_and_plots(script, plot, tmp_path):
    r = subprocess.run([sys.executable, str(HERE / script), str(tmp_path)], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    png = tmp_path / plot
    assert png.exists() and png.stat().st_size > 10_000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"plot: {png}" in r.stdout
