"""``lsvd.importer``: a robot description (URDF or xacro) to a robot file's contents, checked by
the firmware: read (lsvd.urdf), fitted (lsvd.family), placed (tool and mount) and built by
``lsvd_robot_from_joints``, the constructor every robot file goes through."""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from . import family, urdf
from .robot import Robot
from .robotfile import RobotDescription, matrix

ArrayF = npt.NDArray[np.float64]

MOUNTS: dict[str, tuple[float, ...]] = {
    "floor": (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    "ceiling": (0.0, 0.0, 0.0, math.pi, 0.0, 0.0),
    "wall": (0.0, 0.0, 0.0, 0.0, -math.pi / 2.0, 0.0),
}
"""Named mounts: the base frame's pose in the world as x, y, z (m), roll, pitch, yaw (rad)."""


def pose_matrix(xyz_rpy: Sequence[float]) -> ArrayF:
    """The 4x4 transform of x, y, z, roll, pitch, yaw: URDF's rpy, R = Rz(yaw) Ry(pitch)
    Rx(roll)."""
    x, y, z, r, p, w = (float(v) for v in xyz_rpy)
    cr, sr, cp, sp = math.cos(r), math.sin(r), math.cos(p), math.sin(p)
    cw, sw = math.cos(w), math.sin(w)
    T = np.eye(4)
    T[:3, :3] = [
        [cw * cp, cw * sp * sr - sw * cr, cw * sp * cr + sw * sr],
        [sw * cp, sw * sp * sr + cw * cr, sw * sp * cr - cw * sr],
        [-sp, cp * sr, cp * cr],
    ]
    T[:3, 3] = (x, y, z)
    # the rounding of multiples of pi/2 (sin(pi) = 1.2e-16) made exact: the ceiling's and the
    # walls' rotations are then signed permutations, which the firmware turns without products
    R = T[:3, :3]
    R[np.abs(R) < 1e-15] = 0.0
    R[np.abs(np.abs(R) - 1.0) < 1e-15] = np.sign(R[np.abs(np.abs(R) - 1.0) < 1e-15])
    return T


HOME_SAMPLES = 2000
"""Candidate homes (seeded, uniform within the middle half of each joint's range)."""


def default_home(robot: Robot, lower: ArrayF, upper: ArrayF, seed: int = 0) -> tuple[float, ...]:
    """Where a simulated arm starts when its file gives no home: of HOME_SAMPLES configurations
    within the middle half of each joint's range, the one whose Jacobian has the largest
    smallest singular value (linear rows over the arm's size, so that both halves count alike):
    away from every singularity, the arm neither stretched nor folded."""
    from . import kernel

    mid, half = 0.5 * (lower + upper), 0.25 * (upper - lower)
    q = np.random.default_rng(seed).uniform(mid - half, mid + half, size=(HOME_SAMPLES, 6))
    J = kernel.jacobian(robot, q)
    size = max(float(np.max(np.linalg.norm(kernel.forward(robot, q)[:, :3, 3], axis=1))), 1e-3)
    J[:, :3] /= size
    best = int(np.argmax(np.linalg.svd(J, compute_uv=False)[:, -1]))
    return tuple(float(v) for v in q[best])


def describe(
    description: str | Path,
    *,
    base_link: str | None = None,
    tip_link: str | None = None,
    tool: Sequence[float] | None = None,
    mount: Sequence[float] | str = "floor",
    tolerance: float = family.TOLERANCE,
    packages: Mapping[str, str | Path] | None = None,
    name: str | None = None,
    home: Sequence[float] | None = None,
) -> tuple[RobotDescription, family.Fit]:
    """The robot file's contents for a description, and the fit they came from. ``tool`` and
    ``mount`` are x, y, z, roll, pitch, yaw (m, rad; the mount also a name of MOUNTS); ``home``
    six joint values within the limits (default: ``default_home``). Raises DescriptionError
    (FamilyError) naming what is wrong, the firmware's refusal included."""
    chain = urdf.read(description, base_link=base_link, tip_link=tip_link, packages=packages)
    try:
        fitted = family.fit(chain, tolerance)
    except family.FamilyError as e:
        raise family.FamilyError(f"{description}: {e}") from None
    placed = MOUNTS[mount] if isinstance(mount, str) else tuple(mount)
    info = {
        "source": {
            "description": str(description),
            "base_link": chain.base_link,
            "tip_link": chain.tip_link,
        },
        "fit": {
            "tolerance": tolerance,
            "deviation": fitted.deviation,
            "position_deviation": fitted.position_deviation,
            "angle_deviation": fitted.angle_deviation,
            "samples": family.SAMPLES,
            "parameters": family.parameters(fitted),
        },
    }
    desc = RobotDescription(
        name=name or chain.name,
        structure=fitted.structure,
        joints=fitted.chain.joints,
        flange=fitted.chain.flange,
        tool=matrix(pose_matrix(tool or MOUNTS["floor"])),
        mount=matrix(pose_matrix(placed)),
        info=tuple((k, json.dumps(v)) for k, v in info.items()),
    )
    robot = check(desc, str(description))
    lower = np.array([j.lower for j in desc.joints])
    upper = np.array([j.upper for j in desc.joints])
    if home is None:
        home = default_home(robot, lower, upper)
    elif len(home) != 6 or not bool(np.all((lower <= home) & (np.asarray(home) <= upper))):
        raise urdf.DescriptionError(
            f"{description}: --home {list(home)} is not 6 values within the limits"
        )
    return dataclasses.replace(desc, home=tuple(float(v) for v in home)), fitted


def check(desc: RobotDescription, source: str) -> Robot:
    """The firmware's robot of a description (both precisions built); DescriptionError with the
    firmware's reason when it refuses it."""
    from . import kernel

    robot = Robot.of_description(desc)
    for precision in kernel.PRECISIONS:
        try:
            kernel.c_robot(robot, precision)
        except ValueError as e:
            raise urdf.DescriptionError(
                f"{source}: the firmware refuses the fitted robot: {e}"
            ) from None
    return robot
