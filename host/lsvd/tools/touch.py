"""The touch demonstration (``make touch``, ``python -m lsvd.tools.touch``): the irb2000 draws a
stroke on a simulated table with the z axis force-controlled at 10 N (force.h's hybrid law), and
runs into an unexpected box with the force guard on. Each case is one ``lsvd-sim`` run on the
fast clock (deterministic: the sensor's noise is seeded); the tool reads its CSV log, plots the
contact force and the path error over time (bench/touch/*.png) and measures the goals into
bench/touch/touch.json, whose block of docs/touch.md (``--docs``) it renders.

The arm starts at q0 = (0, 120, -60, 0, 40, 0) degrees, away from the wrist singularity of the
paper's start (q5 = 0, where the local SVD inverse trades orientation and the hybrid law's
replaced z component gets no help from it), 5 mm above the table; the stroke is the line path
from rest along the world's y, v = 50 mm/s sin(t): out 100 mm and back in 2 pi s. The sensor
reads the contact with 0.1 N of noise and its default bias, which the controller tares at its
first reading (``--ft-tare``). The admittance K_f is half the stability bound of the stiffest
surface, 0.5 rate / stiffness_max, the simulator's default (cli.h).
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import ROOT, docblock, need_matplotlib
from .plot import Run, read_log

DOCS = ROOT / "docs" / "touch.md"
OUT = ROOT / "bench" / "touch"
ROBOT = "irb2000"
RATE = 140.0  # Hz, irb2000's default
Q0 = "0,120,-60,0,40,0"
START = (0.0, -0.0173648838, 2.32072401)  # the tool point at Q0, world frame, m
GAP = 0.005  # m: the table below the start
SETPOINT = 10.0  # N, the force the tool applies to the table (along the world's -z)
SPEED = 0.05  # m/s, the stroke's peak speed
OMEGA = 1.0  # rad/s
STIFFNESS_MAX = 1e5  # N/m, the stiffest surface of the demonstration
GAIN = 0.5 * RATE / STIFFNESS_MAX  # K_f, half the stability bound (the simulator's default)
FORCE_MAX = 30.0  # N, the guard's bound in the box case
BOX_K = 1e5  # N/m
MU = 0.3  # the table's default friction (contact.h), which the stroke drags along -y
GOALS = {"force_rms_pct": 5.0, "path_rms_mm": 1.0, "overshoot_pct": 30.0}


@dataclass
class Case:
    """One run: its name, the table's stiffness, the extra objects and options."""

    name: str
    k: float
    seconds: float
    box: bool = False
    extra: list[str] = field(default_factory=list)

    def table_z(self) -> float:
        return START[2] - GAP

    def args(self) -> list[str]:
        z = self.table_z()
        a = ["--robot", ROBOT, "--q0-deg", Q0, "--scenario", "line"]
        a += ["--path-velocity", f"0,{SPEED},0", "--path-omega", f"{OMEGA}", "--path-from-rest"]
        a += ["--duration", f"{self.seconds}", "--force-axes", "z", "--force-frame", "world"]
        a += ["--force-setpoint", f"0,0,{-SETPOINT}", "--force-stiffness-max", f"{STIFFNESS_MAX}"]
        a += ["--contact", f"plane:z={z:.8g},k={self.k:g}", "--ft-noise", "0.1,0.005"]
        a += ["--ft-tare"]
        if self.box:
            y = START[1] + SPEED / OMEGA  # mid-stroke, where the path is at full speed
            lo = f"{START[0] - 0.1:.8g},{y:.8g},{z - 0.05:.8g}"
            hi = f"{START[0] + 0.1:.8g},{y + 0.1:.8g},{z + 0.05:.8g}"
            a += ["--contact", f"box:min={lo},max={hi},k={BOX_K:g}", "--force-max", f"{FORCE_MAX}"]
        return a + self.extra


def cases(short: bool = False) -> list[Case]:
    """The demonstration's runs; short: the same runs, cut to what the tests need."""
    s = 1.5 if short else 2 * math.pi
    return [
        Case("table-1e4", 1e4, s),
        Case("table-1e5", 1e5, s),
        Case("box", 1e4, 2.5 if not short else 2.0, box=True),
    ]


def run_case(sim: Path, case: Case, log: Path) -> Run:
    """One lsvd-sim run into log, read back (rows of the stopped arm included)."""
    cmd = [str(sim), "--quiet", "--log", str(log), *case.args()]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {proc.returncode}: {proc.stderr}")
    return read_log(log)


def path_error(run: Run) -> np.ndarray:
    """The tangential (x-y) distance from the stroke's point at each sample, m."""
    yd = START[1] + SPEED * (1.0 - np.cos(OMEGA * run["t"])) / OMEGA
    return np.hypot(run["x"] - START[0], run["y"] - yd)


