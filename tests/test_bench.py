"""The benchmark harness on a small input (the float build; `make bench` runs the full one with
LAPACK and KDL): its inputs cover the regions, and what it measures is also right."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import rtbdata
from lsvd import kernel
from lsvd.tools import arm_bench, bench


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


# lsvd-bench --urdf: the firmware on a real arm against Pinocchio and ikpy (lsvd.tools.arm_bench)
KR16 = Path(rtbdata.__file__).parent / "xacro/kuka_description/kuka_kr16/urdf/kr16_2.urdf"


@pytest.fixture(scope="module")
def pin_bench(root) -> Path:
    """build/bench/pin-bench, built by its make target (its headers and libraries are the dev
    extra's wheels, which the venv has)."""
    r = subprocess.run(
        ["make", "-s", "build/bench/pin-bench"], capture_output=True, text=True, cwd=root
    )
    assert r.returncode == 0, r.stdout + r.stderr
    return root / "build" / "bench" / "pin-bench"


def test_the_arm_inputs_reach_the_singularities_they_aim_at():
    """singular_angles gives the joint 3 and joint 5 values at which the KR 16's Jacobian is
    singular (numpy's SVD, not the firmware's regions), and the inputs put configurations in
    the firmware's elbow and wrist regions, and outside every region."""
    robot, _, _ = arm_bench.arm(KR16)
    elbow, wrist = arm_bench.singular_angles(robot)
    q = np.array([0.3, -1.0, 0.5, 0.4, 0.8, 0.2])
    for joint, angle in ((2, elbow), (2, elbow + np.pi), (4, wrist)):
        at = q.copy()
        at[joint] = angle
        assert np.linalg.svd(kernel.jacobian(robot, at), compute_uv=False)[-1] < 1e-12
    assert np.linalg.svd(kernel.jacobian(robot, q), compute_uv=False)[-1] > 1e-2
    q, _ = arm_bench.inputs(robot, 4000)
    lim = kernel.limits(robot)
    assert np.all(q >= lim["q_min"]) and np.all(q <= lim["q_max"])
    _, regions = kernel.lsvd_solve(robot, q, np.ones(6))
    assert np.mean(regions & kernel.REGION_WRIST > 0) > 0.05
    assert np.mean(regions & kernel.REGION_ELBOW > 0) > 0.02
    assert 0.3 < np.mean(regions == 0) < 0.9


def test_pin_bench_times_pinocchio_and_lsvd_and_both_solve_alike(pin_bench, tmp_path):
    """pin-bench on 4,000 configurations of the KR 16: every row timed (16 calls a sample), two
    chunk groups with their ratios; Pinocchio's joint rates (its own reading of the URDF) equal
    the firmware's outside the singular regions to 1e-9 relative and solve numpy's J qdot =
    xdot everywhere; the firmware's rows from C++ are kernel.lsvd_solve's. Not timings."""
    sec = arm_bench.velocity(KR16, 4000, tmp_path, exe=pin_bench)
    assert sec["robot"] == "kuka_kr16_2" and sec["tip"] == "tool0" and sec["n"] == 4000
    assert list(sec["solvers"]) == ["lsvd_from_q", "pin_frame_jacobian", "pin_joint_jacobians"]
    for st in sec["solvers"].values():
        assert st["samples"] == 250 and st["n"] == 4000
        assert 0 < st["ns_median"] <= st["ns_p99"] <= st["ns_max"]
    assert sec["pairs"]["chunk"] == 2000 and sec["pairs"]["groups"] == 2
    for name in ("pin_frame_jacobian", "pin_joint_jacobians"):
        pair = sec["pairs"][name]
        assert 0 < pair["ratio_p10"] <= pair["ratio"] <= pair["ratio_p90"]
        assert sec["checks"][f"{name}_vs_lsvd_max_rel"] < 1e-9
    assert sec["checks"]["lsvd_vs_kernel_max_abs"] < 1e-12
    # the files themselves, against references of their own
    robot, _, _ = arm_bench.arm(KR16)
    q, x = arm_bench.inputs(robot, 4000)
    ours = np.fromfile(tmp_path / "pin.lsvd_from_q.bin").reshape(-1, 6)
    want, regions = kernel.lsvd_solve(robot, q, x)
    np.testing.assert_allclose(ours, want, rtol=1e-12, atol=1e-12)
    J = kernel.jacobian(robot, q)
    outside = regions == 0
    assert 0.3 < outside.mean() < 0.9
    for name in ("pin_frame_jacobian", "pin_joint_jacobians"):
        theirs = np.fromfile(tmp_path / f"pin.{name}.bin").reshape(-1, 6)
        d = np.linalg.norm(theirs[outside] - ours[outside], axis=1)
        assert (d / np.linalg.norm(ours[outside], axis=1)).max() < 1e-9
        res = np.linalg.norm(np.einsum("nij,nj->ni", J, theirs) - x, axis=1)
        assert (res / np.linalg.norm(x, axis=1)).max() < 1e-9
    text = arm_bench.markdown({**sec, "machine": bench._machine(), "revision": None})
    assert text.count("| `pin_") == 2 and "firmware revision not recorded" in text


def test_pin_bench_refuses_what_it_cannot_time(pin_bench, tmp_path):
    robot, _, _ = arm_bench.arm(KR16)
    np.asarray(robot.params).tofile(tmp_path / "robot.bin")
    np.zeros((17, 12)).tofile(tmp_path / "odd.bin")
    np.zeros(61).tofile(tmp_path / "short.bin")
    np.zeros((16, 12)).tofile(tmp_path / "in.bin")

    def run(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([str(pin_bench), *args], capture_output=True, text=True)

    base = [str(KR16), "tool0"]
    out = str(tmp_path / "out")
    r = run(*base, str(tmp_path / "robot.bin"), str(tmp_path / "odd.bin"), "0.04", out)
    assert r.returncode == 2 and "not a positive multiple of 16" in r.stderr
    r = run(*base, str(tmp_path / "short.bin"), str(tmp_path / "in.bin"), "0.04", out)
    assert r.returncode == 2 and "refused the robot" in r.stderr
    r = run(str(KR16), "no_such_link", str(tmp_path / "robot.bin"), str(tmp_path / "in.bin"),
            "0.04", out)  # fmt: skip
    assert r.returncode == 2 and "has no frame no_such_link" in r.stderr
    assert run().returncode == 2 and "usage: pin-bench" in run().stderr


def test_every_ik_solver_reaches_the_poses_from_the_same_seeds():
    """lsvd.tools.arm_bench.ik on eight poses of the KR 16: the closed form, Pinocchio's CLIK at
    both steps and ikpy all converge, and every answer reaches its pose to TOL measured by
    Pinocchio (the closed form's every solution too); ikpy's chain of the URDF is the arm's.
    Not timings: the fields exist and are ordered."""
    sec = arm_bench.ik(KR16, 8, seed=3)
    assert list(sec["solvers"]) == ["lsvd_ik", "pin_clik_dt1", "pin_clik_dt0.1", "ikpy"]
    for name, row in sec["solvers"].items():
        assert row["converged"] == 1.0, name
        assert row["error_max"] < arm_bench.TOL, name
        assert 0 < row["ns_median"] <= row["ns_p90"] <= row["ns_max"]
    assert sec["solvers"]["lsvd_ik"]["ratio_to_lsvd"] == 1.0
    assert sec["solvers"]["lsvd_ik"]["count"] == "solutions"
    assert 1 <= sec["solvers"]["lsvd_ik"]["count_max"] <= kernel.IK_MAX_SOLUTIONS
    # a whole step converges in fewer iterations than the documentation's tenth of one
    clik = sec["solvers"]
    assert clik["pin_clik_dt1"]["count_max"] < clik["pin_clik_dt0.1"]["count_median"]
    assert sec["lsvd_every_solution_error_max"] < arm_bench.TOL
    assert sec["batched_status_ok"] == 1.0 and sec["batched_ns_per_pose"] > 0
    robot, base, _ = arm_bench.arm(KR16)
    chain = arm_bench.ikpy_chain(KR16, base)
    q = arm_bench.inputs(robot, 50)[0]
    full = np.zeros((50, len(chain.links)))
    full[:, np.array(chain.active_links_mask)] = q
    got = np.array([chain.forward_kinematics(f) for f in full])
    assert np.abs(got - kernel.forward(robot, q)).max() < 1e-9
    text = arm_bench.ik_markdown({**sec, "machine": bench._machine(), "revision": None})
    assert text.count("\n| `") == 4


def test_lsvd_bench_urdf_only_adds_its_sections_and_keeps_the_rest(pin_bench, tmp_path, root):
    """`lsvd-bench --urdf ARM --urdf-only` (make bench-urdf) puts the two sections, each with
    its machine and firmware revision, into OUT/results.json beside what the file held, and
    writes docs/benchmarks.md only for bench/results.json; without --urdf it is refused."""
    (tmp_path / "results.json").write_text(json.dumps({"robot": "irb2000", "n": 7}))
    docs = (root / "docs" / "benchmarks.md").read_bytes()
    argv = ["--out", str(tmp_path), "--urdf", str(KR16), "--urdf-only"]
    assert bench.main([*argv, "--pin-n", "2000", "--ik-poses", "2"]) == 0
    out = json.loads((tmp_path / "results.json").read_text())
    assert out["robot"] == "irb2000" and out["n"] == 7
    for key in ("pinocchio", "ik"):
        assert out[key]["revision"]["firmware"] and out[key]["machine"]["cores"] > 0
    assert out["pinocchio"]["n"] == 2000 and out["ik"]["poses"] == 2
    assert (root / "docs" / "benchmarks.md").read_bytes() == docs
    with pytest.raises(SystemExit):
        bench.main(["--out", str(tmp_path), "--urdf-only"])
