"""``lsvd.family``: whether a six-joint chain belongs to the family the firmware inverts, and the
exact member of the family nearest to it.

The family (docs/robot-file.md): the industrial 6R arm (joint 2 perpendicular to joint 1, joint
3 parallel to joint 2, shoulder, elbow and lateral offsets of any size, a spherical wrist: axes
4, 5 and 6 through one point with 4 perpendicular to 5 perpendicular to 6) and the SCARA
(joints 1 and 2 parallel, joint 3 prismatic along them, a spherical wrist). A description from
CAD holds these to its export's rounding, not exactly: :func:`fit` makes each condition exact
(directions projected, the wrist axes moved through one point), and :func:`deviation` measures
what that changed, the largest displacement between the description's own kinematics and the
fitted model over the joint ranges. :func:`fit` refuses, naming the first condition that fails
and by how much, when a condition is off by more than the tolerance can absorb.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from .urdf import Chain, DescriptionError, Joint

ArrayF = npt.NDArray[np.float64]

TOLERANCE = 2e-5
"""The default tolerance, m: half the +-0.04 mm repeatability of the most repeatable arms of the
family, so a fit within it changes nothing that can be measured on the arm, and the size of a
1e-5 rad CAD tilt seen 2 m away."""

LEVER = 0.25
"""A rotation's deviation counts as the displacement it causes this far (m) from the flange: the
point of a long tool."""

SAMPLES = 4000
"""Configurations (seeded, uniform within the limits) over which the deviation is measured."""


class FamilyError(DescriptionError):
    """A chain outside the family; the message names the first failed condition and by how much."""


@dataclass(frozen=True)
class Fit:
    """The fitted chain and what the fit changed."""

    structure: str  # "pks" or "scara"
    chain: Chain
    deviation: float  # m, the largest displacement (position, or rotation times LEVER)
    position_deviation: float  # m, of the flange's origin
    angle_deviation: float  # rad, of the flange's orientation


def _unit(v: ArrayF) -> ArrayF:
    return v / np.linalg.norm(v)


def _angle_off(cos_or_sin: float) -> float:
    return math.asin(min(1.0, abs(cos_or_sin)))


def _line_distance(p: ArrayF, u: ArrayF, q: ArrayF, v: ArrayF) -> tuple[float, ArrayF]:
    """Distance between the lines p + s u and q + t v (not parallel) and the point on the first."""
    w = p - q
    uv = float(u @ v)
    d, e = float(u @ w), float(v @ w)
    denom = 1.0 - uv * uv
    s = (uv * e - d) / denom
    t = (e - uv * d) / denom
    on_u = p + s * u
    return float(np.linalg.norm(on_u - (q + t * v))), on_u


def _point_line(c: ArrayF, p: ArrayF, u: ArrayF) -> float:
    w = c - p
    return float(np.linalg.norm(w - (w @ u) * u))


def _mm(x: float) -> str:
    return f"{x * 1e3:.3g} mm"


def _deg(x: float) -> str:
    return f"{math.degrees(x):.3g} deg"


Step = Callable[[list[ArrayF], list[ArrayF]], tuple[str, str]]
"""One condition of the family: makes it exact in place (axes, points) and returns what it was
("joint 5's axis is off perpendicular to joint 4's") and by how much ("0.1 deg")."""


def _perpendicular(i: int, j: int) -> Step:
    """Joint j+1's axis made perpendicular to joint i+1's."""

    def step(a: list[ArrayF], p: list[ArrayF]) -> tuple[str, str]:
        off = _angle_off(float(a[i] @ a[j]))
        a[j] = _unit(a[j] - (a[j] @ a[i]) * a[i])
        return f"joint {j + 1}'s axis is off perpendicular to joint {i + 1}'s", _deg(off)

    return step


def _parallel(i: int, j: int) -> Step:
    """Joint j+1's axis made parallel (either sense) to joint i+1's."""

    def step(a: list[ArrayF], p: list[ArrayF]) -> tuple[str, str]:
        off = _angle_off(float(np.linalg.norm(np.cross(a[i], a[j]))))
        a[j] = math.copysign(1.0, float(a[i] @ a[j])) * a[i]
        return f"joint {j + 1}'s axis is off parallel to joint {i + 1}'s", _deg(off)

    return step


def _wrist_lines(a: list[ArrayF], p: list[ArrayF]) -> tuple[str, str]:
    """Joint 5's axis moved to meet joint 4's (the wrist centre: the point of 4 nearest to 5)."""
    miss, centre = _line_distance(p[3], a[3], p[4], a[4])
    p[3] = p[4] = centre
    return "joint 5's axis misses joint 4's", _mm(miss)


def _wrist_centre(a: list[ArrayF], p: list[ArrayF]) -> tuple[str, str]:
    """Joint 6's axis moved through the wrist centre."""
    miss = _point_line(p[3], p[5], a[5])
    p[5] = p[3].copy()
    return "joint 6's axis misses the wrist centre", _mm(miss)


