"""Robot models: the firmware's presets and custom parameters, as hashable values."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from .robotfile import RobotDescription

PRESETS: tuple[str, ...] = ("irb2000", "zebra0", "scara", "puma560", "irb140", "kr5")
"""Preset names accepted wherever a robot is expected (see README: Robot presets)."""

Limits = tuple[float, float, float, float, float, float]


STRUCTURES: tuple[str, ...] = ("pks", "scara")
"""The structures of ``Robot.from_joints``, in the firmware's order (robot.h, lsvd_structure)."""

IDENTITY: tuple[tuple[float, ...], ...] = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def _floats(
    name: str, values: Sequence[Sequence[float]] | Sequence[float], shape: tuple[int, ...]
) -> tuple[float, ...]:
    """``values`` as a flat tuple of floats of that shape (rows of a matrix, or a vector).

    Raises ValueError when the shape is not ``shape`` or a value is not finite.
    """
    try:
        if len(shape) == 2:
            rows = [tuple(float(x) for x in row) for row in values]  # type: ignore[union-attr]
            ok = len(rows) == shape[0] and all(len(r) == shape[1] for r in rows)
            flat = tuple(x for r in rows for x in r)
        else:
            flat = tuple(float(x) for x in values)  # type: ignore[arg-type]
            ok = len(flat) == shape[0]
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numbers of shape {shape}") from exc
    if not ok:
        raise ValueError(f"{name} must have shape {shape}")
    if not all(math.isfinite(x) for x in flat):
        raise ValueError(f"{name} must be finite")
    return flat


