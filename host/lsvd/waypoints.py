"""``lsvd.waypoints``: a trajectory a user writes, as poses to pass through (docs/waypoints.md).

    path = WaypointPath.load("pick.json", "irb2000")   # PathError before any motion
    path.target(t, p0, R0)                              # a paths.Target; absolute poses
    path.duration, path.start, path.poses               # its end, its first pose, every pose
    path.retarget(t, new_waypoints)                     # new goals from the state at t

A waypoints file (CSV or JSON) lists poses in the robot's world frame, each with an optional
speed cap for the segment that ends at it (m/s of the tool point) and an optional blend radius
(m). Every file is checked before any motion: each refusal is a PathError naming the file, the
line (CSV) or the index (JSON) and what is wrong.

Time parameterisation (Ruckig, jerk-limited and time-optimal): each segment, from waypoint i to
i + 1, is a straight line in position and a geodesic on the rotation group (about the fixed axis
of R_i^T R_{i+1}), both driven by one path parameter s in [0, 1]:

    p(s) = p_i + s (p_{i+1} - p_i),   R(s) = R_i exp(s theta k^),   theta k = log(R_i^T R_{i+1})

so that the tool's velocity is L s' (L the segment's length), its angular velocity theta s', and
likewise for the accelerations and jerks: the norms are those of s', s'', s''' scaled by L and
theta, and Ruckig's limits on s (the smaller of the linear and the angular limit over L and
theta) bound the norms exactly, not per axis. A blend superposes the next segment's profile on
the end of the current one; both then run at ``blend_factor`` of the limits, chosen so that the
sum, with the rotation's cross terms, stays within them (``blend_factor``). Re-targeting brakes
each moving profile along its own segment with Ruckig from its current state (s, s', s''), then
goes on to the new goals: position, velocity and acceleration stay continuous.
"""

from __future__ import annotations

import bisect
import csv
import dataclasses
import json
import math
import threading
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import ruckig

from . import kernel
from .errors import PathError
from .paths import Target
from .robot import Robot

ArrayF = npt.NDArray[np.float64]

HEADROOM = 0.8  # of the controller's tool limits: the rest is the feedback's, to correct errors
JERK_TIME = 0.05  # s: the jerk limits are the acceleration limits over this (7 cycles at 140 Hz)
ORTHONORMAL_TOL = 1e-6  # a rotation matrix's |R^T R - I| (max entry), as the robot file's
SETTLE = 0.5  # s after the trajectory's end that a run streams by default (the arm settles)
CSV_REQUIRED = ("x", "y", "z", "qw", "qx", "qy", "qz")
CSV_OPTIONAL = ("speed", "blend")
JSON_TOP = ("format", "version", "speed", "blend", "waypoints")
JSON_WAYPOINT = ("position", "quaternion", "rotation", "rpy", "speed", "blend")
ORIENTATIONS = ("quaternion", "rotation", "rpy")
TINY = 1e-9  # m or rad: a segment shorter than this has no translation (or no rotation)


@dataclass(frozen=True)
class Limits:
    """The trajectory's limits on the tool: ``speed`` (m/s), ``angular_speed`` (rad/s),
    ``accel`` (m/s^2), ``angular_accel`` (rad/s^2), ``jerk`` (m/s^3), ``angular_jerk``
    (rad/s^3), each on the norm of the vector (the tool point's linear or the tool's angular)."""

    speed: float
    angular_speed: float
    accel: float
    angular_accel: float
    jerk: float
    angular_jerk: float

    @classmethod
    def of(
        cls, robot: str | Robot, headroom: float = HEADROOM, jerk_time: float = JERK_TIME
    ) -> Limits:
        """``headroom`` of the controller's tool limits for ``robot`` (``kernel.defaults``:
        tool_speed_max, tool_angular_speed_max, tool_accel_max, tool_angular_accel_max), the
        jerks the accelerations over ``jerk_time`` s. Raises ValueError for a headroom outside
        (0, 1], a jerk time <= 0 or a controller without tool limits (0: off)."""
        if not 0 < headroom <= 1:
            raise ValueError(f"the headroom is a fraction in (0, 1], got {headroom}")
        if not jerk_time > 0:
            raise ValueError(f"the jerk time must be > 0 s, got {jerk_time}")
        d = kernel.defaults(robot)
        raw = (d.tool_speed_max, d.tool_angular_speed_max, d.tool_accel_max)
        if min(*raw, d.tool_angular_accel_max) <= 0:
            raise ValueError("the controller's tool limits are off: give the Limits yourself")
        a, alpha = headroom * d.tool_accel_max, headroom * d.tool_angular_accel_max
        return cls(
            headroom * d.tool_speed_max,
            headroom * d.tool_angular_speed_max,
            a,
            alpha,
            a / jerk_time,
            alpha / jerk_time,
        )


