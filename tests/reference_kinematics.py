"""Independent numpy kinematics of the presets, written from docs/paper.md (frame conventions
and the SCARA skeleton), not from the firmware's product-of-exponentials form; used as the
test reference."""

from __future__ import annotations

import numpy as np

EPS = 0.04
PRESET_LENGTHS = {
    "irb2000": (0.75, 0.85, 0.85, 0.10),  # l1, l2, l3bar, l5
    "zebra0": (0.1875, 0.2125, 0.2125, 0.025),
}
SCARA = (0.3, 0.325, 0.275, 0.1)  # d1, l1, l2, l5
# The presets' standard DH tables (metres, degrees): d, a, alpha
DH_TABLES = {
    "puma560": (
        [0.67183, 0, 0.15005, 0.4318, 0, 0],
        [0, 0.4318, 0.0203, 0, 0, 0],
        [90, 0, -90, 90, -90, 0],
    ),
    "irb140": ([0.352, 0, 0, 0.38, 0, 0.065], [0.07, 0.36, 0, 0, 0, 0], [-90, 0, -90, 90, -90, 0]),
    "kr5": ([0.4, 0, 0, -0.62, 0, -0.115], [0.18, 0.6, 0.12, 0, 0, 0], [-90, 0, 90, -90, 90, 180]),
}
ALL_ROBOTS = ("irb2000", "zebra0", "scara", "puma560", "irb140", "kr5")


def dh_transform(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0, sa, ca, d],
            [0, 0, 0, 1.0],
        ]
    )


def closest_point(p: np.ndarray, u: np.ndarray, r: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Midpoint of the closest points of the lines p + s u and r + t v."""
    w0 = p - r
    b, d, e = u @ v, u @ w0, v @ w0
    den = 1.0 - b * b
    s, t = (b * e - d) / den, (e - b * d) / den
    return 0.5 * (p + s * u + r + t * v)


def dh_chain(table: tuple, q: np.ndarray, offsets: np.ndarray | None = None) -> dict:
    """Product of the DH transforms of ``table`` at ``q``: axes, origins, wrist centre, tool."""
    d, a, alpha = (np.asarray(c, dtype=float) for c in table)
    alpha = np.radians(alpha)
    off = np.zeros(6) if offsets is None else offsets
    T = np.eye(4)
    z, o = [], []
    for i in range(6):
        z.append(T[:3, 2].copy())
        o.append(T[:3, 3].copy())
        T = T @ dh_transform(q[i] + off[i], d[i], a[i], alpha[i])
    o4 = closest_point(o[3], z[3], o[4], z[4])
    return {"z": np.array(z), "o": np.array(o), "o4": o4, "o6": T[:3, 3].copy(), "R": T[:3, :3]}


def skeleton(name: str, q: np.ndarray) -> dict[str, np.ndarray]:
    """docs/paper.md, frame conventions: axes z0..z5, points o0..o5, o4, o6, tool rotation."""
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
    if robot in DH_TABLES:
        return dh_chain(DH_TABLES[robot], q)
    return scara(q) if robot == "scara" else skeleton(robot, q)


def jacobian(robot: str, q: np.ndarray, about: str = "o6") -> np.ndarray:
    """Eq. (2) from the reference frames; prismatic joint 3 of the SCARA gives [z; 0]."""
    fr = frames(robot, q)
    target = fr[about]
    J = np.zeros((6, 6))
    for i in range(6):
        z = fr["z"][i]
        if robot == "scara" and i == 2:  # prismatic
            J[:3, i] = z
            continue
        if about == "o4" and i >= 3:
            J[3:, i] = z
            continue
        J[:3, i] = np.cross(z, target - fr["o"][i])
        J[3:, i] = z
    return J


def _plane_angle_cos(u: np.ndarray, w: np.ndarray, n: np.ndarray) -> float:
    """Cosine of the angle between u and w projected onto the plane with normal n."""
    up = u - (u @ n) * n
    wp = w - (w @ n) * n
    return float(up @ wp / (np.linalg.norm(up) * np.linalg.norm(wp)))


def region_quantities(robot: str, q: np.ndarray) -> dict[str, float]:
    """Signed quantities of the three regions: alpha (the shoulder term), the elbow cosine and
    the wrist cosine z3 . z5, from the reference frames."""
    fr = frames(robot, q)
    z, o, o4 = fr["z"], fr["o"], fr["o4"]
    if robot == "scara":
        ez = np.array([0.0, 0.0, 1.0])
        return {
            "alpha": np.inf,
            "elbow": _plane_angle_cos(o[1] - o[0], o4 - o[1], ez),
            "wrist": float(z[3] @ z[5]),
        }
    return {
        "alpha": float(np.cross(z[0], z[1]) @ (o4 - o[0])),
        "elbow": _plane_angle_cos(o[2] - o[1], o4 - o[2], z[1]),
        "wrist": float(z[3] @ z[5]),
    }


def regions(robot: str, q: np.ndarray) -> dict[str, float]:
    """The clamped quantities: |alpha| (PKS), 1 - |cos| of the elbow and of the wrist."""
    r = region_quantities(robot, q)
    return {
        "shoulder": abs(r["alpha"]),
        "elbow": 1.0 - abs(r["elbow"]),
        "wrist": 1.0 - abs(r["wrist"]),
    }


def arm_lengths(robot: str) -> dict[str, float]:
    """Upper-arm and fore lengths in the arm plane, |h| and the lateral offset (for bounds)."""
    q = np.zeros(6)
    fr = frames(robot, q)
    z, o, o4 = fr["z"], fr["o"], fr["o4"]
    n = np.array([0.0, 0.0, 1.0]) if robot == "scara" else z[1]
    i, j = (0, 1) if robot == "scara" else (1, 2)

    def across(v: np.ndarray) -> float:
        return float(np.linalg.norm(v - (v @ n) * n))

    lateral = 0.0 if robot == "scara" else float(z[1] @ (o4 - o[0]))
    return {
        "upper": across(o[j] - o[i]),
        "fore": across(o4 - o[j]),
        "h": float(np.linalg.norm(fr["o6"] - o4)),
        "lateral": abs(lateral),
    }


def random_q(robot: str, rng: np.random.Generator, n: int) -> np.ndarray:
    q = rng.uniform(-np.pi, np.pi, size=(n, 6))
    if robot == "scara":
        q[:, 2] = rng.uniform(-0.21, 0.0, size=n)
    return q
