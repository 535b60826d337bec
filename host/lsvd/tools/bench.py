"""``lsvd-bench`` (``make bench``): every solver on the same inputs, measured side by side in one
run; the whole control cycle; the realtime scheduler's period error; with ``--urdf``, a real arm
against Pinocchio and ikpy (lsvd.tools.arm_bench). Writes bench/results.json and
bench/results.png and prints a table. Figures are measurements of this run on this machine, at
the firmware revision the results file records (lsvd.tools.revision) and the docs print."""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from .. import kernel
from . import ROOT, docblock, need_matplotlib
from .revision import describe, firmware_revision

BIN = ROOT / "build" / "bench"


def inputs(robot: str, n: int, seed: int = 7) -> tuple[np.ndarray, np.ndarray]:
    """n configurations, half of them pushed into or near the elbow and wrist regions, and a
    sixth put on the shoulder singularity (l2 = l3bar: q3 = pi - 2 q2); random velocities."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (n, 6))
    near = rng.random(n) < 0.5
    q[near, 2] = rng.choice([0.0, np.pi], near.sum()) + rng.uniform(-0.35, 0.35, near.sum())
    q[near, 4] = rng.choice([0.0, np.pi], near.sum()) + rng.uniform(-0.35, 0.35, near.sum())
    shoulder = rng.random(n) < 1 / 6
    q[shoulder, 2] = np.pi - 2 * q[shoulder, 1] + rng.uniform(-0.03, 0.03, shoulder.sum())
    return q, rng.normal(size=(n, 6))


def _run(cmd: list[str], ok: tuple[int, ...] = (0,)) -> dict[str, Any]:
    """The JSON object on the last line of cmd's output; an exit status outside `ok` raises."""
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode not in ok:
        raise subprocess.CalledProcessError(proc.returncode, cmd, proc.stdout, proc.stderr)
    return dict(json.loads(proc.stdout.strip().splitlines()[-1]))


def _time_per_call(fn: Any, args: list[tuple[Any, ...]]) -> np.ndarray:
    ns = np.empty(len(args))
    clock = time.perf_counter_ns
    for k, a in enumerate(args):
        t0 = clock()
        fn(*a)
        ns[k] = clock() - t0
    return ns


def _stats(ns: np.ndarray) -> dict[str, float]:
    return {
        "ns_median": float(np.median(ns)),
        "ns_p99": float(np.percentile(ns, 99)),
        "ns_max": float(ns.max()),
        "ns_mean": float(ns.mean()),
        "n": len(ns),
    }


def _say(msg: str) -> None:
    print(f"lsvd-bench: {msg}", file=sys.stderr, flush=True)


def _parse(argv: list[str] | None) -> argparse.Namespace:
    """The options; exits 2 for a bad one and, when matplotlib is missing, before any run."""
    parser = argparse.ArgumentParser(prog="lsvd-bench", description=__doc__)
    parser.add_argument(
        "--robot", default="irb2000", choices=["irb2000", "zebra0", "puma560", "irb140", "kr5"]
    )
    parser.add_argument("--n", type=int, default=100_000, help="configurations (100000)")
    parser.add_argument("--cycles", type=int, default=1_000_000, help="control cycles (1e6)")
    parser.add_argument("--realtime-s", type=float, default=10.0, help="scheduler run, s (10)")
    parser.add_argument(
        "--numpy-per-call", type=int, default=100_000, help="numpy per-call samples (100000)"
    )
    parser.add_argument("--out", type=Path, default=ROOT / "bench")
    parser.add_argument(
        "--urdf",
        type=Path,
        help="a real arm's URDF: also Pinocchio's velocity inverse and three IK solvers on it "
        "(lsvd.tools.arm_bench; build/bench/pin-bench, the dev extra)",
    )
    parser.add_argument(
        "--urdf-only",
        action="store_true",
        help="run only the --urdf comparisons and put them into OUT/results.json, keeping the rest",
    )
    parser.add_argument("--pin-n", type=int, default=100_000, help="--urdf configurations (1e5)")
    parser.add_argument("--ik-poses", type=int, default=1000, help="--urdf IK poses (1000)")
    args = parser.parse_args(argv)
    if args.n < 100:
        parser.error("--n must be at least 100")
    if args.urdf_only and args.urdf is None:
        parser.error("--urdf-only needs --urdf")
    if args.urdf is not None and not args.urdf.is_file():
        parser.error(f"--urdf {args.urdf}: no such file")
    if args.pin_n < 2000 or args.pin_n % 16 or args.ik_poses < 1:
        parser.error("--pin-n must be a multiple of 16 and at least 2000, --ik-poses at least 1")
    need_matplotlib(parser.prog)
    return args


