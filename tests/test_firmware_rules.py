"""The firmware's portability rules: headers, heap, I/O, globals; and no measured figure in a
comment of the firmware, its tools or the simulator."""

from __future__ import annotations

import re
import sys

ALLOWED = {"math.h", "stdint.h", "stdbool.h", "stddef.h", "string.h"}
FORBIDDEN_CALLS = ("malloc", "calloc", "realloc", "free", "printf", "fprintf", "puts", "fopen")


def _sources(root):
    fw = root / "firmware"
    return sorted([*fw.glob("src/*.[ch]"), *fw.glob("include/lsvd/*.h")])


def test_only_the_allowed_system_headers(root):
    for path in _sources(root):
        text = path.read_text()
        for header in re.findall(r"#include <([^>]+)>", text):
            assert header in ALLOWED, f"{path.name} includes <{header}>"


def test_no_heap_no_stdio(root):
    for path in _sources(root):
        text = re.sub(r"/\*.*?\*/", "", path.read_text(), flags=re.S)
        for call in FORBIDDEN_CALLS:
            assert not re.search(rf"\b{call}\s*\(", text), f"{path.name} calls {call}"


def test_no_mutable_globals(root):
    """No object of the firmware lives in a writable section (.data, .bss): only read-only tables
    (.rodata, and .data.rel.ro, which -fPIC uses for tables of pointers). The one exception is
    the pointer to the controller that the paper's next_path_point() drives."""
    import shutil
    import subprocess

    import pytest

    if shutil.which("objdump") is None:
        pytest.skip("objdump (binutils) is not installed, so the object files cannot be inspected")
    for precision in ("f32", "f64"):
        for obj in sorted((root / "build" / precision).glob("*.o")):
            out = subprocess.run(
                ["objdump", "-t", str(obj)], capture_output=True, text=True, check=True
            )
            for line in out.stdout.splitlines():
                parts = line.split()
                if " O " not in line or len(parts) < 5:
                    continue
                section = parts[-3]
                if (obj.name, parts[-1]) == ("next_path_point.o", "bound_controller"):
                    continue
                if section.startswith((".data", ".bss")) and not section.startswith(".data.rel.ro"):
                    raise AssertionError(f"{obj.name}: writable object {parts[-1]} in {section}")


def test_the_scalar_header_names_no_tool(root):
    """real.h is the firmware's ground floor: a counting type comes in from the tool's build."""
    text = (root / "firmware" / "include" / "lsvd" / "real.h").read_text()
    assert re.findall(r"#include [<\"]([^>\"]+)", text) == ["math.h", "math.h"]
    assert "tools" not in text and "flop_count" not in text


# A figure that a tool measures, in a comment of the firmware, its tools or the simulator: flop
# counts (make flops), sizes and stacks (make cross, the host's build), instruction counts
# (make m4-test), timings and speed-ups (make bench, make ab). Such a figure goes stale with the
# next change of the code without a test noticing; the docs hold it, written by the command that
# measures it, and the comment points there (docs/algorithm.md#calls, #cycle, docs/api.md#sizes,
# docs/benchmarks.md, docs/platforms.md).
_NUMBER = r"\d[\d,.]*(?:\s*(?:\+|-|\u2013|to|or|x)\s*\d[\d,.]*)*"
MEASURED = {
    "a flop count": rf"\b{_NUMBER}\s+flops?\b",
    "a size": rf"\b{_NUMBER}\s*(?:bytes?|KiB|KB|kB|MiB|MB)\b",
    "an instruction count": rf"\b{_NUMBER}\s+(?:instructions?|instr\.)",
    "a timing": rf"\b{_NUMBER}\s*(?:ns|µs|us)\b",
    "a count of CPU cycles": rf"\b{_NUMBER}\s+(?:CPU\s+)?cycles\s+(?:more|less|longer|shorter)\b",
    "a speed-up": rf"\b{_NUMBER}\s*(?:%|x|times)\s+(?:faster|slower|longer|shorter|as fast)\b",
}
# Design constants that read like measurements: (file, the words around the figure, why).
DESIGN = [
    ("firmware/include/lsvd/node.h", "saturating at 8191.875 us", "the TPDO field's range"),
    ("sim/stats.h", "smallest resolved value (1 ns", "the histogram's range"),
    ("firmware/tools/flops.cpp", "The goal of a preset's whole lsvd cycle", "the goals themselves"),
    ("firmware/tools/m4/main.c", "a loop of exactly 2 instructions", "the calibration loop"),
]


