"""The firmware revision a measurement was made at, for the results files whose figures cannot be
pinned by a test (timings, instruction counts, code sizes): each records it, and the docs print it
beside the figures, so that a reader sees which firmware they describe.

The revision is a hash of the firmware's sources, the files the Makefile builds the firmware
from (``firmware/src/*.c``, ``firmware/src/*.h``, ``firmware/include/lsvd/*.h``): their paths and
contents, so that it is the same in any checkout of the same sources and changes with any edit of
them, committed or not. Beside it, the commit of the checkout, and whether the firmware differs
from that commit's."""

from __future__ import annotations

import fnmatch
import hashlib
import subprocess
from pathlib import Path

from . import ROOT

PATTERNS = ("firmware/src/*.c", "firmware/src/*.h", "firmware/include/lsvd/*.h")


def _digest(files: dict[str, bytes]) -> str:
    h = hashlib.sha256()
    for path in sorted(files):
        h.update(path.encode() + b"\0" + str(len(files[path])).encode() + b"\0" + files[path])
    return h.hexdigest()[:12]


def _git(root: Path, *args: str) -> str | None:
    try:
        proc = subprocess.run(["git", *args], cwd=root, capture_output=True, text=True, check=False)
    except OSError:
        return None
    return proc.stdout if proc.returncode == 0 else None


def _matches(path: str) -> bool:
    return any(fnmatch.fnmatchcase(path, p) and path.count("/") == p.count("/") for p in PATTERNS)


def firmware_sha(root: Path = ROOT, commit: str | None = None) -> str | None:
    """The hash of the firmware's sources in the working tree of `root`, or at `commit` (any
    revision git knows); None when there are none (an installed package) or git cannot say."""
    files: dict[str, bytes] = {}
    if commit is None:
        for pattern in PATTERNS:
            for path in root.glob(pattern):
                files[path.relative_to(root).as_posix()] = path.read_bytes()
    else:
        listing = _git(root, "ls-tree", "-r", "--name-only", commit, "--", "firmware")
        if listing is None:
            return None
        for name in filter(_matches, listing.splitlines()):
            blob = subprocess.run(
                ["git", "show", f"{commit}:{name}"], cwd=root, capture_output=True, check=True
            )
            files[name] = blob.stdout
    return _digest(files) if files else None


def firmware_revision(root: Path = ROOT) -> dict[str, str | bool | None]:
    """What a results file records: ``firmware`` (firmware_sha of the working tree), ``commit``
    (the checkout's short commit, None outside git) and ``changed`` (the firmware differs from
    that commit's)."""
    sha = firmware_sha(root)
    head = _git(root, "rev-parse", "--short=12", "HEAD")
    commit = head.strip() if head else None
    return {
        "firmware": sha,
        "commit": commit,
        "changed": commit is not None and firmware_sha(root, commit) != sha,
    }


def describe(rev: dict[str, str | bool | None] | None) -> str:
    """The revision as the docs print it, at the end of a clause: "firmware 0123456789ab of commit
    fedcba987654", "with local changes" when the firmware was not that commit's, "a revision
    recorded afterwards" when it was added to the results file after the measurement
    (``afterwards``: the commit that wrote the figures, before results files recorded one)."""
    if not rev or not rev.get("firmware"):
        return "firmware revision not recorded"
    text = f"firmware {rev['firmware']}"
    if rev.get("commit"):
        text += f" of commit {rev['commit']}" + (
            " with local changes" if rev.get("changed") else ""
        )
    return text + (", a revision recorded afterwards" if rev.get("afterwards") else "")
