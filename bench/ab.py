"""``make ab``: the working tree's controller step against another revision's, side by side in
one process. Builds the firmware of the base (a git revision, HEAD by default, or a directory
holding a firmware/ tree: a scratch variant) and of the working tree, uncommitted changes
included, links both into build/ab/lsvd-ab (bench/ab.c, bench/ab_side.c) and runs it per robot:
alternating chunks of steps of each side's structured and generic controllers, the median of
the pairs' B/A ratios (B the working tree), each side's generic/structured speedup, and whether
the two sides' commands stay bit-identical. Changes of about 1% can be told apart this way (two
builds of one source come out within about 1% of each other); separate processes on a shared
machine cannot. Writes build/ab/report.json (--out).

    .venv/bin/python bench/ab.py --base HEAD~1 --cflags "$(CFLAGS_FW)" [--robots irb2000,puma560]

Exit status: 0; 1 a build or a run failed (its output is printed); 2 bad arguments or a base
that cannot be had.
"""

from __future__ import annotations

import argparse
import json
import shlex
import shutil
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ENTRY_POINTS = ("setup", "chunk", "state")


class ABError(Exception):
    """A step of the build or the run failed; exit_code says how (1 or 2)."""

    def __init__(self, message: str, exit_code: int = 1) -> None:
        super().__init__(message)
        self.exit_code = exit_code


def run(cmd: list[str], cwd: Path | None = None) -> str:
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd)
    if r.returncode != 0:
        raise ABError(f"`{shlex.join(cmd)}` failed ({r.returncode}):\n{r.stdout}{r.stderr}")
    return r.stdout


