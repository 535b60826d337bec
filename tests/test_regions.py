"""Inside the singular regions: finite, bounded and continuous across the region boundaries.

The bound tested (derived in README, "Behaviour inside the singular regions"): with
n_w = |v| + |h| |w|, every 3x3 step is bounded by its clamped singular values, so

  PKS:   |f11| <= n_w / eps
         |(f12, f13)| <= |L^-1| (sqrt 2 / eps) (n_w + |d| |f11|)
         |f2|  <= |w| + |f11| + sqrt 2 |(f12, f13)|
  SCARA: |(f11, f12)| <= |L^-1| (sqrt 2 / eps) n_w,  |f13| <= n_w,
         |f2| <= |w| + sqrt 2 |(f11, f12)|
  both:  |f3|  <= (sqrt 3 / eps) |f2|

where |L^-1| is the Frobenius norm of Omega_4 and d the lateral offset (0 for the presets).
"""

from __future__ import annotations

import numpy as np
import pytest
import reference_kinematics as ref
from conftest import PRECISIONS
from lsvd import kernel

EPS = ref.EPS
DELTA = np.arccos(1.0 - EPS)  # the region half-width in angle (SPEC erratum 4), 16.26 deg


def bound(robot: str, xdot: np.ndarray, eps: float = EPS, lateral: float = 0.0) -> float:
    """The analytic bound of the module docstring on |qdot| for this xdot."""
    if robot == "scara":
        _, la, lb, l5 = ref.SCARA
    else:
        _, la, lb, l5 = ref.PRESET_LENGTHS[robot]
    v, w = np.linalg.norm(xdot[:3]), np.linalg.norm(xdot[3:])
    n_w = v + l5 * w
    inv_l = np.sqrt(2.0 / la**2 + 1.0 / lb**2)
    if robot == "scara":
        arm = inv_l * np.sqrt(2.0) / eps * n_w  # joints 1, 2 in the plane, joint 3 = v_w,z
        f1 = np.hypot(arm, n_w)
        f2 = w + np.sqrt(2.0) * arm
    else:
        shoulder = n_w / eps
        arm = inv_l * np.sqrt(2.0) / eps * (n_w + lateral * shoulder)
        f1 = np.hypot(shoulder, arm)
        f2 = w + shoulder + np.sqrt(2.0) * arm
    f3 = np.sqrt(3.0) / eps * f2
    return float(np.hypot(f1, f3))


def singular_configurations(robot: str, rng: np.random.Generator, n: int) -> np.ndarray:
    """Configurations in every region and intersection: exactly singular and near the bound."""
    qs = ref.random_q(robot, rng, n)
    elbow = 1 if robot == "scara" else 2
    kind = rng.integers(0, 4, size=(n, 2))
    for col, j in ((0, elbow), (1, 4)):
        exact = np.where(rng.random(n) < 0.5, 0.0, np.pi)
        near = exact + rng.choice([-1, 1], n) * DELTA * rng.uniform(0.9, 0.999, n)
        inside = exact + rng.uniform(-DELTA, DELTA, n)
        qs[:, j] = np.select(
            [kind[:, col] == 0, kind[:, col] == 1, kind[:, col] == 2],
            [exact, near, inside],
            qs[:, j],
        )
    if robot != "scara":
        # put a third of them on the shoulder singularity: alpha = 0 (l2 = l3bar: q3 = pi - 2 q2)
        shoulder = rng.random(n) < 0.33
        qs[shoulder, 2] = np.pi - 2.0 * qs[shoulder, 1] + rng.uniform(-0.02, 0.02, shoulder.sum())
    return qs


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("robot", ["irb2000", "zebra0", "scara"])
def test_finite_and_bounded_in_every_region(robot, precision):
    rng = np.random.default_rng(20)
    qs = singular_configurations(robot, rng, 20_000)
    xdot = rng.normal(size=(len(qs), 6))
    qdot, regions = kernel.lsvd_solve(robot, qs, xdot, precision=precision)
    assert np.all(np.isfinite(qdot))
    seen = set(np.unique(regions).tolist())
    expected = {0, 2, 4, 6} | ({1, 3, 5, 7} if robot != "scara" else set())
    assert expected <= seen, f"not every region combination was exercised: {sorted(seen)}"
    ratio = [np.linalg.norm(qd) / bound(robot, x) for qd, x in zip(qdot, xdot, strict=True)]
    print(f"{robot} {precision}: max |qdot| / bound = {max(ratio):.3f}")
    assert max(ratio) <= 1.0


