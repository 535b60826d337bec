"""Plots of simulator and host logs in the style of the paper's Fig. 5."""

from __future__ import annotations

import csv
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

Run = dict[str, npt.NDArray[np.float64]]


def read_log(path: str | Path) -> Run:
    """A CSV log of lsvd-sim or lsvd-host as columns of floats (rows of status < 0 dropped).

    Returns a dict from column name to a float64 array ``(M,)`` of the M rows kept, in the log's
    units (t in s, angles in rad, qd1..qd6 in rad/s, pos_err in m). A log without a ``status``
    column keeps every row. Raises ValueError when no row is left or a value is not a number
    (TypeError for a short row), OSError when the file cannot be read.
    """
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        rows = [r for r in reader if int(float(r.get("status", "0"))) >= 0]
    if not rows:
        raise ValueError(f"{path}: no controller cycles in the log")
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def _save(fig: Any, axes: Iterable[Any], out: str | Path) -> Path:
    """The figure with a grid on each of ``axes``, laid out and written to ``out`` (its
    directory made), closed; the path."""
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path


def plot_runs(runs: Sequence[tuple[str, Run]], out: str | Path, title: str = "") -> Path:
    """Joint velocities (solid for the first run, dashed for the second), tracking-error norms and
    the singular regions over time, one PNG.

    ``runs`` is a non-empty sequence of ``(name, run)`` with ``run`` as ``read_log`` gives it
    (columns t, qd1..qd6, pos_err, ori_err and regions); runs after the second are dotted, then
    dash-dotted, then the styles repeat. The errors are drawn in mm and mrad (1e3 times the
    logged values). ``out`` is the PNG's path (its folder is created); ``title`` replaces the
    default title of the top panel. Returns ``out`` as a Path. Raises IndexError for no runs and
    KeyError for a missing column.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    styles = ["-", "--", ":", "-."]
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, axes = plt.subplots(
        3, 1, figsize=(9, 9), sharex=True, gridspec_kw={"height_ratios": [3, 2, 1.2]}
    )
    ax_q, ax_e, ax_r = axes
    for n, (name, run) in enumerate(runs):
        ls = styles[n % len(styles)]
        for j in range(6):
            ax_q.plot(
                run["t"],
                run[f"qd{j + 1}"],
                ls,
                color=colours[j],
                lw=1.2,
                label=f"q{j + 1}" if n == 0 else None,
            )
        ax_e.plot(run["t"], 1e3 * run["pos_err"], ls, color="k", lw=1.2, label=f"|e_p| {name}")
        label = f"|e_o| (mrad) {name}"
        ax_e.plot(run["t"], 1e3 * run["ori_err"], ls, color="tab:red", lw=1.0, label=label)
        regions = run["regions"].astype(int)
        for b, colour in enumerate(("tab:blue", "tab:orange", "tab:green")):
            row = np.where((regions >> b) & 1, float(3 * n + b), np.nan)
            ax_r.plot(run["t"], row, ls, color=colour, lw=4)
    ax_q.set_ylabel("joint velocity (rad/s)")
    ax_q.legend(ncol=6, fontsize=8, loc="upper right")
    first = runs[0][0]
    second = runs[1][0] if len(runs) > 1 else ""
    ax_q.set_title(
        title or f"joint velocities: solid {first}" + (f", dashed {second}" if second else "")
    )
    ax_e.set_ylabel("|e_p| (mm), |e_o| (mrad)")
    ax_e.legend(fontsize=8, loc="upper right")
    ticks = [3 * n + b for n in range(len(runs)) for b in range(3)]
    labels = [f"{name} {r}" for name, _ in runs for r in ("shoulder", "elbow", "wrist")]
    ax_r.set_yticks(ticks, labels, fontsize=8)
    ax_r.set_ylim(-0.7, 3 * len(runs) - 0.3)
    ax_r.set_title("singular regions (bar: inside)", fontsize=9)
    ax_r.set_xlabel("t (s)")
    return _save(fig, axes, out)


def plot_contact(run: Run, out: str | Path, title: str = "") -> Path:
    """The contact of a simulator run over time, one PNG: the contact force on the tool point in
    the world (cfx, cfy, cfz and its norm, N), the force sensor's reading as current_force got it
    (fx, fy, fz in N; tx, ty, tz in N m, the sensor's frame) and the penetration depth (mm).

    ``run`` is a log as ``read_log`` gives it (lsvd-sim's columns t, cfx..cfz, fx..tz, depth; a
    NaN reading, the sensor's ``nan`` fault, leaves a gap). ``out`` is the PNG's path (its
    folder is created); ``title`` replaces the default title. Returns ``out`` as a Path. Raises
    KeyError for a missing column.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = run["t"]
    fig, (ax_c, ax_f, ax_t, ax_d) = plt.subplots(
        4, 1, figsize=(9, 9), sharex=True, gridspec_kw={"height_ratios": [3, 3, 2, 1.2]}
    )
    for axis, colour in zip("xyz", ("tab:red", "tab:green", "tab:blue"), strict=True):
        ax_c.plot(t, run[f"cf{axis}"], color=colour, lw=1.2, label=f"F{axis}")
        ax_f.plot(t, run[f"f{axis}"], color=colour, lw=1.0, label=f"f{axis}")
        ax_t.plot(t, run[f"t{axis}"], color=colour, lw=1.0, label=f"tau{axis}")
    norm = np.sqrt(run["cfx"] ** 2 + run["cfy"] ** 2 + run["cfz"] ** 2)
    ax_c.plot(t, norm, "k--", lw=1.0, label="|F|")
    ax_c.set_ylabel("contact force, world (N)")
    ax_c.set_title(title or "contact force on the tool point and the force sensor's reading")
    ax_f.set_ylabel("sensor force (N)")
    ax_t.set_ylabel("sensor torque (N m)")
    ax_d.plot(t, 1e3 * run["depth"], color="k", lw=1.2)
    ax_d.set_ylabel("depth (mm)")
    ax_d.set_xlabel("t (s)")
    for ax in (ax_c, ax_f, ax_t):
        ax.legend(ncol=4, fontsize=8, loc="upper right")
    return _save(fig, (ax_c, ax_f, ax_t, ax_d), out)
