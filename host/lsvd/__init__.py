"""lsvd: the local SVD inverse of robot Jacobians, from Python.

``lsvd.kernel`` binds the firmware (cffi, compiled from ``firmware/``); ``lsvd.Robot`` names a
robot model, a preset or custom parameters; ``lsvd.controller``, ``lsvd.host`` and ``lsvd.cli``
run the controller and the CAN host. The research and documentation tools are ``lsvd.tools``,
whose plots need the ``tools`` extra (``pip install 'lsvd[tools]'``).
"""

from __future__ import annotations

from .robot import PRESETS, Robot

__all__ = ["PRESETS", "Robot"]
__version__ = "0.1.0"