def blend_factor(lim: Limits) -> float:
    """The fraction c of the limits at which two overlapping segments (a blend) run, so that
    their sum stays within the limits. Position: the velocities, accelerations and jerks add,
    so c <= 1/2. Rotation: R = R_A E_B, omega = omega_A + R_A omega_B, whose derivatives add
    the cross terms omega_A x (.): |alpha| <= 2 c A + c^2 W^2 and |jerk| <= 2 c J + 3 c^2 A W +
    c^3 W^3 (W, A, J the angular limits). The largest c in (0, 1/2] meeting all three, by
    bisection."""
    W, A, J = lim.angular_speed, lim.angular_accel, lim.angular_jerk

    def ok(c: float) -> bool:
        return 2 * c * A + (c * W) ** 2 <= A and 2 * c * J + 3 * c * c * A * W + (c * W) ** 3 <= J

    lo, hi = 0.0, 0.5
    if ok(hi):
        return hi
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


@dataclass(frozen=True)
class Waypoint:
    """One pose: ``position`` ``(3,)`` (m, world frame), ``rotation`` ``(3, 3)`` (the tool's
    axes as columns), ``speed`` the cap of the segment that ends here (m/s, None: the limit),
    ``blend`` the radius (m, 0: stop here), ``origin`` where it was read (``"pick.csv:3"``,
    ``"pick.json: waypoint 2"``; None: named by its index in messages)."""

    position: ArrayF
    rotation: ArrayF
    speed: float | None = None
    blend: float = 0.0
    origin: str | None = None


def quaternion_rotation(q: Sequence[float]) -> ArrayF:
    """The rotation of quaternion ``q`` = (qw, qx, qy, qz), normalised. ValueError when zero."""
    n = math.sqrt(sum(v * v for v in q))
    if not n > 1e-12:
        raise ValueError("a zero quaternion is no rotation")
    w, x, y, z = (v / n for v in q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def rpy_rotation(rpy_deg: Sequence[float]) -> ArrayF:
    """Roll, pitch, yaw (degrees) about the fixed x, y, z axes: Rz(yaw) Ry(pitch) Rx(roll),
    URDF's and ROS's convention."""
    r, p, y = (math.radians(v) for v in rpy_deg)
    cr, sr, cp, sp, cy, sy = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        math.sin(y),
    )
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def matrix_rotation(rows: Any) -> ArrayF:
    """A 3x3 rotation given as three rows; ValueError unless orthonormal to ORTHONORMAL_TOL
    with determinant +1 (a reflection is no rotation)."""
    R = np.array(rows, dtype=np.float64)
    if R.shape != (3, 3):
        raise ValueError(f"a rotation is three rows of three numbers, got shape {R.shape}")
    dev = float(np.max(np.abs(R.T @ R - np.eye(3))))
    if dev > ORTHONORMAL_TOL:
        raise ValueError(f"the rotation matrix is not orthonormal (|R^T R - I| = {dev:.3g})")
    if np.linalg.det(R) < 0:
        raise ValueError("the rotation matrix has determinant -1: a reflection, not a rotation")
    return R


