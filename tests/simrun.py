"""Run build/lsvd-sim as a real process and read its JSON summary and CSV log."""

from __future__ import annotations

import json
import os
import subprocess
from dataclasses import dataclass
from pathlib import Path

from lsvd.tools.plot import read_log

ROOT = Path(__file__).resolve().parents[1]
SIM = Path(os.environ.get("LSVD_SIM", ROOT / "build" / "lsvd-sim"))  # make sanitize


@dataclass
class SimRun:
    code: int
    summary: dict
    stdout: str
    stderr: str


def sim(*args: str, stdin: str | None = None, timeout: float = 120) -> SimRun:
    proc = subprocess.run(
        [str(SIM), *args], capture_output=True, text=True, input=stdin, timeout=timeout
    )
    lines = proc.stdout.strip().splitlines()
    summary = json.loads(lines[-1]) if lines and lines[-1].startswith("{") else {}
    return SimRun(proc.returncode, summary, proc.stdout, proc.stderr)


def log_rows(path: Path) -> list[dict[str, float]]:
    import csv

    with open(path, newline="") as f:
        return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]


__all__ = ["SIM", "SimRun", "log_rows", "read_log", "sim"]
