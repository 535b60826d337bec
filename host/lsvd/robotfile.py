"""``lsvd.robotfile``: the robot file, a JSON document with a format name and a version that
carries a robot in the firmware's own terms (docs/robot-file.md): six joints (axis and a point on
it at q = 0 in the base frame, limits), the flange and the tool, the mount in the world.

:func:`load` refuses a file that is not exactly that with a :class:`RobotFileError` whose message
names the file and the key; :func:`save` writes atomically (a temporary file renamed over the
target), so a refused or interrupted write leaves no file, or the previous one, behind.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from .errors import UsageError

FORMAT = "lsvd-robot"
VERSION = 1
ORTHONORMAL_TOL = 1e-6
"""How far R^T R may be from the identity (each entry) for a rotation to be accepted."""

ArrayF = npt.NDArray[np.float64]
Matrix = tuple[tuple[float, ...], ...]
IDENTITY: Matrix = tuple(tuple(1.0 if r == c else 0.0 for c in range(4)) for r in range(4))


class RobotFileError(UsageError, ValueError):
    """A robot file that cannot be used; the message names the file and the key."""


@dataclass(frozen=True)
class FileJoint:
    """One moving joint at q = 0 in the base frame (m, rad): the robot file's, and the chain's
    that lsvd.urdf reads (``lsvd.urdf.Joint``), without acceleration and jerk limits there."""

    name: str
    prismatic: bool
    axis: tuple[float, float, float]
    point: tuple[float, float, float]
    lower: float
    upper: float
    velocity: float
    acceleration: float | None = None
    jerk: float | None = None


@dataclass(frozen=True)
class RobotDescription:
    """What a robot file holds. Transforms are 4x4 row-major nested tuples: ``flange`` (the tip
    link at q = 0 in the base frame), ``tool`` (the TCP in the flange frame), ``mount`` (the base
    frame in the world)."""

    name: str
    structure: str
    joints: tuple[FileJoint, ...]
    flange: Matrix
    tool: Matrix = IDENTITY
    mount: Matrix = IDENTITY
    home: tuple[float, ...] | None = None
    info: tuple[tuple[str, str], ...] = field(default=(), compare=False)

    def tcp(self) -> ArrayF:
        """The TCP at q = 0 in the base frame: flange times tool."""
        return np.array(self.flange) @ np.array(self.tool)


def _transform_json(T: Matrix) -> dict[str, Any]:
    return {"rotation": [list(r[:3]) for r in T[:3]], "position": [r[3] for r in T[:3]]}


def to_json(d: RobotDescription) -> dict[str, Any]:
    """The JSON document of a description (``info`` entries are JSON texts kept as they are)."""
    doc: dict[str, Any] = {
        "format": FORMAT,
        "version": VERSION,
        "name": d.name,
        "structure": d.structure,
    }
    doc["joints"] = [
        {
            "name": j.name,
            "type": "prismatic" if j.prismatic else "revolute",
            "axis": list(j.axis),
            "point": list(j.point),
            "lower": j.lower,
            "upper": j.upper,
            "velocity": j.velocity,
            "acceleration": j.acceleration,
            "jerk": j.jerk,
        }
        for j in d.joints
    ]
    doc["flange"] = _transform_json(d.flange)
    doc["tool"] = _transform_json(d.tool)
    doc["mount"] = _transform_json(d.mount)
    if d.home is not None:
        doc["home"] = list(d.home)
    for key, text in d.info:
        doc[key] = json.loads(text)
    return doc


def save(d: RobotDescription, path: str | Path) -> None:
    """Write ``d`` to ``path`` atomically (write a temporary file beside it, then rename)."""
    target = Path(path)
    text = json.dumps(to_json(d), indent=2, allow_nan=False) + "\n"
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", dir=target.parent or Path("."))
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def load(path: str | Path) -> RobotDescription:
    """The description in the robot file at ``path``; RobotFileError when it is not one."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise RobotFileError(f"{p}: cannot be read: {e}") from None

    def no_constants(word: str) -> float:
        raise ValueError(f"{word} is not a JSON number")

    def no_repeats(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
        keys = [k for k, _ in pairs]
        repeated = sorted({k for k in keys if keys.count(k) > 1})
        if repeated:
            raise ValueError(f"key {repeated[0]!r} appears twice in one object")
        return dict(pairs)

    try:
        doc = json.loads(text, parse_constant=no_constants, object_pairs_hook=no_repeats)
    except ValueError as e:
        raise RobotFileError(f"{p}: not JSON: {e}") from None
    return from_json(doc, str(p))


class _Reader:
    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, key: str, what: str) -> RobotFileError:
        return RobotFileError(f"{self.source}: {key}: {what}")

    def get(self, obj: Any, key: str, where: str) -> Any:
        if not isinstance(obj, dict) or key not in obj:
            raise self.fail(where, f"missing key {key!r}")
        return obj[key]

    def number(self, value: Any, where: str, low: float = -math.inf) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(where, f"not a number: {json.dumps(value)}")
        x = float(value)
        if not math.isfinite(x):
            raise self.fail(where, f"not finite: {value}")
        if not x > low:
            raise self.fail(where, f"must be > {low:g}, got {x:g}")
        return x

    def vector(self, value: Any, where: str, n: int = 3) -> tuple[float, ...]:
        if not isinstance(value, list) or len(value) != n:
            raise self.fail(where, f"needs {n} numbers")
        return tuple(self.number(v, f"{where}[{i}]") for i, v in enumerate(value))

    def transform(self, value: Any, where: str) -> Matrix:
        rows = self.get(value, "rotation", where)
        if not isinstance(rows, list) or len(rows) != 3:
            raise self.fail(f"{where}.rotation", "needs 3 rows of 3 numbers")
        R = np.array([self.vector(r, f"{where}.rotation[{i}]") for i, r in enumerate(rows)])
        if np.max(np.abs(R.T @ R - np.eye(3))) > ORTHONORMAL_TOL or np.linalg.det(R) < 0.0:
            raise self.fail(f"{where}.rotation", "not a rotation (orthonormal, determinant +1)")
        t = self.vector(self.get(value, "position", where), f"{where}.position")
        return (*tuple(tuple(float(x) for x in (*R[i], t[i])) for i in range(3)), IDENTITY[3])


