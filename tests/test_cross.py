"""The Cortex-M4F build (make cross) keeps compiling warning-free, links no heap or stdio, needs no
software double-precision, and its stack stays bounded. Runs where arm-none-eabi-gcc is installed
(make cross installs it); the test suite itself installs nothing. Its report's Python part runs
everywhere, on a build made of stand-ins for the toolchain's outputs."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import pytest
from lsvd.tools import docblock, results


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
    # the whole firmware, the node and the comparison methods (wdls, servo) included, in 48 KiB
    # of flash: three quarters of the smallest Cortex-M4F parts' 64 KiB
    assert sum(m["text"] for m in report["sizes"].values()) < 48 * 1024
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


def _fake_build(tmp_path):
    """A build directory as make cross leaves it, and stand-ins for arm-none-eabi-size, -nm and
    -gcc on a PATH of their own."""
    build = tmp_path / "cortex-m4"
    build.mkdir()
    for name in ("lsvd", "controller", "next_path_point"):
        (build / f"{name}.o").write_bytes(b"")
    (build / "link-check.elf").write_bytes(b"")
    (build / "lsvd.ci").write_text(
        'graph: { node: { title: "lsvd_inverse" label: "lsvd_inverse\\nlsvd.c:1:1\\n56 bytes '
        '(static)" }\nedge: { sourcename: "lsvd_inverse" targetname: "fabsf" }\n}\n'
    )
    (build / "controller.ci").write_text(
        'graph: { node: { title: "lsvd_controller_step" label: "x\\n600 bytes (static)" }\n'
        'node: { title: "next_path_point" label: "x\\n16 bytes (static)" }\n'
        'edge: { sourcename: "next_path_point" targetname: "lsvd_controller_step" }\n'
        'edge: { sourcename: "lsvd_controller_step" targetname: "lsvd_inverse" }\n}\n'
    )
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    tools = {
        "arm-none-eabi-size": "echo '   text    data     bss     dec     hex filename'\n"
        'for f in "$@"; do echo "   1000       0       4    1004     3ec $f"; done',
        "arm-none-eabi-nm": "echo '00000001 T next_path_point'; echo '00000002 T __errno'",
        "arm-none-eabi-gcc": "echo 12.2.1",
    }
    for name, body in tools.items():
        (bin_dir / name).write_text("#!/bin/sh\n" + body + "\n")
        (bin_dir / name).chmod(0o755)
    env = {**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ['PATH']}"}
    return build, env


def test_the_report_records_its_revision_and_leaves_the_docs(root, tmp_path):
    """lsvd.tools.cross writes build/.../report.json, with the firmware revision and the
    compiler's version, and touches nothing tracked unless asked (make cross DOCS=1)."""
    build, env = _fake_build(tmp_path)
    tracked = {
        p: p.read_bytes() for p in (root / "docs" / "benchmarks.md", root / "bench" / "cross.json")
    }
    proc = subprocess.run(
        [sys.executable, "-m", "lsvd.tools.cross", str(build)],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    report = json.loads((build / "report.json").read_text())
    assert len(report["revision"]["firmware"]) == 12
    assert report["compiler"] == "12.2.1"
    assert report["stack_next_path_point"]["bytes"] == 16 + 600 + 56
    assert report["stack_next_path_point"]["plus_library"] == ["fabsf"]
    assert report["forbidden_linked"] == [] and report["libm_errno"] is True
    assert all(p.read_bytes() == text for p, text in tracked.items())


def test_recording_a_report_writes_its_file_and_block(root, tmp_path):
    """make cross DOCS=1: the report becomes bench/cross.json and the block is rendered from it,
    with its revision (here in a copy of the checkout's docs)."""
    (tmp_path / "docs").mkdir()
    shutil.copy(root / "docs" / "benchmarks.md", tmp_path / "docs" / "benchmarks.md")
    report = {**results.load("cross"), "revision": {"firmware": "0123456789ab", "commit": None}}
    assert results.record("cross", report, root=tmp_path) == []
    assert json.loads((tmp_path / "bench" / "cross.json").read_text()) == report
    block = docblock.extract(tmp_path / "docs" / "benchmarks.md", "cross")
    assert block == results.cross_markdown(report)
    assert "firmware 0123456789ab" in block
