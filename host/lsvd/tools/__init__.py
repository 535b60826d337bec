"""The research and documentation tools: ``lsvd-bench``, ``lsvd-paper``, ``lsvd-compare``,
``lsvd-sweep``, the flop counts, the sizes, the Cortex-M4F reports, the imported arms they count
and run (``lsvd.tools.arm``) and the generated blocks of the docs.

They are installed with the package but need the ``tools`` extra to plot (matplotlib,
``pip install 'lsvd[tools]'``); the runtime (``lsvd.kernel``, ``lsvd.controller``,
``lsvd.host``, ``lsvd.cli`` ...) never imports them at import time, so an installation without
the extra runs the controller and the CAN host.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
"""The checkout the tools read and write (docs/, bench/, build/): host/lsvd/tools/ lies three
levels below it. In an installed package it is a folder without them, where the docs' blocks are
not found and so not written (``docblock.replace``)."""

EXTRA = "pip install 'lsvd[tools]'"


def need_matplotlib(prog: str) -> None:
    """Return when matplotlib imports; otherwise print one line saying that ``prog`` needs the
    tools extra and how to install it, and exit with status 2 (the status of a usage error), so
    that a tool that plots stops before it measures anything rather than with a traceback at its
    end."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        print(f"{prog} needs the tools extra: {EXTRA}", file=sys.stderr)
        raise SystemExit(2) from None
