"""Forward kinematics and Jacobians of the firmware against independent numpy references."""

from __future__ import annotations

import numpy as np
import pytest
import reference_kinematics as ref
from conftest import ROBOTS
from lsvd import kernel


@pytest.mark.parametrize("robot", ROBOTS)
def test_forward_matches_reference(robot):
    rng = np.random.default_rng(1)
    qs = ref.random_q(robot, rng, 500)
    T = kernel.forward(robot, qs)
    assert T.shape == (500, 4, 4)
    for q, t in zip(qs, T, strict=True):
        fr = ref.frames(robot, q)
        np.testing.assert_allclose(t[:3, 3], fr["o6"], atol=1e-12)
        np.testing.assert_allclose(t[:3, :3], fr["R"], atol=1e-12)
        np.testing.assert_array_equal(t[3], [0, 0, 0, 1])


def test_home_pose_of_the_frame_conventions():
    """q = 0: the arm lies horizontal along +y (docs/paper.md, frame conventions)."""
    T = kernel.forward("irb2000", np.zeros(6))
    np.testing.assert_allclose(T[:3, 3], [0.0, 0.85 + 0.85 + 0.10, 0.75], atol=1e-15)
    np.testing.assert_allclose(T[:3, 2], [0.0, 1.0, 0.0], atol=1e-15)


@pytest.mark.parametrize("robot", ROBOTS)
def test_jacobian_matches_reference_and_finite_differences(robot):
    rng = np.random.default_rng(2)
    h = 1e-6
    for q in ref.random_q(robot, rng, 200):
        J = kernel.jacobian(robot, q)
        np.testing.assert_allclose(J, ref.jacobian(robot, q), atol=1e-12)
        fd = np.zeros((6, 6))
        for i in range(6):
            dq = np.zeros(6)
            dq[i] = h
            Tp = kernel.forward(robot, q + dq)
            Tm = kernel.forward(robot, q - dq)
            fd[:3, i] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
            # orientation rows: [w]x = dR/dq R^T
            W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ kernel.forward(robot, q)[:3, :3].T
            fd[3:, i] = [W[2, 1], W[0, 2], W[1, 0]]
        np.testing.assert_allclose(J, fd, atol=1e-7)


@pytest.mark.parametrize("robot", ROBOTS)
def test_wrist_jacobian_relates_to_jacobian_by_eq_3(robot):
    """J = [[I, -[h]x], [0, I]] J_w with h = o6 - o4, i.e. v = v_w + w x h."""
    rng = np.random.default_rng(3)
    for q in ref.random_q(robot, rng, 200):
        fr = ref.frames(robot, q)
        hx = fr["o6"] - fr["o4"]
        skew = np.array([[0, -hx[2], hx[1]], [hx[2], 0, -hx[0]], [-hx[1], hx[0], 0]])
        M = np.block([[np.eye(3), -skew], [np.zeros((3, 3)), np.eye(3)]])
        Jw = kernel.wrist_jacobian(robot, q)
        np.testing.assert_allclose(M @ Jw, kernel.jacobian(robot, q), atol=1e-12)
        np.testing.assert_allclose(Jw, ref.jacobian(robot, q, about="o4"), atol=1e-12)
        # block-triangular structure of eq. (4)
        np.testing.assert_array_equal(Jw[:3, 3:], 0.0)


def test_eq_11_with_errata():
    """J11 of the skeleton is eq. (11) with docs/errata.md#e1 and #e2."""
    rng = np.random.default_rng(4)
    _, l2, l3, _ = ref.PRESET_LENGTHS["irb2000"]
    for q in ref.random_q("irb2000", rng, 100):
        c1, s1 = np.cos(q[0]), np.sin(q[0])
        c2, s2 = np.cos(q[1]), np.sin(q[1])
        c23, s23 = np.cos(q[1] + q[2]), np.sin(q[1] + q[2])
        alpha = l2 * c2 + l3 * c23
        beta = l2 * s2 + l3 * s23
        J11 = np.array(
            [
                [-alpha * c1, beta * s1, l3 * s1 * s23],
                [-alpha * s1, -beta * c1, -l3 * c1 * s23],
                [0.0, alpha, l3 * c23],
            ]
        )
        np.testing.assert_allclose(kernel.wrist_jacobian("irb2000", q)[:3, :3], J11, atol=1e-12)


def test_alpha_is_element_3_2_of_j11():
    """docs/errata.md#e7: alpha = l2 c2 + l3bar c23 (with #e1) is the (3,2) element of J11, not
    the (2,3)th. J11 = d o4 / d(q1, q2, q3) (eq. 4), here by central differences of the wrist
    centre of the numpy skeleton: of its nine elements, only (3,2) equals alpha at every sampled
    configuration; the (2,3)th is -l3bar c1 s23. The firmware's J11 has alpha at (3,2) too."""
    rng = np.random.default_rng(5)
    _, l2, l3, _ = ref.PRESET_LENGTHS["irb2000"]
    qs = ref.random_q("irb2000", rng, 200)
    h = 1e-6
    J11 = np.empty((len(qs), 3, 3))
    for n, q in enumerate(qs):
        for i in range(3):
            dq = np.zeros(6)
            dq[i] = h
            plus, minus = ref.skeleton("irb2000", q + dq), ref.skeleton("irb2000", q - dq)
            J11[n, :, i] = (plus["o4"] - minus["o4"]) / (2 * h)
    alpha = l2 * np.cos(qs[:, 1]) + l3 * np.cos(qs[:, 1] + qs[:, 2])
    off = np.max(np.abs(J11 - alpha[:, None, None]), axis=0)  # per element, over the samples
    assert [tuple(ij) for ij in np.argwhere(off < 1e-7)] == [(2, 1)], off
    assert off[1, 2] > 0.5  # the (2,3)th is no alpha anywhere near
    np.testing.assert_allclose(
        J11[:, 1, 2], -l3 * np.cos(qs[:, 0]) * np.sin(qs[:, 1] + qs[:, 2]), atol=1e-8
    )
    firmware = kernel.wrist_jacobian("irb2000", qs)[:, :3, :3]
    np.testing.assert_allclose(firmware[:, 2, 1], alpha, atol=1e-12)
    np.testing.assert_allclose(firmware, J11, atol=1e-8)


@pytest.mark.parametrize("precision", ["float32", "float64"])
def test_float_build_is_float(precision):
    """The float32 build really computes in single precision (its error is ~1e-7, not 1e-16)."""
    q = np.array([0.3, 0.7, -1.2, 0.4, 1.1, -0.5])
    T = kernel.forward("irb2000", q, precision=precision)
    e = np.max(np.abs(T[:3, 3] - ref.skeleton("irb2000", q)["o6"]))
    if precision == "float32":
        assert 1e-9 < e < 1e-5
    else:
        assert e < 1e-14
