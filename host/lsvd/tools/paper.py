"""``lsvd-paper``: the paper's Section 3 simulation and the Zebra-0 experiment, in the simulator.

Runs ``lsvd-sim`` on the paper's scenario (docs/paper.md, scenarios) with ``lsvd`` and with
``dlsi`` for 8 s, and the Zebra-0 experiment (with and without the Cartesian limits), on the
simulated clock (``--clock fast``: deterministic, so a test can run them again and compare the
figures), then the Zebra-0 experiment once more in realtime mode for its timings; writes the logs,
a Fig. 5-style PNG and ``paper.json``, and prints the figures beside the paper's words. With
``--docs`` (``make paper``) it writes the deterministic figures into docs/simulator.md (block
"paper") and the realtime timings into bench/paper.json, with the firmware revision they were
measured at, and the block "paper-realtime" rendered from it.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from .. import kernel
from . import docblock, need_matplotlib
from .plot import Run, plot_runs, read_log
from .revision import describe, firmware_revision

XDOT_P = np.array([0.05, 0.2, 0.2])
SIMULATOR_MD = docblock.DOCS / "simulator.md"
RESULTS = docblock.DOCS.parent / "bench" / "paper.json"
# lsvd-sim's options that switch the Cartesian limits off (the tool speed and acceleration)
NO_CARTESIAN_LIMITS = [
    "--tool-speed-max",
    "0",
    "--tool-angular-speed-max",
    "0",
    "--tool-accel-max",
    "0",
    "--tool-angular-accel-max",
    "0",
]
EPS = kernel.defaults("irb2000").eps  # the region bound the scenarios run with
WRIST_BAND_DEG = math.degrees(math.acos(1.0 - EPS))  # 16.26 degrees


def run_sim(sim: Path, args: list[str]) -> dict[str, Any]:
    """Run the simulator binary ``sim`` with ``--quiet`` and ``args``; returns the JSON summary
    it prints as its last line of stdout. Raises RuntimeError when it exits non-zero (which
    includes a deadline overrun, exit 3, and a stall, exit 5), OSError when it cannot be
    started, and ValueError or IndexError when stdout holds no JSON line."""
    proc = subprocess.run([str(sim), "--quiet", *args], capture_output=True, text=True)
    if proc.returncode not in (0,):
        raise RuntimeError(f"lsvd-sim {' '.join(args)} failed ({proc.returncode}): {proc.stderr}")
    return dict(json.loads(proc.stdout.strip().splitlines()[-1]))


def metrics(run: Run, period: float = 4.0) -> dict[str, float | bool]:
    """What the paper reports, measured: the initial error peak and when, the error after
    convergence, and the configuration after one period.

    ``run`` is a log of the paper's scenario (``read_log``: t, pos_err, ori_err, q1, q5,
    qd1..qd6); ``period`` is the path's period, s. Returns the peak |e_p| (m) and its time (s),
    the largest |e_p| from t = 1 s on and the last one (m), the largest |e_o| overall and from
    1 s on, z1 . xdot_p at the start (the value at the paper's q1 = 0, not read from the log)
    and at the first sample at or after ``period``, q5 there (degrees) and whether it left the
    exact wrist singularity (|q5| > 1 degree) and the wrist region for eps = EPS, and the
    largest |qdot_i| (rad/s); when the orientation error peaks, joint 1's fastest rate and when,
    z1 itself after one period, and the largest |q5| (degrees). Raises IndexError when no sample
    is at or after ``period``,
    ValueError when none is at or after 1 s, KeyError for a missing column.
    """
    t, pe = run["t"], run["pos_err"]
    k = int(np.argmax(pe))
    after = t >= 1.0
    i4 = int(np.searchsorted(t, period))
    q1, q5 = run["q1"][i4], run["q5"][i4]
    z1 = np.array([math.cos(q1), math.sin(q1), 0.0])
    return {
        "peak_pos_err_m": float(pe[k]),
        "peak_t_s": float(t[k]),
        "pos_err_max_after_1s_m": float(pe[after].max()),
        "pos_err_final_m": float(pe[-1]),
        "ori_err_max": float(run["ori_err"].max()),
        "ori_err_max_after_1s": float(run["ori_err"][after].max()),
        "z1_dot_xp_start": float(XDOT_P[0]),
        "z1_dot_xp_after_period": float(z1 @ XDOT_P),
        "q5_deg_after_period": float(math.degrees(q5)),
        "left_exact_wrist_singularity": bool(abs(math.degrees(q5)) > 1.0),
        "left_wrist_region": bool(abs(math.degrees(q5)) >= WRIST_BAND_DEG),
        "qdot_max_rad_s": float(max(np.abs(run[f"qd{j}"]).max() for j in range(1, 7))),
        "ori_err_peak_t_s": float(t[int(np.argmax(run["ori_err"]))]),
        "qd1_max_rad_s": float(np.abs(run["qd1"]).max()),
        "qd1_max_t_s": float(t[int(np.argmax(np.abs(run["qd1"])))]),
        "z1_after_period": [float(z1[0]), float(z1[1]), 0.0],
        "q5_abs_max_deg": float(np.degrees(np.abs(run["q5"]).max())),
    }


def section3(sim: Path, out: Path, duration: float) -> tuple[dict[str, Any], list[tuple[str, Run]]]:
    """The paper's Section 3 with lsvd and with dlsi on the simulated clock: per method its
    metrics, the simulator's execution times and regions (not deterministic: not in the docs),
    and the logs."""
    runs: list[tuple[str, Run]] = []
    summary: dict[str, Any] = {}
    for method in ("lsvd", "dlsi"):
        log = out / f"paper-{method}.csv"
        print(f"lsvd-paper: Section 3, {method}, {duration:g} s ...", file=sys.stderr)
        sim_summary = run_sim(
            sim,
            [
                "--robot",
                "irb2000",
                "--method",
                method,
                "--scenario",
                "paper",
                "--duration",
                str(duration),
                "--log",
                str(log),
            ],
        )
        run = read_log(log)
        runs.append((method, run))
        summary[method] = {
            **metrics(run),
            "exec_us_p50": sim_summary["exec_us_p50"],
            "exec_us_max": sim_summary["exec_us_max"],
            "regions_seen": sim_summary["regions_seen"],
        }
    return summary, runs


ZEBRA = ["--robot", "zebra0", "--scenario", "zebra"]
ZEBRA_KEYS = ("cycles", "aborted", "step_max_deg", "pos_err_max", "pos_err_final", "final_q")
TIMING_KEYS = (
    "cycles",
    "aborted",
    "exec_us_p50",
    "exec_us_p99",
    "exec_us_max",
    "exec_cycles_max",
    "deadline_us",
    "period_us_mean",
    "period_us_max",
    "missed_periods",
    "preempted_calls",
)


def zebra(sim: Path, out: Path, duration: float) -> dict[str, Any]:
    """The Zebra-0 experiment on the simulated clock, with the Cartesian limits and without:
    what a realtime run that misses no period commands, deterministically."""
    print(f"lsvd-paper: Zebra-0, {duration:g} s ...", file=sys.stderr)
    log = out / "zebra.csv"
    z = run_sim(sim, [*ZEBRA, "--duration", str(duration), "--log", str(log)])
    free = run_sim(sim, [*ZEBRA, "--duration", str(duration), *NO_CARTESIAN_LIMITS])
    q3 = np.abs(read_log(log)["q3"])
    return {
        **{k: z[k] for k in ZEBRA_KEYS},
        "pos_err_max_without_cartesian_limits": free["pos_err_max"],
        "q3_abs_min_rad": float(q3.min()),
    }


def realtime(sim: Path, out: Path, duration: float, fast_q: list[float]) -> dict[str, Any]:
    """The Zebra-0 experiment in realtime mode: its timings, and whether it commanded what the
    run on the simulated clock did (its final joint angles the same)."""
    print(f"lsvd-paper: Zebra-0, realtime, {duration:g} s ...", file=sys.stderr)
    z = run_sim(
        sim,
        [
            *ZEBRA,
            "--clock",
            "realtime",
            "--duration",
            str(duration),
            "--log",
            str(out / "zebra-realtime.csv"),
        ],
    )
    timing = {k: z[k] for k in TIMING_KEYS}
    timing["period_us_nominal"] = 1e6 / kernel.defaults("zebra0").rate_hz
    timing["budget_fraction_max"] = z["exec_us_max"] / z["deadline_us"]
    timing["same_final_q_as_fast"] = z["final_q"] == fast_q
    return timing


NONE = "\u2013"  # an en dash: the paper gives no figure
ROWS = [
    ("initial error peak", "large peak at the start", "peak_pos_err_m", "{:.1f} mm", 1e3),
    ("time of the peak", "initial transient", "peak_t_s", "{:.2f} s", 1.0),
    ("error after convergence (t > 1 s)", "small", "pos_err_max_after_1s_m", "{:.2f} mm", 1e3),
    ("error at the end", "small", "pos_err_final_m", "{:.2f} mm", 1e3),
    ("largest orientation error", NONE, "ori_err_max", "{:.3f} rad", 1.0),
    ("time of it", NONE, "ori_err_peak_t_s", "{:.2f} s", 1.0),
    ("fastest joint 1 rate", NONE, "qd1_max_rad_s", "{:.2f} rad/s", 1.0),
    ("time of it", NONE, "qd1_max_t_s", "{:.2f} s", 1.0),
    (
        "z1.xp after one period (0.05 at the start)",
        "0 (Fig. 4)",
        "z1_dot_xp_after_period",
        "{:.4f}",
        1.0,
    ),
    ("q5 after one period", "wrist singularity left", "q5_deg_after_period", "{:.1f} deg", 1.0),
    (
        f"largest \\|q5\\| (the wrist region: {WRIST_BAND_DEG:.1f} deg)",
        NONE,
        "q5_abs_max_deg",
        "{:.1f} deg",
        1.0,
    ),
]


def markdown(summary: dict[str, Any]) -> str:
    """The deterministic figures for docs/simulator.md (block "paper"): Section 3's table, z1
    after one period, and the Zebra-0 run on the simulated clock."""
    s3 = summary["section3"]
    table = ["| quantity | paper | lsvd | dlsi |", "|---|---|---|---|"]
    for label, paper, key, fmt, scale in ROWS:
        table.append(
            f"| {label} | {paper} | {fmt.format(s3['lsvd'][key] * scale)} | "
            f"{fmt.format(s3['dlsi'][key] * scale)} |"
        )
    z1 = {
        m: ", ".join(f"{round(x, 3) + 0.0:.3f}" for x in s3[m]["z1_after_period"])
        for m in ("lsvd", "dlsi")
    }
    zb = summary["zebra0"]
    return (
        "\n".join(table)
        + f"\n\nz1 after one period: lsvd [{z1['lsvd']}], dlsi [{z1['dlsi']}] ([1, 0, 0] at the "
        "start).\n\n"
        f"Zebra-0, one period on the simulated clock: {zb['cycles']} cycles, "
        f"{'an overrun' if zb['aborted'] else 'no overrun'}, largest step "
        f"{zb['step_max_deg']:.3f} deg, largest tracking error {zb['pos_err_max'] * 1e3:.1f} mm "
        f"({zb['pos_err_max_without_cartesian_limits'] * 1e3:.1f} mm without the Cartesian "
        f"limits), {zb['pos_err_final'] * 1e3:.2f} mm at the end; q3 "
        + (
            "reaches the elbow singularity (within 1e-6 rad)"
            if zb["q3_abs_min_rad"] < 1e-6
            else f"comes within {zb['q3_abs_min_rad']:.2g} rad of the elbow singularity"
        )
        + ".\n"
    )


def realtime_markdown(results: dict[str, Any]) -> str:
    """The realtime Zebra-0 run's timings for docs/simulator.md (block "paper-realtime"), from
    bench/paper.json: what `make paper` measured, at which firmware revision."""
    zb = results["zebra0_realtime"]
    same = (
        "the same final joint angles as on the simulated clock"
        if zb["same_final_q_as_fast"]
        else "final joint angles that differ from those on the simulated clock"
    )
    return (
        f"Zebra-0 in realtime mode, run of {results['date']} at {describe(results['revision'])}: "
        f"{zb['cycles']} cycles, {'an overrun' if zb['aborted'] else 'no overrun'}, "
        f"{zb['missed_periods']} missed periods, {zb['preempted_calls']} preempted calls, {same}; "
        f"`next_path_point` p50 {zb['exec_us_p50']:.2f} µs, p99 {zb['exec_us_p99']:.2f} µs, max "
        f"{zb['exec_us_max']:.2f} µs of the {zb['deadline_us']:.0f} µs deadline "
        f"({100 * zb['budget_fraction_max']:.1f}% of it); period mean "
        f"{zb['period_us_mean']:.1f} µs for {zb['period_us_nominal']:.1f} µs nominal (max "
        f"{zb['period_us_max']:.1f} µs).\n"
    )


def deterministic(sim: Path, out: Path, duration: float = 8.0, zebra_duration: float = 10.0) -> str:
    """The block "paper" from fresh runs on the simulated clock (what tests/test_docs.py
    compares with docs/simulator.md)."""
    s3, _ = section3(sim, out, duration)
    return markdown({"section3": s3, "zebra0": zebra(sim, out, zebra_duration)})


def main(argv: list[str] | None = None) -> int:
    """The ``lsvd-paper`` command (see the module docstring); ``argv`` defaults to
    ``sys.argv[1:]``. Returns 0, or 1 when a Zebra-0 summary says ``aborted``; but an overrun
    makes lsvd-sim exit 3, so ``run_sim`` raises RuntimeError first, as for any failing run. Bad
    options (a missing simulator, ``--duration`` below 4 s) exit through argparse (SystemExit
    2)."""
    parser = argparse.ArgumentParser(
        prog="lsvd-paper",
        description="Reproduce the paper's Section 3 simulation (lsvd and dlsi, Fig. 5) and the "
        "Zebra-0 experiment in the simulator; write logs, a PNG and a JSON summary.",
    )
    parser.add_argument(
        "--sim",
        type=Path,
        default=Path("build/lsvd-sim"),
        help="simulator binary (default: build/lsvd-sim)",
    )
    parser.add_argument("--out", type=Path, default=Path("out"), help="output folder (out/)")
    parser.add_argument("--duration", type=float, default=8.0, help="Section 3 run length, s")
    parser.add_argument(
        "--zebra-duration",
        type=float,
        default=10.0,
        help="Zebra-0 run length, s (one period of its path is 10 s)",
    )
    parser.add_argument(
        "--docs",
        action="store_true",
        help="write docs/simulator.md's blocks and bench/paper.json (make paper)",
    )
    parser.add_argument(
        "--no-realtime",
        action="store_true",
        help="skip the realtime Zebra-0 run (its timings, block and results file stay)",
    )
    args = parser.parse_args(argv)
    need_matplotlib(parser.prog)
    if not args.sim.exists():
        parser.error(f"{args.sim} not found: run `make build` first")
    if args.duration < 4.0:
        parser.error("--duration must cover one period of the path (4 s)")
    args.out.mkdir(parents=True, exist_ok=True)

    s3, runs = section3(args.sim, args.out, args.duration)
    png = plot_runs(
        runs,
        args.out / "paper.png",
        "Section 3 (irb2000): joint velocities, solid lsvd, dashed dlsi",
    )
    summary: dict[str, Any] = {
        "section3": s3,
        "zebra0": zebra(args.sim, args.out, args.zebra_duration),
    }
    text = markdown(summary)
    timing = None
    if not args.no_realtime:
        rt = realtime(args.sim, args.out, args.zebra_duration, summary["zebra0"]["final_q"])
        summary["zebra0_realtime"] = rt
        timing = {
            "revision": firmware_revision(),
            "date": time.strftime("%Y-%m-%d"),
            "zebra0_realtime": rt,
        }
    (args.out / "paper.json").write_text(json.dumps(summary, indent=2) + "\n")
    print("\n" + text)
    if timing is not None:
        print(realtime_markdown(timing))
    if args.docs:
        docblock.replace(SIMULATOR_MD, "paper", text)
        if timing is not None:
            RESULTS.write_text(json.dumps(timing, indent=2) + "\n")
            docblock.replace(SIMULATOR_MD, "paper-realtime", realtime_markdown(timing))
        print(f"wrote the blocks of {SIMULATOR_MD}" + (f" and {RESULTS}" if timing else ""))
    print(f"wrote {png}, {args.out / 'paper.json'}, and the logs in {args.out}/")
    aborted = summary["zebra0"]["aborted"] or (
        timing is not None and timing["zebra0_realtime"]["aborted"]
    )
    return 1 if aborted else 0


if __name__ == "__main__":
    sys.exit(main())
