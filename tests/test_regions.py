"""Inside the singular regions: finite, bounded and continuous across the region boundaries,
for every preset.

The bound tested (docs/algorithm.md, "Behaviour inside the singular regions"):
with n_w = |v| + |h| |w|, every 3x3 step is bounded by its clamped singular values, so

  PKS:   |f11| <= n_w / eps
         |(f12, f13)| <= |L^-1| (sqrt 2 / eps) (n_w + |d| |f11|)
         |f2|  <= |w| + |f11| + sqrt 2 |(f12, f13)|
  SCARA: |(f11, f12)| <= |L^-1| (sqrt 2 / eps) n_w,  |f13| <= n_w,
         |f2| <= |w| + sqrt 2 |(f11, f12)|
  both:  |f3|  <= (sqrt 3 / eps) |f2|

where |L^-1| is the Frobenius norm of Omega_4 and d the lateral offset.

Configurations are placed with the reference kinematics: the elbow and wrist cosines are
A cos t + B sin t of one joint t, and the shoulder term alpha is C + A cos t + B sin t of q2.
"""

from __future__ import annotations

import numpy as np
import pytest
import reference_kinematics as ref
from conftest import PRECISIONS, ROBOTS
from lsvd import kernel

EPS = ref.EPS
DELTA = np.arccos(1.0 - EPS)  # the region half-width in angle (docs/errata.md#e4), 16.26 deg
PKS = tuple(r for r in ROBOTS if r != "scara")


def elbow_joint(robot: str) -> int:
    return 1 if robot == "scara" else 2


def bound(robot: str, xdot: np.ndarray, eps: float = EPS) -> float:
    """The analytic bound of the module docstring on |qdot| for this xdot."""
    L = ref.arm_lengths(robot)
    v, w = np.linalg.norm(xdot[:3]), np.linalg.norm(xdot[3:])
    n_w = v + L["h"] * w
    inv_l = np.sqrt(2.0 / L["upper"] ** 2 + 1.0 / L["fore"] ** 2)
    if robot == "scara":
        arm = inv_l * np.sqrt(2.0) / eps * n_w  # joints 1, 2 in the plane, joint 3 = v_w,z
        f1 = np.hypot(arm, n_w)
        f2 = w + np.sqrt(2.0) * arm
    else:
        shoulder = n_w / eps
        arm = inv_l * np.sqrt(2.0) / eps * (n_w + L["lateral"] * shoulder)
        f1 = np.hypot(shoulder, arm)
        f2 = w + shoulder + np.sqrt(2.0) * arm
    f3 = np.sqrt(3.0) / eps * f2
    return float(np.hypot(f1, f3))


def harmonic(robot: str, q: np.ndarray, joint: int, key: str) -> tuple[float, float, float]:
    """(C, A, B) with quantity(t) = C + A cos t + B sin t when q[joint] = t."""
    vals = []
    for t in (0.0, np.pi / 2, np.pi):
        qq = q.copy()
        qq[joint] = t
        vals.append(ref.region_quantities(robot, qq)[key])
    c = 0.5 * (vals[0] + vals[2])
    return c, vals[0] - c, vals[1] - c


def solve_harmonic(c: float, a: float, b: float, target: float) -> list[float]:
    """All t in (-pi, pi] with c + a cos t + b sin t = target."""
    r, tau = np.hypot(a, b), np.arctan2(b, a)
    if r == 0 or abs((target - c) / r) > 1:
        return []
    dt = np.arccos((target - c) / r)
    return [float(np.angle(np.exp(1j * (tau + s * dt)))) for s in (1, -1)]


