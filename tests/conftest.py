from __future__ import annotations

import sys
from pathlib import Path

import pytest
from hypothesis import settings

# the property tests draw the same examples in every run: a verdict that does not depend on the
# draw (a failure found once is a failure every time, and fixed, not rerun)
settings.register_profile("lsvd", derandomize=True)
settings.load_profile("lsvd")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

ROBOTS = ("irb2000", "zebra0", "scara", "puma560", "irb140", "kr5")
PRECISIONS = ("float64", "float32")
REL_TOL = {"float64": 1e-10, "float32": 1e-4}


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT
