"""Report of the firmware on the emulated Cortex-M4F (``make m4-test``): reads the output of
build/m4/lsvd-m4.elf under QEMU, compares its joint trajectories with the host's float build of
the same sources (the cffi module), converts the SysTick measurements into instructions, and
writes build/m4/report.json. Exits 1 when a trajectory differs from the host's by more than
TRAJECTORY_BOUND_RAD or the program did not finish.

Usage: python -m lsvd.tools.m4 BUILD_DIR [--docs] (BUILD_DIR: the directory with output.txt)
"""

from __future__ import annotations

import json
import struct
import sys
import time
from pathlib import Path

import numpy as np

from . import results
from .revision import describe, firmware_revision

# The two builds compile the same C with the same single precision, in ISO C mode (GCC contracts
# no a*b + c into an FMA there) and with the firmware's own sine and cosine, so today they agree
# bit for bit. A compiler or C library that rounds differently would differ by a rounding, a few
# units in the last place of a float (1e-7 rad); the closed
# loop corrects them instead of letting them grow, except that near a singularity the clamped
# inverse multiplies a rounding by up to 1/eps = 25 for a cycle. The bound, 1e-4 rad, is a
# thousand ulps: a quarter of the joint command's wire resolution times 400, and a hundredth of
# the 1-degree step of the Zebra-0; a real divergence (another branch of the algorithm taken)
# shows as a difference of 1e-2 rad or more.
#
# One place is a bifurcation, not a rounding: the Zebra-0 path leaves the workspace, and the arm
# stays stretched at the exact elbow singularity (q3 = 0 to within 1e-7 rad) for hundreds of
# cycles. Which way it folds back depends on the sign of a rounding there, so the two builds may
# fold differently (both are valid) and differ by tenths of a radian for a while. There the
# bound applies up to the first cycle at the singularity (|q3| < ELBOW_SINGULAR_RAD) and to the
# end of the run, where both builds are back on the path at the same pose.
TRAJECTORY_BOUND_RAD = 1e-4
ELBOW_SINGULAR_RAD = 1e-3
CPI = 1.25  # cycles per instruction assumed for a Cortex-M4F running this code (see docs)
CLOCK_HZ = 168e6
BUDGET_US = 1500.0
GOAL_INSTRUCTIONS = 5000


def parse(text: str) -> dict:
    out: dict = {"trajectories": {}, "ticks": {}, "stack": {}, "done": False}
    for line in text.splitlines():
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "Q":
            q = [struct.unpack("<f", bytes.fromhex(h)[::-1])[0] for h in parts[3:9]]
            out["trajectories"].setdefault(parts[1], []).append(q)
        elif parts[0] == "T":
            out["ticks"][parts[1]] = {
                "n": int(parts[2]),
                "median": int(parts[3]),
                "max": int(parts[4]),
            }
        elif parts[0] == "CAL":
            out["calibration"] = (int(parts[1]), int(parts[2]))
        elif parts[0] == "STACK":
            out["stack"][parts[1]] = int(parts[2])
        elif parts[0] == "DONE":
            out["done"] = True
    return out


def host_trajectory(preset: str, calls: int) -> np.ndarray:
    """The same scenario on the host's float build of the firmware (cffi, in-process)."""
    from ..controller import Controller

    c = Controller(preset, precision="float32")
    q = np.array([0.0, 2.0943951, -1.0471976, 0.0, 0.0, 0.0], dtype=np.float32).astype(float)
    out = []
    for _ in range(calls):
        _, q = c.step(q)
        out.append(q.copy())
    return np.array(out)


