"""Report of the Cortex-M4F build (``make cross``): code size per module, the worst-case stack of
next_path_point and of the kernel from GCC's call-graph information, and the symbols a program
linking the library needs (no heap, no stdio), with the firmware revision and the compiler's
version, in BUILD_DIR/report.json; the same for the product library (BUILD_DIR/product, built
with -DLSVD_PRODUCT: no comparison solver) under "product", with the comparison solvers' symbols
it still holds (none). With --docs (``make cross DOCS=1``) also bench/cross.json and the block of
docs/benchmarks.md written from it (lsvd.tools.results); without, nothing tracked is touched.
Usage: python -m lsvd.tools.cross BUILD_DIR [--docs]"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import time
from pathlib import Path

from . import results
from .revision import describe, firmware_revision

FORBIDDEN = (
    "malloc",
    "calloc",
    "realloc",
    "free",
    "_malloc_r",
    "_free_r",
    "printf",
    "fprintf",
    "sprintf",
    "puts",
    "fopen",
    "fwrite",
    "_write",
    "_sbrk",
)

# The comparison solvers and what only they use (reference.h, servo.h, solve.h, the controller's
# dispatch to them): none of these is in the product library.
COMPARISON = (
    "lsvd_svd6",
    "lsvd_dlsi_inverse",
    "lsvd_pinv_inverse",
    "lsvd_pinv_svd",
    "lsvd_wdls_inverse",
    "lsvd_wdls_kdl_inverse",
    "lsvd_svf_inverse",
    "lsvd_servo_inverse",
    "lsvd_condition_number",
    "lsvd_dlsi_solve",
    "lsvd_pinv_solve",
    "lsvd_wdls_solve",
    "lsvd_wdls_kdl_solve",
    "lsvd_svf_solve",
    "lsvd_servo_solve",
    "solve_on_jacobian",
)


def sizes(build: Path) -> dict[str, dict[str, int]]:
    out = subprocess.run(
        ["arm-none-eabi-size", *sorted(str(p) for p in build.glob("*.o"))],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    result = {}
    for line in out.splitlines()[1:]:
        text, data, bss, _, _, name = line.split()
        result[Path(name).stem] = {"text": int(text), "data": int(data), "bss": int(bss)}
    return result


def call_graph(build: Path) -> tuple[dict[str, int], dict[str, set[str]]]:
    """Stack frame per function and its callees, from the .ci files of -fcallgraph-info=su."""
    frames: dict[str, int] = {}
    calls: dict[str, set[str]] = {}
    for ci in build.glob("*.ci"):
        text = ci.read_text()
        for title, label in re.findall(r'node: \{ title: "([^"]+)" label: "([^"]*)"', text):
            m = re.search(r"(\d+) bytes", label)
            name = title.split(":")[-1]
            if m:
                frames[name] = max(frames.get(name, 0), int(m.group(1)))
            calls.setdefault(name, set())
        for src, dst in re.findall(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"', text):
            calls.setdefault(src.split(":")[-1], set()).add(dst.split(":")[-1])
    return frames, calls


def worst_stack(
    fn: str, frames: dict[str, int], calls: dict[str, set[str]], seen: tuple[str, ...] = ()
) -> tuple[int, list[str], set[str]]:
    """Deepest path from fn; library functions (no frame known) are listed apart."""
    if fn in seen:
        raise ValueError(f"recursion through {fn}")
    unknown: set[str] = set()
    best, path = 0, []
    for callee in calls.get(fn, ()):
        if callee not in frames:
            unknown.add(callee)
            continue
        depth, p, u = worst_stack(callee, frames, calls, (*seen, fn))
        unknown |= u
        if depth > best:
            best, path = depth, p
    return frames.get(fn, 0) + best, [fn, *path], unknown


def symbols(path: Path) -> set[str]:
    """The names nm lists for an ELF file or an archive (defined or not)."""
    out = subprocess.run(
        ["arm-none-eabi-nm", str(path)], capture_output=True, text=True, check=True
    ).stdout
    return {line.split()[-1] for line in out.splitlines() if line.strip() and ":" not in line}


def library(build: Path) -> dict:
    """Sizes, stacks and linked symbols of the library built in one directory."""
    frames, calls = call_graph(build)
    report: dict = {"sizes": sizes(build)}
    for fn in ("next_path_point", "lsvd_inverse", "lsvd_controller_step"):
        depth, path, lib = worst_stack(fn, frames, calls)
        report[f"stack_{fn}"] = {"bytes": depth, "path": path, "plus_library": sorted(lib)}
    linked = symbols(build / "link-check.elf")
    report["forbidden_linked"] = sorted(s for s in FORBIDDEN if s in linked)
    report["soft_double_helpers"] = sorted(s for s in linked if re.match(r"__aeabi_d", s))
    report["libm_errno"] = "__errno" in linked
    return report


def compiler_version() -> str | None:
    try:
        out = subprocess.run(
            ["arm-none-eabi-gcc", "-dumpversion"], capture_output=True, text=True, check=True
        )
    except (OSError, subprocess.CalledProcessError):
        return None
    return out.stdout.strip() or None


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    build = Path(args[0])
    report: dict = {
        "revision": firmware_revision(),
        "date": time.strftime("%Y-%m-%d"),
        "compiler": compiler_version(),
        **library(build),
    }
    product = build / "product"
    if product.is_dir():
        held = symbols(build / "libfirmware-product.a")
        report["product"] = {
            "library": "libfirmware-product.a",
            **library(product),
            "comparison_symbols": sorted(s for s in held if s.split(".")[0] in COMPARISON),
        }
    (build / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    print(f"{describe(report['revision'])}, arm-none-eabi-gcc {report['compiler']}")
    side = report.get("product", {}).get("sizes")
    print(f"{'module':20} {'text':>7} {'data':>6} {'bss':>6}" + (" product text" if side else ""))
    for name, s in sorted(report["sizes"].items()):
        extra = f" {side[name]['text']:12}" if side and name in side else ""
        print(f"{name:20} {s['text']:7} {s['data']:6} {s['bss']:6}{extra}")
    total = {k: sum(v[k] for v in report["sizes"].values()) for k in ("text", "data", "bss")}
    extra = f" {sum(v['text'] for v in side.values()):12}" if side else ""
    print(f"{'total':20} {total['text']:7} {total['data']:6} {total['bss']:6}{extra}")
    failed = False
    for label, part in (("", report), ("product: ", report.get("product"))):
        if part is None:
            continue
        for fn in ("next_path_point", "lsvd_inverse"):
            st = part[f"stack_{fn}"]
            print(
                f"{label}stack of {fn}: {st['bytes']} bytes worst case "
                f"({' -> '.join(st['path'])}), plus the library's "
                f"{', '.join(st['plus_library']) or 'nothing'}"
            )
        print(
            f"{label}heap or stdio symbols linked: "
            + (", ".join(part["forbidden_linked"]) or "none")
        )
        print(
            f"{label}software double-precision helpers linked: "
            + (", ".join(part["soft_double_helpers"]) or "none")
        )
        print(f"{label}errno from libm: {'yes' if part['libm_errno'] else 'no'}")
        failed = failed or bool(part["forbidden_linked"])
    if "product" in report:
        held = report["product"]["comparison_symbols"]
        print("product: comparison solvers' symbols: " + (", ".join(held) or "none"))
        failed = failed or bool(held)
    if failed:
        return 1
    if "--docs" in args[1:]:
        missing = results.record("cross", report)
        print(
            f"wrote {results.FILES['cross']} and its block of docs/benchmarks.md"
            + (f" (not found: {', '.join(missing)})" if missing else "")
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
