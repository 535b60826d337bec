"""Report of the Cortex-M4F build (``make cross``): code size per module, the worst-case stack of
next_path_point and of the kernel from GCC's call-graph information, and the symbols a program
linking the library needs (no heap, no stdio), with the firmware revision and the compiler's
version, in BUILD_DIR/report.json. With --docs (``make cross DOCS=1``) also bench/cross.json and
the block of docs/benchmarks.md written from it (lsvd.tools.results); without, nothing tracked
is touched. Usage: python -m lsvd.tools.cross BUILD_DIR [--docs]"""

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
    frames, calls = call_graph(build)
    report: dict = {
        "revision": firmware_revision(),
        "date": time.strftime("%Y-%m-%d"),
        "compiler": compiler_version(),
        "sizes": sizes(build),
    }
    for fn in ("next_path_point", "lsvd_inverse", "lsvd_controller_step"):
        depth, path, lib = worst_stack(fn, frames, calls)
        report[f"stack_{fn}"] = {"bytes": depth, "path": path, "plus_library": sorted(lib)}
    elf = build / "link-check.elf"
    nm = subprocess.run(
        ["arm-none-eabi-nm", str(elf)], capture_output=True, text=True, check=True
    ).stdout
    symbols = {line.split()[-1] for line in nm.splitlines() if line.strip()}
    report["forbidden_linked"] = sorted(s for s in FORBIDDEN if s in symbols)
    report["soft_double_helpers"] = sorted(s for s in symbols if re.match(r"__aeabi_d", s))
    report["libm_errno"] = "__errno" in symbols
    (build / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    total = {k: sum(v[k] for v in report["sizes"].values()) for k in ("text", "data", "bss")}
    print(f"{describe(report['revision'])}, arm-none-eabi-gcc {report['compiler']}")
    print(f"{'module':20} {'text':>7} {'data':>6} {'bss':>6}")
    for name, s in sorted(report["sizes"].items()):
        print(f"{name:20} {s['text']:7} {s['data']:6} {s['bss']:6}")
    print(f"{'total':20} {total['text']:7} {total['data']:6} {total['bss']:6}")
    for fn in ("next_path_point", "lsvd_inverse"):
        st = report[f"stack_{fn}"]
        print(
            f"stack of {fn}: {st['bytes']} bytes worst case ({' -> '.join(st['path'])}), plus "
            f"the library's {', '.join(st['plus_library']) or 'nothing'}"
        )
    print("heap or stdio symbols linked: " + (", ".join(report["forbidden_linked"]) or "none"))
    print(
        "software double-precision helpers linked: "
        + (", ".join(report["soft_double_helpers"]) or "none")
    )
    print(f"errno from libm: {'yes' if report['libm_errno'] else 'no'}")
    if report["forbidden_linked"]:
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
