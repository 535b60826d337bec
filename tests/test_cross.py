"""The Cortex-M4F build (make cross) keeps compiling warning-free, links no heap or stdio, needs no
software double-precision, and its stack stays bounded. Runs where arm-none-eabi-gcc is installed
(make cross installs it); the test suite itself installs nothing. Its report's Python part runs
everywhere, on a build made of stand-ins for the toolchain's outputs."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys

import pytest
from lsvd import controller, kernel
from lsvd.tools import docblock, results
from lsvd.tools.cross import COMPARISON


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
    # every module (the node with its robot download, store and restore, the consumer heartbeat,
    # the configurable PDOs, the IK, the second-order CLIK, the force reading and hybrid law, the
    # comparison methods wdls and servo) within 72 KiB, and the product library (no comparison
    # methods) within 68 KiB: more than the 64 KiB of flash of the smallest Cortex-M4F parts,
    # which an application fits by linking only what it calls (--gc-sections: one that does not
    # call lsvd_ik leaves its 5.5 KB out); docs/benchmarks.md gives both
    assert sum(m["text"] for m in report["sizes"].values()) < 72 * 1024
    assert sum(m["text"] for m in report["product"]["sizes"].values()) < 68 * 1024
    assert sum(m["data"] + m["bss"] for m in report["sizes"].values()) <= 16


# the comparison solvers: every function that reference.h, servo.h and solve.h declare, except
# the two ways into the local inverse that solve.h also holds
HEADERS = ("reference.h", "servo.h", "solve.h")
KEPT = {"lsvd_solve", "lsvd_solve_generic"}


def _declared(root):
    text = "".join((root / "firmware" / "include" / "lsvd" / h).read_text() for h in HEADERS)
    return set(re.findall(r"^[a-z_][\w ]*\b(lsvd_\w+)\(", text, flags=re.M)) - KEPT


def test_the_report_knows_every_comparison_solver(root):
    """lsvd.tools.cross's list of the symbols a product library must not hold: the headers'
    comparison solvers and the controller's dispatch to them (controller.c)."""
    assert set(COMPARISON) == _declared(root) | {"solve_on_jacobian"}


