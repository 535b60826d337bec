"""The shape of the code: functions short enough to read at once, a CLI that only parses.

Limits: a C function in firmware/ or sim/ under 120 lines, a Python function in host/ under 80,
host/lsvd/cli.py under 200 lines. A C function is counted from the first line of its signature to
its closing brace (the style of .clang-format puts both braces of a function at column 0).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
C_LIMIT = 120
PY_LIMIT = 80
CLI_LIMIT = 200


def c_functions(path: Path) -> list[tuple[str, int]]:
    """(signature's first line, length in lines) of every function defined in a C file."""
    lines = path.read_text().splitlines()
    found: list[tuple[str, int]] = []
    start = -1
    for i, line in enumerate(lines):
        if line == "{":
            start = i - 1
            while start > 0:
                above = lines[start - 1]
                if not above.strip() or above.endswith((";", "*/", "}")) or above[:1] in "#/ }":
                    break
                start -= 1
        elif line.startswith("}") and start >= 0:
            found.append((lines[start].strip(), i - start + 1))
            start = -1
    return found


def python_functions(path: Path) -> list[tuple[str, int]]:
    tree = ast.parse(path.read_text())
    return [
        (node.name, (node.end_lineno or node.lineno) - node.lineno + 1)
        for node in ast.walk(tree)
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)
    ]


def test_the_counter_sees_every_c_function():
    # one definition per public prototype at least: the counter finds what the compiler would
    text = (ROOT / "firmware/src/jerk.c").read_text()
    defined = re.findall(r"^[a-z_].*\b(lsvd_jerk_\w+)\(", text, flags=re.M)
    counted = [sig for sig, _ in c_functions(ROOT / "firmware/src/jerk.c")]
    assert defined and all(any(name + "(" in sig for sig in counted) for name in defined)


def test_c_functions_are_short():
    long = [
        f"{path.relative_to(ROOT)}: {sig} ({n} lines)"
        for folder in ("firmware", "sim")
        for path in sorted((ROOT / folder).rglob("*.c"))
        for sig, n in c_functions(path)
        if n >= C_LIMIT
    ]
    assert not long, "C functions of 120 lines or more:\n" + "\n".join(long)


def test_python_functions_are_short():
    long = [
        f"{path.relative_to(ROOT)}: {name} ({n} lines)"
        for path in sorted((ROOT / "host").rglob("*.py"))
        for name, n in python_functions(path)
        if n >= PY_LIMIT
    ]
    assert not long, "Python functions of 80 lines or more:\n" + "\n".join(long)


def test_the_cli_only_parses():
    n = len((ROOT / "host/lsvd/cli.py").read_text().splitlines())
    assert n < CLI_LIMIT, f"host/lsvd/cli.py has {n} lines"
