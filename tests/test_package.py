"""The package installs and works outside the checkout: a wheel built from this source tree
(pip wheel, in pip's isolated build environment: the cffi extension modules are compiled from
firmware/src at build time), installed into a fresh virtual environment in a temporary
directory, then used from there: the kernel, the controller, the protocol's files as package
data, the `lsvd-host` command."""

from __future__ import annotations

import subprocess
import sys
import venv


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
    assert r.returncode == 0 and r.stdout.strip() == "12", r.stdout + r.stderr
    host = env_dir / "bin" / "lsvd-host"
    r = subprocess.run([str(host), "eds"], capture_output=True, text=True, cwd=work, timeout=120)
    assert r.returncode == 0 and r.stdout == (root / "firmware" / "lsvd.eds").read_text()
    r = subprocess.run([str(host), "run", "--help"], capture_output=True, text=True, cwd=work)
    assert r.returncode == 0 and "Exit status" in r.stdout