def _commented(root):
    fw = root / "firmware"
    return sorted(
        [
            *_sources(root),
            *fw.glob("tools/*.[ch]pp"),
            *fw.glob("tools/*.c"),
            *fw.glob("tools/m4/*.[ch]"),
            *(root / "sim").glob("*.[ch]"),
        ]
    )


def _comments(text: str):
    """Each comment as one line of words, with the line it starts on."""
    for m in re.finditer(r"/\*.*?\*/|//[^\n]*", text, re.S):
        body = re.sub(r"^\s*\*+ ?", "", m.group(0), flags=re.M)
        yield text.count("\n", 0, m.start()) + 1, " ".join(body.split())


def measured_figures(root, path) -> list[tuple[str, str]]:
    """The measured figures in the comments of `path`, but for the design constants of DESIGN:
    (the figure, where it is and its context)."""
    rel = path.relative_to(root).as_posix()
    allowed = [words for where, words, _ in DESIGN if where == rel]
    hits = []
    for line, comment in _comments(path.read_text()):
        for what, pattern in MEASURED.items():
            for m in re.finditer(pattern, comment):
                around = comment[max(0, m.start() - 120) : m.end() + 40]
                if not any(words in around for words in allowed):
                    hits.append((m.group(0), f"{rel}:{line}: {what}: ...{around.strip()}..."))
    return hits


def test_no_measured_figure_in_a_comment(root):
    hits = [where for path in _commented(root) for _, where in measured_figures(root, path)]
    assert not hits, "\n".join(hits)


def test_the_figure_rule_catches_them(tmp_path, monkeypatch):
    """The patterns find what they are meant to, in comments as the headers had them before the
    rule, and let code and the figures that are no measurement through (a size that is a design
    constant, such as a queue's, needs its line in DESIGN)."""
    header = tmp_path / "firmware" / "include" / "lsvd" / "x.h"
    header.parent.mkdir(parents=True)
    header.write_text(
        "/* Time: 54 flops worst case; about 1,010 flops with\n"
        " * lsvd_factorise(). 2 + 4 + 2 flops.\n"
        " * Memory: one lsvd_robot is 492 bytes (about 1.9 KiB; 3.8 KB less on a Cortex-M4F).\n"
        " * 2,360 instructions a cycle; about 4.6 ns on x86-64; 4 to 10 cycles more. */\n"
        "#define QUEUE 64 /* frames held at most, 64 KiB of them */\n"
        "// 12 flops here\n"
        'static const char *s = "a string of 13 flops is not a comment";\n'
        "/* the stream's timeout: 3 cycles; a queue of 64 frames; 140 Hz; 1 degree */\n"
    )
    found = [figure for figure, _ in measured_figures(tmp_path, header)]
    assert found == [
        "54 flops",
        "1,010 flops",
        "2 + 4 + 2 flops",
        "492 bytes",
        "1.9 KiB",
        "3.8 KB",
        "2,360 instructions",
        "4.6 ns",
        "4 to 10 cycles more",
        "64 KiB",
        "12 flops",
    ]
    design = [*DESIGN, ("firmware/include/lsvd/x.h", "frames held at most", "a queue's size")]
    monkeypatch.setattr(sys.modules[__name__], "DESIGN", design)
    assert "64 KiB" not in [figure for figure, _ in measured_figures(tmp_path, header)]
