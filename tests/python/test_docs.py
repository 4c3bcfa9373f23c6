# SPDX-License-Identifier: BSD-3-Clause
"""Every ```python block of docs/python.md (from the repository root) and docs/viewer.md (in a scratch directory:
it writes files) runs as printed, except those marked ```python skip (fragments that name the reader's own
arrays)."""
import re
import subprocess
import sys

import pytest

from conftest import ROOT


@pytest.mark.parametrize("page", ["python.md", "viewer.md"])
def test_python_snippets_run(page, tmp_path):
    text = (ROOT / "docs" / page).read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks, "docs/%s has no runnable python block" % page
    cwd = ROOT if page == "python.md" else tmp_path
    for code in blocks:
        r = subprocess.run([sys.executable, "-c", code], cwd=cwd, capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, code + r.stderr
    if page == "viewer.md":
        assert (tmp_path / "my_loop.json").read_text().startswith('{"format":"coopkin-replay","version":1')
