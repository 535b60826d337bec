"""lsvd: the local SVD inverse of robot Jacobians, from Python.

``lsvd.kernel`` binds the firmware (cffi, compiled from ``firmware/``); ``lsvd.Robot`` names a
robot model, a preset or custom parameters.
"""

from __future__ import annotations

from .robot import PRESETS, Robot

__all__ = ["PRESETS", "Robot"]
__version__ = "0.1.0"
