"""The Python sources are ruff-clean and formatted (the C sources are held by -Werror)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

RUFF = Path(sys.executable).with_name("ruff")


def test_ruff_check(root):
    proc = subprocess.run(
        [str(RUFF), "check", "host", "tests"], cwd=root, capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_ruff_format(root):
    proc = subprocess.run(
        [str(RUFF), "format", "--check", "host", "tests"], cwd=root, capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