def singular_configurations(robot: str, rng: np.random.Generator, n: int) -> np.ndarray:
    """Configurations in every region and intersection: exactly singular, inside, near the bound."""
    qs = ref.random_q(robot, rng, n)
    j_e = elbow_joint(robot)
    q0 = ref.random_q(robot, rng, 1)[0]
    centres = {}
    for key, j in (("elbow", j_e), ("wrist", 4)):
        _, a, b = harmonic(robot, q0, j, key)  # constant term 0: depends on this joint only
        centres[j] = np.arctan2(b, a)  # cos = +1 here, -1 at + pi
    for j, t0 in centres.items():
        kind = rng.integers(0, 4, n)
        centre = t0 + np.where(rng.random(n) < 0.5, 0.0, np.pi)
        near = centre + rng.choice([-1, 1], n) * DELTA * rng.uniform(0.9, 0.999, n)
        inside = centre + rng.uniform(-DELTA, DELTA, n)
        qs[:, j] = np.select([kind == 0, kind == 1, kind == 2], [centre, near, inside], qs[:, j])
    if robot != "scara":
        for k in np.flatnonzero(rng.random(n) < 0.33):  # a third on the shoulder: alpha = 0
            roots = solve_harmonic(*harmonic(robot, qs[k], 1, "alpha"), 0.0)
            if roots:
                qs[k, 1] = roots[0] + rng.uniform(-0.01, 0.01)
    return qs


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("robot", ROBOTS)
def test_finite_and_bounded_in_every_region(robot, precision):
    rng = np.random.default_rng(20)
    qs = singular_configurations(robot, rng, 8000)
    xdot = rng.normal(size=(len(qs), 6))
    qdot, regions = kernel.lsvd_solve(robot, qs, xdot, precision=precision)
    assert np.all(np.isfinite(qdot))
    seen = set(np.unique(regions).tolist())
    expected = {0, 2, 4, 6} | ({1, 3, 5, 7} if robot != "scara" else set())
    assert expected <= seen, f"not every region combination was exercised: {sorted(seen)}"
    ratio = [np.linalg.norm(qd) / bound(robot, x) for qd, x in zip(qdot, xdot, strict=True)]
    print(f"{robot} {precision}: max |qdot| / bound = {max(ratio):.3f}")
    assert max(ratio) <= 1.0


@pytest.mark.parametrize("robot", ROBOTS)
def test_region_mask_agrees_with_the_reference(robot):
    """The firmware's mask is the reference's |alpha| < eps, 1 - |c| < eps (away from the bound)."""
    rng = np.random.default_rng(23)
    qs = singular_configurations(robot, rng, 1500)
    _, regions = kernel.lsvd_solve(robot, qs, np.ones(6))
    checked = 0
    for q, mask in zip(qs, regions, strict=True):
        r = ref.regions(robot, q)
        if min(abs(v - EPS) for v in r.values()) < 1e-6:
            continue
        want = (r["shoulder"] < EPS) * 1 + (r["elbow"] < EPS) * 2 + (r["wrist"] < EPS) * 4
        assert mask == want, (q, r)
        checked += 1
    assert checked > 1400


def _jumps(robot: str, q: np.ndarray, j: int, x: np.ndarray) -> tuple[list[float], int]:
    jumps = []
    flipped = 0
    for h in (1e-6, 1e-7):
        qa, qb = q.copy(), q.copy()
        qa[j] -= h
        qb[j] += h
        (a, ra), (b, rb) = kernel.lsvd_solve(robot, qa, x), kernel.lsvd_solve(robot, qb, x)
        flipped = ra ^ rb
        jumps.append(np.linalg.norm(a - b) / max(np.linalg.norm(a), 1.0))
    return jumps, flipped


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("region", ["elbow", "wrist", "shoulder"])
def test_continuous_across_every_boundary(robot, region):
    """A step of 2h across a boundary changes qdot by O(h): no jump where the formula switches
    (1/alpha meets sgn(alpha)/eps, eq. (13) meets eq. (14), the SVD form meets the inverse)."""
    if region == "shoulder" and robot == "scara":
        pytest.skip("the SCARA has no shoulder singularity (paper section 2.5)")
    rng = np.random.default_rng(21)
    bit = {"shoulder": 1, "elbow": 2, "wrist": 4}[region]
    j = {"elbow": elbow_joint(robot), "wrist": 4, "shoulder": 1}[region]
    key = {"elbow": "elbow", "wrist": "wrist", "shoulder": "alpha"}[region]
    targets = (EPS, -EPS) if region == "shoulder" else (1 - EPS, EPS - 1)
    tested = 0
    for _ in range(40):
        q = ref.random_q(robot, rng, 1)[0]
        x = rng.normal(size=6)
        for target in targets:
            for t in solve_harmonic(*harmonic(robot, q, j, key), target):
                qq = q.copy()
                qq[j] = t
                r = ref.regions(robot, qq)
                others = [k for k in ("shoulder", "elbow", "wrist") if k != region]
                if any(abs(r[k] - EPS) < 1e-4 for k in others):
                    continue  # two boundaries at once: not this test
                jumps, flipped = _jumps(robot, qq, j, x)
                assert flipped == bit, "the step must cross exactly this boundary"
                # continuous: the change shrinks with the step (a jump would not), and is small
                assert jumps[1] < 0.2 * jumps[0] + 1e-12
                assert jumps[0] < 1e-2
                tested += 1
    assert tested >= 40


