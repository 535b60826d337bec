"""``make flops``: runs ``build/lsvd-flops`` (firmware/tools/flops.cpp) and writes what it counted
into the docs: the flop table, the whole control cycle, its phases, its exact cycles and the flops
of each call in docs/algorithm.md, and the headline figures of README.md, each between the markers
of host/lsvd/tools/docblock.py. Every figure of those blocks is rendered from the JSON object the
tool prints as its last line, so tests/test_flops.py can render them again from a fresh run and
compare.

Each ``--arm ROBOT_FILE`` (``make flops`` gives the imported KUKA KR 16-2s of build/arm/,
lsvd.tools.arm) is passed to the tool as lsvd.tools.arm's text and counted beside the presets: its
block compares it with the closest preset (lsvd.tools.arm.CLOSEST).

Usage: python -m lsvd.tools.flops [--exe build/lsvd-flops] [--arm ROBOT_FILE]... [--docs]
[-- TOOL ARGS]. The exit status is the tool's (3 while a whole cycle is above its goal), after the
docs are written.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from . import ROOT, arm, docblock

ALGORITHM = docblock.DOCS / "algorithm.md"
README = docblock.DOCS.parent / "README.md"
PHASES = (
    "reading",
    "kinematics",
    "force",
    "target",
    "tracking",
    "shaping",
    "inverse",
    "joints",
    "twist",
    "motion",
)
DASH = "\u2013"  # an en dash, between the ends of a range
CALL_LABELS = {
    "lsvd_pose_twist_given_angular": "`lsvd_pose_twist_given`, the angular block given",
    "lsvd_pose_twist_given_wrist_centre": "`lsvd_pose_twist_given`, the wrist centre's given",
}
# the blocks of docs/algorithm.md, in the order they appear there
BLOCKS = (
    "flops-branches",
    "flops-beside",
    "flops-calls",
    "flops-cycle",
    "flops-clik2",
    "flops-arm",
    "flops-phases",
    "flops-split",
    "flops-lean",
)


def arm_arguments(arms: Sequence[str | Path], directory: Path) -> list[str]:
    """lsvd-flops' --arm arguments for these robot files, their texts written into
    ``directory`` (lsvd.tools.arm.data)."""
    out = []
    for path in arms:
        text = directory / f"{arm.label(path)}.txt"
        text.write_text(arm.data(path))
        out += ["--arm", str(text)]
    return out


def run(
    exe: Path, args: list[str] | None = None, arms: Sequence[str | Path] = ()
) -> tuple[int, str, dict[str, Any] | None]:
    """Run lsvd-flops, with each robot file of ``arms`` as an imported arm (--arm, its text
    written to a temporary directory); its exit status, its output, and the JSON of its last
    line (None when there is none, as after a bad argument)."""
    with tempfile.TemporaryDirectory(prefix="lsvd-flops-") as tmp:
        given = arm_arguments(arms, Path(tmp))
        proc = subprocess.run(
            [str(exe), *given, *(args or [])], capture_output=True, text=True, check=False
        )
    result = None
    lines = proc.stdout.strip().splitlines()
    if lines and lines[-1].startswith("{"):
        result = json.loads(lines[-1])
    return proc.returncode, proc.stdout + proc.stderr, result


def presets(result: dict[str, Any]) -> list[str]:
    """The presets in the tool's order."""
    return list(dict.fromkeys(b["robot"] for b in result["branches"]))


def _n(x: float) -> str:
    """An integer for prose, with thousands separators."""
    return f"{round(x):,}"


def _span(values: list[int]) -> str:
    lo, hi = min(values), max(values)
    return _n(lo) if lo == hi else f"{_n(lo)} to {_n(hi)}"


def _names(names: list[str]) -> str:
    if not names:
        return "none"
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


def _on(some: list[str], every: list[str]) -> str:
    """Which presets, in prose: every preset, no preset, or their names."""
    if some == every:
        return "every preset"
    return "the " + _names(some) if some else "no preset"


