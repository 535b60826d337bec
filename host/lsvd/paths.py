"""Target paths for the host: the paper's, the Zebra-0's, or poses from a CSV file."""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np
import numpy.typing as npt

from . import kernel
from .errors import PathError
from .robot import Robot

ArrayF = npt.NDArray[np.float64]


@dataclass
class Target:
    """One desired pose and velocity in the robot's world frame (its base frame, placed by its
    mount when it has one: firmware robot.h, frames): ``position`` ``(3,)`` p_d (m),
    ``rotation`` ``(3, 3)`` R_d (columns n, s, a of the tool), ``velocity`` ``(6,)`` the
    feed-forward twist ``[v; w]`` (m/s, rad/s)."""

    position: ArrayF
    rotation: ArrayF
    velocity: ArrayF  # [v; w]


class TargetPath(Protocol):
    """What the host streams: a target at each time ``t`` (s) of the stream. A relative path
    (``absolute`` False) starts from the robot's pose ``p0``, ``R0`` when the stream begins, and
    is moved to where the robot is after a stall; an absolute one ignores them, and the stream
    stops when the robot is too far from it after a stall."""

    absolute: bool

    def target(self, t: float, p0: ArrayF, R0: ArrayF) -> Target: ...


class StartsAt(Protocol):
    """An absolute path that names the pose it starts at (its target at t = 0): the stream
    brings the arm there before the path (``lsvd.approach``). ``CsvPath`` is one; the function
    ``start_pose`` falls back on ``target(0)`` for an absolute path without the method."""

    def start_pose(self) -> tuple[ArrayF, ArrayF]: ...


def start_pose(path: TargetPath) -> tuple[ArrayF, ArrayF] | None:
    """Where an absolute path starts: ``(position (3,) m, rotation (3, 3))`` in the world frame,
    by its ``start_pose()`` when it has one, else its target at t = 0; None for a relative path
    (it starts wherever the arm is)."""
    if not path.absolute:
        return None
    named = getattr(path, "start_pose", None)
    if callable(named):
        p, R = named()
        return np.asarray(p, dtype=np.float64), np.asarray(R, dtype=np.float64)
    first = path.target(0.0, np.zeros(3), np.eye(3))
    return np.asarray(first.position, dtype=np.float64), np.asarray(first.rotation, np.float64)


class LinePath:
    """p(t) = p0 + xdot_p sin(omega t) / omega, orientation held (docs/paper.md, scenarios).

    ``velocity`` is xdot_p ``(3,)`` (m/s, the linear velocity at t = 0), ``omega`` the angular
    frequency (rad/s, non-zero; the period is 2 pi / omega s). Kept as the attributes
    ``velocity`` (a float64 array) and ``omega``. ``PAPER`` and ``ZEBRA`` are the two scenarios.
    """

    absolute = False  # from the robot's pose at the start

    def __init__(self, velocity: tuple[float, float, float], omega: float) -> None:
        self.velocity = np.asarray(velocity, dtype=np.float64)
        self.omega = omega

    def target(self, t: float, p0: ArrayF, R0: ArrayF) -> Target:
        """The target at time ``t`` (s) of a path started at ``p0`` ``(3,)`` (m) with orientation
        ``R0`` ``(3, 3)``: position p(t), rotation ``R0`` itself (not copied) and velocity
        ``[xdot_p cos(omega t); 0]``. Raises ZeroDivisionError when ``omega`` is 0."""
        s = math.sin(self.omega * t) / self.omega
        c = math.cos(self.omega * t)
        return Target(p0 + self.velocity * s, R0, np.concatenate([self.velocity * c, np.zeros(3)]))


PAPER = LinePath((0.05, 0.2, 0.2), math.pi / 2)
ZEBRA = LinePath((0.01, 0.05, 0.05), math.pi / 5)


def _rotation(qw: float, qx: float, qy: float, qz: float) -> ArrayF:
    n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    if not n > 0:
        raise ValueError("zero quaternion")
    w, x, y, z = qw / n, qx / n, qy / n, qz / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