ROUNDING = 1e-9
"""Components of an axis, a point or the flange below this (m, or of a unit vector) are the
description's rounding and are made exactly 0: sin(pi) = 1.2e-16 of an rpy of pi, and pi/2
written to 12 digits (1.57079632679, the KUKA flanges': 4.9e-12). An axis then is exactly the
z axis, a flange turned by 90 degrees exactly that, and the firmware's constant rotations signed
permutations (no products in the cycle). What it moves is in the deviation like the rest."""


def _rounding(a: list[ArrayF], p: list[ArrayF]) -> tuple[str, str]:
    """Every component of the axes and points below ROUNDING made 0 (the axes renormalised)."""
    worst = 0.0
    for v in (*a, *p):
        small = np.abs(v) < ROUNDING
        worst = max(worst, float(np.max(np.abs(v[small]), initial=0.0)))
        v[small] = 0.0
    for i, v in enumerate(a):
        a[i] = _unit(v)
    return "the description's rounding", f"{worst:.3g}"


WRIST: tuple[Step, ...] = (_perpendicular(3, 4), _perpendicular(4, 5), _wrist_lines, _wrist_centre)
STEPS: dict[str, tuple[Step, ...]] = {
    "pks": (_rounding, _perpendicular(0, 1), _parallel(1, 2), *WRIST),
    "scara": (_rounding, _parallel(0, 1), _parallel(0, 2), *WRIST),
}


def _structure(chain: Chain) -> str:
    prismatic = [j.prismatic for j in chain.joints]
    if not any(prismatic):
        return "pks"
    if prismatic == [False, False, True, False, False, False]:
        return "scara"
    which = ", ".join(str(i + 1) for i, p in enumerate(prismatic) if p)
    raise FamilyError(
        f"joint(s) {which} prismatic: the family has only revolute joints, or a prismatic joint 3 "
        "(the SCARA)"
    )


def _with(chain: Chain, a: list[ArrayF], p: list[ArrayF]) -> Chain:
    joints = tuple(
        replace(j, axis=_tuple(a[i]), point=_tuple(p[i])) for i, j in enumerate(chain.joints)
    )
    return replace(chain, joints=joints)


def fit(chain: Chain, tolerance: float = TOLERANCE) -> Fit:
    """The exact member of the family nearest to ``chain``; FamilyError when there is none within
    ``tolerance`` (m). Joint types pick the structure: all revolute is the 6R arm, a prismatic
    joint 3 the SCARA; anything else is refused. The conditions are made exact one by one (the
    order of STEPS); the first after which the model deviates from the description by more than
    the tolerance is named, with its size and the deviation."""
    structure = _structure(chain)
    a = [np.array(j.axis) for j in chain.joints]
    p = [np.array(j.point) for j in chain.joints]
    q = samples(chain)
    reference = forward(chain, q)
    pos = ang = 0.0
    for step in STEPS[structure]:
        what, size = step(a, p)
        pos, ang = _deviation_at(reference, forward(_with(chain, a, p), q))
        if max(pos, ang * LEVER) > tolerance:
            raise FamilyError(
                f"{what} by {size}: fitting it moves the flange by {_mm(max(pos, ang * LEVER))}, "
                f"above the tolerance {_mm(tolerance)}"
            )
    if structure == "scara" and a[1] @ a[0] < 0.0:
        raise FamilyError("joint 2's axis is opposite to joint 1's: the SCARA needs them alike")
    fitted = _with(chain, a, p)
    flange = np.where(np.abs(fitted.flange_matrix()) < ROUNDING, 0.0, fitted.flange_matrix())
    fitted = replace(fitted, flange=tuple(tuple(float(x) for x in r) for r in flange))
    pos, ang = _deviation_at(reference, forward(fitted, q))
    return Fit(structure, fitted, max(pos, ang * LEVER), pos, ang)


