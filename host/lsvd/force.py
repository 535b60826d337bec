"""``lsvd.force``: a run that presses the tool onto a surface (``lsvd-host run --force N``).

Before NMT start the host writes the node's hybrid force/position law by SDO (0x2402, force.h,
docs/canopen.md) and tares the sensor (0x2401); during the run it reads the measured wrench of
each cycle from Wrench1..2 (TPDO7-8) and reports the force along the setpoint.

The force is one push of ``newtons`` along one axis, the task frame's z:
  - ``world`` (the default): F_d = (0, 0, -N) in the world frame, the tool pushing down, as onto
    a table; the arm's orientation does not matter;
  - ``tool``: F_d = (0, 0, +N) in the tool frame, the tool pushing along its own z (the
    approach axis, out of the flange), onto whatever it points at.
The other axes follow the path. force.h's F is the force the tool applies to its environment,
F = -R_task^T R6 f with f the sensor's reading in the tool frame: the measured push along the
setpoint's direction d (unit, frame 0) is F . d = -(R6 f) . d."""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from . import kernel

HYBRID = 0x2402  # hybrid force control (REC): the subs below, firmware/lsvd.eds
GUARD = 0x2400  # the force sensor and its guard (REC): 6 the force limit, N
TARE = (0x2401, 0, 0x65726174)  # "tare": the bias becomes the reading less the tool's weight
FRAMES = {"tool": 0, "world": 1}
RATE_HZ = kernel.defaults().rate_hz


@dataclass(frozen=True)
class ForceOptions:
    """The push: ``newtons`` (> 0) along the ``frame``'s z (above); ``approach_speed`` (m/s)
    toward the surface before contact; ``stiffness`` (N/m): the stiffest surface expected, from
    which the admittance K_f = 0.5 rate / stiffness keeps the loop stable (force.h: K_f k dt <
    1); contact from ``contact`` of the push (a fraction), lost below half of that for
    ``release_s`` (s); ``force_max`` (N) the guard's limit, which stops the arm (a latched stop,
    force.h), three times the push when None."""

    newtons: float
    frame: str = "world"
    approach_speed: float = 0.01
    stiffness: float = 1e5
    contact: float = 0.2
    release_s: float = 0.1
    force_max: float | None = None

    @property
    def guard(self) -> float:
        """The guard's force limit (N, 0x2400:6): ``force_max``, or three times the push."""
        return 3.0 * self.newtons if self.force_max is None else self.force_max

    @property
    def setpoint(self) -> tuple[float, float, float]:
        return (0.0, 0.0, self.newtons if self.frame == "tool" else -self.newtons)

    @property
    def gain(self) -> float:
        return 0.5 * RATE_HZ / self.stiffness

    @property
    def contact_force(self) -> float:
        return self.contact * self.newtons

    def writes(self) -> list[tuple[int, int, bytes, str]]:
        """The SDO downloads (index, sub, data, what) of the law, the axes selected last: the
        node checks the whole law at each write, and a selection needs the rest on."""
        f32 = lambda x: struct.pack("<f", x)  # noqa: E731
        release = max(1, round(self.release_s * RATE_HZ))
        out = [(GUARD, 6, f32(self.guard), f"guard {self.guard:g} N (0x2400:6)")]
        out += [(HYBRID, 2, bytes([FRAMES[self.frame]]), f"task frame {self.frame}")]
        out += [
            (HYBRID, 3 + k, f32(v), f"setpoint {'xyz'[k]} {v:g} N")
            for k, v in enumerate(self.setpoint)
        ]
        out += [
            (HYBRID, 6, f32(self.gain), f"admittance {self.gain:.3g} m/(N s)"),
            (HYBRID, 7, f32(self.stiffness), f"stiffest surface {self.stiffness:g} N/m"),
            (HYBRID, 8, f32(self.approach_speed), f"approach {self.approach_speed:g} m/s"),
            (HYBRID, 9, f32(self.contact_force), f"contact {self.contact_force:g} N"),
            (HYBRID, 10, f32(0.5 * self.contact_force), "release at half of it"),
            (HYBRID, 11, release.to_bytes(4, "little"), f"after {release} samples"),
            (HYBRID, 1, bytes([4]), "z force-controlled"),
        ]
        return out

    def direction(self, pose: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """The push's unit direction d in the world at the tool ``pose`` (4x4, world frame): the
        world's -z, or the tool's z."""
        if self.frame == "tool":
            return np.asarray(pose, dtype=float)[:3, 2].copy()
        return np.array([0.0, 0.0, -1.0])

    def push(self, robot: object, q: npt.ArrayLike, wrench: npt.ArrayLike) -> float:
        """The measured push along the setpoint (N) of a cycle's joint command ``q`` and its
        wrench f (sensor frame): F . d = -(R6 f) . d, the tool pushing its environment back."""
        T = kernel.forward(robot, q)  # type: ignore[arg-type]
        f = np.asarray(wrench, dtype=float)[:3]
        return float(-(T[:3, :3] @ f) @ self.direction(T))


class ForceStats:
    """The measured push of the cycles from the first at or above the contact force on: mean,
    RMS error against the setpoint, peak; bounded memory."""

    def __init__(self, options: ForceOptions) -> None:
        self.options = options
        self.count = 0
        self.total = 0.0
        self.squares = 0.0
        self.peak = 0.0

    def add(self, push: float) -> None:
        if self.count == 0 and push < self.options.contact_force:
            self.peak = max(self.peak, push)
            return
        self.count += 1
        self.total += push
        self.squares += (push - self.options.newtons) ** 2
        self.peak = max(self.peak, push)

    @property
    def mean(self) -> float:
        return self.total / self.count if self.count else math.nan

    @property
    def rms_error(self) -> float:
        return math.sqrt(self.squares / self.count) if self.count else math.nan

    def text(self) -> str:
        o = self.options
        if self.count == 0:
            return (
                f"  force: no contact (setpoint {o.newtons:g} N along the {o.frame}'s "
                f"{'z' if o.frame == 'tool' else '-z'}; peak {self.peak:.2f} N)"
            )
        return (
            f"  force along the {o.frame}'s {'z' if o.frame == 'tool' else '-z'}: mean "
            f"{self.mean:.2f} N of {o.newtons:g} N, RMS error {self.rms_error:.2f} N, peak "
            f"{self.peak:.2f} N over {self.count} cycles in contact"
        )