class CsvPath:
    """Poses from a CSV with the header ``t,x,y,z,qw,qx,qy,qz`` (seconds, metres, a quaternion in
    the robot's world frame) and optionally ``vx,vy,vz,wx,wy,wz``; linear interpolation in
    between, the velocity from finite differences when not given. Absolute poses: p0 and R0 are
    ignored.

    ``path`` is the CSV file. Quaternions (qw first) are normalised. The velocity columns are
    used only when all six are present. Attributes: ``t`` ``(M,)`` (s), ``p`` ``(M, 3)`` (m),
    ``R`` ``(M, 3, 3)`` and ``v`` ``(M, 6)`` (m/s, rad/s) or ``None``, for the M >= 2 poses.
    The interpolation is linear for the position and the given velocity only: the rotation is
    the nearer pose's, and without velocity columns the angular velocity is zero (see
    ``target``).

    Raises PathError (a ValueError) when the file cannot be read or is not text, the header
    lacks a required column, a value is not a number or not finite (the line is named), there
    are fewer than two poses, the times do not strictly increase, or a quaternion is zero.
    """

    absolute = True  # the poses are in the world frame, wherever the robot starts
    REQUIRED = ("t", "x", "y", "z", "qw", "qx", "qy", "qz")
    VELOCITY = ("vx", "vy", "vz", "wx", "wy", "wz")

    def __init__(self, path: str | Path) -> None:
        try:
            with open(path, newline="") as f:
                reader = csv.DictReader(f)
                header = reader.fieldnames or []
                missing = [c for c in self.REQUIRED if c not in header]
                if missing:
                    raise PathError(
                        f"{path}: the header lacks {', '.join(missing)} "
                        f"(need {','.join(self.REQUIRED)})"
                    )
                has_v = all(c in header for c in self.VELOCITY)
                rows = []
                for line, row in enumerate(reader, start=2):
                    try:
                        vals = [float(row[c]) for c in self.REQUIRED]
                        vel = [float(row[c]) for c in self.VELOCITY] if has_v else []
                    except (TypeError, ValueError) as exc:
                        raise PathError(f"{path}:{line}: not a number ({exc})") from None
                    if not all(math.isfinite(v) for v in vals + vel):
                        raise PathError(f"{path}:{line}: values must be finite")
                    rows.append((vals, vel))
        except OSError as exc:
            raise PathError(f"cannot read the path file {path}: {exc.strerror or exc}") from None
        except UnicodeDecodeError as exc:
            raise PathError(f"{path}: not a text CSV file ({exc.reason})") from None
        if len(rows) < 2:
            raise PathError(f"{path}: needs at least two poses")
        self.t = np.array([r[0][0] for r in rows])
        if np.any(np.diff(self.t) <= 0):
            raise PathError(f"{path}: the times in column t must increase")
        self.p = np.array([r[0][1:4] for r in rows])
        try:
            self.R = np.array([_rotation(*r[0][4:8]) for r in rows])
        except ValueError as exc:
            raise PathError(f"{path}: a quaternion is zero ({exc})") from None
        self.v = np.array([r[1] for r in rows]) if has_v else None

    def start_pose(self) -> tuple[ArrayF, ArrayF]:
        """The first pose, where the path's target at t = 0 is: ``(p[0], R[0])`` (copies)."""
        return self.p[0].copy(), self.R[0].copy()

    @property
    def duration(self) -> float:
        """The time of the last pose, s (``t[-1]``, measured from t = 0, not from ``t[0]``)."""
        return float(self.t[-1])

    def target(self, t: float, p0: ArrayF, R0: ArrayF) -> Target:
        """The target at time ``t`` (s); ``p0`` and ``R0`` are ignored (absolute poses).

        Position: linear between the poses around ``t``, held at the first and last pose
        outside ``t[0] .. t[-1]``. Rotation: the nearer of the two poses (no interpolation).
        Velocity: the given columns interpolated the same way, or else the finite difference of
        the two positions (m/s) with zero angular velocity, zero outside ``t[0] .. t[-1]``.
        Raises nothing.
        """
        i = int(np.clip(np.searchsorted(self.t, t) - 1, 0, len(self.t) - 2))
        a = float(np.clip((t - self.t[i]) / (self.t[i + 1] - self.t[i]), 0.0, 1.0))
        p = (1 - a) * self.p[i] + a * self.p[i + 1]
        R = self.R[i] if a < 0.5 else self.R[i + 1]
        if self.v is not None:
            v = (1 - a) * self.v[i] + a * self.v[i + 1]
        else:
            inside = self.t[0] <= t <= self.t[-1]
            lin = (self.p[i + 1] - self.p[i]) / (self.t[i + 1] - self.t[i]) if inside else 0 * p
            v = np.concatenate([lin, np.zeros(3)])
        return Target(p, R, v)


