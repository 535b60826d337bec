"""The sources are formatted: Python by ruff (and ruff-clean), C and C++ by clang-format with the
repository's .clang-format (the same files as `make lint`)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

RUFF = Path(sys.executable).with_name("ruff")
CLANG_FORMAT = Path(sys.executable).with_name("clang-format")
C_SOURCES = (
    "firmware/src/*.[ch]",
    "firmware/include/lsvd/*.h",
    "firmware/tools/*.[ch]pp",
    "firmware/tools/*.c",
    "firmware/tools/m4/*.c",
    "sim/*.[ch]",
    "tests/c/*.[ch]",
    "fuzz/*.c",
    "bench/*.c",
    "bench/*.cpp",
    "host/lsvd/_binding.c",
)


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


def test_c_format(root):
    files = sorted(str(p.relative_to(root)) for g in C_SOURCES for p in root.glob(g))
    assert len(files) > 50
    proc = subprocess.run(
        [str(CLANG_FORMAT), "--dry-run", "--Werror", *files],
        cwd=root,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
