"""The sources are formatted: Python by ruff (and ruff-clean), C and C++ by clang-format with the
repository's .clang-format, on the same files as `make lint`: ruff finds the Python files itself
from the repository's root (pyproject.toml's [tool.ruff]), and the C and C++ files are the
Makefile's list (`make print-c-files`)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

RUFF = Path(sys.executable).with_name("ruff")
CLANG_FORMAT = Path(sys.executable).with_name("clang-format")


def _run(cmd: list[str], root: Path) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, cwd=root, capture_output=True, text=True)


def _git_files(root: Path, *patterns: str) -> set[str]:
    proc = _run(["git", "ls-files", "--", *patterns], root)
    assert proc.returncode == 0, proc.stderr
    return set(proc.stdout.split())


def test_ruff_check(root):
    proc = _run([str(RUFF), "check"], root)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_ruff_format(root):
    proc = _run([str(RUFF), "format", "--check"], root)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_ruff_sees_every_python_file(root):
    """The excludes of [tool.ruff], which the lint and the formatter share, leave no tracked
    Python file out."""
    tracked = _git_files(root, "*.py")
    assert len(tracked) > 50
    proc = _run([str(RUFF), "check", "--show-files"], root)
    seen = {str(Path(f).relative_to(root)) for f in proc.stdout.split() if f.endswith(".py")}
    assert tracked <= seen, sorted(tracked - seen)


def _c_files(root: Path) -> list[str]:
    proc = _run(["make", "-s", "--no-print-directory", "print-c-files"], root)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.split()


def test_c_files_are_every_tracked_c_and_cpp_file(root):
    files = _c_files(root)
    assert len(files) > 50
    assert set(files) >= _git_files(root, "*.c", "*.h", "*.cpp", "*.hpp")
    assert not [f for f in files if f.startswith("host/lsvd/_kernel_")], files


def test_c_format(root):
    files = _c_files(root)
    proc = _run([str(CLANG_FORMAT), "--dry-run", "--Werror", *files], root)
    assert proc.returncode == 0, proc.stderr[-3000:]