def settle_time() -> dict[str, float]:
    """Five time constants of the admittance loop, 1 / (K_f k), after the first contact."""
    return {"1e4": 5.0 / (GAIN * 1e4), "1e5": 5.0 / (GAIN * 1e5)}


def measure_table(run: Run, k: float) -> dict[str, float | int | bool]:
    """The steady contact and its onset: the normal force's RMS error against the setpoint and
    the path's RMS error after five time constants; the overshoot; contact lost after it began."""
    t, fz, depth = run["t"], run["cfz"], run["depth"]
    first = int(np.argmax(depth > 0.0))
    settled = t >= t[first] + 5.0 / (GAIN * k)
    err = fz[settled] - SETPOINT
    force_rms = float(np.sqrt(np.mean(err**2)))
    path_rms = float(np.sqrt(np.mean(path_error(run)[settled] ** 2)))
    peak = float(fz[first:].max())
    lost = int((depth[first:] == 0.0).sum())
    out: dict[str, float | int | bool] = {
        "k": k,
        "contact_t": float(t[first]),
        "settled_from_t": float(t[settled][0]),
        "force_rms_n": force_rms,
        "force_rms_pct": 100.0 * force_rms / SETPOINT,
        "force_mean_n": float(fz[settled].mean()),
        "path_rms_mm": 1e3 * path_rms,
        "path_max_mm": 1e3 * float(path_error(run)[settled].max()),
        "peak_n": peak,
        "overshoot_pct": 100.0 * max(0.0, peak - SETPOINT) / SETPOINT,
        "contact_lost_samples": lost,
    }
    out["force_ok"] = out["force_rms_pct"] <= GOALS["force_rms_pct"]
    out["path_ok"] = out["path_rms_mm"] <= GOALS["path_rms_mm"]
    out["onset_ok"] = out["overshoot_pct"] <= GOALS["overshoot_pct"] and lost == 0
    return out


def box_damping() -> float:
    """The box's default normal damping, 2 sqrt(k 1 kg) (docs/simulator.md), N s/m."""
    return 2.0 * math.sqrt(BOX_K * 1.0)


def measure_box(run: Run) -> dict[str, float | int]:
    """The box at full speed: the first cycle at FORCE_LIMIT, the cycles from it to the arm at
    rest (its speed below 1% of the speed at the trip) and the distance it moved meanwhile; the
    force there against k d + c v + mu N (the box's spring and damper at the trip's depth and
    speed, and the table's friction on the stroke, along the same -y);
    the cycles after the trip that are not FORCE_LIMIT (the fault latches, controller.h: none
    runs the path again); the peak force; the depth at the end and its static force k d
    against the force read there."""
    status, t = run["status"], run["t"]
    p = np.stack([run["x"], run["y"], run["z"]], axis=1)
    speed = np.zeros(len(t))
    speed[1:] = np.linalg.norm(np.diff(p, axis=0), axis=1) * RATE
    trip = int(np.argmax(status == 12))  # LSVD_CTRL_ERR_FORCE_LIMIT
    if status[trip] != 12:
        raise RuntimeError("the guard did not trip")
    v0 = float(speed[trip])
    rest = trip + int(np.argmax(speed[trip:] < 0.01 * v0))
    y_face = START[1] + SPEED / OMEGA
    depth = p[:, 1] - y_face
    push = -run["cfy"]  # the box's -y face pushes the tool back along -y
    return {
        "force_max_n": FORCE_MAX,
        "trip_t": float(t[trip]),
        "force_before_trip_n": float(push[trip - 1]),
        "force_at_trip_n": float(push[trip]),
        "speed_at_trip_mm_s": 1e3 * v0,
        "depth_at_trip_mm": 1e3 * float(depth[trip]),
        "predicted_at_trip_n": BOX_K * float(depth[trip])
        + box_damping() * v0
        + MU * float(run["cfz"][trip]),
        "cycles_to_rest": rest - trip,
        "stopping_distance_mm": 1e3 * float(p[rest, 1] - p[trip, 1]),
        "resumed_cycles": int((status[trip:] == 0).sum()),
        "peak_n": float(push.max()),
        "peak_t": float(t[int(np.argmax(push))]),
        "final_depth_mm": 1e3 * float(depth[-1]),
        "final_n": float(push[-1]),
        "predicted_final_n": BOX_K * float(depth[-1]),
    }


