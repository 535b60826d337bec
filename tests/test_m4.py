"""The firmware on an emulated Cortex-M4F (`make m4-test`): it runs, its trajectories are those of
the host's float build (lsvd.tools.m4 says why and where they may not be), and its
stack stays within what GCC's static analysis allows. Runs where qemu-system-arm and
arm-none-eabi-gcc are installed (`make m4-test` installs them; the test suite installs nothing).
Instruction counts are reported, not asserted against a figure: they are a benchmark. The
report's Python part runs everywhere, on an output made up of the host's own trajectories."""

from __future__ import annotations

import json
import shutil
import struct
import subprocess

import pytest
from lsvd.tools import docblock, results
from lsvd.tools import m4 as m4_report


@pytest.fixture(scope="module")
def report(root):
    missing = [t for t in ("qemu-system-arm", "arm-none-eabi-gcc") if shutil.which(t) is None]
    if missing:
        pytest.skip(f"{', '.join(missing)} not installed here; `make m4-test` installs them")
    proc = subprocess.run(["make", "-s", "m4-test"], cwd=root, capture_output=True, text=True)
    print(proc.stdout)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return json.loads((root / "build" / "m4" / "report.json").read_text())


def test_the_m4f_runs_both_scenarios_as_the_host_does(report):
    assert report["finished"]
    for preset, calls in (("irb2000", 1120), ("zebra0", 1400)):
        t = report["trajectories"][preset]
        assert t["calls"] == calls
        assert t["checked_difference_rad"] <= report["trajectory_bound_rad"]
    # the paper's scenario never reaches the elbow singularity: compared over the whole run
    assert report["trajectories"]["irb2000"]["first_elbow_singular_cycle"] is None


def test_the_counts_are_consistent_and_the_stack_bounded(report):
    ins = report["instructions"]
    assert report["instructions_per_tick"] > 0
    # the parts of a cycle are each smaller than the cycle; the structured kinematics cost less
    # than the generic ones, and their sines and cosines less than they do
    for part in ("pose_eval", "sincos_6", "factorise", "jacobian", "lsvd_inverse"):
        assert 0 < ins[part]["median_instructions"] < ins["irb2000"]["median_instructions"]
    assert ins["sincos_6"]["median_instructions"] < ins["pose_eval"]["median_instructions"]
    # the firmware's sine and cosine, six of them, against newlib's sinf and cosf, six of each
    assert ins["sincos_6"]["median_instructions"] < ins["sin_cos_6"]["median_instructions"]
    assert ins["pose_eval"]["median_instructions"] < ins["frames_eval"]["median_instructions"]
    assert ins["sin_cos_6"]["median_instructions"] < ins["frames_eval"]["median_instructions"]
    stack = report["stack_bytes"]
    assert 0 < stack["lsvd_inverse"] <= 128  # GCC's call graph: 72 bytes
    # the local inverse's cycle: the other methods' frames and J are in a frame of their own,
    # not in the cycle's (680 bytes measured; GCC's call graph bounds the Servo method's path)
    assert 0 < stack["next_path_point_irb2000"] <= 768


def _output() -> str:
    """What lsvd-m4.elf prints, made of the host's float build's own commands: the calibration,
    the commands, the SysTick counts and the stack marks."""
    lines = ["CAL 40000 200000"]
    for preset, calls in (("irb2000", 1120), ("zebra0", 1400)):
        for k, q in enumerate(m4_report.host_trajectory(preset, calls)):
            bits = [struct.unpack("<I", struct.pack("<f", float(x)))[0] for x in q]
            lines.append(f"Q {preset} {k} " + " ".join(f"{b:08x}" for b in bits))
    for name in results.M4_CALLS:
        lines.append(f"T {name} 100 400 500")
    lines += ["STACK next_path_point_irb2000 672", "STACK lsvd_inverse 56", "DONE"]
    return "\n".join(lines) + "\n"


def test_the_report_records_its_revision_and_leaves_the_docs(root, tmp_path):
    """lsvd.tools.m4 writes build/m4/report.json with the firmware revision, and touches
    nothing tracked unless asked (make m4-test DOCS=1)."""
    (tmp_path / "output.txt").write_text(_output())
    tracked = [root / "docs" / "platforms.md", root / "README.md", root / "bench" / "m4.json"]
    before = [p.read_bytes() for p in tracked]
    assert m4_report.main([str(tmp_path)]) == 0
    report = json.loads((tmp_path / "report.json").read_text())
    assert len(report["revision"]["firmware"]) == 12
    assert report["trajectories"]["irb2000"]["largest_difference_rad"] == 0
    assert report["instructions"]["irb2000"]["median_instructions"] == 2000
    assert [p.read_bytes() for p in tracked] == before


def test_recording_a_report_writes_its_file_and_blocks(root, tmp_path):
    """make m4-test DOCS=1: the report becomes bench/m4.json, and the blocks of platforms.md and
    the README are rendered from it, with its revision (here in copies of the docs)."""
    (tmp_path / "docs").mkdir()
    shutil.copy(root / "docs" / "platforms.md", tmp_path / "docs" / "platforms.md")
    shutil.copy(root / "README.md", tmp_path / "README.md")
    report = {**results.load("m4"), "revision": {"firmware": "0123456789ab", "commit": None}}
    assert results.record("m4", report, root=tmp_path) == []
    assert json.loads((tmp_path / "bench" / "m4.json").read_text()) == report
    block = docblock.extract(tmp_path / "docs" / "platforms.md", "m4")
    assert block == results.m4_markdown(report) and "firmware 0123456789ab" in block
    readme = docblock.extract(tmp_path / "README.md", "readme-m4")
    assert readme == results.m4_readme(report) and "bit for bit" in readme