Rows = dict[str, dict[str, Any]]
Outputs = dict[str, np.ndarray]


def _c_solvers(robot: str, tmp: Path) -> tuple[Rows, Outputs, dict[str, Any]]:
    """The firmware's solvers in both builds and Orocos KDL's on tmp/in.bin: their timings,
    their joint rates, and bench-f32's chunk pairs of lsvd_from_q."""
    solvers: Rows = {}
    results: Outputs = {}
    from_q_pair: dict[str, Any] = {}
    for build, label in (("bench-f32", "f32"), ("bench-f64", "f64")):
        _say(f"C solvers, {label} firmware ...")
        r = _run([str(BIN / build), "solvers", robot, str(tmp / "in.bin"), str(tmp / label)])
        if label == "f32":
            from_q_pair = r["from_q_pair"]
        for name, st in r["solvers"].items():
            key = f"{name}_{label}" if name.startswith("lsvd") else name
            solvers[key] = st
            results[key] = np.fromfile(tmp / f"{label}.{name}.bin").reshape(-1, 6)
    _say("Orocos KDL ...")
    r = _run([str(BIN / "kdl-bench"), robot, str(tmp / "in.bin"), str(tmp / "kdl")])
    for name, st in r["solvers"].items():
        solvers[name] = st
        results[name] = np.fromfile(tmp / f"kdl.{name}.bin").reshape(-1, 6)
    return solvers, results, from_q_pair


def _numpy_solvers(
    robot: str, q: np.ndarray, x: np.ndarray, J: np.ndarray, m: int, solvers: Rows, results: Outputs
) -> dict[str, list[np.ndarray]]:
    """numpy per call on the first m inputs and batched on all, and the batched Python
    lsvd_solve, added to solvers and results; the per-call joint rates, by row."""
    _say("numpy ...")
    n = len(q)
    pinv_args = [(J[k], x[k]) for k in range(m)]
    kept: dict[str, list[np.ndarray]] = {"numpy_pinv_per_call": [], "numpy_solve_per_call": []}

    def pinv_call(a: np.ndarray, b: np.ndarray) -> None:
        kept["numpy_pinv_per_call"].append(np.linalg.pinv(a) @ b)

    def solve_call(a: np.ndarray, b: np.ndarray) -> None:
        kept["numpy_solve_per_call"].append(np.linalg.solve(a, b))

    solvers["numpy_pinv_per_call"] = _stats(_time_per_call(pinv_call, pinv_args))
    solvers["numpy_solve_per_call"] = _stats(_time_per_call(solve_call, pinv_args))
    t0 = time.perf_counter_ns()
    results["numpy_pinv_batched"] = np.einsum("nij,nj->ni", np.linalg.pinv(J), x)
    solvers["numpy_pinv_batched"] = {"ns_mean": (time.perf_counter_ns() - t0) / n}
    t0 = time.perf_counter_ns()
    results["numpy_solve_batched"] = np.linalg.solve(J, x[..., None])[..., 0]
    solvers["numpy_solve_batched"] = {"ns_mean": (time.perf_counter_ns() - t0) / n}
    for prec in ("float32", "float64"):
        t0 = time.perf_counter_ns()
        results[f"cffi_batched_{prec}"] = kernel.lsvd_solve(robot, q, x, precision=prec)[0]
        solvers[f"cffi_batched_{prec}"] = {"ns_mean": (time.perf_counter_ns() - t0) / n}
    for st in solvers.values():  # batched rows: one total over N, no per-call distribution
        st.setdefault("ns_median", st["ns_mean"])
        st.setdefault("ns_p99", None)
        st.setdefault("ns_max", None)
    return kept


