"""The committed results of the measurements a test cannot repeat (timings, instruction counts on
the emulated Cortex-M4F, code sizes and stacks of the cross build), and the blocks of the docs
written from them.

Each results file records the firmware revision it was measured at (lsvd.tools.revision), and each
block prints it beside the figures. ``make cross`` and ``make m4-test`` write their reports under
build/ only; with ``DOCS=1`` they also copy them here and write the blocks (``record``).
``make docs`` (``python -m lsvd.tools.results``) writes every block again from the committed
files, and tests/test_docs.py checks that each block is what its file renders (``blocks``).
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from . import docblock
from .revision import describe

ROOT = docblock.DOCS.parent

# the results file of each measurement, relative to the checkout
FILES = {
    "cross": "bench/cross.json",
    "m4": "bench/m4.json",
    "paper": "bench/paper.json",
    "bench-irb2000": "bench/results.json",
    "bench-puma560": "bench/puma560/results.json",
    # a section of a results file: FILE#KEY (lsvd-bench --urdf's, with its own revision)
    "bench-pinocchio": "bench/results.json#pinocchio",
    "bench-ik": "bench/results.json#ik",
    "cell": "bench/cell.json",
}


def cross_markdown(report: dict[str, Any]) -> str:
    """The sizes and stacks of the Cortex-M4F build for docs/benchmarks.md (block "cross")."""
    sizes = report["sizes"]
    total = {k: sum(v[k] for v in sizes.values()) for k in ("text", "data", "bss")}
    compiler = report.get("compiler") or "(version not recorded)"
    product = report.get("product")
    side = product["sizes"] if product else None
    rows = [
        f"Built with `arm-none-eabi-gcc` {compiler}, `-O2`, at {describe(report.get('revision'))}:",
        "",
        "| module | text (bytes) | data | bss |" + (" product text |" if side else ""),
        "|---|---|---|---|" + ("---|" if side else ""),
    ]
    for name, s in sorted(sizes.items()):
        extra = f" {side[name]['text']} |" if side and name in side else " |" if side else ""
        rows.append(f"| {name} | {s['text']} | {s['data']} | {s['bss']} |{extra}")
    extra = f" **{sum(v['text'] for v in side.values())}** |" if side else ""
    rows.append(f"| **total** | **{total['text']}** | {total['data']} | {total['bss']} |{extra}")
    for fn in ("lsvd_inverse", "next_path_point"):
        st = report[f"stack_{fn}"]
        lib = ", ".join(f"`{x}`" for x in st["plus_library"])
        rows.append("")
        rows.append(
            f"Stack of `{fn}`, from GCC's call graph: {st['bytes']} bytes worst case "
            f"({' → '.join(st['path'])}), plus the library's {lib}."
        )
    if product:
        st = product["stack_next_path_point"]
        rows.append("")
        rows.append(
            f"The product library (`{product['library']}`, `-DLSVD_PRODUCT`: no comparison "
            f"solver): stack of `next_path_point` {st['bytes']} bytes worst case "
            f"({' → '.join(st['path'])}); comparison solvers' symbols in it: "
            + (", ".join(f"`{x}`" for x in product["comparison_symbols"]) or "none")
            + "."
        )
    return "\n".join(rows) + "\n"


M4_CALLS = {
    "irb2000": "`next_path_point`, paper scenario (lsvd)",
    "irb2000-force": "`next_path_point`, paper scenario with force control (hybrid law in contact)",
    "zebra0": "`next_path_point`, Zebra-0 scenario",
    "kr5": "`next_path_point`, kr5, the paper's path from its home",
    "pose_eval": "`lsvd_pose_eval` (the structured kinematics and factors, 6 sin/cos)",
    "sincos_6": "of which `lsvd_sincos6` (the six angles)",
    "frames_eval": "`lsvd_frames_eval` (the generic kinematics, with its 6 sin/cos)",
    "sin_cos_6": "of which 6 x `sinf` + `cosf` (newlib)",
    "jacobian": "`lsvd_jacobian` (the check of the step's tool speed)",
    "factorise": "`lsvd_factorise`",
    "lsvd_inverse": "`lsvd_inverse` (the paper's kernel)",
}


def m4_markdown(r: dict[str, Any]) -> str:
    """The measured figures of the emulated Cortex-M4F for docs/platforms.md (block "m4")."""
    rows = [
        "Measured"
        + (f" on {r['date']}" if r.get("date") else "")
        + f" at {describe(r.get('revision'))}:",
        "",
        f"| what | median instructions | worst instructions | worst us at 168 MHz, "
        f"{r['cpi_assumed']} CPI |",
        "|---|---|---|---|",
    ]
    arms = r.get("arms", {})
    labels = {}
    for key, label in M4_CALLS.items():
        labels[key] = label
        if key == "kr5":  # the imported arms beside the preset they are compared with
            for name, a in arms.items():
                labels[name] = (
                    f"`next_path_point`, `{name}` (imported {a['name']}), the paper's path from "
                    "its home"
                )
    for key, label in labels.items():
        v = r["instructions"][key]
        rows.append(
            f"| {label} | {v['median_instructions']:.0f} | "
            f"{v['worst_instructions']:.0f} | {v['worst_us_at_168mhz']:.1f} |"
        )
    t = r["trajectories"]
    st = r["stack_bytes"]
    others = ", ".join(
        f"{name} {t[name]['largest_difference_rad']:.2g} rad"
        for name in ("kr5", *arms)
        if name in t
    )
    rows += [
        "",
        _m4_force(r),
        "",
        f"Trajectories against the host's float build: paper scenario "
        f"{t['irb2000']['largest_difference_rad']:.2g} rad at most, with force control "
        f"{t['irb2000-force']['largest_difference_rad']:.2g} rad; Zebra-0 "
        f"{t['zebra0']['largest_difference_before_it_rad']:.2g} rad before the elbow singularity "
        f"(cycle {t['zebra0']['first_elbow_singular_cycle']}), "
        f"{t['zebra0']['final_difference_rad']:.2g} rad at the end "
        f"({t['zebra0']['largest_difference_rad']:.2g} rad in between)"
        + (f"; {others} at most" if others else "")
        + ". Stack high-water marks: "
        f"`next_path_point` {st['next_path_point_irb2000']} bytes "
        f"({st['next_path_point_irb2000-force']} with force control), `lsvd_inverse` "
        f"{st['lsvd_inverse']} bytes. Worst call "
        f"{100 * r['next_path_point_worst_budget_fraction']:.1f}%"
        f" of the 1.5 ms budget; goal of {r['goal_instructions']} instructions "
        f"{'met' if r['goal_met'] else 'not met'}.",
    ]
    if arms:
        rows += ["", _m4_arms(arms, r["arm_ratio_goal"])]
    return "\n".join(rows) + "\n"


def _m4_force(r: dict[str, Any]) -> str:
    """The force-controlled cycle against the cycle without force."""
    ins, f = r["instructions"], r["force"]
    mine, plain = ins["irb2000-force"], ins["irb2000"]
    s = f["settings"]
    diff = {k: mine[f"{k}_instructions"] - plain[f"{k}_instructions"] for k in ("median", "worst")}
    return (
        f"With force control (`irb2000-force`: the paper's scenario with a {s['tool_mass']:g} kg "
        f"tool's weight compensated, every force guard and sensor check on, and the hybrid law "
        f"pressing {-s['setpoint'][2]:g} N down along the world's z, in contact at "
        f"{f['contact_calls']} of {f['calls']} calls) a cycle takes "
        f"{mine['median_instructions']:.0f} instructions at the median and "
        f"{mine['worst_instructions']:.0f} at worst, against {plain['median_instructions']:.0f} "
        f"and {plain['worst_instructions']:.0f} without force: {diff['median']:+.0f} "
        f"({100 * diff['median'] / plain['median_instructions']:+.1f}%) and {diff['worst']:+.0f} "
        f"({100 * diff['worst'] / plain['worst_instructions']:+.1f}%); its worst call is "
        f"{'within' if mine['worst_instructions'] <= r['goal_instructions'] else 'above'} the "
        f"paper cycle's goal of {r['goal_instructions']} instructions."
    )


def _m4_arms(arms: dict[str, Any], goal: float) -> str:
    """The imported arms' instructions per call against the closest preset's."""
    near = next(iter(arms.values()))
    each = "; ".join(
        f"`{name}` ({'mounted' if a['mounted'] else 'not mounted'}, "
        f"{'the structured' if a['structured'] else 'the generic'} kinematics) median "
        f"{a['median_instructions']:.0f} against {a['closest_median_instructions']:.0f} "
        f"({a['median_ratio']:.3f}), worst {a['worst_instructions']:.0f} against "
        f"{a['closest_worst_instructions']:.0f} ({a['worst_ratio']:.3f}), "
        f"{'within' if a['within_goal'] else 'outside'} {100 * goal:.0f}%"
        for name, a in arms.items()
    )
    return (
        f"The imported arms against the closest preset, the {near['closest']}, "
        f"{near['closest_why']}. Instructions per call: {each}."
    )


def m4_readme(r: dict[str, Any]) -> str:
    """The Cortex-M4F's figures in README.md's first paragraphs (block "readme-m4")."""
    step = r["instructions"]["irb2000"]
    largest = max(t["largest_difference_rad"] for t in r["trajectories"].values())
    commands = (
        "bit for bit those of the host's float build"
        if largest == 0
        else f"within {largest:.2g} rad of the host's float build's"
    )
    return (
        f"On an emulated Cortex-M4F: {step['median_instructions']:,.0f} instructions a control "
        f"cycle, {step['worst_instructions']:,.0f} at worst "
        f"({100 * r['next_path_point_worst_budget_fraction']:.1f}% of the 1.5 ms budget at "
        f"168 MHz), with commands {commands}; measured by `make m4-test` "
        f"([docs/platforms.md](docs/platforms.md)) at {describe(r.get('revision'))}.\n"
    )


def _bench(out: dict[str, Any]) -> str:
    from .bench import markdown

    return markdown(out)


def _pinocchio(section: dict[str, Any]) -> str:
    from .arm_bench import markdown

    return markdown(section)


def _ik(section: dict[str, Any]) -> str:
    from .arm_bench import ik_markdown

    return ik_markdown(section)


def _cell(report: dict[str, Any]) -> str:
    from .cell import markdown

    return markdown(report)


def _paper(summary: dict[str, Any]) -> str:
    from .paper import realtime_markdown

    return realtime_markdown(summary)


# (file of the block, block name, the results file's key in FILES, the renderer)
BLOCKS: tuple[tuple[str, str, str, Callable[[dict[str, Any]], str]], ...] = (
    ("docs/benchmarks.md", "cross", "cross", cross_markdown),
    ("docs/platforms.md", "m4", "m4", m4_markdown),
    ("README.md", "readme-m4", "m4", m4_readme),
    ("docs/benchmarks.md", "bench-irb2000", "bench-irb2000", _bench),
    ("docs/benchmarks.md", "bench-puma560", "bench-puma560", _bench),
    ("docs/benchmarks.md", "bench-pinocchio", "bench-pinocchio", _pinocchio),
    ("docs/benchmarks.md", "bench-ik", "bench-ik", _ik),
    ("docs/simulator.md", "paper-realtime", "paper", _paper),
    ("docs/can.md", "cell", "cell", _cell),
)


def load(kind: str, root: Path = ROOT) -> dict[str, Any]:
    """The results of `kind`: its file, or the section of it that FILES names after a "#"."""
    name, _, key = FILES[kind].partition("#")
    data = dict(json.loads((root / name).read_text()))
    return dict(data[key]) if key else data


def blocks(root: Path = ROOT, kinds: set[str] | None = None) -> dict[tuple[Path, str], str]:
    """(doc, block name) -> its text, rendered from the committed results files (of `kinds`
    only, when given)."""
    out = {}
    for doc, name, kind, render in BLOCKS:
        if kinds is None or kind in kinds:
            out[(root / doc, name)] = render(load(kind, root))
    return out


def write(root: Path = ROOT, kinds: set[str] | None = None) -> list[str]:
    """Write the blocks from the results files; the blocks that were not found."""
    return [
        f"{path.name}:{name}"
        for (path, name), text in blocks(root, kinds).items()
        if not docblock.replace(path, name, text)
    ]


def record(kind: str, report: dict[str, Any], root: Path = ROOT) -> list[str]:
    """Commit-ready: copy a measurement's report to its results file and write its blocks."""
    name, _, key = FILES[kind].partition("#")
    path = root / name
    path.parent.mkdir(parents=True, exist_ok=True)
    if key:  # a section: the rest of the file is kept
        whole = json.loads(path.read_text()) if path.exists() else {}
        path.write_text(json.dumps({**whole, key: report}, indent=2) + "\n")
    else:
        path.write_text(json.dumps(report, indent=1) + "\n")
    return write(root, {kind})


def main(argv: list[str] | None = None) -> int:
    """``make docs``: every block written from the committed results files."""
    del argv
    missing = write()
    for doc, name, kind, _ in BLOCKS:
        print(f"{doc}: block {name} from {FILES[kind]}")
    if missing:
        print(f"lsvd.tools.results: blocks not found: {', '.join(missing)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
