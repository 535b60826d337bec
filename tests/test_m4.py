"""The firmware on an emulated Cortex-M4F (`make m4-test`): it runs, its trajectories are those of
the host's float build (firmware/tools/m4/report.py says why and where they may not be), and its
stack stays within what GCC's static analysis allows. Runs where qemu-system-arm and
arm-none-eabi-gcc are installed (`make m4-test` installs them; the test suite installs nothing).
Instruction counts are reported, not asserted against a figure: they are a benchmark."""

from __future__ import annotations

import json
import shutil
import subprocess

import pytest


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
