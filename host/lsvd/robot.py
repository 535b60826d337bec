"""Robot models: the firmware's presets and custom parameters, as hashable values."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

PRESETS: tuple[str, ...] = ("irb2000", "zebra0", "scara", "puma560", "irb140", "kr5")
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
    skeleton, docs/paper.md, frame conventions: ``params = (l1, l2, l3bar, l5)``) or ``"scara"``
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
    def _custom(
        cls,
        kind: str,
        params: Sequence[float],
        q_min: Sequence[float] | None,
        q_max: Sequence[float] | None,
        qdot_max: Sequence[float] | None,
    ) -> Robot:
        values = tuple(float(v) for v in params)
        return cls(
            kind=kind,
            name=f"{kind}{values}",
            params=values,
            q_min=_six("q_min", q_min),
            q_max=_six("q_max", q_max),
            qdot_max=_six("qdot_max", qdot_max),
        )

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
        return cls._custom("pks", (l1, l2, l3bar, l5), q_min, q_max, qdot_max)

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
        return cls._custom("scara", (d1, l1, l2, l5), q_min, q_max, qdot_max)

    @classmethod
    def from_dh(
        cls,
        d: Sequence[float],
        a: Sequence[float],
        alpha: Sequence[float],
        offset: Sequence[float] | None = None,
        *,
        prismatic: Sequence[bool] | None = None,
        degrees: bool = False,
        base: Sequence[Sequence[float]] | None = None,
        tool: Sequence[Sequence[float]] | None = None,
        name: str = "dh",
        q_min: Sequence[float] | None = None,
        q_max: Sequence[float] | None = None,
        qdot_max: Sequence[float] | None = None,
    ) -> Robot:
        """A robot from a standard DH table (per joint ``d``, ``a``, ``alpha``, joint ``offset``).

        Frame i-1 -> i is Rz(q + offset) Tz(d) Tx(a) Rx(alpha). Angles are radians unless
        ``degrees``. ``base`` (world <- frame 0) and ``tool`` (frame 6 <- tool) are 4x4
        homogeneous transforms; the tool point is the tool frame's origin (frame 6 by default).
        The firmware checks that the arm belongs to the family (joint 1 perpendicular to joint 2,
        joints 2 and 3 parallel, a spherical wrist with 4 perpendicular to 5 perpendicular to 6;
        SCARA when joint 3 is prismatic) and refuses it with the violated condition otherwise.
        """
        k = math.pi / 180.0 if degrees else 1.0
        cols = {
            "d": _six("d", d),
            "a": _six("a", a),
            "alpha": _six("alpha", [v * k for v in alpha]),
            "offset": _six("offset", [v * k for v in (offset if offset is not None else [0] * 6)]),
        }
        mask = 0
        if prismatic is not None:
            flags = list(prismatic)
            if len(flags) != 6:
                raise ValueError(f"prismatic needs 6 values, got {len(flags)}")
            mask = sum(1 << i for i, f in enumerate(flags) if f)
        extra: list[tuple[str, float]] = [("prismatic", float(mask))]
        for label, transform in (("base", base), ("tool", tool)):
            if transform is None:
                continue
            rows = [tuple(float(x) for x in row) for row in transform]
            if len(rows) != 4 or any(len(r) != 4 for r in rows):
                raise ValueError(f"{label} must be a 4x4 homogeneous transform")
            if not all(math.isfinite(x) for r in rows for x in r):
                raise ValueError(f"{label} must be finite")
            extra.extend((f"{label}{i}", x) for i, x in enumerate(v for r in rows for v in r))
        params = tuple(v for key in ("d", "a", "alpha", "offset") for v in cols[key] or ())
        return cls(
            kind="dh",
            name=name,
            params=params,
            q_min=_six("q_min", q_min),
            q_max=_six("q_max", q_max),
            qdot_max=_six("qdot_max", qdot_max),
            extra=tuple(extra),
        )

    def transform(self, label: str) -> tuple[float, ...] | None:
        """The 16 row-major values of the ``base`` or ``tool`` transform of a DH robot."""
        values = tuple(v for key, v in self.extra if key.startswith(label) and key != label)
        return values if len(values) == 16 else None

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