def _table(
    solvers: Rows,
    results: Outputs,
    kept: dict[str, list[np.ndarray]],
    J: np.ndarray,
    x: np.ndarray,
    outside: np.ndarray,
) -> list[dict[str, Any]]:
    """One row per solver: its timings, its speed against lsvd_kernel_f32's, its errors against
    numpy.linalg.solve outside every region and its residuals inside."""
    exact = np.linalg.solve(J[outside], x[outside][..., None])[..., 0]
    base = solvers["lsvd_kernel_f32"]["ns_median"]
    table = []
    for name, st in solvers.items():
        qd = results.get(name)
        row: dict[str, Any] = {
            "name": name,
            **st,
            "ratio_to_lsvd": st["ns_median"] / base,
            "max_rel_err": None,
        }
        if name in kept:  # per call on the first m inputs
            m = len(kept[name])
            sub = outside[:m]
            got = np.array(kept[name])[sub]
            want = np.linalg.solve(J[:m][sub], x[:m][sub][..., None])[..., 0]
            err = np.linalg.norm(got - want, axis=1) / np.linalg.norm(want, axis=1)
            row["max_rel_err"] = float(err.max())
        if qd is not None:
            err = np.linalg.norm(qd[outside] - exact, axis=1) / np.linalg.norm(exact, axis=1)
            res = np.linalg.norm(
                np.einsum("nij,nj->ni", J[~outside], qd[~outside]) - x[~outside], axis=1
            ) / np.linalg.norm(x[~outside], axis=1)
            row["max_rel_err"] = float(err.max())
            row["median_rel_err"] = float(np.median(err))
            row["residual_inside_median"] = float(np.median(res))
            row["residual_inside_max"] = float(res.max())
            row["qdot_max_inside"] = float(np.abs(qd[~outside]).max())
        table.append(row)
    return table


def _cross(results: Outputs) -> dict[str, float]:
    """KDL's ChainIkSolverVel_wdls (setEps, setLambda as kdl-bench sets them) against the
    firmware's reproduction of its schedule, on every input."""
    cross: dict[str, float] = {}
    if "kdl_wdls" in results and "wdls_kdl" in results:
        diff = np.abs(results["kdl_wdls"] - results["wdls_kdl"]).max(axis=1)
        scale = np.maximum(1.0, np.abs(results["wdls_kdl"]).max(axis=1))
        cross["kdl_wdls_vs_wdls_kdl_max_rel"] = float((diff / scale).max())
    return cross


def _cycle(robot: str, cycles: int) -> dict[str, Any]:
    """The control cycle's timings (bench-f32 cycle) with its counted flops (lsvd-flops)."""
    _say(f"control cycle, {cycles} cycles ...")
    cycle = _run([str(BIN / "bench-f32"), "cycle", str(cycles), robot])
    # exit 3: a whole cycle above its goal, which the report shows; 1 (above the paper) raises
    flops = _run([str(ROOT / "build" / "lsvd-flops"), "--samples", "20000"], ok=(0, 3))
    cycle["flops_lsvd_kernel_worst"] = flops["pks_worst"]
    cycle["flops_cycle_max"] = flops["cycle_lsvd_max"]
    return cycle


SCHEDULER_KEYS = (
    "cycles",
    "period_us_mean",
    "period_err_us_p50",
    "period_err_us_p99",
    "period_err_us_max",
    "missed_periods",
    "exec_us_p50",
    "exec_us_max",
    "preempted_calls",
)


