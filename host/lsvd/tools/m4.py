"""Report of the firmware on the emulated Cortex-M4F (``make m4-test``): reads the output of
build/m4/lsvd-m4.elf under QEMU, compares its joint trajectories with the host's float build of
the same sources (the cffi module), converts the SysTick measurements into instructions, and
writes build/m4/report.json. Exits 1 when a trajectory differs from the host's by more than
TRAJECTORY_BOUND_RAD, the program did not finish or refused a robot, or a scenario is missing,
unknown or started elsewhere than its reference (``failures``).

The program runs, besides the paper's and the Zebra-0's scenarios, the paper's with the force
settings on (FORCE_LABEL: FORCE, the readings of force_reading; the hybrid law in contact, which
the host's reference checks: ``failures``), the closest preset's
(lsvd.tools.arm.CLOSEST, the kr5: its default path, the paper's line, from its home) and each
imported arm compiled into it (build/arm/arms.h, lsvd.tools.arm) on the paper's path from the
arm's home; each arm's robot file is given with --arm, for the host's reference and for the
comparison of its instructions per call with the closest preset's (a benchmark: reported, not a
condition of the exit status).

Usage: python -m lsvd.tools.m4 BUILD_DIR [--arm ROBOT_FILE]... [--docs] (BUILD_DIR: the directory
with output.txt)
"""

from __future__ import annotations

import json
import struct
import sys
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from ..controller import Force
from ..robot import Robot
from . import arm, results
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
ARM_RATIO_GOAL = 0.1  # an imported arm's instructions per call within 10% of the closest preset's
PAPER_Q0 = (0.0, 2.0943951, -1.0471976, 0.0, 0.0, 0.0)  # main.c's paper_q0, rad

# main.c's run_force: the paper's scenario with the force settings on, every value exact in binary
# (the binding converts the doubles to the same floats), no filter (its exp at init is the C
# library's, newlib's on the M4 and glibc's here); gain 2^-11: gain 1e5 / 140 < 1 (force.h)
FORCE_LABEL = "irb2000-force"
FORCE = Force(
    tool_mass=1.0,
    tool_com=(0.0, 0.0, -0.0625),
    filter_hz=0.0,
    force_max=64.0,
    torque_max=8.0,
    rate_max=4096.0,
    saturation_force=512.0,
    saturation_torque=32.0,
    step_max=256.0,
    frozen_cycles=5,
    select=4,
    frame="world",
    setpoint=(0.0, 0.0, -10.0),
    gain=0.00048828125,
    stiffness_max=1e5,
    approach_speed=0.0078125,
    contact_force=2.0,
    release_force=1.0,
    release_cycles=3,
)


def _floats(words: list[str]) -> list[float]:
    """Floats from the hexadecimal of their bits (main.c's print_bits)."""
    return [struct.unpack("<f", bytes.fromhex(h)[::-1])[0] for h in words]


def parse(text: str) -> dict:
    out: dict = {
        "trajectories": {},
        "start": {},
        "ticks": {},
        "stack": {},
        "errors": [],
        "done": False,
    }
    for line in text.splitlines():
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "Q":
            out["trajectories"].setdefault(parts[1], []).append(_floats(parts[3:9]))
        elif parts[0] == "START":
            out["start"][parts[1]] = _floats(parts[2:8])
        elif parts[0] == "ERROR":
            out["errors"].append(parts[1])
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


def force_reading(k: int) -> np.ndarray:
    """main.c's force_reading: the force sensor's wrench at call k (N, N m, sensor frame), each
    value a multiple of a power of two (the same float in both builds), six new values at every
    call, |f| near 10 N."""
    return np.array([0.25 * (k % 3), 0.0, 10.0 + 0.125 * (k % 8), 0.0, 0.0078125 * (k % 5), 0.0])


