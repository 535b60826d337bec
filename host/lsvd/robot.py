"""Robot models: the firmware's presets and custom parameters, as hashable values."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

PRESETS: tuple[str, ...] = ("irb2000", "zebra0", "scara")
"""Preset names accepted wherever a robot is expected (see README: Robot presets)."""

Limits = tuple[float, float, float, float, float, float]


def _six(name: str, values: Sequence[float] | None) -> Limits | None:
    if values is None:
        return None
    out = tuple(float(v) for v in values)
    if len(out) != 6:
        raise ValueError(f"{name} needs 6 values, got {len(out)}")
    if not all(math.isfinite(v) for v in out):
        raise ValueError(f"{name} must be finite, got {out}")
    return out  # type: ignore[return-value]


@dataclass(frozen=True)
class Robot:
    """A robot model the firmware can build.

    ``kind`` is ``"preset"`` (``params`` empty, ``name`` the preset), ``"pks"`` (the paper's
    skeleton, SPEC section 1: ``params = (l1, l2, l3bar, l5)``) or ``"scara"``
    (``params = (d1, l1, l2, l5)``). Limits left as ``None`` keep the firmware's.
    """

    kind: str
    name: str
    params: tuple[float, ...] = ()
    q_min: Limits | None = None
    q_max: Limits | None = None
    qdot_max: Limits | None = None
    extra: tuple[tuple[str, float], ...] = field(default=(), compare=True)

    @classmethod
    def preset(cls, name: str) -> Robot:
        if name not in PRESETS:
            raise ValueError(f"unknown robot preset {name!r}; known presets: {', '.join(PRESETS)}")
        return cls(kind="preset", name=name)

    @classmethod
    def pks(
        cls,
        l1: float,
        l2: float,
        l3bar: float,
        l5: float,
        *,
        q_min: Sequence[float] | None = None,
        q_max: Sequence[float] | None = None,
        qdot_max: Sequence[float] | None = None,
    ) -> Robot:
        """The paper's PUMA-type skeleton with custom lengths (metres)."""
        params = tuple(float(v) for v in (l1, l2, l3bar, l5))
        return cls(
            kind="pks",
            name=f"pks{params}",
            params=params,
            q_min=_six("q_min", q_min),
            q_max=_six("q_max", q_max),
            qdot_max=_six("qdot_max", qdot_max),
        )

    @classmethod
    def scara(
        cls,
        d1: float,
        l1: float,
        l2: float,
        l5: float,
        *,
        q_min: Sequence[float] | None = None,
        q_max: Sequence[float] | None = None,
        qdot_max: Sequence[float] | None = None,
    ) -> Robot:
        """A SCARA with a spherical wrist (paper section 2.5) with custom lengths (metres)."""
        params = tuple(float(v) for v in (d1, l1, l2, l5))
        return cls(
            kind="scara",
            name=f"scara{params}",
            params=params,
            q_min=_six("q_min", q_min),
            q_max=_six("q_max", q_max),
            qdot_max=_six("qdot_max", qdot_max),
        )

    @classmethod
    def of(cls, robot: str | Robot) -> Robot:
        """A Robot from a preset name or a Robot."""
        if isinstance(robot, Robot):
            return robot
        if isinstance(robot, str):
            return cls.preset(robot)
        raise ValueError(
            f"robot must be a preset name or an lsvd.Robot, got {type(robot).__name__}"
        )