def _tuple(v: ArrayF) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def forward(chain: Chain, q: ArrayF) -> ArrayF:
    """The flange frames (N, 4, 4) at the configurations ``q`` (N, 6): the product of
    exponentials of the chain's joints (numpy, Rodrigues)."""
    q = np.atleast_2d(np.asarray(q, dtype=np.float64))
    T = np.broadcast_to(np.eye(4), (q.shape[0], 4, 4)).copy()
    for i, j in enumerate(chain.joints):
        T = T @ _exp(j, q[:, i])
    return T @ chain.flange_matrix()


def _exp(j: Joint, theta: ArrayF) -> ArrayF:
    n = theta.shape[0]
    w = np.array(j.axis)
    p = np.array(j.point)
    E = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
    if j.prismatic:
        E[:, :3, 3] = theta[:, None] * w
        return E
    K = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    s, c = np.sin(theta)[:, None, None], np.cos(theta)[:, None, None]
    R = np.eye(3) + s * K + (1.0 - c) * (K @ K)
    E[:, :3, :3] = R
    E[:, :3, 3] = p - R @ p
    return E


def samples(chain: Chain, n: int = SAMPLES, seed: int = 0) -> ArrayF:
    """``n`` configurations uniform within the limits, the corners of the ranges first."""
    lo = np.array([j.lower for j in chain.joints])
    hi = np.array([j.upper for j in chain.joints])
    rng = np.random.default_rng(seed)
    corners = np.array([lo, hi, 0.5 * (lo + hi)])
    return np.vstack([corners, rng.uniform(lo, hi, size=(max(n - 3, 0), 6))])


def deviation(a: Chain, b: Chain, n: int = SAMPLES) -> tuple[float, float]:
    """The largest flange position (m) and orientation (rad) differences of two chains over
    ``n`` configurations within ``a``'s limits."""
    q = samples(a, n)
    return _deviation_at(forward(a, q), forward(b, q))


def _deviation_at(Ta: ArrayF, Tb: ArrayF) -> tuple[float, float]:
    pos = float(np.max(np.linalg.norm(Ta[:, :3, 3] - Tb[:, :3, 3], axis=1)))
    Rd = np.einsum("nji,njk->nik", Ta[:, :3, :3], Tb[:, :3, :3])
    cos = np.clip((np.trace(Rd, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0)
    # arccos loses precision near 1: the skew part's norm gives small angles accurately
    skew = np.stack(
        [Rd[:, 2, 1] - Rd[:, 1, 2], Rd[:, 0, 2] - Rd[:, 2, 0], Rd[:, 1, 0] - Rd[:, 0, 1]]
    )
    ang = np.arctan2(0.5 * np.linalg.norm(skew, axis=0), cos)
    return pos, float(np.max(ang))


def _across(v: ArrayF, axis: ArrayF) -> float:
    """The length of v across a unit axis (its part perpendicular to it)."""
    return float(np.linalg.norm(v - (v @ axis) * axis))


def parameters(fit: Fit) -> dict[str, float]:
    """The fitted arm in the family's own terms (m), as a datasheet gives them, at q = 0:

    - ``shoulder_offset``: from joint 1's axis to joint 2's (PKS), or joint 1's to joint 2's
      (the SCARA's first link);
    - ``upper_arm``: joint 2's axis to joint 3's (PKS), or joint 2's to the wrist centre (SCARA);
    - ``forearm``: joint 3's axis to the wrist centre, across it (PKS);
    - ``lateral_offset``: the wrist centre's distance from joint 1's axis along joint 2's (PKS);
    - ``flange``: the wrist centre to the flange's origin.
    """
    j = fit.chain.joints
    a = [np.array(x.axis) for x in j]
    p = [np.array(x.point) for x in j]
    centre = p[3]
    flange = fit.chain.flange_matrix()[:3, 3]
    out = {"flange": float(np.linalg.norm(flange - centre))}
    if fit.structure == "pks":
        out["shoulder_offset"] = _line_distance(p[0], a[0], p[1], a[1])[0]
        out["upper_arm"] = _across(p[2] - p[1], a[1])
        out["forearm"] = _across(centre - p[2], a[1])
        out["lateral_offset"] = float(a[1] @ (centre - p[0]))
    else:
        out["shoulder_offset"] = _across(p[1] - p[0], a[0])
        out["upper_arm"] = _across(centre - p[1], a[0])
    return out
