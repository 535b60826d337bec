"""setuptools hooks (everything else is in pyproject.toml): the cffi extension modules, compiled
from the firmware's sources at install time (host/lsvd/_build.py), and the protocol's files
(firmware/lsvd.dbc, firmware/lsvd.eds) as package data, copied from the firmware at build time so
that the repository holds one copy."""

from __future__ import annotations

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent
DATA = ("lsvd.dbc", "lsvd.eds")


class BuildWithProtocolFiles(build_py):
    def run(self) -> None:
        super().run()
        target = Path(self.build_lib) / "lsvd" / "data"
        target.mkdir(parents=True, exist_ok=True)
        for name in DATA:
            shutil.copyfile(ROOT / "firmware" / name, target / name)


setup(
    cmdclass={"build_py": BuildWithProtocolFiles},
    cffi_modules=["host/lsvd/_build.py:ffi_f32", "host/lsvd/_build.py:ffi_f64"],
)