def host_run(
    robot: str | Robot,
    calls: int,
    start: list[float] | tuple[float, ...] = PAPER_Q0,
    force: Force | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The same scenario on the host's float build of the firmware (cffi, in-process): the
    robot's default scenario (the Zebra-0's for the zebra0, the paper's otherwise) from
    ``start`` (rad, m; rounded to float), with the force settings ``force`` and the readings of
    force_reading (None: none, and a zero reading). The commands ``(calls, 6)``, each call's
    return code and whether the hybrid law was in contact."""
    from ..controller import Controller

    c = Controller(robot, precision="float32", force=force)
    q = np.array(start, dtype=np.float32).astype(float)
    out, codes, contact = [], [], []
    for k in range(calls):
        rc, q = c.step(q, None if force is None else force_reading(k))
        out.append(q.copy())
        codes.append(rc)
        contact.append(c.force[1])
    return np.array(out), np.array(codes), np.array(contact)


def host_trajectory(
    robot: str | Robot,
    calls: int,
    start: list[float] | tuple[float, ...] = PAPER_Q0,
    force: Force | None = None,
) -> np.ndarray:
    """The commands of host_run."""
    return host_run(robot, calls, start, force)[0]


def _trajectory(q: np.ndarray, ref: np.ndarray) -> dict:
    """A trajectory against the host's: where they differ, and what the check reads (up to the
    first cycle at the elbow singularity, and the last)."""
    diff = np.abs(q - ref).max(axis=1)
    singular = np.nonzero(np.abs(ref[:, 2]) < ELBOW_SINGULAR_RAD)[0]
    before = int(singular[0]) if len(singular) else len(q)
    return {
        "calls": len(q),
        "largest_difference_rad": float(diff.max()),
        "cycle_of_largest": int(diff.argmax()),
        "first_elbow_singular_cycle": before if before < len(q) else None,
        "largest_difference_before_it_rad": float(diff[:before].max()),
        "final_difference_rad": float(diff[-1]),
        "checked_difference_rad": max(float(diff[:before].max()), float(diff[-1])),
        "identical_commands": int((diff == 0).sum()),
    }


def _reference(
    label: str, arms: dict[str, Path], start: list[float] | None
) -> tuple[str | Robot | None, tuple[float, ...] | None, Force | None]:
    """The host's robot of a scenario, where it starts and its force settings: a preset's, from
    the paper's start (irb2000, zebra0, and irb2000 with FORCE) or from where the program says it
    started (the closest preset's home); an arm's, from its robot file's home (None: a scenario
    the report does not know)."""
    paper = tuple(float(x) for x in np.array(PAPER_Q0, dtype=np.float32))
    if label in arms:
        home = np.array(arm.values(arms[label])[1]["home"], dtype=np.float32)
        return arm.reference_robot(arms[label]), tuple(float(x) for x in home), None
    if label in ("irb2000", "zebra0"):
        return label, paper, None
    if label == FORCE_LABEL:
        return "irb2000", paper, FORCE
    if label == arm.CLOSEST and start is not None:
        return label, tuple(start), None
    return None, None, None


def _force_entry(force: Force, codes: np.ndarray, contact: np.ndarray) -> dict:
    """The force scenario's settings and what its host reference did with them (the same run
    as the M4F's when their commands agree): the calls, those that faulted, those in contact."""
    return {
        "label": FORCE_LABEL,
        "settings": asdict(force),
        "reading": "f = (0.25 (k mod 3), 0, 10 + 0.125 (k mod 8)) N, "
        "tau = (0, 0.0078125 (k mod 5), 0) N m at call k, sensor frame",
        "calls": len(codes),
        "fault_calls": int((codes != 0).sum()),
        "contact_calls": int(contact.sum()),
    }


def _arm_entry(label: str, path: Path, instructions: dict) -> dict:
    """An imported arm's instructions per call beside the closest preset's, and their ratios."""
    from .. import kernel

    mine, near = instructions[label], instructions[arm.CLOSEST]
    geometry = kernel.geometry(arm.reference_robot(path), "float32")
    ratio = {k: mine[f"{k}_instructions"] / near[f"{k}_instructions"] for k in ("median", "worst")}
    return {
        "file": str(path),
        "name": arm.values(path)[0].name,
        "mounted": bool(geometry["mounted"]),
        "structured": bool(geometry["structured"]),
        "closest": arm.CLOSEST,
        "closest_why": arm.CLOSEST_WHY,
        "median_instructions": mine["median_instructions"],
        "worst_instructions": mine["worst_instructions"],
        "closest_median_instructions": near["median_instructions"],
        "closest_worst_instructions": near["worst_instructions"],
        "median_ratio": ratio["median"],
        "worst_ratio": ratio["worst"],
        "within_goal": all(abs(r - 1.0) <= ARM_RATIO_GOAL for r in ratio.values()),
    }