def _boundary_angle(side: str) -> float:
    return {"zero+": DELTA, "zero-": -DELTA, "pi+": np.pi + DELTA, "pi-": np.pi - DELTA}[side]


@pytest.mark.parametrize("robot", ["irb2000", "scara"])
@pytest.mark.parametrize("joint", ["elbow", "wrist"])
@pytest.mark.parametrize("side", ["zero+", "zero-", "pi+", "pi-"])
def test_continuous_across_elbow_and_wrist_boundaries(robot, joint, side):
    """A step of 2h across the boundary changes qdot by O(h): no jump where the formula switches."""
    rng = np.random.default_rng(21)
    j = 4 if joint == "wrist" else (1 if robot == "scara" else 2)
    for _ in range(50):
        q = ref.random_q(robot, rng, 1)[0]
        if robot != "scara" and joint == "wrist":
            q[2] = -1.2  # keep the elbow and shoulder out of the way
            q[1] = 0.4
        q[j] = _boundary_angle(side)
        x = rng.normal(size=6)
        jumps = []
        for h in (1e-6, 1e-7):
            qa, qb = q.copy(), q.copy()
            qa[j] -= h
            qb[j] += h
            (a, ra), (b, rb) = kernel.lsvd_solve(robot, qa, x), kernel.lsvd_solve(robot, qb, x)
            assert ra != rb, "the step must cross the boundary"
            jumps.append(np.linalg.norm(a - b) / max(np.linalg.norm(a), 1.0))
        # continuous: the change shrinks with the step (a jump would not), and is small
        assert jumps[1] < 0.2 * jumps[0] + 1e-12
        assert jumps[0] < 1e-2


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_continuous_across_shoulder_boundary(sign):
    """|alpha| = eps: 1/alpha meets sgn(alpha)/eps."""
    rng = np.random.default_rng(22)
    _, l2, l3, _ = ref.PRESET_LENGTHS["irb2000"]
    for _ in range(50):
        q = ref.random_q("irb2000", rng, 1)[0]
        q[2] = -1.0
        q[4] = 1.0
        # solve alpha(q2) = sign * eps by bisection near the shoulder singularity
        q3 = q[2]

        def alpha(t: float, q3: float = q3) -> float:
            return l2 * np.cos(t) + l3 * np.cos(t + q3) - sign * EPS

        lo, hi = 2.0, 2.0 + np.pi / 2
        a_lo = alpha(lo)
        if a_lo * alpha(hi) > 0:
            continue
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if alpha(mid) * a_lo > 0:
                lo = mid
            else:
                hi = mid
        q[1] = 0.5 * (lo + hi)
        x = rng.normal(size=6)
        jumps = []
        for h in (1e-6, 1e-7):
            qa, qb = q.copy(), q.copy()
            qa[1] -= h
            qb[1] += h
            (a, ra), (b, rb) = (
                kernel.lsvd_solve("irb2000", qa, x),
                kernel.lsvd_solve("irb2000", qb, x),
            )
            assert (ra ^ rb) == kernel.REGION_SHOULDER
            jumps.append(np.linalg.norm(a - b) / max(np.linalg.norm(a), 1.0))
        assert jumps[1] < 0.2 * jumps[0] + 1e-12
        assert jumps[0] < 1e-2


def test_paper_start_is_shoulder_and_wrist_singular():
    q0 = np.radians([0, 120, -60, 0, 0, 0])
    qdot, regions = kernel.lsvd_solve("irb2000", q0, [0.05, 0.2, 0.2, 0, 0, 0])
    assert regions == kernel.REGION_SHOULDER | kernel.REGION_WRIST
    # the lost direction is z1 = [1 0 0]; motion orthogonal to it is still exact (paper sec. 3)
    J = kernel.jacobian("irb2000", q0)
    x = np.array([0.0, 0.2, 0.2, 0.0, 0.0, 0.0])
    qd, _ = kernel.lsvd_solve("irb2000", q0, x)
    np.testing.assert_allclose(J @ qd, x, atol=1e-12)
    assert np.all(np.isfinite(qdot))


def test_elbow_restricted_refuses_the_elbow_region():
    q = np.array([0.1, 0.5, 0.05, 0.2, 0.7, 0.1])
    qdot, status = kernel.lsvd_solve("irb2000", q, np.ones(6), method="lsvd-elbow-restricted")
    assert status == kernel.ERR_ELBOW_RESTRICTED
    np.testing.assert_array_equal(qdot, 0.0)
