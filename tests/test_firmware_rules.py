"""The firmware's portability rules: headers, heap, I/O, globals."""

from __future__ import annotations

import re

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
