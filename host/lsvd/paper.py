"""``lsvd-paper``: the paper's Section 3 simulation and the Zebra-0 experiment, in the simulator.

Runs ``lsvd-sim`` on the paper's scenario (docs/paper.md, scenarios) with ``lsvd`` and with
``dlsi`` for 8 s in fast mode, and the Zebra-0 experiment in realtime mode; writes the logs, a
Fig. 5-style PNG and ``paper.json``, prints the measured figures beside the paper's words, and
writes them into docs/simulator.md.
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

from .plot import Run, plot_runs, read_log

XDOT_P = np.array([0.05, 0.2, 0.2])
WRIST_BAND_DEG = math.degrees(math.acos(1.0 - 0.04))  # 16.26 degrees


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
    exact wrist singularity (|q5| > 1 degree) and the wrist region for eps = 0.04, and the
    largest |qdot_i| (rad/s). Raises IndexError when no sample is at or after ``period``,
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
    }


def main(argv: list[str] | None = None) -> int:
    """The ``lsvd-paper`` command (see the module docstring); ``argv`` defaults to
    ``sys.argv[1:]``. Returns 0, or 1 when the Zebra-0 summary says ``aborted``; but an overrun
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
        help="Zebra-0 realtime run length, s (one period of its path is 10 s)",
    )
    args = parser.parse_args(argv)
    if not args.sim.exists():
        parser.error(f"{args.sim} not found: run `make build` first")
    if args.duration < 4.0:
        parser.error("--duration must cover one period of the path (4 s)")
    args.out.mkdir(parents=True, exist_ok=True)

    runs: list[tuple[str, Run]] = []
    summary: dict[str, Any] = {"section3": {}, "zebra0": {}}
    for method in ("lsvd", "dlsi"):
        log = args.out / f"paper-{method}.csv"
        print(f"lsvd-paper: Section 3, {method}, {args.duration:g} s ...", file=sys.stderr)
        sim = run_sim(
            args.sim,
            [
                "--robot",
                "irb2000",
                "--method",
                method,
                "--scenario",
                "paper",
                "--duration",
                str(args.duration),
                "--log",
                str(log),
            ],
        )
        run = read_log(log)
        runs.append((method, run))
        summary["section3"][method] = {
            **metrics(run),
            "exec_us_p50": sim["exec_us_p50"],
            "exec_us_max": sim["exec_us_max"],
            "regions_seen": sim["regions_seen"],
        }
    png = plot_runs(
        runs,
        args.out / "paper.png",
        "Section 3 (irb2000): joint velocities, solid lsvd, dashed dlsi",
    )

    print(f"lsvd-paper: Zebra-0, realtime, {args.zebra_duration:g} s ...", file=sys.stderr)
    zlog = args.out / "zebra-realtime.csv"
    z = run_sim(
        args.sim,
        [
            "--robot",
            "zebra0",
            "--scenario",
            "zebra",
            "--clock",
            "realtime",
            "--duration",
            str(args.zebra_duration),
            "--log",
            str(zlog),
        ],
    )
    summary["zebra0"] = {
        k: z[k]
        for k in (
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
            "step_max_deg",
            "pos_err_max",
            "pos_err_final",
        )
    }
    summary["zebra0"]["budget_fraction_max"] = z["exec_us_max"] / z["deadline_us"]
    (args.out / "paper.json").write_text(json.dumps(summary, indent=2) + "\n")

    s3 = summary["section3"]
    rows = [
        ("initial error peak", "large peak at the start", "peak_pos_err_m", "{:.1f} mm", 1e3),
        ("time of the peak", "initial transient", "peak_t_s", "{:.2f} s", 1.0),
        ("error after convergence (t > 1 s)", "small", "pos_err_max_after_1s_m", "{:.2f} mm", 1e3),
        ("error at the end", "small", "pos_err_final_m", "{:.2f} mm", 1e3),
        (
            "z1.xp after one period (0.05 at the start)",
            "0 (Fig. 4)",
            "z1_dot_xp_after_period",
            "{:.4f}",
            1.0,
        ),
        ("q5 after one period", "wrist singularity left", "q5_deg_after_period", "{:.1f} deg", 1.0),
    ]
    table = ["| quantity | paper | lsvd | dlsi |", "|---|---|---|---|"]
    for label, paper, key, fmt, scale in rows:
        table.append(
            f"| {label} | {paper} | {fmt.format(s3['lsvd'][key] * scale)} | "
            f"{fmt.format(s3['dlsi'][key] * scale)} |"
        )
    zb = summary["zebra0"]
    zebra = (
        f"Zebra-0 realtime: {zb['cycles']} cycles, overrun: {zb['aborted']}, largest step "
        f"{zb['step_max_deg']:.3f} deg, largest tracking error {zb['pos_err_max'] * 1e3:.1f} mm, "
        f"next_path_point p50 {zb['exec_us_p50']:.2f} us, p99 {zb['exec_us_p99']:.2f} us, max "
        f"{zb['exec_us_max']:.2f} us of {zb['deadline_us']:.0f} us, period mean "
        f"{zb['period_us_mean']:.1f} us (max {zb['period_us_max']:.1f} us, missed "
        f"{zb['missed_periods']})"
    )
    print("\n" + "\n".join(table) + "\n\n" + zebra)
    from . import docblock

    docblock.replace(
        docblock.DOCS / "simulator.md",
        "paper",
        f"Run of {time.strftime('%Y-%m-%d')}:\n\n" + "\n".join(table) + "\n\n" + zebra + ".\n",
    )
    print(f"\nwrote {png}, {args.out / 'paper.json'}, and the logs in {args.out}/")
    return 1 if zb["aborted"] else 0


if __name__ == "__main__":
    sys.exit(main())
