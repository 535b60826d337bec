"""The Cortex-M4F build (make cross) keeps compiling warning-free, links no heap or stdio, needs no
software double-precision, and its stack stays bounded. Runs where arm-none-eabi-gcc is installed
(make cross installs it); the test suite itself installs nothing."""

from __future__ import annotations

import json
import shutil
import subprocess

import pytest


@pytest.fixture(scope="module")
def report(root):
    if shutil.which("arm-none-eabi-gcc") is None:
        pytest.skip("arm-none-eabi-gcc is not installed here; `make cross` installs it")
    proc = subprocess.run(["make", "-s", "cross"], cwd=root, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    print(proc.stdout)
    return json.loads((root / "build" / "cortex-m4" / "report.json").read_text())


def test_no_heap_no_stdio_no_soft_double(report):
    assert report["forbidden_linked"] == []
    assert report["soft_double_helpers"] == []


def test_stack_and_size_bounds(report):
    assert report["stack_lsvd_inverse"]["bytes"] <= 128
    assert report["stack_next_path_point"]["bytes"] <= 2048
    # the whole firmware, the node and the comparison methods (wdls, servo) included, in 40 KiB
    # of flash
    assert sum(m["text"] for m in report["sizes"].values()) < 40 * 1024
    assert sum(m["data"] + m["bss"] for m in report["sizes"].values()) <= 16


def test_the_firmware_carries_no_object_dictionary_names(root, report):
    """The object dictionary's names are for the EDS generator on the host: a firmware build
    (LSVD_OD_NAMES at its default, 0) has none of them, while the Python package's build, which
    generates the EDS from them, does (the EDS tests read them)."""
    od = (root / "build" / "cortex-m4" / "od.o").read_bytes()
    node = (root / "build" / "cortex-m4" / "node.o").read_bytes()
    for name in (b"Pre-defined error field", b"Producer heartbeat time", b"Mapped object"):
        assert name not in od and name not in node, name
    assert report["sizes"]["od"]["text"] < 6 * 1024
