"""The local SVD inverse and the reference solvers against numpy/LAPACK."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
import reference_kinematics as ref
from conftest import PRECISIONS, REL_TOL, ROBOTS
from lsvd import kernel

N_RANDOM = 10_000
MARGIN = 1e-3  # keep clear of the region boundaries so float rounding cannot flip a branch


def outside_all_regions(robot: str, qs: np.ndarray, eps: float = ref.EPS) -> np.ndarray:
    keep = []
    for q in qs:
        r = ref.regions(robot, q)
        keep.append(
            r["shoulder"] > eps + MARGIN and r["elbow"] > eps + MARGIN and r["wrist"] > eps + MARGIN
        )
    return np.array(keep)


@functools.cache
def _outside_cases(robot: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """10,000 configurations outside every region, velocities, and the numpy solutions (the
    float32 cases are re-solved at the float-rounded angles in the test)."""
    rng = np.random.default_rng(10)
    qs = ref.random_q(robot, rng, 3 * N_RANDOM)
    qs = qs[outside_all_regions(robot, qs)][:N_RANDOM]
    assert len(qs) == N_RANDOM
    return qs, rng.normal(size=(N_RANDOM, 6)), np.array([ref.jacobian(robot, q) for q in qs])


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("method", ["lsvd", "lsvd-elbow-restricted"])
def test_lsvd_equals_numpy_solve_outside_regions(robot, precision, method):
    qs, xdot, J = _outside_cases(robot)
    if precision == "float32":
        qs = qs.astype(np.float32).astype(np.float64)  # the angles the float firmware sees
        J = np.array([ref.jacobian(robot, q) for q in qs])
    qdot, regions = kernel.lsvd_solve(robot, qs, xdot, method=method, precision=precision)
    assert np.all(regions == 0)
    expected = np.linalg.solve(J, xdot[..., None])[..., 0]
    rel = np.linalg.norm(qdot - expected, axis=1) / np.linalg.norm(expected, axis=1)
    print(f"{robot} {precision} {method}: max relative error {rel.max():.2e}")
    assert rel.max() <= REL_TOL[precision]


def eq15_printed(c5: float, s5: float) -> np.ndarray:
    """Eq. (15) as printed: (J22^T J22)^-1 outside the wrist region, in the paper's words."""
    return np.array([[1 / s5, 0.0, -c5 / s5], [0.0, 1.0, 0.0], [c5 / s5, 0.0, 1 / s5]])


def eq15_corrected(c5: float, s5: float) -> np.ndarray:
    """Eq. (15) as docs/errata.md#e3 corrects it."""
    return np.array([[1.0, 0.0, -c5], [0.0, s5**2, 0.0], [-c5, 0.0, 1.0]]) / s5**2