def log_so3(R: ArrayF) -> ArrayF:
    """The rotation vector theta k of ``R`` (theta in [0, pi])."""
    c = max(-1.0, min(1.0, (np.trace(R) - 1) / 2))
    theta = math.acos(c)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if theta < 1e-7:
        return w / 2
    if theta > math.pi - 1e-6:  # near a half turn: the axis from the diagonal
        B = (R + np.eye(3)) / 2
        i = int(np.argmax(np.diag(B)))
        k = B[:, i] / math.sqrt(max(B[i, i], 1e-300))
        return k * theta * (1.0 if k @ w >= 0 else -1.0)
    return w * theta / (2 * math.sin(theta))


def exp_so3(k: ArrayF, angle: float) -> ArrayF:
    """exp(angle k^) for a unit axis ``k`` (Rodrigues)."""
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * (K @ K)


def _number(value: Any, where: str, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise PathError(f"{where}: {what} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise PathError(f"{where}: {what} must be finite, got {value!r}")
    return v


def _numbers(value: Any, n: int, where: str, what: str) -> list[float]:
    if not isinstance(value, list) or len(value) != n:
        raise PathError(f"{where}: {what} must be a list of {n} numbers, got {value!r}")
    return [_number(v, where, what) for v in value]


def _options(speed: float | None, blend: float | None, where: str) -> tuple[float | None, float]:
    if speed is not None and not speed > 0:
        raise PathError(f"{where}: the speed must be > 0 m/s, got {speed:g}")
    if blend is not None and blend < 0:
        raise PathError(f"{where}: the blend radius must be >= 0 m, got {blend:g}")
    return speed, blend or 0.0


def _refuse_unknown(obj: dict[str, Any], known: Sequence[str], where: str, what: str) -> None:
    """PathError naming the fields of the JSON object ``obj`` that are not ``known``."""
    unknown = [k for k in obj if k not in known]
    if unknown:
        raise PathError(
            f"{where}: unknown field {', '.join(map(repr, unknown))} "
            f"({what} has {', '.join(known)})"
        )


def _json_waypoint(w: Any, where: str, defaults: dict[str, Any]) -> Waypoint:
    if not isinstance(w, dict):
        raise PathError(f"{where}: a waypoint is an object, got {w!r}")
    _refuse_unknown(w, JSON_WAYPOINT, where, "a waypoint")
    if "position" not in w:
        raise PathError(f"{where}: no position")
    p = _numbers(w["position"], 3, where, "position")
    given = [k for k in ORIENTATIONS if k in w]
    if len(given) != 1:
        raise PathError(
            f"{where}: give exactly one orientation of {', '.join(ORIENTATIONS)}, got "
            f"{', '.join(given) or 'none'}"
        )
    try:
        if given[0] == "quaternion":
            R = quaternion_rotation(_numbers(w["quaternion"], 4, where, "quaternion"))
        elif given[0] == "rpy":
            R = rpy_rotation(_numbers(w["rpy"], 3, where, "rpy"))
        else:
            rows = w["rotation"]
            if not isinstance(rows, list) or len(rows) != 3:
                raise PathError(f"{where}: rotation must be three rows of three numbers")
            R = matrix_rotation([_numbers(r, 3, where, "a rotation row") for r in rows])
    except ValueError as exc:
        if isinstance(exc, PathError):
            raise
        raise PathError(f"{where}: {exc}") from None
    speed = _number(w["speed"], where, "speed") if "speed" in w else defaults.get("speed")
    blend = _number(w["blend"], where, "blend") if "blend" in w else defaults.get("blend")
    speed, blend_r = _options(speed, blend, where)
    return Waypoint(np.array(p), R, speed, blend_r, where)


def read_json(path: str | Path) -> list[Waypoint]:
    """The waypoints of a JSON file (docs/waypoints.md). Raises PathError."""
    try:
        doc = json.loads(Path(path).read_text())
    except OSError as exc:
        raise PathError(f"cannot read the waypoints file {path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise PathError(f"{path}: not a text file ({exc.reason})") from None
    except json.JSONDecodeError as exc:
        raise PathError(f"{path}:{exc.lineno}: not JSON ({exc.msg})") from None
    if not isinstance(doc, dict):
        raise PathError(f"{path}: the file is an object with a list 'waypoints'")
    _refuse_unknown(doc, JSON_TOP, str(path), "the file")
    if doc.get("format", "lsvd-waypoints") != "lsvd-waypoints" or doc.get("version", 1) != 1:
        raise PathError(f"{path}: not an lsvd-waypoints file of version 1")
    defaults = {k: _number(doc[k], str(path), k) for k in ("speed", "blend") if k in doc}
    items = doc.get("waypoints")
    if not isinstance(items, list):
        raise PathError(f"{path}: no list 'waypoints'")
    n = len(items)
    return [
        _json_waypoint(w, f"{path}: waypoint {i}", _defaults_at(defaults, i, n))
        for i, w in enumerate(items)
    ]


def _defaults_at(defaults: dict[str, Any], i: int, n: int) -> dict[str, Any]:
    """The file's default speed and blend as they apply to waypoint ``i`` of ``n``: the speed
    after the first (the start caps no segment), the blend between the first and the last."""
    out = dict(defaults)
    if i == 0:
        out.pop("speed", None)
    if i in (0, n - 1):
        out.pop("blend", None)
    return out


def _csv_row(row: dict[str, str | None], where: str) -> Waypoint:
    vals: list[float] = []
    for c in CSV_REQUIRED:
        text = (row.get(c) or "").strip()
        try:
            v = float(text)
        except ValueError:
            raise PathError(f"{where}: {c} is not a number ({text!r})") from None
        if not math.isfinite(v):
            raise PathError(f"{where}: {c} must be finite, got {text}")
        vals.append(v)
    opt: dict[str, float | None] = {}
    for c in CSV_OPTIONAL:
        text = (row.get(c) or "").strip()
        opt[c] = None if text == "" else _number_text(text, where, c)
    try:
        R = quaternion_rotation(vals[3:7])
    except ValueError as exc:
        raise PathError(f"{where}: {exc}") from None
    speed, blend = _options(opt["speed"], opt["blend"], where)
    return Waypoint(np.array(vals[:3]), R, speed, blend, where)


def _number_text(text: str, where: str, what: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise PathError(f"{where}: {what} is not a number ({text!r})") from None
    if not math.isfinite(v):
        raise PathError(f"{where}: {what} must be finite, got {text}")
    return v


def read_csv(path: str | Path) -> list[Waypoint]:
    """The waypoints of a CSV file: the header x,y,z,qw,qx,qy,qz and optionally speed, blend
    (an empty cell: not given); lines that begin with # are comments. Raises PathError."""
    try:
        with open(path, newline="") as f:
            lines = [
                (n, s) for n, s in enumerate(f, 1) if s.strip() and not s.lstrip().startswith("#")
            ]
    except OSError as exc:
        raise PathError(f"cannot read the waypoints file {path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise PathError(f"{path}: not a text CSV file ({exc.reason})") from None
    if not lines:
        raise PathError(f"{path}: empty (no header x,y,z,qw,qx,qy,qz, no waypoints)")
    reader = csv.DictReader([s for _, s in lines])
    header = [h.strip() for h in reader.fieldnames or []]
    reader.fieldnames = header
    missing = [c for c in CSV_REQUIRED if c not in header]
    unknown = [c for c in header if c not in CSV_REQUIRED + CSV_OPTIONAL]
    if missing or unknown:
        raise PathError(
            f"{path}:{lines[0][0]}: "
            + (f"the header lacks {', '.join(missing)}" if missing else "")
            + ("; " if missing and unknown else "")
            + (f"unknown column {', '.join(unknown)}" if unknown else "")
            + f" (columns: {','.join(CSV_REQUIRED)}[,speed][,blend])"
        )
    out = []
    for (n, _), row in zip(lines[1:], reader, strict=True):
        if None in row:
            raise PathError(f"{path}:{n}: more cells than the header's {len(header)}")
        out.append(_csv_row(row, f"{path}:{n}"))
    return out


def read(path: str | Path) -> list[Waypoint]:
    """The waypoints of ``path``, a .json or a .csv file. Raises PathError."""
    suffix = Path(path).suffix.lower()
    if suffix == ".json":
        return read_json(path)
    if suffix == ".csv":
        return read_csv(path)
    raise PathError(f"{path}: a waypoints file is a .csv or a .json file")


def validate(
    wps: Sequence[Waypoint], where: str, robot: str | Robot, lim: Limits, first: int = 2
) -> None:
    """The checks of the waypoints before any motion: at least ``first`` of them (2; 1 for a
    re-target, where the current pose is the first), no speed above the controller's tool
    limit, no blend at the first or the last, no waypoint equal to the one before, and every
    pose reachable within the joint limits (``kernel.ik_batch``). Raises PathError naming the
    waypoint: where it was read (the CSV's line, the JSON's index), else ``where`` and its
    index from 0."""
    if len(wps) < first:
        raise PathError(
            f"{where}: {'empty: no waypoints' if not wps else 'only one waypoint'}; "
            f"a trajectory needs at least {first}"
        )
    vmax = kernel.defaults(robot).tool_speed_max
    names = [w.origin or f"{where}: waypoint {i}" for i, w in enumerate(wps)]
    for i, w in enumerate(wps):
        at = names[i]
        if w.speed is not None and w.speed > lim.speed:
            raise PathError(
                f"{at}: speed {w.speed:g} m/s is above the trajectory's limit {lim.speed:g} m/s "
                f"({lim.speed / vmax:.0%} of the controller's tool_speed_max {vmax:g} m/s)"
            )
        if i == 0 and first == 2 and w.speed is not None:
            raise PathError(f"{at}: the first waypoint is the start; its speed caps no segment")
        if w.blend > 0 and (i == len(wps) - 1 or (i == 0 and first == 2)):
            raise PathError(f"{at}: a blend at the first or the last waypoint blends nothing")
        if i > 0:
            prev = wps[i - 1]
            turn = float(np.linalg.norm(log_so3(prev.rotation.T @ w.rotation)))
            if np.linalg.norm(w.position - prev.position) < TINY and turn < TINY:
                raise PathError(f"{at}: the same pose as the waypoint before ({names[i - 1]})")
    check_reachable([w.position for w in wps], [w.rotation for w in wps], robot, names)


def check_reachable(
    p: Sequence[ArrayF], R: Sequence[ArrayF], robot: str | Robot, names: Sequence[str]
) -> None:
    """Every pose (positions ``p``, rotations ``R``) has a configuration within the joint limits
    (``kernel.ik_batch``, as ``paths.check_reachable``). Raises PathError naming the first
    that has none by its entry of ``names``."""
    _, _, count, status = kernel.ik_batch(robot, (np.array(R), np.array(p)))
    for i in np.nonzero(count == 0)[0]:
        why = (
            "beyond the arm's reach"
            if status[i] == kernel.ERR_IK_UNREACHABLE
            else "not a rotation"
            if status[i] == kernel.ERR_QUATERNION
            else "reached only outside the joint limits"
        )
        raise PathError(
            f"{names[i]} (at {np.array2string(np.asarray(p[i]), precision=4)} m) is {why}"
        )


@dataclass
class Piece:
    """One segment's motion: from ``t0`` (s) the path parameter s(t - t0) of ``traj`` (Ruckig)
    moves the tool by s ``dp`` (m) and turns it by exp(s ``theta`` ``axis``^) in the frame of the
    rotation before it; ``limits`` the (velocity, acceleration, jerk) limits of s. Each
    re-target while it moves appends to ``stops`` (its time, a Ruckig braking from the state
    there, s absolute), which takes s over from then on."""

    t0: float
    traj: Any  # ruckig.Trajectory
    dp: ArrayF
    axis: ArrayF
    theta: float
    limits: tuple[float, float, float]
    stops: tuple[tuple[float, Any], ...] = ()

    @property
    def end(self) -> float:
        start, traj = self.stops[-1] if self.stops else (self.t0, self.traj)
        return start + float(traj.duration)

    def state(self, t: float) -> tuple[float, float, float]:
        """s, s', s'' at time ``t`` (held before the start and after the end)."""
        start, traj = self.t0, self.traj
        for at, stop in self.stops:
            if t >= at:
                start, traj = at, stop
        tau = min(max(t - start, 0.0), float(traj.duration))
        pos, vel, acc = traj.at_time(tau)
        if t >= self.end:
            return float(pos[0]), 0.0, 0.0
        return float(pos[0]), float(vel[0]), float(acc[0])


class Schedule:
    """The pieces of a trajectory from the pose ``base`` (position, rotation), with the prefix
    poses (after every piece before index j has finished) and the running latest end, so that
    ``evaluate`` finds the moving pieces by bisection. Not changed once made: a re-target makes
    a new one, which the path swaps in whole."""

    def __init__(self, base: tuple[ArrayF, ArrayF], pieces: list[Piece]) -> None:
        self.pieces = pieces
        p, R = base
        self.prefix = [(p.copy(), R.copy())]
        self.ends: list[float] = []
        latest = -math.inf
        for pc in pieces:
            s = pc.state(pc.end)[0]
            p = p + s * pc.dp
            R = R @ exp_so3(pc.axis, s * pc.theta)
            self.prefix.append((p, R))
            latest = max(latest, pc.end)
            self.ends.append(latest)
        self.starts = [pc.t0 for pc in pieces]

    @property
    def duration(self) -> float:
        return max(self.ends, default=0.0)

    def evaluate(self, t: float) -> tuple[ArrayF, ArrayF, ArrayF]:
        """Position, rotation and [v; w] at ``t``: the finished pieces' prefix, then the pieces
        started and not finished, in order."""
        j = bisect.bisect_right(self.ends, t)  # the first piece not finished
        p, R = self.prefix[j]
        p = p.copy()
        v = np.zeros(3)
        w = np.zeros(3)
        for pc in self.pieces[j : bisect.bisect_right(self.starts, t)]:
            s, sd, _ = pc.state(t)
            p += s * pc.dp
            v += sd * pc.dp
            w += R @ (pc.axis * (pc.theta * sd))
            R = R @ exp_so3(pc.axis, s * pc.theta)
        return p, R, np.concatenate([v, w])


def _ruckig(s: tuple[float, float, float], limits: tuple[float, float, float], stop: bool) -> Any:
    """A 1-DoF Ruckig trajectory of s from the state ``s`` (s, s', s''): to s = 1 at rest, or
    with ``stop`` to rest wherever the braking ends (the velocity interface)."""
    inp = ruckig.InputParameter(1)
    inp.current_position, inp.current_velocity, inp.current_acceleration = [s[0]], [s[1]], [s[2]]
    v, a, j = limits
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v], [a], [j]
    if stop:
        inp.control_interface = ruckig.ControlInterface.Velocity
        inp.target_velocity, inp.target_acceleration = [0.0], [0.0]
        # the state comes from a profile within these limits; rounding must not refuse it
        inp.current_velocity = [max(-v, min(v, s[1]))]
        inp.current_acceleration = [max(-a, min(a, s[2]))]
    else:
        inp.target_position, inp.target_velocity, inp.target_acceleration = [1.0], [0.0], [0.0]
    traj = ruckig.Trajectory(1)
    result = ruckig.Ruckig(1).calculate(inp, traj)
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise PathError(f"Ruckig found no trajectory ({result})")
    return traj


class WaypointPath:
    """The trajectory through ``waypoints`` for ``robot`` under ``limits`` (``Limits.of(robot)``
    by default), a ``paths.TargetPath`` of absolute poses (``absolute`` True: ``p0``, ``R0`` are
    ignored). ``source`` names the file in messages. Raises PathError as ``validate`` does.

    Attributes: ``poses`` the waypoints (a list of ``Waypoint``), ``start`` the first pose
    ``(position, rotation)`` (where an approach brings the arm), ``duration`` (s) the end of the
    motion, ``limits``. ``target`` and ``retarget`` may be called from different threads."""

    absolute = True

    def __init__(
        self,
        waypoints: Sequence[Waypoint],
        robot: str | Robot,
        limits: Limits | None = None,
        source: str = "waypoints",
    ) -> None:
        self.robot = robot
        self.limits = limits if limits is not None else Limits.of(robot)
        self.source = source
        self.period = 1.0 / kernel.defaults(robot).rate_hz  # the stream's, s (``target``)
        self.blend = blend_factor(self.limits)
        validate(waypoints, source, robot, self.limits)
        self.poses = list(waypoints)
        self.start = (self.poses[0].position.copy(), self.poses[0].rotation.copy())
        self._lock = threading.Lock()  # one re-target at a time
        self._schedule = Schedule(self.start, self._plan(self.poses, 0.0))
        self._check_samples(self._schedule, 0.0)

    @classmethod
    def load(
        cls, path: str | Path, robot: str | Robot, limits: Limits | None = None
    ) -> WaypointPath:
        """The trajectory of the waypoints file ``path`` (``read``), checked. Raises PathError."""
        return cls(read(path), robot, limits, source=str(path))

    def start_pose(self) -> tuple[ArrayF, ArrayF]:
        """Where the path starts (``paths.StartsAt``): the first waypoint's position and
        rotation, where the stream's approach brings the arm."""
        return self.start

    @property
    def duration(self) -> float:
        """When the motion ends, s (every piece at rest)."""
        return self._schedule.duration

    @property
    def pieces(self) -> list[Piece]:
        """The segments' motions, in order (a re-target's braking included)."""
        return self._schedule.pieces

    def _segment_limits(self, a: Waypoint, b: Waypoint, blended: bool) -> tuple[float, ...]:
        lim = self.limits
        c = self.blend if blended else 1.0
        speed = min(b.speed if b.speed is not None else lim.speed, c * lim.speed)
        return (
            speed,
            c * lim.angular_speed,
            c * lim.accel,
            c * lim.angular_accel,
            c * lim.jerk,
            c * lim.angular_jerk,
        )

    def _plan(self, wps: Sequence[Waypoint], t0: float) -> list[Piece]:
        """The pieces of the segments between ``wps`` from time ``t0``: each starts when the
        previous one ends, or with a blend at their waypoint when the previous one is within
        the blend radius of it (and the one before that has ended: at most two overlap)."""
        pieces: list[Piece] = []
        n = len(wps)
        for i in range(n - 1):
            a, b = wps[i], wps[i + 1]
            blended = (i > 0 and a.blend > 0) or (i + 1 < n - 1 and b.blend > 0)
            dp = b.position - a.position
            L = float(np.linalg.norm(dp))
            rv = log_so3(a.rotation.T @ b.rotation)
            theta = float(np.linalg.norm(rv))
            if L < TINY and theta < TINY:
                continue  # a re-target's first goal where the braking ends: nothing to move
            axis = rv / theta if theta > TINY else np.array([0.0, 0.0, 1.0])
            v, w, acc, alpha, j, jw = self._segment_limits(a, b, blended)
            limits = (
                min(v / L if L > TINY else math.inf, w / theta if theta > TINY else math.inf),
                min(acc / L if L > TINY else math.inf, alpha / theta if theta > TINY else math.inf),
                min(j / L if L > TINY else math.inf, jw / theta if theta > TINY else math.inf),
            )
            traj = _ruckig((0.0, 0.0, 0.0), limits, stop=False)
            start = t0 if not pieces else pieces[-1].end
            if pieces and a.blend > 0:
                prev = pieces[-1]
                Lp = float(np.linalg.norm(prev.dp))
                if Lp > TINY:
                    f = min(0.5, a.blend / Lp)
                    at = prev.traj.get_first_time_at_position(0, 1.0 - f)
                    if at is not None:
                        start = prev.t0 + float(at)
                    if len(pieces) > 1:
                        start = max(start, pieces[-2].end)
            pieces.append(Piece(start, traj, dp, axis, theta if theta > TINY else 0.0, limits))
        return pieces

    def target(self, t: float, p0: ArrayF, R0: ArrayF) -> Target:
        """The target at ``t`` (s; held at the first pose before 0 and at the last after the
        end); ``p0``, ``R0`` are ignored (absolute poses). Its feed-forward twist is the mean
        over the coming period, ``[p(t + T) - p(t); log(R(t + T) R(t)^T)] / T`` (T = ``period``,
        world frame): the twist whose one step of the controller's Euler integration lands on
        the next target, so that a first-order controller tracks the trajectory without the lag
        an instantaneous twist leaves (about its change over the period), and the commanded
        motion keeps the trajectory's limits. Raises nothing."""
        schedule = self._schedule  # one reference read: a swap is atomic
        p, R, _ = schedule.evaluate(t)
        p1, R1, _ = schedule.evaluate(t + self.period)
        w, _ = kernel.rotation_log(R1 @ R.T)
        return Target(p, R, np.concatenate([(p1 - p), np.asarray(w)]) / self.period)

    def retarget(self, t: float, waypoints: Sequence[Waypoint]) -> None:
        """Replace the goals after time ``t`` (s, the stream's time) by ``waypoints`` (at least
        one; the pose at the end of the braking is the first): each piece moving at ``t`` brakes
        along its own segment from its state at ``t`` (s, s', s'') by Ruckig, then the new
        segments follow, planned as ``__init__`` plans them; the targets up to ``t`` are
        unchanged, and position, velocity and acceleration are continuous at ``t``. Raises
        PathError as ``validate`` does (the trajectory is then unchanged)."""
        wps = list(waypoints)
        where = f"{self.source}: retarget"
        validate(wps, where, self.robot, self.limits, first=1)
        with self._lock:
            now = self._schedule
            kept: list[Piece] = []
            for pc in now.pieces:
                if pc.end <= t:
                    kept.append(pc)
                elif pc.t0 <= t:
                    stop = _ruckig(pc.state(t), pc.limits, stop=True)
                    kept.append(dataclasses.replace(pc, stops=(*pc.stops, (t, stop))))
            begin = max([t, *(pc.end for pc in kept)])
            p, R, _ = Schedule(self.start, kept).evaluate(begin)
            new = Schedule(self.start, kept + self._plan([Waypoint(p, R), *wps], begin))
            self._check_samples(new, t, "retarget")
            self._schedule = new  # the stream's next target is the new plan's
            self.poses = self.poses + wps

    def _check_samples(self, schedule: Schedule, t0: float, what: str = "") -> None:
        """Every pose ``schedule`` passes at 140 Hz from ``t0`` is reachable within the joint
        limits (a segment between reachable waypoints may leave the workspace). Raises PathError
        naming the time and, for a file's plan (``what`` empty), the segment's waypoints."""
        dt = 1.0 / kernel.defaults(self.robot).rate_hz
        times = np.arange(t0, schedule.duration + dt, dt)
        states = [schedule.evaluate(float(t)) for t in times]
        _, _, count, status = kernel.ik_batch(
            self.robot, (np.array([s[1] for s in states]), np.array([s[0] for s in states]))
        )
        bad = np.nonzero(count == 0)[0]
        if len(bad):
            i = int(bad[0])
            seg = bisect.bisect_right(schedule.starts, float(times[i])) - 1
            why = (
                "beyond the arm's reach"
                if status[i] == kernel.ERR_IK_UNREACHABLE
                else "reached only outside the joint limits"
            )
            between = f"between waypoints {seg} and {seg + 1}, " if not what else ""
            raise PathError(
                f"{self.source}: {what + ': ' if what else ''}the trajectory at t = "
                f"{times[i]:.3f} s ({between}at {np.array2string(states[i][0], precision=4)} m) "
                f"is {why}: the straight line and the turn between reachable poses leave the "
                "workspace; add a waypoint"
            )


def load(path: str | Path, robot: str | Robot, limits: Limits | None = None) -> WaypointPath:
    """``WaypointPath.load``."""
    return WaypointPath.load(path, robot, limits)