def _nm(path):
    out = subprocess.run(["arm-none-eabi-nm", str(path)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return {line.split()[-1].split(".")[0] for line in out.stdout.splitlines() if " " in line}


def test_the_product_library_leaves_the_comparison_solvers_out(root, report):
    """make cross also builds libfirmware-product.a (-DLSVD_PRODUCT): the same firmware without
    the comparison solvers, smaller, its stack no longer through the Servo method's frames, and
    linked as the full library is (no heap, no stdio, no software double)."""
    product = report["product"]
    assert product["library"] == "libfirmware-product.a"
    full_text = sum(m["text"] for m in report["sizes"].values())
    product_text = sum(m["text"] for m in product["sizes"].values())
    assert product_text < full_text - 2048, (product_text, full_text)
    assert product["sizes"]["reference"]["text"] == 0 == product["sizes"]["servo"]["text"]
    full = _nm(root / "build" / "cortex-m4" / "libfirmware.a")
    held = _nm(root / "build" / "cortex-m4" / "libfirmware-product.a")
    assert set(COMPARISON) <= full and "solve_on_jacobian" in full
    assert not (set(COMPARISON) | {"solve_on_jacobian"}) & held
    assert {"lsvd_inverse", "lsvd_solve", "lsvd_controller_step", "next_path_point"} <= held
    assert product["comparison_symbols"] == []
    assert product["forbidden_linked"] == [] and product["soft_double_helpers"] == []
    assert product["stack_next_path_point"]["bytes"] < report["stack_next_path_point"]["bytes"]
    assert "lsvd_servo_inverse" not in product["stack_next_path_point"]["path"]
    assert product["stack_lsvd_inverse"] == report["stack_lsvd_inverse"]


PRODUCT_PROGRAM = r"""
#include <stdio.h>
#include "lsvd/controller.h"
#include "lsvd/reference.h"
int main(void)
{
    static lsvd_controller ctrl;
    lsvd_controller_config cfg;
    lsvd_setting_range range;
    real_t q[6] = {0, 2.0943951F, -1.0471976F, 0, 0.5F, 0};
    real_t next[6];
    const real_t force[6] = {0, 0, 0, 0, 0, 0};
    int method;
    if (lsvd_controller_config_init(&cfg, "irb2000") != LSVD_OK) return 1;
    for (method = 0; method < LSVD_CTRL_METHOD_COUNT; ++method) {
        int rc;
        cfg.method = (lsvd_ctrl_method)method;
        rc = lsvd_controller_config_check(&cfg, NULL, &range);
        if (rc == LSVD_OK) {
            printf("%d %d\n", method, rc);
        } else {
            printf("%d %d %s %g\n", method, rc, range.name, (double)range.high);
        }
    }
    cfg.method = LSVD_CTRL_LSVD;
    if (lsvd_controller_init(&ctrl, &cfg) != LSVD_OK) return 2;
    printf("step %d\n", lsvd_controller_step(&ctrl, q, next, force));
    ctrl.config.method = LSVD_CTRL_DLSI;
    printf("step %d\n", lsvd_controller_step(&ctrl, q, next, force));
    return 0;
}
"""


def test_the_product_build_refuses_the_comparison_methods(root, tmp_path):
    """Built with -DLSVD_PRODUCT (here with the host's compiler), the configuration check refuses
    every method but the local inverse and its elbow-restricted variant with
    LSVD_ERR_SETTING_HIGH, the method's range 0 .. 1, and a step whose method was set by hand
    afterwards stops with LSVD_CTRL_ERR_SOLVER."""
    cc = shutil.which(os.environ.get("CC", "cc"))
    assert cc is not None, "no C compiler (make build needs one too)"
    program = tmp_path / "product.c"
    program.write_text(PRODUCT_PROGRAM)
    exe = tmp_path / "product"
    sources = sorted(str(p) for p in (root / "firmware" / "src").glob("*.c"))
    flags = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-Wshadow", "-O1"]
    include = f"-I{root / 'firmware' / 'include'}"
    command = [cc, *flags, "-DLSVD_PRODUCT", include, str(program), *sources, "-lm", "-o", str(exe)]
    build = subprocess.run(command, capture_output=True, text=True)
    assert build.returncode == 0, build.stderr
    run = subprocess.run([str(exe)], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr
    refused = f"{kernel.ERR_SETTING_HIGH} method 1"
    assert run.stdout.splitlines() == [
        "0 0",
        "1 0",
        *(f"{m} {refused}" for m in range(2, len(kernel.METHODS))),
        "step 0",
        f"step {controller.ERR_SOLVER}",
    ]


def test_the_firmware_carries_no_object_dictionary_names(root, report):
    """The object dictionary's names are for the EDS generator on the host: a firmware build
    (LSVD_OD_NAMES at its default, 0) has none of them, while the Python package's build, which
    generates the EDS from them, does (the EDS tests read them)."""
    od = (root / "build" / "cortex-m4" / "od.o").read_bytes()
    node = (root / "build" / "cortex-m4" / "node.o").read_bytes()
    for name in (b"Pre-defined error field", b"Producer heartbeat time", b"Mapped object"):
        assert name not in od and name not in node, name
    # the table itself: one row per sub-index, the configurable PDOs' mapping records (the
    # wrench's TPDO7-8 among them), the robot download's arrays and the force objects (one row
    # per array object would shrink it)
    assert report["sizes"]["od"]["text"] < 8 * 1024


def _fake_build(tmp_path):
    """A build directory as make cross leaves it, and stand-ins for arm-none-eabi-size, -nm and
    -gcc on a PATH of their own."""
    build = tmp_path / "cortex-m4"
    for where in (build, build / "product"):
        where.mkdir()
        for name in ("lsvd", "controller", "next_path_point"):
            (where / f"{name}.o").write_bytes(b"")
        (where / "link-check.elf").write_bytes(b"")
        (where / "lsvd.ci").write_text(
            'graph: { node: { title: "lsvd_inverse" label: "lsvd_inverse\\nlsvd.c:1:1\\n56 bytes '
            '(static)" }\nedge: { sourcename: "lsvd_inverse" targetname: "fabsf" }\n}\n'
        )
        (where / "controller.ci").write_text(
            'graph: { node: { title: "lsvd_controller_step" label: "x\\n600 bytes (static)" }\n'
            'node: { title: "next_path_point" label: "x\\n16 bytes (static)" }\n'
            'edge: { sourcename: "next_path_point" targetname: "lsvd_controller_step" }\n'
            'edge: { sourcename: "lsvd_controller_step" targetname: "lsvd_inverse" }\n}\n'
        )
    (build / "libfirmware-product.a").write_bytes(b"")
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    tools = {
        "arm-none-eabi-size": "echo '   text    data     bss     dec     hex filename'\n"
        'for f in "$@"; do echo "   1000       0       4    1004     3ec $f"; done',
        "arm-none-eabi-nm": "echo '00000001 T next_path_point'; echo '00000002 T __errno'\n"
        'case "$1" in *product.a) [ -n "$LEAK" ] && echo "00000003 t $LEAK";; esac; exit 0',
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
    product = report["product"]
    assert product["library"] == "libfirmware-product.a" and product["comparison_symbols"] == []
    assert product["stack_next_path_point"]["bytes"] == 16 + 600 + 56
    assert product["sizes"] == report["sizes"]
    assert all(p.read_bytes() == text for p, text in tracked.items())


@pytest.mark.parametrize("leak", ["lsvd_dlsi_inverse", "solve_on_jacobian.constprop.0"])
def test_the_report_fails_where_the_product_holds_a_comparison_solver(root, tmp_path, leak):
    build, env = _fake_build(tmp_path)
    proc = subprocess.run(
        [sys.executable, "-m", "lsvd.tools.cross", str(build)],
        capture_output=True,
        text=True,
        env={**env, "LEAK": leak},
    )
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert json.loads((build / "report.json").read_text())["product"]["comparison_symbols"] == [
        leak
    ]
    assert f"comparison solvers' symbols: {leak}" in proc.stdout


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