def _table(header: list[str], rows: list[list[str]]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(out) + "\n"


def _branch_rows(result: dict[str, Any], robot: str) -> list[dict[str, Any]]:
    return [b for b in result["branches"] if b["robot"] == robot]


def _same_counts(a: list[dict[str, Any]], b: list[dict[str, Any]]) -> bool:
    def key(rows: list[dict[str, Any]]) -> list[tuple[Any, ...]]:
        return [(r["method"], r["regions"], r["c"], r["paper"], r["construction"]) for r in rows]

    return key(a) == key(b)


def branch_table(result: dict[str, Any]) -> str:
    """The flop table: per preset and method, the branch outside every region and the worst
    branch (the first preset: every branch of at most one region too). A preset whose counts
    are an earlier one's, branch for branch, is named instead of repeated."""
    rows: list[list[str]] = []
    shown: list[str] = []
    alike: list[tuple[str, str]] = []
    for robot in presets(result):
        mine = _branch_rows(result, robot)
        twin = next((s for s in shown if _same_counts(mine, _branch_rows(result, s))), None)
        if twin is not None:
            alike.append((robot, twin))
            continue
        first = not shown
        shown.append(robot)
        worst_paper = max(b["paper_total"] for b in mine if b["method"] == "lsvd")
        for method in dict.fromkeys(b["method"] for b in mine):
            branches = [b for b in mine if b["method"] == method]
            top = max(b["total"] for b in branches)
            worst = [b for b in branches if b["total"] == top][-1]
            for b in branches:
                single = b["regions"].count("+") == 0
                is_worst = b is worst
                if not (
                    is_worst
                    or (method == "lsvd" and (b["regions"] == "none" or (first and single)))
                ):
                    continue
                label = b["regions"].replace("+", " + ") + (" (worst)" if is_worst else "")
                total = f"**{b['total']}**" if is_worst else str(b["total"])
                if b["lateral"]:
                    paper = f"{b['paper_total'] - 2} + 2"
                elif not b["paper_given"]:
                    paper = f"{DASH} (≤ {worst_paper})"
                elif is_worst and b["paper_total"] == b["total"]:
                    paper = f"**{b['paper_total']}**"
                else:
                    paper = str(b["paper_total"])
                rows.append([robot, method, label, *(str(c) for c in b["c"]), total, paper])
    text = _table(["robot", "method", "regions", "C1", "C2", "C3", "total", "paper"], rows)
    if alike:
        text += "\n" + "; ".join(f"{a} counts exactly as {b}" for a, b in alike) + ".\n"
    return text


def beside_text(result: dict[str, Any]) -> str:
    """What the paper's rules leave out of the table: v_w and the kinematics."""
    vw = sorted({b["vw"] for b in result["branches"]})
    names = presets(result)
    kin = [result[f"cycle_{r}_kinematics"] for r in names]
    generic = [result["calls"]["lsvd_pose_eval_generic"][r][1] for r in names]
    return (
        f"Beside these, `v_w` costs {_span(vw)} flops and building the factors from the joint "
        f"angles {_span(kin)} (the structured kinematics of `firmware/src/pose.c`, with six sines "
        "and cosines from `lsvd_sincos6`, which the rules do not count; the generic product of "
        f"exponentials, kept as their reference, {_span(generic)}, the arm's levers that the "
        "twist reads included); both are excluded by the paper's rules and shown by `make flops` "
        "as separate columns.\n"
    )


def calls_table(result: dict[str, Any]) -> str:
    """The flops of one call of each function, per preset: the smallest to the largest count
    over the tool's configurations."""
    names = presets(result)
    rows = []
    for function, per in result["calls"].items():
        cells = []
        for r in names:
            lo, hi = per[r]
            cells.append(str(lo) if lo == hi else f"{lo}{DASH}{hi}")
        rows.append([CALL_LABELS.get(function, f"`{function}`"), *cells])
    any_robot = ", ".join(
        f"`{f}` {lo}" if lo == hi else f"`{f}` {lo}{DASH}{hi}"
        for f, (lo, hi) in result["calls_any_robot"].items()
    )
    failed = sum(result["svd6_not_converged"].values())
    n = result["calls_samples"] * len(names)
    return (
        _table(["function", *names], rows)
        + f"\nOn any robot: {any_robot}. `lsvd_svd6` reached its sweep bound in {failed} of "
        f"the {n:,} configurations.\n"
    )


def cycle_block(result: dict[str, Any]) -> str:
    """The whole cycle per method on the paper's scenario, then per preset against its goal."""
    methods = _table(
        ["method (irb2000, paper's scenario)", "cycle, worst", "cycle, mean"],
        [[f"`{m['method']}`", str(m["max"]), f"{m['mean']:.0f}"] for m in result["cycle_methods"]],
    )
    rows = []
    for r in presets(result):
        rows.append(
            [
                r,
                str(result[f"cycle_{r}_max"]),
                f"{result[f'cycle_{r}_mean']:.0f}",
                str(result[f"cycle_{r}_kinematics"]),
                str(result[f"cycle_{r}_generic_max"]),
                str(result[f"cycle_{r}_generic_kinematics"]),
                str(result[f"cycle_{r}_through_joints"]),
                str(result[f"cycle_{r}_goal"]),
            ]
        )
    per_robot = _table(
        [
            "robot",
            "cycle, worst",
            "cycle, mean",
            "kinematics and factors",
            "generic cycle, worst",
            "generic kinematics",
            "worst through the joints phase",
            "goal",
        ],
        rows,
    )
    names = presets(result)
    met = [r for r in names if result[f"cycle_{r}_max"] <= result[f"cycle_{r}_goal"]]
    dearer = [result[f"cycle_{r}_generic_max"] - result[f"cycle_{r}_max"] for r in names]
    kin = [result[f"cycle_{r}_kinematics"] for r in names]
    generic = [result[f"cycle_{r}_generic_kinematics"] for r in names]
    goal = f"The goal is met on {_on(met, names)}" + (
        "." if met == names else ": `make flops` exits with status 3."
    )
    return (
        methods
        + "\n"
        + per_robot
        + "\n"
        + f"The structured kinematics cost {_span(kin)} flops against {_span(generic)} for the "
        f"generic ones, and the worst cycle with the generic ones costs {_span(dearer)} flops "
        f"more. {goal}\n"
    )


def clik2_block(result: dict[str, Any]) -> str:
    """The second-order CLIK's whole cycle beside the first order's, per preset: its default
    path from its home pose, and the lean run's path (joint 5 bent 45 degrees more); and the
    first order's force-controlled cycle on the lean run (force.h: the guard, the gravity
    compensation, the tool's z at 10 N in contact)."""
    names = presets(result)
    rows = []
    for r in names:
        runs = result[f"clik2_{r}"]
        rows.append([r, *(f"{worst} / {mean:.0f}" for worst, mean in runs)])
    table = _table(
        [
            "robot (worst / mean)",
            "first order",
            "second order",
            "first order, joint 5 bent",
            "second order, joint 5 bent",
            "force-controlled z, joint 5 bent",
        ],
        rows,
    )
    extra = [result[f"clik2_{r}"][1][1] - result[f"clik2_{r}"][0][1] for r in names]
    force = [result[f"clik2_{r}"][4][1] - result[f"clik2_{r}"][2][1] for r in names]
    jdot = [result["calls"]["lsvd_pose_jdot_qdot"][r][1] for r in names]
    return (
        table
        + "\n"
        + f"The second order costs {_span([round(x) for x in extra])} flops more a cycle on "
        f"average on the default paths: `lsvd_pose_jdot_qdot` ({_span(jdot)}), the twist of "
        "the previous rates (`lsvd_pose_twist`) and the law of eq. (19). The force-controlled "
        f"cycle costs {_span([round(x) for x in force])} flops more than the first order's on "
        "the same path: the tool's gravity, the guard's norms and the admittance along the "
        "tool's z (force.h).\n"
    )


def _arm_row(label: str, a: dict[str, Any]) -> list[str]:
    lo, hi = a["inverse"]
    pose = a["pose_eval"]
    return [
        label,
        "yes" if a["mounted"] else "no",
        str(a["max"]),
        f"{a['mean']:.0f}",
        str(a["kinematics"]),
        str(pose[0]) if pose[0] == pose[1] else f"{pose[0]}{DASH}{pose[1]}",
        str(lo) if lo == hi else f"{lo}{DASH}{hi}",
        str(a["generic_max"]),
    ]


def _arm_why(a: dict[str, Any]) -> str:
    """What makes an arm's cycle dearer than a preset's of its structure: its mount, its
    constant rotations."""
    why = []
    if a["mounted"]:
        off = a["mount_offset"]
        what = (
            f"differs from the identity by rounding alone (the largest entry of |M - I| is "
            f"{off:.2g})"
            if off < 1e-6
            else f"is a rotation, not the identity (the largest entry of |M - I| is {off:.2g})"
        )
        why.append(
            f"its firmware mount (robot.h, frames) {what}, so each cycle converts between the "
            "world and frame 0"
        )
    full = [
        name
        for name, key in (("C", "arm_to_wrist_permutation"), ("K", "wrist_to_tool_permutation"))
        if not a[key]
    ]
    if full:
        why.append(
            f"its constant rotation{'s' if len(full) > 1 else ''} {' and '.join(full)} "
            f"{'are' if len(full) > 1 else 'is'} a full matrix, not a signed permutation, in this "
            "count's double precision (pose.h)"
        )
    return "; ".join(why) if why else "nothing: it counts as a preset of its structure"


def arm_block(result: dict[str, Any]) -> str:
    """The imported arms beside the closest preset (lsvd.tools.arm.CLOSEST)."""
    arms = result.get("arms", [])
    if not arms:
        return "No imported arm was counted (`make flops` counts build/arm/'s).\n"
    near = arm.CLOSEST
    calls = result["calls"]
    preset = {
        "mounted": False,
        "max": result[f"cycle_{near}_max"],
        "mean": result[f"cycle_{near}_mean"],
        "kinematics": result[f"cycle_{near}_kinematics"],
        "pose_eval": calls["lsvd_pose_eval"][near],
        "inverse": calls["lsvd_inverse"][near],
        "generic_max": result[f"cycle_{near}_generic_max"],
    }
    header = [
        "robot",
        "mounted",
        "cycle, worst",
        "cycle, mean",
        "kinematics and factors",
        "`lsvd_pose_eval` per call",
        "`lsvd_inverse` per call",
        "generic cycle, worst",
    ]
    rows = [_arm_row(f"{near} (preset)", preset)]
    rows += [_arm_row(f"{a['label']} ({a['name']})", a) for a in arms]
    text = _table(header, rows) + "\n"
    text += f"The closest preset is the {near}, {arm.CLOSEST_WHY}.\n"
    for a in arms:
        kind = "the structured kinematics" if a["structured"] else "the generic kinematics"
        text += (
            f"\n`{a['label']}` runs {kind}: {a['kinematics']} flops for them against the "
            f"{near}'s {preset['kinematics']} ({a['kinematics'] - preset['kinematics']:+d}), a "
            f"mean cycle of {a['mean']:.0f} against {preset['mean']:.0f} "
            f"({a['mean'] - preset['mean']:+.0f}); what it costs more: {_arm_why(a)}.\n"
        )
    return text


def phase_table(result: dict[str, Any]) -> str:
    rows = [
        [r, *(f"{mean:.0f} / {largest}" for mean, largest in result[f"phases_{r}"])]
        for r in presets(result)
    ]
    return _table(["robot", *PHASES], rows)


def split_text(result: dict[str, Any]) -> str:
    """The irb2000's mean cycle split into what the algorithm needs and what the limits add,
    and each preset's cycle without the twist check and the motion's acceleration limit."""
    phases = dict(zip(PHASES, result["phases_irb2000"], strict=True))

    def mean(*names: str) -> str:
        return _n(sum(phases[p][0] for p in names))

    through = ", ".join(
        f"{result[f'cycle_{r}_through_joints']} on the {r}" for r in presets(result)
    )
    return (
        f"The kinematics, the inverse, the path and the tracking error make "
        f"{mean('kinematics', 'inverse', 'target', 'tracking')} of the irb2000's "
        f"{_n(result['cycle_irb2000_mean'])} flops on average, the sample's clock, the joint "
        f"readings, the force reading and the joint acceleration and jerk bounds "
        f"{mean('reading', 'force')}, and the Cartesian "
        f"limits of [safety.md](safety.md) (shaping, joints, twist, motion) the remaining "
        f"{mean('shaping', 'joints', 'twist', 'motion')}. Without the step's twist check and the "
        f"motion's acceleration limit a cycle would cost at most {through} (the table's column "
        "before the goal).\n"
    )


def lean_block(result: dict[str, Any]) -> str:
    names = presets(result)
    rows = []
    for r in names:
        lean = result[f"lean_{r}"]
        rows.append(
            [
                r,
                str(lean["exact"]),
                str(lean["median"]),
                str(lean["max"]),
                str(lean["path_max"]),
                str(result[f"cycle_{r}_goal"]),
            ]
        )
    table = _table(["robot", "exact cycles", "median", "largest", "path's worst", "goal"], rows)
    some = [r for r in names if result[f"lean_{r}"]["exact"] > 0]
    median = [r for r in some if result[f"lean_{r}"]["median"] <= result[f"cycle_{r}_goal"]]
    largest = [r for r in some if result[f"lean_{r}"]["max"] <= result[f"cycle_{r}_goal"]]
    none = [r for r in names if r not in some]
    return (
        table
        + "\n"
        + f"The median exact cycle is within the goal on {_on(median, names)}, the largest (the "
        f"first exact cycle after an inexact one) on {_on(largest, names)}"
        + (f"; the {_names(none)} had no exact cycle on this path" if none else "")
        + ".\n"
    )


def readme_text(result: dict[str, Any]) -> str:
    """The figures of README.md's first paragraphs."""
    names = presets(result)
    kin = [result[f"cycle_{r}_kinematics"] for r in names]
    generic = [result["calls"]["lsvd_pose_eval_generic"][r][1] for r in names]
    return (
        f"Counted from the shipped source by `make flops`: {result['pks_worst']} flops per "
        f"inverse for a PUMA-type arm ({result['puma560_worst']} with the PUMA 560's lateral "
        f"offset, {result['scara_worst']} for the SCARA); {_span(kin)} for the structured "
        f"kinematics that feed it, against {_span(generic)} for the product of exponentials; "
        f"a whole control cycle with its Cartesian and joint acceleration limits "
        f"{_n(result['cycle_irb2000_mean'])} flops on average on the paper's scenario, "
        f"{_n(result['cycle_irb2000_max'])} at most "
        "([docs/algorithm.md](docs/algorithm.md#cycle)).\n"
    )


def blocks(result: dict[str, Any]) -> dict[tuple[Path, str], str]:
    """Every block this module writes: (file, block name) -> its text."""
    render = {
        "flops-branches": branch_table,
        "flops-beside": beside_text,
        "flops-calls": calls_table,
        "flops-cycle": cycle_block,
        "flops-clik2": clik2_block,
        "flops-arm": arm_block,
        "flops-phases": phase_table,
        "flops-split": split_text,
        "flops-lean": lean_block,
    }
    out = {(ALGORITHM, name): render[name](result) for name in BLOCKS}
    out[(README, "readme-flops")] = readme_text(result)
    return out


def write_docs(result: dict[str, Any]) -> list[str]:
    """Write every block; the names of those not found (e.g. in an installed package)."""
    return [
        f"{path.name}:{name}"
        for (path, name), text in blocks(result).items()
        if not docblock.replace(path, name, text)
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m lsvd.tools.flops", description=__doc__)
    parser.add_argument("--exe", type=Path, default=ROOT / "build" / "lsvd-flops")
    parser.add_argument(
        "--arm",
        type=Path,
        action="append",
        default=[],
        help="a robot file counted beside the presets (repeatable)",
    )
    parser.add_argument("--docs", action="store_true", help="write the docs' blocks")
    parser.add_argument("tool_args", nargs="*", help="passed to lsvd-flops (after --)")
    args = parser.parse_args(argv)
    status, output, result = run(args.exe, args.tool_args, args.arm)
    print(output, end="")
    if result is None:
        return status or 2
    if args.docs:
        missing = write_docs(result)
        where = ", ".join(sorted({p.name for p, _ in blocks(result)}))
        print(
            f"lsvd.tools.flops: wrote the blocks of {where}"
            + (f"; missing: {missing}" if missing else ""),
            file=sys.stderr,
        )
    return status


if __name__ == "__main__":
    sys.exit(main())
