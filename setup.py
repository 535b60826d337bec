"""setuptools hook: the package carries the protocol's files (firmware/lsvd.dbc, firmware/lsvd.eds)
as package data, copied from the firmware at build time so that there is one copy in the
repository. Everything else is in pyproject.toml."""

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


setup(cmdclass={"build_py": BuildWithProtocolFiles})