def plot_case(run: Run, name: str, out: Path) -> Path:
    """The contact force's normal (and, for the box, its y) component and the path error over
    time, one PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_f, ax_e) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    ax_f.plot(run["t"], run["cfz"], label="normal force F_z (table)")
    if "box" in name:
        ax_f.plot(run["t"], -run["cfy"], label="box force -F_y")
        ax_f.axhline(FORCE_MAX, ls=":", color="r", label=f"guard {FORCE_MAX:g} N")
    ax_f.axhline(SETPOINT, ls="--", color="k", lw=0.8, label=f"setpoint {SETPOINT:g} N")
    ax_f.set_ylabel("contact force, N")
    ax_f.legend(loc="upper right")
    ax_f.set_title(f"{ROBOT}: {name}")
    ax_e.plot(run["t"], 1e3 * path_error(run), label="tangential path error")
    ax_e.plot(run["t"], 1e3 * run["depth"], label="depth into the surface")
    ax_e.set_ylabel("mm")
    ax_e.set_xlabel("t, s")
    ax_e.legend(loc="upper right")
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out


def measure(sim: Path, out: Path | None, short: bool = False) -> dict:
    """Every case run, measured and (out not None) plotted into out."""
    data: dict = {
        "robot": ROBOT,
        "q0_deg": Q0,
        "rate_hz": RATE,
        "setpoint_n": SETPOINT,
        "gain": GAIN,
        "stiffness_max": STIFFNESS_MAX,
        "goals": GOALS,
        "cases": {},
    }
    with tempfile.TemporaryDirectory() as tmp:
        for case in cases(short):
            run = run_case(sim, case, Path(tmp) / f"{case.name}.csv")
            m = measure_box(run) if case.box else measure_table(run, case.k)
            m["command"] = "build/lsvd-sim " + " ".join(case.args())
            data["cases"][case.name] = m
            if out is not None:
                plot_case(run, case.name, out / f"{case.name}.png")
    return data


def _yes(ok: object) -> str:
    return "met" if ok else "**not met**"


def render(data: dict) -> str:
    """The docs block of the measured goals."""
    c = data["cases"]
    lines = [
        f"irb2000 at {data['rate_hz']:g} Hz, setpoint {data['setpoint_n']:g} N, "
        f"K_f = {data['gain']:.3g} m/(N s) (half of rate / {data['stiffness_max']:g} N/m), "
        "0.1 N sensor noise.",
        "",
        "| surface | force RMS error | path RMS error | overshoot | contact lost |",
        "|---|---|---|---|---|",
    ]
    for name in ("table-1e4", "table-1e5"):
        m = c[name]
        lines.append(
            f"| {m['k']:.0e} N/m | {m['force_rms_n']:.3f} N = {m['force_rms_pct']:.2f}% "
            f"({_yes(m['force_ok'])}) | {m['path_rms_mm']:.4f} mm ({_yes(m['path_ok'])}) | "
            f"{m['overshoot_pct']:.1f}% (peak {m['peak_n']:.2f} N) | "
            f"{m['contact_lost_samples']} samples ({_yes(m['onset_ok'])}) |"
        )
    b = c["box"]
    lines += [
        "",
        f"Box (k = {BOX_K:g} N/m, c = {box_damping():.0f} N s/m) at "
        f"{b['speed_at_trip_mm_s']:.1f} mm/s, guard {b['force_max_n']:g} N: FORCE_LIMIT at "
        f"t = {b['trip_t']:.4f} s, the first cycle above ({b['force_before_trip_n']:.2f} N "
        f"before), {b['force_at_trip_n']:.2f} N at {b['depth_at_trip_mm']:.3f} mm in against "
        f"k d + c v + mu N = {b['predicted_at_trip_n']:.2f} N; at rest "
        f"{b['cycles_to_rest']} cycle(s) later after "
        f"{b['stopping_distance_mm']:.3f} mm. The fault latches: "
        f"{b['resumed_cycles']} cycle(s) after it run the path again, the peak is "
        f"{b['peak_n']:.2f} N at t = {b['peak_t']:.4f} s, and the arm rests "
        f"{b['final_depth_mm']:.3f} mm in, reading {b['final_n']:.2f} N against k d = "
        f"{b['predicted_final_n']:.2f} N.",
    ]
    return "\n".join(lines) + "\n"


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="lsvd-touch", description=__doc__.split("\n\n")[0])
    p.add_argument("--sim", type=Path, default=ROOT / "build" / "lsvd-sim", help="lsvd-sim")
    p.add_argument("--out", type=Path, default=OUT, help="where touch.json and the PNGs go")
    p.add_argument("--docs", action="store_true", help="write docs/touch.md's block")
    p.add_argument("--short", action="store_true", help="the short runs (tests), no plots")
    return p


def main(argv: list[str] | None = None) -> int:
    """Run, measure, plot, write touch.json (and the docs block). 0, or 1 when a run failed."""
    args = _parser().parse_args(argv)
    if not args.short:
        need_matplotlib("lsvd-touch")
    try:
        data = measure(args.sim, None if args.short else args.out, args.short)
    except RuntimeError as e:
        print(f"lsvd-touch: {e}", file=sys.stderr)
        return 1
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "touch.json").write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
    text = render(data)
    print(text, end="")
    if args.docs and not docblock.replace(DOCS, "touch", text):
        print(f"lsvd-touch: {DOCS}: no block 'touch'", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
