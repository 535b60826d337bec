"""The firmware's controller (``lsvd_controller_step``, the code behind ``next_path_point``).

``Controller`` runs one controller instance in-process through cffi, the same float or double
build of the firmware that the simulator links, so a trajectory computed here can be compared
with one from ``lsvd-sim`` or received over CAN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from . import kernel
from .robot import Robot

OK = 0
ERR_NOT_CONFIGURED = 1
ERR_INVALID_INPUT = 2
ERR_JOINT_LIMIT = 3
ERR_TARGET_TIMEOUT = 4
ERR_SOLVER = 5
ERR_NUMERIC = 6
ERR_INVALID_TARGET = 7
ERR_TARGET_UNREACHABLE = 8
ERR_TARGET_JUMP = 9
ERR_TARGET_FEEDFORWARD = 10
ERR_TARGET_TURN = 11

LIMIT_SPEED = 1
LIMIT_STEP = 2
LIMIT_POSITION = 4
LIMIT_TOOL = 8

# lsvd_controller_config fields that bound the motion, in the binding's order; None keeps the
# preset's default (controller.h).
LIMIT_FIELDS = (
    "target_jump_max",
    "target_turn_max",
    "tool_speed_max",
    "tool_angular_speed_max",
    "tool_accel_max",
    "tool_angular_accel_max",
    "limit_tolerance",
)

SCENARIOS = {"paper": 0, "zebra": 1, "stream": 2}
PAPER_Q0_DEG = (0.0, 120.0, -60.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Status:
    """What the controller reports after a step (lsvd_controller_status)."""

    cycle: int
    fault: int
    regions: int
    limited: int
    t: float
    pos_err: float
    ori_err: float
    position: npt.NDArray[np.float64]
    qdot: npt.NDArray[np.float64]
    twist: npt.NDArray[np.float64]  # J(current_angle) qdot, the tool twist [v; w] commanded


class Controller:
    """One controller instance; ``step`` is one call of next_path_point.

    The keyword arguments of ``LIMIT_FIELDS`` (metres, radians, seconds) override the preset's
    Cartesian limits and target checks; 0 turns one off."""

    def __init__(
        self,
        robot: str | Robot = "irb2000",
        *,
        method: str = "lsvd",
        scenario: str | None = None,
        eps: float = 0.04,
        gain: float = 20.0,
        rate_hz: float = 140.0,
        step_max: float | None = None,
        target_timeout_cycles: int = 3,
        precision: str = "float32",
        **limits: float,
    ) -> None:
        unknown = set(limits) - set(LIMIT_FIELDS)
        if unknown:
            raise TypeError(f"unknown limits {sorted(unknown)}; known: {', '.join(LIMIT_FIELDS)}")
        if method not in kernel.METHODS:
            raise ValueError(f"method must be one of {tuple(kernel.METHODS)}, got {method!r}")
        model = Robot.of(robot)
        if scenario is None:
            scenario = "zebra" if model.name == "zebra0" else "paper"
        if scenario not in SCENARIOS:
            raise ValueError(f"scenario must be one of {tuple(SCENARIOS)}, got {scenario!r}")
        self._mod = kernel._module(precision)
        ffi, lib = self._mod.ffi, self._mod.lib
        self._robot = kernel.c_robot(model, precision)
        self._ctrl = ffi.new("lsvd_controller *")
        rc = lib.lsvdpy_controller_init(
            self._ctrl,
            self._robot,
            model.name.encode(),
            kernel.METHODS[method],
            float(eps),
            float(gain),
            float(rate_hz),
            -1.0 if step_max is None else float(step_max),
            SCENARIOS[scenario],
            int(target_timeout_cycles),
            ffi.from_buffer(
                "double[]",
                np.array([float(limits.get(k, math.nan)) for k in LIMIT_FIELDS]),
            ),
        )
        if rc != 0:
            raise ValueError(f"the controller refused the configuration (code {rc})")
        self.rate_hz = float(rate_hz)

    def step(
        self, current_angle: npt.ArrayLike, current_force: npt.ArrayLike | None = None
    ) -> tuple[int, npt.NDArray[np.float64]]:
        """One sample: ``(return code, next_angle)``. NaN inputs are passed on as they are (the
        firmware answers them with a safe stop)."""
        ffi, lib = self._mod.ffi, self._mod.lib
        cur = np.ascontiguousarray(np.asarray(current_angle, dtype=np.float64).reshape(6))
        force = np.zeros(6) if current_force is None else current_force
        f = np.ascontiguousarray(np.asarray(force, dtype=np.float64).reshape(6))
        nxt = np.empty(6)
        rc = lib.lsvdpy_controller_step(
            self._ctrl,
            ffi.from_buffer("double[]", cur),
            ffi.from_buffer("double[]", nxt),
            ffi.from_buffer("double[]", f),
        )
        return int(rc), nxt

    @property
    def status(self) -> Status:
        out = np.empty(22)
        self._mod.lib.lsvdpy_controller_status(
            self._ctrl, self._mod.ffi.from_buffer("double[]", out)
        )
        return Status(
            cycle=int(out[0]),
            fault=int(out[1]),
            regions=int(out[2]),
            limited=int(out[3]),
            t=float(out[4]),
            pos_err=float(out[5]),
            ori_err=float(out[6]),
            position=out[7:10].copy(),
            qdot=out[10:16].copy(),
            twist=out[16:22].copy(),
        )

    def missed(self, periods: int) -> None:
        """The caller skipped ``periods`` samples (lsvd_controller_missed)."""
        self._mod.lib.lsvdpy_controller_missed(self._ctrl, int(periods))

    def set_target(
        self, position: npt.ArrayLike, rotation: npt.ArrayLike, velocity: npt.ArrayLike
    ) -> int:
        """Streaming: the newest complete target (p_d, R_d, xdot_d). Returns 0 or the ERR_*
        code of the check that refused it (the previous target is kept)."""
        ffi = self._mod.ffi
        p = np.ascontiguousarray(np.asarray(position, dtype=np.float64).reshape(3))
        r = np.ascontiguousarray(np.asarray(rotation, dtype=np.float64).reshape(9))
        v = np.ascontiguousarray(np.asarray(velocity, dtype=np.float64).reshape(6))
        return int(
            self._mod.lib.lsvdpy_controller_set_target(
                self._ctrl,
                ffi.from_buffer("double[]", p),
                ffi.from_buffer("double[]", r),
                ffi.from_buffer("double[]", v),
            )
        )


def fault_text(code: int) -> str:
    """The firmware's description of a step fault (ERR_*) or of a negative error code."""
    return kernel.error_text(code)


def closed_loop(
    controller: Controller, q0: npt.ArrayLike, cycles: int
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int32]]:
    """The simulator's ideal plant in Python: the joints follow every command exactly.
    Returns the joint angles sampled at each cycle ``(cycles, 6)`` and the return codes."""
    q = np.asarray(q0, dtype=np.float64).copy()
    qs = np.empty((cycles, 6))
    codes = np.empty(cycles, dtype=np.int32)
    for k in range(cycles):
        qs[k] = q
        codes[k], q = controller.step(q)
    return qs, codes