def check_wire(path: TargetPath, duration: float, rate_hz: float | None = None) -> None:
    """Every target the path gives within `duration` fits the wire (the DBC's ranges of the
    Target signals): the position within +-128 m, the feed-forward within +-4 m/s and +-32 rad/s.
    Raises PathError naming the first pose that does not, before anything is sent.

    ``duration`` (s) and ``rate_hz`` (Hz) set the times checked: a ``LinePath`` at every sample
    k / rate_hz below ``duration``, a ``CsvPath`` at its pose times up to ``duration`` + one
    sample. The ranges are those of the x, vx and wx signals, applied to every axis. A
    ``LinePath`` is evaluated from p0 = 0, so its position check bounds the displacement from
    the start, not the absolute position. Raises ImportError when cantools (the DBC reader) is
    missing.
    """
    from . import protocol  # the DBC, read with cantools

    ranges = [protocol.signal_range(protocol.carrier(s), s) for s in ("x", "vx", "wx")]
    (p_lo, p_hi), (v_lo, v_hi), (w_lo, w_hi) = ranges
    p0 = np.zeros(3)
    R0 = np.eye(3)
    rate_hz = kernel.defaults().rate_hz if rate_hz is None else rate_hz
    times = path.t if isinstance(path, CsvPath) else np.arange(0.0, duration, 1.0 / rate_hz)
    for t in times:
        if t > duration + 1.0 / rate_hz:
            break
        tg = path.target(float(t), p0, R0)
        for what, values, lo, hi, unit in (
            ("position", tg.position, p_lo, p_hi, "m"),
            ("linear velocity", tg.velocity[:3], v_lo, v_hi, "m/s"),
            ("angular velocity", tg.velocity[3:], w_lo, w_hi, "rad/s"),
        ):
            if np.any(values < lo) or np.any(values > hi):
                worst = float(values[np.argmax(np.abs(values))])
                raise PathError(
                    f"the path's {what} at t = {t:.4f} s is {worst:.6g} {unit}, outside what the "
                    f"CAN target carries ([{lo:g}, {hi:g}] {unit} per axis)"
                    + (
                        "; with no velocity columns it comes from the times and positions: "
                        "are two poses too close in time?"
                        if isinstance(path, CsvPath) and path.v is None and what != "position"
                        else ""
                    )
                )


def _poses(path: CsvPath) -> ArrayF:
    T = np.broadcast_to(np.eye(4), (len(path.t), 4, 4)).copy()
    T[:, :3, :3] = path.R
    T[:, :3, 3] = path.p
    return T


def check_reachable(path: CsvPath, robot: str | Robot) -> None:
    """Every pose of a CSV path has a joint configuration within the robot's limits (the
    firmware's closed-form IK, ``kernel.ik_batch``). Raises PathError naming the first pose that
    has none, before anything is sent: beyond the arm's reach, or reached only outside the joint
    limits."""
    _, _, count, status = kernel.ik_batch(robot, _poses(path))
    for i in np.nonzero(count == 0)[0]:
        why = (
            "beyond the arm's reach"
            if status[i] == kernel.ERR_IK_UNREACHABLE
            else "reached only outside the joint limits"
        )
        raise PathError(
            f"the path's pose at t = {path.t[i]:g} s (row {i + 1}, at "
            f"{np.array2string(path.p[i], precision=4)} m) is {why}"
        )


def start_configuration(path: CsvPath, robot: str | Robot, q_near: npt.ArrayLike) -> ArrayF:
    """Where the arm should stand for a CSV path to start at its first pose: of the first pose's
    IK solutions within the limits, the one nearest ``q_near`` (rad; the robot's home, say).
    Raises PathError as ``check_reachable`` does when the first pose has none."""
    solutions = kernel.ik(robot, _poses(path)[0], q_near=q_near)
    if not solutions:
        check_reachable(path, robot)  # names the reason
    return np.asarray(solutions[0].q, dtype=np.float64)


def load(source: str) -> LinePath | CsvPath:
    """The path named by ``source``: ``"paper"`` (``PAPER``), ``"zebra"`` (``ZEBRA``), or else
    the CSV file at that path (``CsvPath``). Raises PathError as ``CsvPath`` does."""
    if source == "paper":
        return PAPER
    if source == "zebra":
        return ZEBRA
    return CsvPath(source)