def _compose(outer: tuple[float, ...], inner: tuple[float, ...]) -> tuple[float, ...]:
    """Two placements (row-major rotation, 9 values, then position, 3) composed, outer after
    inner: R = R_o R_i, t = R_o t_i + t_o."""
    ro, to, ri, ti = outer[:9], outer[9:], inner[:9], inner[9:]
    rot = tuple(
        sum(ro[3 * i + k] * ri[3 * k + j] for k in range(3)) for i in range(3) for j in range(3)
    )
    pos = tuple(sum(ro[3 * i + k] * ti[k] for k in range(3)) + to[i] for i in range(3))
    return rot + pos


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
    """A robot model the firmware can build: a frozen, hashable value (``lsvd.kernel`` caches
    the firmware's robot per value). Build one with ``preset``, ``pks``, ``scara``, ``from_dh``,
    ``from_joints`` or ``of``, and place it with ``mounted``; the firmware checks it when it is
    first used (``lsvd.kernel.c_robot``).

    ``kind`` is ``"preset"`` (``params`` empty, ``name`` the preset), ``"pks"`` (the paper's
    skeleton, docs/paper.md, frame conventions: ``params = (l1, l2, l3bar, l5)``, m),
    ``"scara"`` (``params = (d1, l1, l2, l5)``, m), ``"dh"`` (``params`` the 24 values of the
    columns d, a, alpha, offset of a DH table, m and rad; ``extra`` the prismatic mask and the
    base and tool transforms) or ``"joints"`` (``params``: the structure's index in
    ``STRUCTURES``, the prismatic mask, the 18 axis and 18 point values joint by joint, the tool
    rotation (9, row-major) and position (3), the mount rotation (9) and position (3): 62
    values, ``from_joints``). ``mount`` is empty or 12 values, a rotation (9, row-major) and a
    position (3, m): where the robot's own world frame (its base frame) sits in the world
    (``mounted``); every Cartesian quantity of ``lsvd.kernel`` and ``lsvd.controller`` is in
    that world frame. ``q_min``, ``q_max`` (rad, m for a prismatic joint),
    ``qdot_max`` (rad/s, m/s), ``qddot_max`` (rad/s^2, m/s^2) and ``qdddot_max`` (rad/s^3,
    m/s^3) are 6 values each; limits left as ``None`` keep the firmware's (a preset's own, or
    +-pi rad, 5 rad/s, 50 rad/s^2 and 5000 rad/s^3; a joint's acceleration limit defaults to its
    speed limit over 0.1 s, its jerk limit to the acceleration limit used over 0.01 s).
    """

    kind: str
    name: str
    params: tuple[float, ...] = ()
    q_min: Limits | None = None
    q_max: Limits | None = None
    qdot_max: Limits | None = None
    qddot_max: Limits | None = None
    qdddot_max: Limits | None = None
    extra: tuple[tuple[str, float], ...] = field(default=(), compare=True)
    mount: tuple[float, ...] = ()
    file: str | None = field(default=None, compare=False)
    """The robot file it was loaded from (``Robot.load``), for tools that pass it on."""

    @classmethod
    def preset(cls, name: str) -> Robot:
        """The firmware's preset ``name`` (one of ``PRESETS``), with its own limits.

        Raises ValueError for a name that is not a preset.
        """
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
        qddot_max: Sequence[float] | None,
        qdddot_max: Sequence[float] | None,
    ) -> Robot:
        values = tuple(float(v) for v in params)
        return cls(
            kind=kind,
            name=f"{kind}{values}",
            params=values,
            q_min=_six("q_min", q_min),
            q_max=_six("q_max", q_max),
            qdot_max=_six("qdot_max", qdot_max),
            qddot_max=_six("qddot_max", qddot_max),
            qdddot_max=_six("qdddot_max", qdddot_max),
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
        qddot_max: Sequence[float] | None = None,
        qdddot_max: Sequence[float] | None = None,
    ) -> Robot:
        """The paper's PUMA-type skeleton with custom lengths: shoulder height ``l1``, upper arm
        ``l2``, forearm ``l3bar`` = l3 + l4 and wrist-to-tool ``l5``, all in m.

        ``q_min``, ``q_max`` (rad), ``qdot_max`` (rad/s), ``qddot_max`` (rad/s^2) and
        ``qdddot_max`` (rad/s^3), 6 values each, replace the firmware's defaults (+-pi rad,
        5 rad/s, 50 rad/s^2; an acceleration limit not given is the joint's speed limit over
        0.1 s, a jerk limit not given the acceleration limit used over 0.01 s, as the firmware's
        rule, robot.h). Raises ValueError when a limit does not have
        6 finite values. The lengths (finite; ``l2``, ``l3bar`` > 0, ``l5`` >= 0) and the limits
        (min <= max, speeds, accelerations and jerks > 0) are checked by the firmware at first
        use, which raises ValueError then.
        """
        return cls._custom(
            "pks", (l1, l2, l3bar, l5), q_min, q_max, qdot_max, qddot_max, qdddot_max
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
        qddot_max: Sequence[float] | None = None,
        qdddot_max: Sequence[float] | None = None,
    ) -> Robot:
        """A SCARA with a spherical wrist (paper section 2.5) with custom lengths: base height
        ``d1``, links ``l1`` and ``l2``, wrist-to-tool ``l5`` (tool pointing down), all in m.

        Joint 3 is prismatic along +z (its limits in m and m/s; the firmware's defaults are the
        same numbers as ``pks``'s). The firmware wants ``l1``, ``l2`` > 0, ``d1`` finite and
        ``l5`` >= 0. Limits and errors as ``pks``.
        """
        return cls._custom("scara", (d1, l1, l2, l5), q_min, q_max, qdot_max, qddot_max, qdddot_max)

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
        qddot_max: Sequence[float] | None = None,
        qdddot_max: Sequence[float] | None = None,
    ) -> Robot:
        """A robot from a standard DH table (per joint ``d``, ``a``, ``alpha``, joint ``offset``).

        Frame i-1 -> i is Rz(q + offset) Tz(d) Tx(a) Rx(alpha), or Rz(offset) Tz(d + q) Tx(a)
        Rx(alpha) for a prismatic joint.
        ``d``, ``a`` (m), ``alpha`` and ``offset`` (rad unless ``degrees``; offset defaults to
        zeros) have 6 values each; ``degrees`` converts ``alpha`` and ``offset`` only.
        ``prismatic`` is 6 flags (default: all revolute). ``base`` (world <- frame 0) and ``tool``
        (frame 6 <- tool) are 4x4 homogeneous transforms (nested rows); the tool point is the tool
        frame's origin (frame 6 by default). ``name`` names the model; ``q_min``, ``q_max``,
        ``qdot_max``, ``qddot_max``, ``qdddot_max`` as for ``pks`` (firmware default +-pi,
        5 rad/s, 50 rad/s^2; the accelerations not given the speeds over 0.1 s, the jerks the
        accelerations over 0.01 s).
        The firmware checks that the arm belongs to the family (joint 1 perpendicular to joint 2,
        joints 2 and 3 parallel, a spherical wrist with 4 perpendicular to 5 perpendicular to 6;
        SCARA when joint 3 is prismatic) and refuses it with the violated condition otherwise,
        at first use (ValueError then).

        Raises ValueError here when a column, ``prismatic`` or a limit does not have 6 values, a
        value is not finite, or ``base``/``tool`` is not a finite 4x4 transform.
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
            qddot_max=_six("qddot_max", qddot_max),
            qdddot_max=_six("qdddot_max", qdddot_max),
            extra=tuple(extra),
        )

    @classmethod
    def from_joints(
        cls,
        structure: str,
        prismatic: Sequence[bool] | int,
        axes: Sequence[Sequence[float]],
        points: Sequence[Sequence[float]],
        tool_rotation: Sequence[Sequence[float]],
        tool_position: Sequence[float],
        mount_rotation: Sequence[Sequence[float]] | None = None,
        mount_position: Sequence[float] | None = None,
        *,
        name: str = "joints",
        q_min: Sequence[float] | None = None,
        q_max: Sequence[float] | None = None,
        qdot_max: Sequence[float] | None = None,
        qddot_max: Sequence[float] | None = None,
        qdddot_max: Sequence[float] | None = None,
    ) -> Robot:
        """A robot from its joints as a robot file gives them (firmware
        ``lsvd_robot_from_joints``, robot.h): everything in the robot's base frame at q = 0.

        ``structure`` is ``"pks"`` or ``"scara"``. ``prismatic`` is 6 flags or a bit mask (bit
        i: joint i+1). ``axes`` and ``points`` are 6 rows of 3: each joint's axis direction (any
        length above 1e-6 and any sign; joint 1's may point anywhere) and a point on it (m).
        ``tool_rotation`` (3x3, columns the tool frame's axes) and ``tool_position`` (m) are the
        TCP at q = 0. ``mount_rotation`` (3x3) and ``mount_position`` (m) place the base frame in
        the world (world <- base; ``None``: the identity, zero). ``name`` names the model (and,
        as for every robot, picks the controller's defaults: irb2000's unless it is a preset's
        name); the limits as for ``pks``.

        The firmware turns the data into its frame 0 (joint 1 along z) and folds that turn into
        the mount, so forward kinematics, Jacobians, twists and targets are all in the world
        frame. Raises ValueError here for an unknown structure, a wrong shape or a value that is
        not finite; the firmware refuses, at first use (ValueError then), an axis of zero
        length, a mount rotation that is not a rotation (orthonormal to 1e-5, det +1) and a
        structure outside the family (the condition named).
        """
        if structure not in STRUCTURES:
            raise ValueError(f"structure must be one of {STRUCTURES}, got {structure!r}")
        if isinstance(prismatic, int):
            if not 0 <= prismatic < 64:
                raise ValueError(f"prismatic mask must be in 0..63, got {prismatic}")
            mask = prismatic
        else:
            flags = list(prismatic)
            if len(flags) != 6:
                raise ValueError(f"prismatic needs 6 values, got {len(flags)}")
            mask = sum(1 << i for i, f in enumerate(flags) if f)
        params = (
            float(STRUCTURES.index(structure)),
            float(mask),
            *_floats("axes", axes, (6, 3)),
            *_floats("points", points, (6, 3)),
            *_floats("tool_rotation", tool_rotation, (3, 3)),
            *_floats("tool_position", tool_position, (3,)),
            *_floats(
                "mount_rotation", IDENTITY if mount_rotation is None else mount_rotation, (3, 3)
            ),
            *_floats(
                "mount_position",
                (0.0, 0.0, 0.0) if mount_position is None else mount_position,
                (3,),
            ),
        )
        return cls(
            kind="joints",
            name=name,
            params=params,
            q_min=_six("q_min", q_min),
            q_max=_six("q_max", q_max),
            qdot_max=_six("qdot_max", qdot_max),
            qddot_max=_six("qddot_max", qddot_max),
            qdddot_max=_six("qdddot_max", qdddot_max),
        )

    @classmethod
    def load(cls, path: str | Path) -> Robot:
        """The robot of a robot file (docs/robot-file.md; ``lsvd-robot import`` writes them).

        Raises ``lsvd.robotfile.RobotFileError`` (a ValueError) naming the file and the key
        when the file is not a robot file; the firmware checks the robot at first use.
        """
        from .robotfile import load

        return cls.of_description(load(path), file=str(path))

    @classmethod
    def from_urdf(cls, path: str | Path, **options: Any) -> Robot:
        """The robot of a URDF or xacro description, as ``lsvd-robot import`` fits it: the
        keyword ``options`` are ``lsvd.importer.describe``'s (``base_link``, ``tip_link``,
        ``tool``, ``mount``, ``tolerance``, ``packages``, ``name``). Needs the urdf extra.

        Raises ``lsvd.urdf.DescriptionError`` (a ValueError) naming what is wrong.
        """
        from .importer import describe

        return cls.of_description(describe(path, **options)[0])

    @classmethod
    def of_description(cls, d: RobotDescription, file: str | None = None) -> Robot:
        """The robot of a robot file's contents (``lsvd.robotfile.RobotDescription``): the TCP
        is the flange times the tool; acceleration and jerk limits the file leaves out are the
        firmware's defaults for the file's speed limits."""
        tcp = d.tcp()
        mount = np.array(d.mount)
        robot = cls.from_joints(
            d.structure,
            [j.prismatic for j in d.joints],
            [j.axis for j in d.joints],
            [j.point for j in d.joints],
            tcp[:3, :3].tolist(),
            tcp[:3, 3].tolist(),
            mount[:3, :3].tolist(),
            mount[:3, 3].tolist(),
            name=d.name,
            q_min=[j.lower for j in d.joints],
            q_max=[j.upper for j in d.joints],
            qdot_max=[j.velocity for j in d.joints],
        )
        from . import kernel

        # a joint without an acceleration limit: its own speed limit over the firmware's time, as
        # the simulator's reading of the file (sim/robotfile.c) gives it, not from_joints' default
        # of the default speed
        accel_time, _ = kernel.joint_rate_times()
        a = [
            j.velocity / accel_time if j.acceleration is None else j.acceleration for j in d.joints
        ]
        robot = dataclasses.replace(robot, qddot_max=_six("qddot_max", a))
        jerk = [j.jerk for j in d.joints]
        if any(k is not None for k in jerk):
            held = kernel.limits(robot)  # the firmware's default of these accelerations
            k = [held["qdddot_max"][i] if v is None else v for i, v in enumerate(jerk)]
            robot = dataclasses.replace(robot, qdddot_max=_six("qdddot_max", k))
        return dataclasses.replace(robot, file=file)

    def mounted(
        self, rotation: Sequence[Sequence[float]], position: Sequence[float] = (0.0, 0.0, 0.0)
    ) -> Robot:
        """This robot placed in a world frame: its own world frame (a preset's, a PKS's or a
        SCARA's base frame, a DH robot's ``base`` frame, a ``from_joints`` robot's world) sits at
        ``rotation`` (3x3, world <- base, columns the base's axes) and ``position`` (m) in the new
        one. A new frozen Robot; on a robot already mounted, the two placements compose (this
        one after the first). The name, limits and everything else are kept: a mounted preset
        keeps the preset's controller defaults. E.g. a ceiling mount:
        ``Robot.preset("irb2000").mounted([[1, 0, 0], [0, -1, 0], [0, 0, -1]], [0, 0, 3])``.

        Raises ValueError for a wrong shape or a value that is not finite; the firmware refuses a
        rotation that is not one (orthonormal to 1e-5, det +1) at first use (ValueError then).
        """
        given = _floats("rotation", rotation, (3, 3)) + _floats("position", position, (3,))
        mount = given if not self.mount else _compose(given, self.mount)
        return dataclasses.replace(self, mount=mount)

    def transform(self, label: str) -> tuple[float, ...] | None:
        """The 16 row-major values of the ``base`` or ``tool`` transform of a DH robot (``label``
        ``"base"`` or ``"tool"``); ``None`` when it was not given (the identity) or the robot is
        not a DH robot. Raises nothing.
        """
        values = tuple(v for key, v in self.extra if key.startswith(label) and key != label)
        return values if len(values) == 16 else None

    @classmethod
    def of(cls, robot: str | Robot) -> Robot:
        """A Robot from a preset name (``Robot.preset``) or a Robot (returned as it is).

        Raises ValueError for an unknown preset name or a value of any other type.
        """
        if isinstance(robot, Robot):
            return robot
        if isinstance(robot, str):
            return cls.preset(robot)
        raise ValueError(
            f"robot must be a preset name or an lsvd.Robot, got {type(robot).__name__}"
        )
