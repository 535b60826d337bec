"""Independent numpy kinematics of the presets, written from SPEC section 1 and README's SCARA
description (not from the firmware's product-of-exponentials form), used as the test reference."""

from __future__ import annotations

import numpy as np

EPS = 0.04
PRESET_LENGTHS = {
    "irb2000": (0.75, 0.85, 0.85, 0.10),  # l1, l2, l3bar, l5
    "zebra0": (0.1875, 0.2125, 0.2125, 0.025),
}
SCARA = (0.3, 0.325, 0.275, 0.1)  # d1, l1, l2, l5


def skeleton(name: str, q: np.ndarray) -> dict[str, np.ndarray]:
    """SPEC section 1 verbatim: axes z0..z5, points o0..o5, o4, o6 and the tool rotation."""
    l1, l2, l3, l5 = PRESET_LENGTHS[name]
    c = np.cos(q)
    s = np.sin(q)
    ez = np.array([0.0, 0.0, 1.0])
    u = np.array([-s[0], c[0], 0.0])
    z1 = np.array([c[0], s[0], 0.0])
    o1 = np.array([0.0, 0.0, l1])
    o2 = o1 + l2 * (c[1] * u + s[1] * ez)
    c23, s23 = np.cos(q[1] + q[2]), np.sin(q[1] + q[2])
    f = c23 * u + s23 * ez
    o4 = o2 + l3 * f
    z3 = f
    z4 = c[3] * z1 + s[3] * np.cross(f, z1)
    z5 = c[4] * z3 + s[4] * np.cross(z4, z3)
    o6 = o4 + l5 * z5
    x6 = c[5] * z4 + s[5] * np.cross(z5, z4)
    y6 = np.cross(z5, x6)
    z = np.array([ez, z1, z1, z3, z4, z5])
    o = np.array([np.zeros(3), o1, o2, o4, o4, o4])
    return {"z": z, "o": o, "o4": o4, "o6": o6, "R": np.column_stack([x6, y6, z5])}


def _rz(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _ry(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def scara(q: np.ndarray) -> dict[str, np.ndarray]:
    """The scara preset: links along +x at q = 0, quill +z, wrist axes -z, +y, -z, tool down."""
    d1, l1, l2, l5 = SCARA
    ez = np.array([0.0, 0.0, 1.0])
    t12 = q[0] + q[1]
    o1 = l1 * np.array([np.cos(q[0]), np.sin(q[0]), 0.0])
    o4 = o1 + l2 * np.array([np.cos(t12), np.sin(t12), 0.0]) + np.array([0.0, 0.0, d1 + q[2]])
    r3 = _rz(t12)
    r4 = r3 @ _rz(-q[3])
    r5 = r4 @ _ry(q[4])
    r6 = r5 @ _rz(-q[5])
    z3 = -ez
    z4 = r4 @ np.array([0.0, 1.0, 0.0])
    z5 = r5 @ -ez
    o6 = o4 + l5 * z5
    R = r6 @ np.diag([1.0, -1.0, -1.0])
    z = np.array([ez, ez, ez, z3, z4, z5])
    o = np.array([np.zeros(3), o1, o4, o4, o4, o4])
    return {"z": z, "o": o, "o4": o4, "o6": o6, "R": R}


def frames(robot: str, q: np.ndarray) -> dict[str, np.ndarray]:
    return scara(q) if robot == "scara" else skeleton(robot, q)


def jacobian(robot: str, q: np.ndarray, about: str = "o6") -> np.ndarray:
    """Eq. (2) from the reference frames; prismatic joint 3 of the SCARA gives [z; 0]."""
    fr = frames(robot, q)
    target = fr[about]
    J = np.zeros((6, 6))
    for i in range(6):
        z = fr["z"][i]
        if robot == "scara" and i == 2:
            J[:3, i] = z
            continue
        if about == "o4" and i >= 3:
            J[3:, i] = z
            continue
        J[:3, i] = np.cross(z, target - fr["o"][i])
        J[3:, i] = z
    return J


def regions(robot: str, q: np.ndarray) -> dict[str, float]:
    """The clamped quantities: |alpha| (PKS), 1 -+ cos of the elbow, 1 -+ cos q5 (min of each)."""
    if robot == "scara":
        elbow = q[1]
        alpha = np.inf
    else:
        _, l2, l3, _ = PRESET_LENGTHS[robot]
        alpha = abs(l2 * np.cos(q[1]) + l3 * np.cos(q[1] + q[2]))
        elbow = q[2]
    return {
        "shoulder": alpha,
        "elbow": 1.0 - abs(np.cos(elbow)),
        "wrist": 1.0 - abs(np.cos(q[4])),
    }


def random_q(robot: str, rng: np.random.Generator, n: int) -> np.ndarray:
    q = rng.uniform(-np.pi, np.pi, size=(n, 6))
    if robot == "scara":
        q[:, 2] = rng.uniform(-0.21, 0.0, size=n)
    return q