def test_paper_start_is_shoulder_and_wrist_singular():
    q0 = np.radians([0, 120, -60, 0, 0, 0])
    qdot, regions = kernel.lsvd_solve("irb2000", q0, [0.05, 0.2, 0.2, 0, 0, 0])
    assert regions == kernel.REGION_SHOULDER | kernel.REGION_WRIST
    assert np.all(np.isfinite(qdot))
    # the lost direction is z1 = [1 0 0]; motion orthogonal to it is still exact (paper sec. 3)
    J = kernel.jacobian("irb2000", q0)
    x = np.array([0.0, 0.2, 0.2, 0.0, 0.0, 0.0])
    qd, _ = kernel.lsvd_solve("irb2000", q0, x)
    np.testing.assert_allclose(J @ qd, x, atol=1e-12)


@pytest.mark.parametrize("robot", PKS)
def test_elbow_restricted_refuses_the_elbow_region(robot):
    rng = np.random.default_rng(24)
    q = ref.random_q(robot, rng, 1)[0]
    _, a, b = harmonic(robot, q, 2, "elbow")
    q[2] = np.arctan2(b, a)  # exactly elbow singular
    qdot, status = kernel.lsvd_solve(robot, q, np.ones(6), method="lsvd-elbow-restricted")
    assert status == kernel.ERR_ELBOW_RESTRICTED
    np.testing.assert_array_equal(qdot, 0.0)


def test_the_irb2000_range_of_q3_keeps_the_elbow_region_out():
    """docs/errata.md#e8: the robot that eliminates the elbow singularity by restricting a joint,
    for which the paper counts 48 flops, is the ABB IRb 2000 (printed once "IRb-200"). The
    irb2000 preset restricts q3 so (-163 to -17 degrees): at its ends and everywhere between,
    1 - |c3| stays above eps (numpy), and the elbow-restricted method (eq. 14, the 48 flops of
    test_flops::test_counts_are_the_expected_branches) solves every configuration of the
    preset's joint ranges, outside the elbow region, with the exact inverse (numpy) where the
    shoulder and the wrist are regular too. The zebra0 preset, q3 within +-170 degrees, is not
    restricted: the same method meets the elbow region there and refuses it."""
    lim = kernel.limits("irb2000")
    lo, hi = lim["q_min"], lim["q_max"]
    q3 = np.linspace(lo[2], hi[2], 20_001)
    assert np.all(1.0 - np.abs(np.cos(q3)) > EPS), np.degrees([lo[2], hi[2]])
    rng = np.random.default_rng(25)
    qs = rng.uniform(lo, hi, size=(5000, 6))
    qs[:2, 2] = lo[2], hi[2]
    xdot = rng.normal(size=(5000, 6))
    qdot, status = kernel.lsvd_solve("irb2000", qs, xdot, method="lsvd-elbow-restricted")
    assert np.all(status >= 0) and not np.any(status & kernel.REGION_ELBOW)
    exact = 0
    for q, x, got, regions in zip(qs, xdot, qdot, status, strict=True):
        r = ref.regions("irb2000", q)
        assert r["elbow"] > EPS
        if regions == 0 and r["shoulder"] > EPS + 1e-3 and r["wrist"] > EPS + 1e-3:
            want = np.linalg.solve(ref.jacobian("irb2000", q), x)
            np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12 * np.linalg.norm(want))
            exact += 1
    assert exact > 3000, exact
    zebra = kernel.limits("zebra0")
    qz = rng.uniform(zebra["q_min"], zebra["q_max"], size=(5000, 6))
    _, zstatus = kernel.lsvd_solve("zebra0", qz, xdot, method="lsvd-elbow-restricted")
    assert np.sum(zstatus == kernel.ERR_ELBOW_RESTRICTED) > 100
