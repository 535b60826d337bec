"""Blocks of the docs that a make target writes: the figures it measured, between two markers,

    <!-- begin NAME: written by `make TARGET`, do not edit -->
    ...
    <!-- end NAME -->

so that a document cannot keep figures older than the last run of its target."""

from __future__ import annotations

import re
from pathlib import Path

from . import ROOT

DOCS = ROOT / "docs"


def _pattern(name: str) -> re.Pattern[str]:
    return re.compile(
        rf"(<!-- begin {re.escape(name)}:[^\n]*-->\n)(.*?)(<!-- end {re.escape(name)} -->)", re.S
    )


def extract(path: Path, name: str) -> str:
    """The text of block `name` in `path` (ValueError when there is none)."""
    m = _pattern(name).search(path.read_text())
    if m is None:
        raise ValueError(f"{path}: no block {name!r}")
    return m.group(2)


def replace(path: Path, name: str, text: str) -> bool:
    """Write `text` into block `name` of `path`; False (and nothing written) when the file or
    the block is missing, e.g. in an installed package without the docs."""
    if not path.exists():
        return False
    old = path.read_text()
    if _pattern(name).search(old) is None:
        return False
    body = text if text.endswith("\n") else text + "\n"
    path.write_text(_pattern(name).sub(lambda m: m.group(1) + body + m.group(3), old, count=1))
    return True