@pytest.mark.parametrize("robot", ["irb2000", "zebra0"])
def test_eq_15_printed_and_corrected_against_the_wrist_inverse(robot):
    """docs/errata.md#e3: J22 = [z3 z4 z5] of the numpy skeleton gives J22^T J22 =
    [[1, 0, c5], [0, 1, 0], [c5, 0, 1]] (paper, 2.3), and numpy's inverse of it is the
    corrected eq. (15) outside the wrist region. The printed matrix is not that inverse: its
    (1,1) and (3,3) are 1/s5, its (1,3) -c5/s5 and its (3,1) +c5/s5 where 1/s5^2, -c5/s5^2 and
    -c5/s5^2 are needed, so it is not even symmetric; it is right only at q5 = pi/2 (c5 = 0,
    s5 = 1), where both are the identity, and its error grows with the distance from there."""
    rng = np.random.default_rng(14)
    qs = ref.random_q(robot, rng, 2000)
    qs = qs[np.abs(np.cos(qs[:, 4])) < 1 - ref.EPS]  # outside the wrist region, where (15) is used
    assert len(qs) > 1500
    corrected_worst, printed_least = 0.0, np.inf
    for q in qs:
        c5, s5 = np.cos(q[4]), np.sin(q[4])
        J22 = ref.jacobian(robot, q, about="o4")[3:, 3:]
        M = J22.T @ J22
        np.testing.assert_allclose(M, [[1, 0, c5], [0, 1, 0], [c5, 0, 1]], atol=1e-14)
        inverse = np.linalg.inv(M)
        scale = np.abs(inverse).max()
        corrected = np.abs(eq15_corrected(c5, s5) - inverse).max() / scale
        printed = np.abs(eq15_printed(c5, s5) - inverse).max() / scale
        corrected_worst = max(corrected_worst, corrected)
        # how far q5 is from pi/2, where the printed matrix happens to be right
        away = np.hypot(c5, 1.0 - s5)
        assert printed > 0.2 * away, (q[4], printed, away)
        if away > 0.05:
            printed_least = min(printed_least, printed)
    print(f"{robot}: corrected within {corrected_worst:.1e}, printed off by {printed_least:.3f}")
    assert corrected_worst < 1e-13
    assert printed_least > 0.01
    # q5 = pi/2: both are the identity; q5 = -pi/2: the printed one is diag(-1, 1, -1)
    np.testing.assert_array_equal(eq15_printed(0.0, 1.0), np.eye(3))
    np.testing.assert_array_equal(eq15_corrected(0.0, 1.0), np.eye(3))
    np.testing.assert_array_equal(eq15_printed(0.0, -1.0), np.diag([-1.0, 1.0, -1.0]))
    np.testing.assert_array_equal(eq15_corrected(0.0, -1.0), np.eye(3))
    assert np.abs(eq15_printed(0.5, np.sqrt(0.75)) - eq15_printed(0.5, np.sqrt(0.75)).T).max() > 1


def eq17(J: np.ndarray, xdot: np.ndarray, eps: float) -> np.ndarray:
    """Eq. (17) with numpy's SVD; lambda^2 from eq. (16) with sigma_min^2 as the paper defines it,
    the smallest eigenvalue of J^T J (numpy's eigvalsh; docs/errata.md#e6)."""
    U, s, Vt = np.linalg.svd(J)
    smin2 = np.linalg.eigvalsh(J.T @ J).min()
    lam2 = 0.0 if smin2 >= eps**2 else eps**2 - smin2
    return Vt.T @ ((s / (s**2 + lam2)) * (U.T @ xdot))


@pytest.mark.parametrize("robot", ROBOTS)
def test_dlsi_equals_eq_17_everywhere(robot):
    rng = np.random.default_rng(11)
    qs = ref.random_q(robot, rng, 2000)
    # and the exactly singular configurations of the paper's start
    qs[:10] = np.radians([0, 120, -60, 0, 0, 0]) if robot != "scara" else 0.0
    xdot = rng.normal(size=(2000, 6))
    qdot = kernel.dlsi_solve(robot, qs, xdot)
    for q, x, got in zip(qs, xdot, qdot, strict=True):
        want = eq17(ref.jacobian(robot, q), x, ref.EPS)
        np.testing.assert_allclose(got, want, rtol=1e-8, atol=1e-9 * np.linalg.norm(want))


@pytest.mark.parametrize("robot", ROBOTS)
def test_dlsi_float_build_close_to_eq_17(robot):
    rng = np.random.default_rng(12)
    qs = ref.random_q(robot, rng, 500).astype(np.float32).astype(np.float64)
    xdot = rng.normal(size=(500, 6))
    qdot = kernel.dlsi_solve(robot, qs, xdot, precision="float32")
    want = np.array(
        [eq17(ref.jacobian(robot, q), x, ref.EPS) for q, x in zip(qs, xdot, strict=True)]
    )
    rel = np.linalg.norm(qdot - want, axis=1) / np.linalg.norm(want, axis=1)
    assert rel.max() < 1e-3


@pytest.mark.parametrize("robot", ROBOTS)
def test_pinv_equals_numpy_pinv_outside_singularities(robot):
    rng = np.random.default_rng(13)
    qs = ref.random_q(robot, rng, 3000)
    qs = qs[outside_all_regions(robot, qs)][:1000]
    xdot = rng.normal(size=(len(qs), 6))
    qdot = kernel.pinv_solve(robot, qs, xdot)
    for q, x, got in zip(qs, xdot, qdot, strict=True):
        want = np.linalg.pinv(ref.jacobian(robot, q)) @ x
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-10 * np.linalg.norm(want))