def _scheduler(seconds: float) -> dict[str, Any]:
    """The realtime scheduler's period error: lsvd-sim --clock realtime for `seconds`."""
    _say(f"realtime scheduler, {seconds:g} s at {kernel.defaults().rate_hz:g} Hz ...")
    rt = _run(
        [
            str(ROOT / "build" / "lsvd-sim"),
            "--clock",
            "realtime",
            "--duration",
            str(seconds),
            "--quiet",
        ]
    )
    return {k: rt[k] for k in SCHEDULER_KEYS}


def _machine() -> dict[str, Any]:
    return {
        "cpu": _cpu(),
        "cores": _cores(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "date": time.strftime("%Y-%m-%d"),
    }


def main(argv: list[str] | None = None) -> int:
    """The ``lsvd-bench`` command (see the module docstring); ``argv`` defaults to
    ``sys.argv[1:]``. Returns 0; a run that fails raises (subprocess.CalledProcessError)."""
    args = _parse(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    tmp = ROOT / "build" / "bench" / "data"
    tmp.mkdir(parents=True, exist_ok=True)
    if args.urdf_only:
        path = args.out / "results.json"
        out = json.loads(path.read_text()) if path.exists() else {}
        out.update(_arm_sections(args, tmp))
        path.write_text(json.dumps(out, indent=2) + "\n")
        _arm_blocks(out, path)
        _say(f"wrote {path}")
        return 0
    q, x = inputs(args.robot, args.n)
    np.concatenate([q, x], axis=1).astype(np.float64).tofile(tmp / "in.bin")
    J = kernel.jacobian(args.robot, q)
    _, regions = kernel.lsvd_solve(args.robot, q, x)
    outside = regions == 0
    _say(f"{args.n} configurations of {args.robot}: {outside.mean():.0%} outside every region")
    solvers, results, from_q_pair = _c_solvers(args.robot, tmp)
    m = min(args.numpy_per_call, args.n)
    kept = _numpy_solvers(args.robot, q, x, J, m, solvers, results)
    table = _table(solvers, results, kept, J, x, outside)
    cross = _cross(results)
    cycle = _cycle(args.robot, args.cycles)
    _say("side by side: the structured and the generic kinematics ...")
    # cycle-pair times whole chunks of 2,000 steps per variant
    side = side_by_side(
        args.robot, max(2_000, min(args.cycles, 200_000)), q, x, J, solvers, from_q_pair
    )
    out = {
        "machine": _machine(),
        "revision": firmware_revision(),
        "robot": args.robot,
        "n": args.n,
        "outside_fraction": float(outside.mean()),
        "solvers": table,
        "cross_checks": cross,
        "cycle": cycle,
        "side_by_side": side,
        "scheduler": _scheduler(args.realtime_s),
    }
    if args.urdf is not None:
        out.update(_arm_sections(args, tmp))
    (args.out / "results.json").write_text(json.dumps(out, indent=2) + "\n")
    docblock.replace(docblock.DOCS / "benchmarks.md", f"bench-{args.robot}", markdown(out))
    _arm_blocks(out, args.out / "results.json")
    _print(out)
    _chart(table, args.out / "results.png")
    _say(f"wrote {args.out / 'results.json'} and {args.out / 'results.png'}")
    return 0


ARM_BLOCKS = {"pinocchio": "bench-pinocchio", "ik": "bench-ik"}
"""The --urdf sections of the results file and their blocks of docs/benchmarks.md."""


def _arm_sections(args: argparse.Namespace, tmp: Path) -> dict[str, Any]:
    """The --urdf comparisons (lsvd.tools.arm_bench), each with the machine and the firmware
    revision it ran at (a section may be measured apart from the rest of the file)."""
    from . import arm_bench

    urdf = args.urdf.resolve()
    _say(f"Pinocchio and lsvd_solve on {urdf.name}, {args.pin_n} configurations ...")
    pin = arm_bench.velocity(urdf, args.pin_n, tmp / "pin")
    _say(f"lsvd_ik, Pinocchio's CLIK and ikpy on {urdf.name}, {args.ik_poses} poses ...")
    ik = arm_bench.ik(urdf, args.ik_poses)
    for sec in (pin, ik):
        sec["machine"] = _machine()
        sec["revision"] = firmware_revision()
    print(arm_bench.markdown(pin))
    print(arm_bench.ik_markdown(ik))
    return {"pinocchio": pin, "ik": ik}


def _arm_blocks(out: dict[str, Any], path: Path) -> None:
    """The --urdf sections' blocks, written when the results file is the one the docs render
    (bench/results.json, lsvd.tools.results.FILES)."""
    from . import arm_bench

    if path.resolve() != (ROOT / "bench" / "results.json").resolve():
        return
    render = {"pinocchio": arm_bench.markdown, "ik": arm_bench.ik_markdown}
    for key, block in ARM_BLOCKS.items():
        if key in out:
            docblock.replace(docblock.DOCS / "benchmarks.md", block, render[key](out[key]))


def side_by_side(
    robot: str,
    cycles: int,
    q: np.ndarray,
    x: np.ndarray,
    J: np.ndarray,
    solvers: dict[str, dict[str, Any]],
    from_q_pair: dict[str, Any],
) -> dict[str, float]:
    """The structured kinematics against the generic ones in one run: lsvd_from_q (the solver
    rows' medians, and the speed-up of ``bench-f32 solvers``' chunk pairs of 2,000
    configurations, one variant then the other, as for the step); the controller step, both
    kinematics in one process (``bench-f32 cycle-pair``) in alternating chunks of 2,000 steps
    each, five such processes of `cycles` steps per variant;
    and the batched Python lsvd_solve from joint angles against numpy.linalg.solve on the
    Jacobian it is given, N = 20,000, nine runs each, alternating. This shared machine switches
    for seconds at a time between two speeds (the step's p50 about 370 and about 590 cycles,
    within one process), which slow both variants about alike. A chunk pair lasts about a
    millisecond, so both of its chunks ran at one speed: the step's speed-up is the median over
    the processes of each one's median chunk-pair ratio, and its times the medians of the
    processes' p50s; lsvd_from_q's is its one process's median chunk-pair ratio. The batched
    call's speed-up is the median of the ratios of each pair of neighbouring runs (a ratio of
    two medians is wrong when the switch falls between the runs of one variant and those of the
    other), its times the medians of the runs."""
    pairs = [_run([str(BIN / "bench-f32"), "cycle-pair", str(cycles), robot]) for _ in range(5)]
    n = min(20_000, len(q))
    ours: list[float] = []
    theirs: list[float] = []
    for _ in range(9):
        t0 = time.perf_counter_ns()
        kernel.lsvd_solve(robot, q[:n], x[:n])
        ours.append((time.perf_counter_ns() - t0) / n)
        t0 = time.perf_counter_ns()
        np.linalg.solve(J[:n], x[:n, :, None])
        theirs.append((time.perf_counter_ns() - t0) / n)
    out = {
        "from_q_ns": solvers["lsvd_from_q_f32"]["ns_median"],
        "from_q_generic_ns": solvers["lsvd_from_q_generic_f32"]["ns_median"],
        "step_ns_p50": float(np.median([r["structured_ns_p50"] for r in pairs])),
        "step_generic_ns_p50": float(np.median([r["generic_ns_p50"] for r in pairs])),
        "step_pair_chunk": float(pairs[0]["chunk"]),
        "step_speedup_p10": float(np.median([r["speedup_p10"] for r in pairs])),
        "step_speedup_p90": float(np.median([r["speedup_p90"] for r in pairs])),
        "batched_n": float(n),
        "batched_lsvd_ns": float(np.median(ours)),
        "batched_numpy_solve_ns": float(np.median(theirs)),
    }
    # the chunk pairs' ratio (the solver rows ran one after the other, and may straddle a switch
    # of the machine's speed); with fewer configurations than a pair, the rows' ratio
    out["from_q_speedup"] = float(
        from_q_pair.get("speedup", out["from_q_generic_ns"] / out["from_q_ns"])
    )
    out["step_speedup"] = float(np.median([r["speedup"] for r in pairs]))
    out["batched_speedup"] = float(np.median(np.array(theirs) / np.array(ours)))
    return out


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _cores() -> int:
    import os

    return os.cpu_count() or 0


def markdown(out: dict[str, Any]) -> str:
    """The benchmark's table and findings for docs/benchmarks.md (block "bench-ROBOT")."""
    rows = [
        f"Run of {out['machine']['date']} on {out['machine']['cpu']}, {out['machine']['cores']} "
        f"cores (shared), at {describe(out.get('revision'))}: robot {out['robot']}, {out['n']} "
        "configurations "
        f"({out['outside_fraction']:.0%} outside every region).",
        "",
        "| solver | median ns | p99 ns | max ns | x lsvd | max rel. error outside | "
        "median residual inside |",
        "|---|---|---|---|---|---|---|",
    ]

    def num(r: dict[str, Any], key: str, fmt: str) -> str:
        return format(r[key], fmt) if r.get(key) is not None else "-"

    for r in out["solvers"]:
        rows.append(
            f"| `{r['name']}` | {r['ns_median']:.1f} | {num(r, 'ns_p99', '.0f')} | "
            f"{num(r, 'ns_max', '.0f')} | {r['ratio_to_lsvd']:.1f} | "
            f"{num(r, 'max_rel_err', '.1e')} | {num(r, 'residual_inside_median', '.2f')} |"
        )
    cross = out.get("cross_checks", {})
    if "kdl_wdls_vs_wdls_kdl_max_rel" in cross:
        # KDL's two settings are the region bound and the wdls damping, the firmware's defaults
        d = kernel.defaults(out["robot"])
        rows += [
            "",
            f"`kdl_wdls` is KDL's `ChainIkSolverVel_wdls` with `setEps({d.eps:g})` and "
            f"`setLambda({d.wdls_lambda:g})` (its defaults, 1e-5 and 0, make it an undamped "
            "pseudo-inverse); `wdls_kdl` is the firmware's `lsvd_wdls_kdl_inverse` with the same "
            "two values, and `svf` its singular-value filtering (eps and lambda_max "
            f"{_same(d.svf_eps, d.svf_lambda_max)}). The two WDLS rows "
            f"differ by at most {cross['kdl_wdls_vs_wdls_kdl_max_rel']:.1e} (the largest "
            "difference of a joint rate over the largest rate, or 1) on these inputs.",
        ]
    c = out["cycle"]
    s = out["scheduler"]
    rows += [
        "",
        f"Control cycle (`lsvd_controller_step`, float firmware, {c['cycles']} cycles of the "
        f"paper's scenario): p50 {c['ns_p50']:.0f} ns, p99 {c['ns_p99']:.0f} ns, p99.99 "
        f"{c['ns_p9999']:.0f} ns, max {c['ns_max']:.0f} ns ({100 * c['budget_fraction_max']:.2f}% "
        f"of the 1.5 ms budget); counted flops per cycle {c['flops_cycle_max']}, of which the "
        f"inverse {c['flops_lsvd_kernel_worst']}.",
    ]
    side = out.get("side_by_side")
    if side is not None:
        rows += [
            "",
            f"Side by side in this run (the goals in brackets; times are medians of the runs; "
            f"the ratios of `lsvd_from_q` and of the step are those of chunk pairs in one "
            f"process, the batched call's the median of each pair of runs' ratios): "
            f"`lsvd_from_q` {side['from_q_ns']:.0f} ns with the structured kinematics against "
            f"{side['from_q_generic_ns']:.0f} ns with the generic ones (the solver rows), "
            f"{side['from_q_speedup']:.2f}x (2.5x); the controller step, p50 "
            f"{side['step_ns_p50']:.0f} against {side['step_generic_ns_p50']:.0f} ns, "
            f"{side['step_speedup']:.2f}x (2.5x; chunk pairs p10 {side['step_speedup_p10']:.2f}x, "
            f"p90 {side['step_speedup_p90']:.2f}x); the batched Python `kernel.lsvd_solve` from "
            f"joint angles, N = {side['batched_n']:.0f}, {side['batched_lsvd_ns']:.0f} ns per "
            f"configuration against {side['batched_numpy_solve_ns']:.0f} ns for "
            f"`numpy.linalg.solve` on the Jacobian it is given, {side['batched_speedup']:.2f}x "
            f"(5x).",
        ]
    rows += [
        "",
        f"Realtime scheduler at {kernel.defaults().rate_hz:g} Hz ({s['cycles']} cycles): period "
        f"error median {s['period_err_us_p50']:.1f} µs, p99 {s['period_err_us_p99']:.1f} µs, max "
        f"{s['period_err_us_max']:.1f} µs; {s['missed_periods']} missed periods.",
    ]
    return "\n".join(rows) + "\n"


def _same(a: float, b: float) -> str:
    """Two settings in prose: one value when they are equal, "a and b" otherwise."""
    return f"{a:g}" if a == b else f"{a:g} and {b:g}"


def _print(out: dict[str, Any]) -> None:
    print(
        f"machine: {out['machine']['cpu']}, {out['machine']['cores']} cores; robot "
        f"{out['robot']}, {out['n']} configurations ({out['outside_fraction']:.0%} outside the "
        "regions)"
    )
    print(
        f"{'solver':32} {'median ns':>10} {'p99 ns':>10} {'max ns':>10} {'x lsvd':>8} "
        f"{'max rel err':>12} {'resid. inside':>14}"
    )
    for r in out["solvers"]:
        p99 = f"{r['ns_p99']:10.0f}" if r.get("ns_p99") is not None else f"{'-':>10}"
        mx = f"{r['ns_max']:10.0f}" if r.get("ns_max") is not None else f"{'-':>10}"
        err = f"{r['max_rel_err']:12.2e}" if r.get("max_rel_err") is not None else f"{'-':>12}"
        res = (
            f"{r['residual_inside_median']:14.2e}"
            if "residual_inside_median" in r
            else f"{'-':>14}"
        )
        print(
            f"{r['name']:32} {r['ns_median']:10.1f} {p99} {mx} {r['ratio_to_lsvd']:8.1f} "
            f"{err} {res}"
        )
    c = out["cycle"]
    print(
        f"control cycle (next_path_point, float firmware, {out['robot']}, {c['cycles']} cycles): "
        f"p50 "
        f"{c['ns_p50']:.0f} ns, p99 {c['ns_p99']:.0f} ns, p99.99 {c['ns_p9999']:.0f} ns, max "
        f"{c['ns_max']:.0f} ns ({c['cycles_p50']:.0f} / {c['cycles_max']:.0f} cycles); "
        f"max {100 * c['budget_fraction_max']:.3f}% of 1.5 ms; flops {c['flops_cycle_max']} "
        f"(kernel {c['flops_lsvd_kernel_worst']})"
    )
    s = out["scheduler"]
    print(
        f"realtime scheduler ({s['cycles']} cycles at {kernel.defaults().rate_hz:g} Hz): period "
        "error median "
        f"{s['period_err_us_p50']:.1f} us, p99 {s['period_err_us_p99']:.1f} us, max "
        f"{s['period_err_us_max']:.1f} us; missed periods {s['missed_periods']}"
    )


def _chart(table: list[dict[str, Any]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [r["name"] for r in table]
    med = [r["ns_median"] for r in table]
    fig, ax = plt.subplots(figsize=(9, 0.35 * len(names) + 1.2))
    ax.barh(names, med, color=["tab:green" if n.startswith("lsvd") else "tab:gray" for n in names])
    ax.set_xscale("log")
    ax.invert_yaxis()
    ax.set_xlabel("ns per inverse (median; batched rows: mean)")
    ax.set_title("one 6x6 velocity inverse, same inputs, one run")
    ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
