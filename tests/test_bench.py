"""The benchmark harness on a small input (the float build; `make bench` runs the full one with
LAPACK and KDL): its inputs cover the regions, and what it measures is also right."""

from __future__ import annotations

import json
import shutil
import subprocess

import numpy as np
import pytest
from lsvd import kernel
from lsvd.tools import bench


def test_inputs_cover_the_regions():
    q, x = bench.inputs("irb2000", 20_000)
    _, regions = kernel.lsvd_solve("irb2000", q, x)
    seen = set(np.unique(regions).tolist())
    assert {0, 1, 2, 4, 6, 7} <= seen
    assert 0.15 < np.mean(regions == 0) < 0.6


def test_bench_f32_times_and_solves(root, tmp_path):
    q, x = bench.inputs("irb2000", 2000)
    np.concatenate([q, x], axis=1).tofile(tmp_path / "in.bin")
    exe = root / "build" / "bench" / "bench-f32"
    out = subprocess.run(
        [str(exe), "solvers", "irb2000", str(tmp_path / "in.bin"), str(tmp_path / "f32")],
        capture_output=True,
        text=True,
        check=True,
    )
    r = json.loads(out.stdout)
    assert r["real_bytes"] == 4 and r["n"] == 2000
    # one chunk pair of lsvd_from_q, structured then generic (make flops: ten times the flops)
    pair = r["from_q_pair"]
    assert pair["chunk"] == 2000 and pair["pairs"] == 1
    assert 1 < pair["speedup_p10"] == pair["speedup"] == pair["speedup_p90"]
    for name in ("lsvd_kernel", "lsvd_kernel_elbow_restricted", "lsvd_from_q"):
        st = r["solvers"][name]
        assert 0 <= st["ns_median"] <= st["ns_p99"] <= st["ns_max"]
    qd = np.fromfile(tmp_path / "f32.lsvd_kernel.bin").reshape(-1, 6)
    want, _ = kernel.lsvd_solve("irb2000", q, x, precision="float32")
    np.testing.assert_allclose(qd, want, rtol=1e-6, atol=1e-6)
    cyc = json.loads(
        subprocess.run(
            [str(exe), "cycle", "5000"], capture_output=True, text=True, check=True
        ).stdout
    )
    assert cyc["cycles"] == 5000 and cyc["ns_p50"] <= cyc["ns_p99"] <= cyc["ns_max"]
    assert 0 < cyc["budget_fraction_max"] and cyc["pos_err_final"] < 0.01


def test_cycle_pair_times_both_kinematics_in_alternating_chunks(root):
    """`bench-f32 cycle-pair`: the structured and the generic kinematics' controllers each run
    the whole path (they end where a controller on it ends, and alike), and the speed-up it
    reports lies among its own chunk pairs' ratios; fewer cycles than one chunk are refused."""
    exe = root / "build" / "bench" / "bench-f32"
    r = json.loads(
        subprocess.run(
            [str(exe), "cycle-pair", "9000"], capture_output=True, text=True, check=True
        ).stdout
    )
    assert r["chunk"] == 2000 and r["pairs"] == 4 and r["cycles"] == 8000
    assert 0 < r["structured_cycles_p50"] and 0 < r["generic_cycles_p50"]
    hz = r["counter_hz"]
    assert abs(r["structured_ns_p50"] - r["structured_cycles_p50"] * 1e9 / hz) < 0.01
    assert abs(r["generic_ns_p50"] - r["generic_cycles_p50"] * 1e9 / hz) < 0.01
    # the generic kinematics execute ten times the flops (make flops): a ratio below 1 would be
    # the two variants' results swapped, whatever the machine's load
    assert 1 < r["speedup_p10"] <= r["speedup"] <= r["speedup_p90"]
    ours, generic = r["pos_err_final"]
    assert ours < 0.01 and abs(ours - generic) < 1e-5
    few = subprocess.run([str(exe), "cycle-pair", "1999"], capture_output=True, text=True)
    assert few.returncode == 2 and "at least 2000 cycles" in few.stderr