def export_revision(rev: str, dest: Path) -> str:
    """The firmware/ tree of git revision rev under dest; returns its short hash."""
    r = subprocess.run(
        ["git", "rev-parse", "--short", "--verify", "--quiet", f"{rev}^{{commit}}"],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    if r.returncode != 0:
        raise ABError(f"--base {rev}: neither a directory nor a revision of this repository", 2)
    sha = r.stdout.strip()
    archive = subprocess.run(
        ["git", "archive", "--format=tar", sha, "firmware/src", "firmware/include"],
        capture_output=True,
        cwd=ROOT,
    )
    if archive.returncode != 0:
        raise ABError(f"--base {rev}: git archive found no firmware there: {archive.stderr!r}", 2)
    shutil.rmtree(dest, ignore_errors=True)
    dest.mkdir(parents=True)
    with tempfile.TemporaryFile() as f:
        f.write(archive.stdout)
        f.seek(0)
        with tarfile.open(fileobj=f) as tar:
            tar.extractall(dest, filter="data")
    return sha


def build_side(side: str, tree: Path, cc: str, cflags: list[str], work: Path) -> Path:
    """tree's firmware and bench/ab_side.c as one object whose globals are ab_SIDE_*."""
    objs = work / side
    shutil.rmtree(objs, ignore_errors=True)
    objs.mkdir(parents=True)
    include = ["-I", str(tree / "firmware" / "include")]
    sources = sorted((tree / "firmware" / "src").glob("*.c"))
    if not sources:
        raise ABError(f"{tree} has no firmware/src/*.c", 2)
    for src in sources:
        run([cc, *cflags, *include, "-c", str(src), "-o", str(objs / f"{src.stem}.o")])
    run(
        [
            cc,
            *cflags,
            "-D_POSIX_C_SOURCE=200809L",
            f"-DAB_SIDE={side}",
            *include,
            "-I",
            str(ROOT / "sim"),
            "-c",
            str(ROOT / "bench" / "ab_side.c"),
            "-o",
            str(objs / "ab_side.o"),
        ]
    )
    merged = work / f"side_{side}.o"
    run(["ld", "-r", "-o", str(merged), *sorted(str(o) for o in objs.glob("*.o"))])
    keep = [f"--keep-global-symbol=ab_{side}_{name}" for name in ENTRY_POINTS]
    run(["objcopy", *keep, str(merged)])
    return merged


def build(base: Path, cc: str, cflags: list[str], out: Path) -> Path:
    a = build_side("a", base, cc, cflags, out)
    b = build_side("b", ROOT, cc, cflags, out)
    exe = out / "lsvd-ab"
    run(
        [
            cc,
            "-std=c99",
            "-O2",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-I",
            str(ROOT / "sim"),
            str(ROOT / "bench" / "ab.c"),
            str(ROOT / "sim" / "cycles.c"),
            str(a),
            str(b),
            "-lm",
            "-o",
            str(exe),
        ]
    )
    return exe


def table(rows: list[dict], base: str) -> str:
    lines = [
        f"A = {base}, B = the working tree; step medians in counter ticks; B/A is the median "
        "(p10-p90) of the pairs' ratios",
        f"{'robot':10s} {'A struct':>9s} {'B struct':>9s} {'B/A struct':>22s} {'A gen':>7s} "
        f"{'B gen':>7s} {'B/A gen':>22s} {'speedup A':>10s} {'B':>6s}  commands",
    ]
    for r in rows:
        s = r["structured"]
        g = r["generic"]
        same = (
            "identical"
            if s["identical"] and g["identical"]
            else (f"differ (max |dq| {max(s['max_dq'], g['max_dq']):.3g} rad)")
        )
        lines.append(
            f"{r['robot']:10s} {s['a_p50']:9.0f} {s['b_p50']:9.0f} "
            f"{s['ratio_median']:8.4f} ({s['ratio_p10']:.4f}-{s['ratio_p90']:.4f}) "
            f"{g['a_p50']:7.0f} {g['b_p50']:7.0f} "
            f"{g['ratio_median']:8.4f} ({g['ratio_p10']:.4f}-{g['ratio_p90']:.4f}) "
            f"{r['speedup_a']:10.3f} {r['speedup_b']:6.3f}  {same}"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="bench/ab.py",
        description=__doc__.split("\n\n")[0] if __doc__ else None,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--base",
        default="HEAD",
        help="side A: a git revision, or a directory holding a firmware/ tree (HEAD)",
    )
    parser.add_argument(
        "--cflags", required=True, help="the firmware's compile flags (make ab passes CFLAGS_FW)"
    )
    parser.add_argument("--cc", default="cc", help="the C compiler (cc)")
    parser.add_argument(
        "--robots", default="irb2000,puma560", help="comma-separated presets (irb2000,puma560)"
    )
    parser.add_argument("--pairs", type=int, default=400, help="pairs of chunks per robot (400)")
    parser.add_argument("--chunk", type=int, default=1000, help="steps per chunk (1000)")
    parser.add_argument(
        "--out",
        type=Path,
        default=ROOT / "build" / "ab",
        help="build and report directory (build/ab)",
    )
    args = parser.parse_args(argv)
    if args.pairs < 1 or args.chunk < 1:
        parser.error("--pairs and --chunk must be at least 1")
    # the flags' own include directory is the working tree's: each side gets its own instead
    cflags = [f for f in shlex.split(args.cflags) if not f.startswith("-I")]
    try:
        if Path(args.base).is_dir():
            base = Path(args.base).resolve()
            if not (base / "firmware" / "src").is_dir():
                raise ABError(f"--base {args.base}: a directory without firmware/src", 2)
            label = args.base
        else:
            base = args.out / "base"
            label = f"{args.base} ({export_revision(args.base, base)})"
        print(f"ab: building side A ({label}) and side B (the working tree)", flush=True)
        exe = build(base, args.cc, cflags, args.out)
        rows = []
        for robot in [r for r in args.robots.split(",") if r]:
            print(f"ab: {robot}: {args.pairs} pairs of {args.chunk}-step chunks", flush=True)
            r = subprocess.run(
                [str(exe), robot, str(args.pairs), str(args.chunk)], capture_output=True, text=True
            )
            if r.returncode != 0:
                raise ABError(
                    f"lsvd-ab {robot} failed ({r.returncode}): {r.stderr.strip()}", r.returncode
                )
            rows.append(json.loads(r.stdout))
    except ABError as exc:
        print(f"ab: {exc}", file=sys.stderr)
        return exc.exit_code
    print(table(rows, label))
    report = args.out / "report.json"
    report.write_text(json.dumps({"base": label, "robots": rows}, indent=1) + "\n")
    print(f"ab: wrote {report}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