def test_lsvd_equals_dlsi_outside_regions():
    """Paper section 3: outside the singular regions both methods give the exact inverse."""
    rng = np.random.default_rng(14)
    qs = ref.random_q("irb2000", rng, 3000)
    qs = qs[outside_all_regions("irb2000", qs)][:500]
    xdot = rng.normal(size=(len(qs), 6))
    a, _ = kernel.lsvd_solve("irb2000", qs, xdot)
    # DLSI is undamped only where sigma_min >= eps, which is not implied by our region tests
    s_min = np.array(
        [np.linalg.svd(ref.jacobian("irb2000", q), compute_uv=False).min() for q in qs]
    )
    b = kernel.dlsi_solve("irb2000", qs, xdot)
    undamped = s_min >= ref.EPS
    assert undamped.sum() > 100
    np.testing.assert_allclose(a[undamped], b[undamped], rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("robot", ROBOTS)
def test_wdls_equals_the_damped_normal_equations_everywhere(robot):
    """KDL's wdls with identity weights: (J^T J + lambda^2 I)^-1 J^T xdot, numpy's solve."""
    rng = np.random.default_rng(14)
    qs = ref.random_q(robot, rng, 1000)
    qs[:10] = np.radians([0, 120, -60, 0, 0, 0]) if robot != "scara" else 0.0
    xdot = rng.normal(size=(1000, 6))
    lam = 0.04
    qdot = kernel.wdls_solve(robot, qs, xdot, lam)
    for q, x, got in zip(qs, xdot, qdot, strict=True):
        J = ref.jacobian(robot, q)
        want = np.linalg.solve(J.T @ J + lam**2 * np.eye(6), J.T @ x)
        np.testing.assert_allclose(got, want, rtol=1e-8, atol=1e-9 * np.linalg.norm(want))


def _filtered(J: np.ndarray, x: np.ndarray, eps: float, lam: float, smallest_only: bool):
    """Singular-value filtering (smallest_only) or KDL's ChainIkSolverVel_wdls schedule, with
    numpy's SVD: sigma / (sigma^2 + l^2), l^2 = (1 - (sigma_min / eps)^2) lam^2 below eps, on
    the smallest singular value or on every one below eps; the others inverted (filtering
    drops those at or below the pseudo-inverse's cut-off, as numpy's pinv does)."""
    U, s, Vt = np.linalg.svd(J)
    smin = s[-1]
    l2 = (1.0 - (smin / eps) ** 2) * lam**2 if smin < eps else 0.0
    damped = np.zeros(6, dtype=bool)
    if smallest_only:
        damped[-1] = l2 > 0.0
    else:
        damped = s < eps
    f = np.where(damped, s / (s**2 + l2), 0.0)
    keep = ~damped & (s > 6 * np.finfo(float).eps * s[0])
    f[keep] = 1.0 / s[keep]
    return Vt.T @ (f * (U.T @ x))


@pytest.mark.parametrize("robot", ROBOTS)
def test_svf_and_kdl_wdls_equal_their_svd_formulas_everywhere(robot):
    """Singular-value filtering and KDL's WDLS schedule, against numpy's SVD: random
    configurations, half of them with the wrist near q5 = 0, and the paper's exactly singular
    start (a zero singular value). Filtering leaves a second small singular value undamped,
    where there is one, so its rates are compared with a looser tolerance."""
    rng = np.random.default_rng(16)
    qs = ref.random_q(robot, rng, 1000)
    qs[:500, 4] = rng.uniform(-0.1, 0.1, 500)
    qs[:10] = np.radians([0, 120, -60, 0, 0, 0]) if robot != "scara" else 0.0
    xdot = rng.normal(size=(1000, 6))
    svf = kernel.svf_solve(robot, qs, xdot, 0.04, lambda_max=0.05)
    kdl = kernel.wdls_solve(robot, qs, xdot, 0.05, eps=0.04)
    inside = 0
    for q, x, a, b in zip(qs, xdot, svf, kdl, strict=True):
        J = ref.jacobian(robot, q)
        want_a = _filtered(J, x, 0.04, 0.05, True)
        want_b = _filtered(J, x, 0.04, 0.05, False)
        np.testing.assert_allclose(a, want_a, rtol=1e-7, atol=1e-8 * np.linalg.norm(want_a))
        np.testing.assert_allclose(b, want_b, rtol=1e-8, atol=1e-9 * np.linalg.norm(want_b))
        inside += np.linalg.svd(J, compute_uv=False)[-1] < 0.04
    assert inside > 300  # the damping was exercised
    # with eps 0, wdls is the fixed-lambda form
    np.testing.assert_array_equal(
        kernel.wdls_solve(robot, qs[:50], xdot[:50], 0.04, eps=0.0),
        kernel.wdls_solve(robot, qs[:50], xdot[:50], 0.04),
    )


def test_svf_and_kdl_wdls_refuse_bad_parameters():
    q, x = np.zeros(6), np.ones(6)
    for bad in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(ValueError, match="lambda_max"):
            kernel.svf_solve("irb2000", q, x, lambda_max=bad)
        with pytest.raises(ValueError, match="eps"):
            kernel.svf_solve("irb2000", q, x, eps=bad)
    for bad in (-1.0, math.inf, math.nan):
        with pytest.raises(ValueError, match="eps"):
            kernel.wdls_solve("irb2000", q, x, eps=bad)


def _servo_reference(robot: str, q: np.ndarray, x: np.ndarray, lower=17.0, hard=30.0, leave=2.0):
    """MoveIt 2 Servo's velocityScalingFactorForSingularity, written again with numpy's SVD."""
    J = ref.jacobian(robot, q)
    U, s, _ = np.linalg.svd(J)
    kappa = s[0] / s[-1]
    u = U[:, -1] / 100.0

    def ahead(v: np.ndarray) -> float:
        return float(np.linalg.cond(ref.jacobian(robot, q + np.linalg.pinv(J) @ v)))

    if ahead(u) <= kappa:
        u = -u
    if (ahead(u) > kappa) == (ahead(-u) > kappa) or abs(u @ x) < 1e-9 * np.linalg.norm(x):
        return None, None  # both ways alike, or a command across u: the sign is arbitrary
    upper = hard if u @ x > 0 else lower + (hard - lower) * leave
    scale = 1.0
    if kappa >= hard:
        scale = 0.0
    elif kappa > lower:
        scale = 1.0 - (kappa - lower) / (upper - lower)
    return scale * (np.linalg.pinv(J) @ x), scale


@pytest.mark.parametrize("robot", ROBOTS)
def test_servo_scaling_is_moveit_servos(robot):
    """Away from exact singularities (where the sign of the singular vector is arbitrary in
    both implementations), the scale and the rates are those of a numpy rewrite of Servo's."""
    rng = np.random.default_rng(15)
    qs = ref.random_q(robot, rng, 600)
    xdot = rng.normal(size=(600, 6))
    qdot, scale = kernel.servo_solve(robot, qs, xdot)
    kinds = set()
    for q, x, got, sc in zip(qs, xdot, qdot, scale, strict=True):
        if np.linalg.cond(ref.jacobian(robot, q)) > 1e6:
            continue
        want, want_scale = _servo_reference(robot, q, x)
        if want is None:
            continue
        assert sc == pytest.approx(want_scale, abs=1e-6)
        np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-8 * (1 + np.linalg.norm(want)))
        kinds.add("halted" if sc == 0 else ("scaled" if sc < 1 else "free"))
    assert kinds == {"halted", "scaled", "free"}  # every branch was met
    # an exact singularity (the paper's start) halts whatever the command
    if robot != "scara":
        q0 = np.tile(np.radians([0, 120, -60, 0, 0, 0]), (50, 1))
        _, sc = kernel.servo_solve(robot, q0, xdot[:50])
        assert np.all(sc == 0.0)