def test_kdl_wdls_is_damped_as_the_firmwares_kdl_schedule(root, tmp_path):
    """`make bench`'s `kdl_wdls` row runs Orocos KDL's ChainIkSolverVel_wdls with setEps(0.04)
    and setLambda(0.04) (its defaults, eps 1e-5 and lambda 0, are an undamped pseudo-inverse):
    on the bench's inputs, about half of them with sigma_min below 0.04, it gives the firmware's
    lsvd_wdls_kdl_inverse (kernel.wdls_solve with eps) to 1e-10, and differs from the fixed-lambda
    form and from the pseudo-inverse. Skipped where `make bench` has not built KDL's side."""
    exe = root / "build" / "bench" / "kdl-bench"
    if not exe.exists():
        pytest.skip("build/bench/kdl-bench not built (make bench installs KDL)")
    q, x = bench.inputs("irb2000", 2000)
    np.concatenate([q, x], axis=1).tofile(tmp_path / "in.bin")
    subprocess.run(
        [str(exe), "irb2000", str(tmp_path / "in.bin"), str(tmp_path / "kdl")],
        capture_output=True,
        text=True,
        check=True,
    )
    got = np.fromfile(tmp_path / "kdl.kdl_wdls.bin").reshape(-1, 6)
    want = kernel.wdls_solve("irb2000", q, x, 0.04, eps=0.04)
    scale = np.maximum(1.0, np.abs(want).max(axis=1))
    assert (np.abs(got - want).max(axis=1) / scale).max() < 1e-10
    sv = np.linalg.svd(kernel.jacobian("irb2000", q), compute_uv=False)
    damped = sv[:, -1] < 0.04
    assert 0.3 < damped.mean() < 0.8
    fixed = kernel.wdls_solve("irb2000", q, x, 0.04)
    pinv = kernel.pinv_solve("irb2000", q, x)
    assert np.abs(got[damped] - pinv[damped]).max() > 1.0
    assert np.abs(got[~damped] - fixed[~damped]).max() > 1e-3


@pytest.mark.parametrize("mode", ["cycle", "cycle-pair"])
def test_a_faulting_step_fails_the_timing_run(root, mode):
    """A robot whose limits exclude the start pose (the SCARA's quill at -1.05 m) holds from the
    first step: the run says so and exits 1 instead of timing the fault path."""
    exe = root / "build" / "bench" / "bench-f32"
    r = subprocess.run([str(exe), mode, "2000", "scara"], capture_output=True, text=True)
    assert r.returncode == 1 and r.stdout == ""
    assert "step 1 of the run faulted" in r.stderr


def test_ab_tells_a_changed_firmware_from_the_same_one(root, tmp_path):
    """`make ab` (bench/ab.py): against a copy of the working tree's firmware both sides' commands
    are bit-identical; against a copy whose paper path is faster along x they differ, and the
    report says so. Each side's generic controller does ten times the flops of its structured
    one (make flops), so both speed-ups exceed 1 whatever the load. A base that is neither a
    directory nor a revision is refused with exit 2."""
    same = tmp_path / "same"
    changed = tmp_path / "changed"
    for tree in (same, changed):
        shutil.copytree(root / "firmware", tree / "firmware")
    path_c = changed / "firmware" / "src" / "path.c"
    source = path_c.read_text()
    assert "path->velocity[0] = LSVD_R(0.05);" in source
    path_c.write_text(source.replace("velocity[0] = LSVD_R(0.05);", "velocity[0] = LSVD_R(0.06);"))
    out = tmp_path / "out"
    for base, identical in ((same, True), (changed, False)):
        r = subprocess.run(
            [
                "make",
                "-s",
                "ab",
                f"AB_BASE={base}",
                "AB_ROBOTS=irb2000,puma560",
                f"AB_ARGS=--pairs 3 --chunk 50 --out {out}",
            ],
            capture_output=True,
            text=True,
            cwd=root,
        )
        assert r.returncode == 0, r.stdout + r.stderr
        report = json.loads((out / "report.json").read_text())
        assert report["base"] == str(base)
        assert [row["robot"] for row in report["robots"]] == ["irb2000", "puma560"]
        for row in report["robots"]:
            assert row["pairs"] == 3 and row["chunk"] == 50
            assert row["speedup_a"] > 1 and row["speedup_b"] > 1
            for kind in ("structured", "generic"):
                k = row[kind]
                assert k["identical"] is identical
                assert (k["max_dq"] == 0) is identical
                assert 0 < k["ratio_p10"] <= k["ratio_median"] <= k["ratio_p90"]
                assert k["a_p50"] > 0 and k["b_p50"] > 0
        assert ("identical" if identical else "differ (max |dq|") in r.stdout
    bad = subprocess.run(
        ["make", "-s", "ab", "AB_BASE=no-such-revision"], capture_output=True, text=True, cwd=root
    )
    assert bad.returncode != 0 and "ab] Error 2" in bad.stderr  # the script's own status
    assert "neither a directory nor a revision" in bad.stderr