def report(build: Path, arms: dict[str, Path] | None = None) -> dict:
    """The report of BUILD_DIR/output.txt; ``arms`` maps each imported arm's label (its robot
    file's stem) to the file."""
    arms = arms or {}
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
        "refused": got["errors"],
        "unknown_scenarios": [],
        "wrong_starts": [],
    }
    for label, q in got["trajectories"].items():
        robot, start, force = _reference(label, arms, got["start"].get(label))
        if robot is None:
            result["unknown_scenarios"].append(label)
            continue
        if label in got["start"] and tuple(got["start"][label]) != start:
            result["wrong_starts"].append(label)  # the program's data are not the file's
        ref, codes, contact = host_run(robot, len(q), start, force)
        result["trajectories"][label] = _trajectory(np.array(q), ref)
        if force is not None:
            result["force"] = _force_entry(force, codes, contact)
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
    result["arm_ratio_goal"] = ARM_RATIO_GOAL
    result["arms"] = {
        label: _arm_entry(label, path, result["instructions"])
        for label, path in arms.items()
        if label in result["instructions"] and arm.CLOSEST in result["instructions"]
    }
    return result


def failures(r: dict, arms: dict[str, Path]) -> list[str]:
    """Why a report fails (empty: it passes): the program did not finish or refused a robot, a
    scenario is missing, unknown or started elsewhere than its reference, a trajectory is off
    the bound, or the force scenario faulted or left contact (its cycle is then not the
    force-controlled one it reports)."""
    expected = {"irb2000", FORCE_LABEL, "zebra0", arm.CLOSEST, *arms}
    out = [] if r["finished"] else ["the program did not finish"]
    f = r.get("force")
    if f is not None and (f["fault_calls"] or f["contact_calls"] != f["calls"]):
        out.append(
            f"{FORCE_LABEL}: {f['fault_calls']} calls faulted, {f['contact_calls']} of "
            f"{f['calls']} in contact"
        )
    out += [f"refused: {label}" for label in r["refused"]]
    out += [f"no scenario {label}" for label in sorted(expected - set(r["trajectories"]))]
    out += [f"unknown scenario {label}" for label in r["unknown_scenarios"]]
    out += [f"{label} started away from its reference's start" for label in r["wrong_starts"]]
    out += [
        f"{label} off the bound"
        for label, t in r["trajectories"].items()
        if t["checked_difference_rad"] > TRAJECTORY_BOUND_RAD
    ]
    return out


def _print(r: dict) -> None:
    print(describe(r["revision"]))
    print(
        f"{'measured':26s} {'median instr.':>14s} {'worst instr.':>13s} {'worst us @168MHz':>17s}"
    )
    for name, v in r["instructions"].items():
        print(
            f"{name:26s} {v['median_instructions']:14.0f} {v['worst_instructions']:13.0f} "
            f"{v['worst_us_at_168mhz']:17.1f}"
        )
    for label, t in r["trajectories"].items():
        where = (
            f", at the elbow singularity from cycle {t['first_elbow_singular_cycle']}: "
            f"{t['largest_difference_before_it_rad']:.3g} rad before it, "
            f"{t['final_difference_rad']:.3g} rad at the end"
            if t["first_elbow_singular_cycle"] is not None
            else ""
        )
        print(
            f"trajectory {label}: {t['calls']} calls, largest difference from the host's float "
            f"build {t['largest_difference_rad']:.3g} rad{where} (bound "
            f"{TRAJECTORY_BOUND_RAD:g})"
        )
    for label, a in r["arms"].items():
        print(
            f"arm {label} against {a['closest']}: median {a['median_instructions']:.0f} / "
            f"{a['closest_median_instructions']:.0f} = {a['median_ratio']:.3f}, worst "
            f"{a['worst_instructions']:.0f} / {a['closest_worst_instructions']:.0f} = "
            f"{a['worst_ratio']:.3f} ({'within' if a['within_goal'] else 'outside'} "
            f"{100 * r['arm_ratio_goal']:.0f}%; mounted: {a['mounted']})"
        )
    f = r.get("force")
    if f is not None:
        print(
            f"force scenario {f['label']}: {f['contact_calls']} of {f['calls']} calls in contact, "
            f"{f['fault_calls']} faulted (host's reference)"
        )
    print("stack (bytes): " + ", ".join(f"{k} {v}" for k, v in r["stack_bytes"].items()))


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else list(argv)
    arms: dict[str, Path] = {}
    paths = []
    k = 0
    while k < len(args):
        if args[k] == "--arm" and k + 1 < len(args):
            arms[arm.label(args[k + 1])] = Path(args[k + 1])
            k += 1
        elif not args[k].startswith("--"):
            paths.append(args[k])
        k += 1
    build = Path(paths[0] if paths else "build/m4")
    r = report(build, arms)
    (build / "report.json").write_text(json.dumps(r, indent=1) + "\n")
    _print(r)
    failed = failures(r, arms)
    if failed:
        print(f"m4-test: FAILED: {'; '.join(failed)}", file=sys.stderr)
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
