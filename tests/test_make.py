"""The Makefile's contracts, from make's own dry run and database (nothing is built): bare `make`
builds the C code into build/ and nothing else, no file target is remade every time by a phony
prerequisite, and `make help` names every phony target."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
from pathlib import Path

# What the default goal's recipes may run: the C and C++ compilers, the archiver, mkdir, cd.
COMPILERS = {"cc", "g++"}
ALLOWED = COMPILERS | {"ar", "mkdir", "cd"}


def _make(root: Path, *args: str) -> str:
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL")}
    proc = subprocess.run(
        ["make", "--no-print-directory", "CC=cc", "CXX=g++", *args],
        cwd=root,
        capture_output=True,
        text=True,
        env=env,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return proc.stdout


def _lines(dry_run: str) -> list[list[str]]:
    """The dry run's recipe lines (each its own shell), continuation lines joined, each line's
    commands split at && and ;."""
    lines = dry_run.replace("\\\n", " ").splitlines()
    return [[c.strip() for c in re.split(r"&&|;", line) if c.strip()] for line in lines]


def _written(lines: list[list[str]]) -> list[str]:
    """Every path the commands write, relative to the repository: compiler and archiver outputs,
    the directories mkdir makes, each resolved against the directory a `cd` moved to."""
    written = []
    for commands in lines:
        cwd = Path()
        for command in commands:
            words = shlex.split(command)
            tool = words[0]
            assert tool in ALLOWED, f"the default goal runs {tool}: {command}"
            if tool == "cd":
                cwd = cwd / words[1]
            elif tool == "mkdir":
                written += [str(cwd / w) for w in words[1:] if not w.startswith("-")]
            elif tool == "ar":
                written.append(str(cwd / words[2]))
            else:
                written.append(str(cwd / words[words.index("-o") + 1]))
    return written


def test_bare_make_builds_the_c_code_into_build_only(root):
    dry_run = _make(root, "-n", "-B").replace(str(root) + "/", "")
    for word in ("pip", "venv", "python", "host/lsvd"):
        assert word not in dry_run, f"`make` mentions {word}"
    written = _written(_lines(dry_run))
    outside = [p for p in written if not Path(os.path.normpath(p)).is_relative_to("build")]
    assert not outside, outside
    for product in (
        "build/f32/libfirmware.a",
        "build/f64/libfirmware.a",
        "build/lsvd-sim",
        "build/lsvd-flops",
        "build/bench/bench-f32",
        "build/cov/f32/test_kernel",
        "build/cov/f64/test_kernel",
    ):
        assert any(os.path.normpath(p) == product for p in written), product


def _database(root: Path) -> tuple[set[str], dict[str, list[str]]]:
    """make's database (-p) without running anything: the phony targets, and each file target's
    normal prerequisites (those left of the |)."""
    text = _make(root, "-p", "-n", "-r", "print-c-files").split("\n# Files\n", 1)[1]
    phony: set[str] = set()
    rules: dict[str, list[str]] = {}
    for line in text.splitlines():
        m = re.match(r"^([^#\s=:][^=:]*?)\s*:(?![:=])\s*(.*)$", line)
        if not m or "%" in m[1]:
            continue
        if m[1] == ".PHONY":
            phony |= set(m[2].split())
        else:
            for target in m[1].split():
                rules[target] = m[2].split("|")[0].split()
    return phony, rules


def test_no_file_target_depends_on_a_phony_one(root):
    """A phony prerequisite is always out of date and would remake its target every time."""
    phony, rules = _database(root)
    assert {"all", "build", "bench-deps", "venv"} <= phony
    assert "build/bench/bench-f64" in rules and "build/bench/kdl-bench" in rules
    forced = {t: sorted(set(p) & phony) for t, p in rules.items() if t not in phony}
    assert not {t: p for t, p in forced.items() if p}


def test_help_names_every_phony_target(root):
    phony, _ = _database(root)
    lines = _make(root, "-s", "help").splitlines()
    assert all(line.startswith("make ") for line in lines), lines
    listed = {line.split()[1] for line in lines if not line.startswith("make  ")}
    assert phony - {".PHONY"} <= listed, sorted(phony - listed)