def report(build: Path) -> dict:
    got = parse((build / "output.txt").read_text())
    ticks, instructions = got["calibration"]
    per_tick = instructions / ticks
    result: dict = {
        "revision": firmware_revision(),
        "date": time.strftime("%Y-%m-%d"),
        "finished": got["done"],
        "counter": "SysTick (processor clock) under QEMU -icount shift=3: each instruction "
        "advances virtual time by 8 ns, SysTick counts 25 MHz of virtual time",
        "instructions_per_tick": per_tick,
        "cpi_assumed": CPI,
        "clock_hz": CLOCK_HZ,
        "trajectory_bound_rad": TRAJECTORY_BOUND_RAD,
        "trajectories": {},
        "instructions": {},
        "stack_bytes": got["stack"],
    }
    for preset, q in got["trajectories"].items():
        q = np.array(q)
        ref = host_trajectory(preset, len(q))
        diff = np.abs(q - ref).max(axis=1)
        singular = np.nonzero(np.abs(ref[:, 2]) < ELBOW_SINGULAR_RAD)[0]
        before = int(singular[0]) if len(singular) else len(q)
        checked = max(float(diff[:before].max()), float(diff[-1]))
        result["trajectories"][preset] = {
            "calls": len(q),
            "largest_difference_rad": float(diff.max()),
            "cycle_of_largest": int(diff.argmax()),
            "first_elbow_singular_cycle": before if before < len(q) else None,
            "largest_difference_before_it_rad": float(diff[:before].max()),
            "final_difference_rad": float(diff[-1]),
            "checked_difference_rad": checked,
            "identical_commands": int((diff == 0).sum()),
        }
    for name, t in got["ticks"].items():
        med = t["median"] * per_tick
        worst = t["max"] * per_tick
        result["instructions"][name] = {
            "calls": t["n"],
            "median_instructions": med,
            "worst_instructions": worst,
            "worst_us_at_168mhz": worst * CPI / CLOCK_HZ * 1e6,
        }
    step = result["instructions"]["irb2000"]
    result["next_path_point_worst_budget_fraction"] = step["worst_us_at_168mhz"] / BUDGET_US
    result["goal_instructions"] = GOAL_INSTRUCTIONS
    result["goal_met"] = step["worst_instructions"] <= GOAL_INSTRUCTIONS
    return result


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    paths = [a for a in args if not a.startswith("--")]
    build = Path(paths[0] if paths else "build/m4")
    r = report(build)
    (build / "report.json").write_text(json.dumps(r, indent=1) + "\n")
    print(describe(r["revision"]))
    print(
        f"{'measured':26s} {'median instr.':>14s} {'worst instr.':>13s} {'worst us @168MHz':>17s}"
    )
    for name, v in r["instructions"].items():
        print(
            f"{name:26s} {v['median_instructions']:14.0f} {v['worst_instructions']:13.0f} "
            f"{v['worst_us_at_168mhz']:17.1f}"
        )
    for preset, t in r["trajectories"].items():
        where = (
            f", at the elbow singularity from cycle {t['first_elbow_singular_cycle']}: "
            f"{t['largest_difference_before_it_rad']:.3g} rad before it, "
            f"{t['final_difference_rad']:.3g} rad at the end"
            if t["first_elbow_singular_cycle"] is not None
            else ""
        )
        print(
            f"trajectory {preset}: {t['calls']} calls, largest difference from the host's float "
            f"build {t['largest_difference_rad']:.3g} rad{where} (bound "
            f"{TRAJECTORY_BOUND_RAD:g})"
        )
    print("stack (bytes): " + ", ".join(f"{k} {v}" for k, v in r["stack_bytes"].items()))
    failed = [
        p
        for p, t in r["trajectories"].items()
        if t["checked_difference_rad"] > TRAJECTORY_BOUND_RAD
    ]
    if not r["finished"] or failed or len(r["trajectories"]) != 2:
        print(
            f"m4-test: FAILED (finished: {r['finished']}, off the bound: {failed})", file=sys.stderr
        )
        return 1
    if "--docs" in args:
        missing = results.record("m4", r)
        print(
            f"wrote {results.FILES['m4']} and its blocks of docs/platforms.md and README.md"
            + (f" (not found: {', '.join(missing)})" if missing else "")
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
