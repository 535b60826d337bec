"""The package installs and works outside the checkout: a wheel built from this source tree
(pip wheel, in pip's isolated build environment: the cffi extension modules are compiled from
firmware/src at build time), installed into a fresh virtual environment in a temporary
directory, then used from there: the kernel, the controller, the protocol's files as package
data, the `lsvd-host` command; without the tools extra, which brings matplotlib. And the runtime
imports without matplotlib or the tools, which say what they need."""

from __future__ import annotations

import subprocess
import sys
import venv

import pytest
from lsvd import protocol

EXTRA = "pip install 'lsvd[tools]'"


def test_a_wheel_installs_and_works_outside_the_checkout(root, tmp_path):
    wheels = tmp_path / "wheels"
    r = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", str(root), "-w", str(wheels)],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    (wheel,) = wheels.glob("lsvd-*.whl")
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=True)
    python = env_dir / "bin" / "python"
    r = subprocess.run(
        [str(python), "-m", "pip", "install", "-q", str(wheel)],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    work = tmp_path / "elsewhere"
    work.mkdir()
    probe = (
        "import lsvd, numpy as np\n"
        "from lsvd import kernel, protocol\n"
        "from lsvd.controller import Controller, PAPER_Q0_DEG\n"
        f"assert lsvd.__file__.startswith({str(env_dir)!r}), lsvd.__file__\n"
        "assert protocol.dbc_path().parent.name == 'data' and protocol.eds_path().exists()\n"
        "T = kernel.forward('irb2000', np.zeros(6))\n"
        "assert np.allclose(T[:3, 3], [0, 1.8, 0.75])\n"
        "code, nxt = Controller().step(np.radians(PAPER_Q0_DEG))\n"
        "assert code == 0 and np.all(np.isfinite(nxt))\n"
        "print(len(protocol.database(5).messages))\n"
    )
    r = subprocess.run(
        [str(python), "-c", probe], capture_output=True, text=True, cwd=work, timeout=120
    )
    messages = len(protocol.database().messages)  # this checkout's DBC, node 1
    assert r.returncode == 0 and r.stdout.strip() == str(messages), r.stdout + r.stderr
    host = env_dir / "bin" / "lsvd-host"
    r = subprocess.run([str(host), "eds"], capture_output=True, text=True, cwd=work, timeout=120)
    assert r.returncode == 0 and r.stdout == (root / "firmware" / "lsvd.eds").read_text()
    r = subprocess.run([str(host), "run", "--help"], capture_output=True, text=True, cwd=work)
    assert r.returncode == 0 and "Exit status" in r.stdout
    # without the tools extra: no matplotlib, and a tool that plots says what to install
    r = subprocess.run(
        [str(python), "-c", "import importlib.util as u; print(u.find_spec('matplotlib'))"],
        capture_output=True,
        text=True,
        cwd=work,
    )
    assert r.returncode == 0 and r.stdout == "None\n", r.stdout + r.stderr
    sim = root / "build" / "lsvd-sim"
    paper = env_dir / "bin" / "lsvd-paper"
    r = subprocess.run(
        [str(paper), "--sim", str(sim), "--out", "paper"], capture_output=True, text=True, cwd=work
    )
    assert r.returncode == 2 and r.stderr == "lsvd-paper needs the tools extra: " + EXTRA + "\n"


# Run first in a subprocess: every "matplotlib..." import fails, as where the tools extra is not
# installed.
HIDE_MATPLOTLIB = """
import importlib.abc, sys


class NoMatplotlib(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == "matplotlib" or name.startswith("matplotlib."):
            raise ImportError(f"no module named {name!r} (hidden)")
        return None


sys.meta_path.insert(0, NoMatplotlib())
try:
    import matplotlib
except ImportError:
    pass
else:
    raise SystemExit("matplotlib is not hidden")
"""


def test_the_runtime_imports_without_matplotlib_or_the_tools(root):
    """Every module of the runtime (lsvd's own, lsvd.tools and the build script aside) imports
    where matplotlib cannot be, and none of them brings in matplotlib or lsvd.tools."""
    probe = HIDE_MATPLOTLIB + (
        "import importlib, pkgutil\n"
        "import lsvd\n"
        "names = sorted(m.name for m in pkgutil.iter_modules(lsvd.__path__)\n"
        "               if not m.ispkg and not m.name.startswith(('_build', '_kernel')))\n"
        "for name in names:\n"
        "    importlib.import_module('lsvd.' + name)\n"
        "loaded = [m for m in sys.modules if m.startswith(('matplotlib', 'lsvd.tools'))]\n"
        "assert not loaded, loaded\n"
        "from lsvd import kernel\n"
        "assert kernel.defaults().gain > 0\n"
        "print(' '.join(names))\n"
    )
    r = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, cwd=root, timeout=120
    )
    assert r.returncode == 0, r.stdout + r.stderr
    runtime = {"cli", "controller", "eds", "host", "kernel", "paths", "protocol", "robot", "run"}
    assert runtime | {"sdo", "settings", "simulator"} <= set(r.stdout.split())


@pytest.mark.parametrize(
    ("module", "prog", "args"),
    [
        ("lsvd.tools.paper", "lsvd-paper", ["--sim", "build/lsvd-sim", "--no-realtime"]),
        ("lsvd.tools.bench", "lsvd-bench", []),
        ("lsvd.tools.compare", "lsvd-compare", ["--sim", "build/lsvd-sim"]),
    ],
)
def test_a_plotting_tool_without_matplotlib_says_so_and_exits_2(root, tmp_path, module, prog, args):
    """Without matplotlib a tool that plots stops before it runs anything, with one line that
    says how to install what it needs, not a traceback."""
    out = tmp_path / "out"
    probe = HIDE_MATPLOTLIB + (
        "import runpy\n"
        f"sys.argv = [{prog!r}, *{args!r}, '--out', {str(out)!r}]\n"
        f"runpy.run_module({module!r}, run_name='__main__')\n"
    )
    r = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, cwd=root, timeout=120
    )
    assert r.returncode == 2, r.stdout + r.stderr
    assert r.stderr == f"{prog} needs the tools extra: {EXTRA}\n"
    assert r.stdout == "" and not out.exists()
