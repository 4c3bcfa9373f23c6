# SPDX-License-Identifier: BSD-3-Clause
"""Every ```python block of docs/python.md runs as printed (from the repository root), except those marked
```python skip (fragments that name the reader's own arrays)."""
import re
import subprocess
import sys

from conftest import ROOT


def test_python_snippets_run():
    text = (ROOT / "docs" / "python.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks, "docs/python.md has no runnable python block"
    for code in blocks:
        r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, code + r.stderr
