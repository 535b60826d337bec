"""The C-level tests of every kernel branch (tests/c/test_kernel.c), both precisions, with gcov."""

from __future__ import annotations

import re
import shutil
import subprocess

import pytest

FILES = (
    "lsvd.c",
    "kinematics.c",
    "pose.c",
    "trig.c",
    "robot.c",
    "reference.c",
    "solve.c",
    "controller.c",
    "config_check.c",
    "next_path_point.c",
    "path.c",
    "node.c",
    "node_od.c",
    "node_robot.c",
    "node_store.c",
    "nmt.c",
    "hbconsumer.c",
    "emcy.c",
    "sync.c",
    "sdo.c",
    "pdo.c",
    "service.c",
    "od.c",
    "error.c",
    "servo.c",
    "jerk.c",
    "ik.c",
    "force.c",
)
# every branch, the CANopen node's defensive ones too (driven through its C API)
FULL_BRANCH_COVERAGE = (
    "lsvd.c",
    "kinematics.c",
    "pose.c",
    "trig.c",
    "sdo.c",
    "error.c",
    "node.c",
    "node_od.c",
    "node_robot.c",
    "node_store.c",
    "nmt.c",
    "hbconsumer.c",
    "emcy.c",
    "sync.c",
    "pdo.c",
    "service.c",
    "od.c",
    "config_check.c",
    "jerk.c",
)


@pytest.mark.parametrize("precision", ["f32", "f64"])
def test_c_kernel(root, precision, tmp_path):
    build = root / "build" / "cov" / precision
    for gcda in build.glob("*.gcda"):
        gcda.unlink()
    proc = subprocess.run([str(build / "test_kernel")], capture_output=True, text=True)
    print(proc.stdout)
    assert proc.returncode == 0, proc.stdout
    m = re.search(r"^(\d+) passed, (\d+) failed$", proc.stdout, re.M)
    assert m and int(m.group(1)) > 100 and m.group(2) == "0"

    if shutil.which("gcov") is None:
        pytest.skip("gcov is not installed: the tests ran, coverage was not measured")
    data = [str(build / f"test_kernel-{f[:-2]}.gcda") for f in FILES]
    cov = subprocess.run(
        ["gcov", "-b", "-n", "-o", str(build), *data],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        check=True,
    )
    report = {}
    for block in cov.stdout.split("File '")[1:]:
        name = block.split("'")[0].rsplit("/", 1)[-1]
        taken = re.search(r"Taken at least once:([\d.]+)% of (\d+)", block)
        lines = re.search(r"Lines executed:([\d.]+)% of (\d+)", block)
        if name in FILES and lines:
            # a file without branches has no "Taken" line
            report[name] = (float(lines.group(1)), float(taken.group(1)) if taken else 100.0)
    for name, (lines, branches) in sorted(report.items()):
        print(f"coverage {precision} {name}: lines {lines:.1f}%, branches taken {branches:.1f}%")
    for name in FULL_BRANCH_COVERAGE:
        assert report[name][1] == 100.0, f"{name}: a branch of the kernel is not tested"
    for name in FILES:
        # the controller's remaining branches are exercised through cffi (test_controller.py)
        assert report[name][0] >= 95.0, name