def from_json(doc: Any, source: str = "<robot file>") -> RobotDescription:
    """The description in a parsed robot file; RobotFileError naming the key otherwise."""
    r = _Reader(source)
    if r.get(doc, "format", "format") != FORMAT:
        raise r.fail("format", f"is {doc['format']!r}, not {FORMAT!r}")
    if r.get(doc, "version", "version") != VERSION:
        raise r.fail("version", f"is {doc['version']!r}; this lsvd reads version {VERSION}")
    name = r.get(doc, "name", "name")
    structure = r.get(doc, "structure", "structure")
    if not isinstance(name, str) or not name:
        raise r.fail("name", "needs a non-empty string")
    if structure not in ("pks", "scara"):
        raise r.fail("structure", f"is {structure!r}, not 'pks' or 'scara'")
    joints = r.get(doc, "joints", "joints")
    if not isinstance(joints, list) or len(joints) != 6:
        raise r.fail(
            "joints", f"needs 6 joints, has {len(joints) if isinstance(joints, list) else 0}"
        )
    home = doc.get("home")
    known = {"format", "version", "name", "structure", "joints", "flange", "tool", "mount", "home"}
    return RobotDescription(
        name=name,
        structure=structure,
        joints=tuple(_joint(r, j, f"joints[{i}]") for i, j in enumerate(joints)),
        flange=r.transform(r.get(doc, "flange", "flange"), "flange"),
        tool=r.transform(doc["tool"], "tool") if "tool" in doc else IDENTITY,
        mount=r.transform(doc["mount"], "mount") if "mount" in doc else IDENTITY,
        home=None if home is None else r.vector(home, "home", 6),
        info=tuple((k, json.dumps(v)) for k, v in doc.items() if k not in known),
    )


def _joint(r: _Reader, j: Any, where: str) -> FileJoint:
    kind = r.get(j, "type", where)
    if kind not in ("revolute", "prismatic"):
        raise r.fail(f"{where}.type", f"is {kind!r}, not 'revolute' or 'prismatic'")
    axis = np.array(r.vector(r.get(j, "axis", where), f"{where}.axis"))
    norm = float(np.linalg.norm(axis))
    if not norm > 1e-9:
        raise r.fail(f"{where}.axis", "zero length")
    lower = r.number(r.get(j, "lower", where), f"{where}.lower")
    upper = r.number(r.get(j, "upper", where), f"{where}.upper")
    if lower > upper:
        raise r.fail(where, f"lower limit {lower:g} is above upper limit {upper:g}")
    optional = [
        None if j.get(k) is None else r.number(j[k], f"{where}.{k}", 0.0)
        for k in ("acceleration", "jerk")
    ]
    return FileJoint(
        name=str(j.get("name", where)),
        prismatic=kind == "prismatic",
        axis=tuple(float(x) for x in axis / norm),  # type: ignore[arg-type]
        point=r.vector(r.get(j, "point", where), f"{where}.point"),  # type: ignore[arg-type]
        lower=lower,
        upper=upper,
        velocity=r.number(r.get(j, "velocity", where), f"{where}.velocity", 0.0),
        acceleration=optional[0],
        jerk=optional[1],
    )


def matrix(values: Sequence[Sequence[float]]) -> Matrix:
    """A nested-tuple 4x4 from any 4x4 array-like."""
    return tuple(tuple(float(x) for x in row) for row in values)
