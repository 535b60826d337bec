"""Robots from DH parameters: the industrial 6R family, its checks, base and tool transforms."""

from __future__ import annotations

import numpy as np
import pytest
import reference_kinematics as ref
from lsvd import Robot, kernel

PUMA = ref.DH_TABLES["puma560"]


def test_from_dh_equals_the_preset():
    r = Robot.from_dh(*PUMA, degrees=True)
    rng = np.random.default_rng(30)
    qs = ref.random_q("puma560", rng, 50)
    np.testing.assert_array_equal(kernel.jacobian(r, qs), kernel.jacobian("puma560", qs))


def test_offsets_shift_the_joint_zero():
    off = np.radians([10, -90, 30, 0, 45, -20])
    r = Robot.from_dh(*PUMA, offset=np.degrees(off), degrees=True)
    rng = np.random.default_rng(31)
    for q in ref.random_q("puma560", rng, 20):
        np.testing.assert_allclose(
            kernel.forward(r, q), kernel.forward("puma560", q + off), atol=1e-12
        )
        fr = ref.dh_chain(PUMA, q, offsets=off)
        np.testing.assert_allclose(kernel.forward(r, q)[:3, 3], fr["o6"], atol=1e-12)


def test_base_and_tool_transforms():
    """The base may translate and turn about z; the tool point is the tool frame's origin."""
    c, s = np.cos(0.7), np.sin(0.7)
    base = np.array([[c, -s, 0, 0.5], [s, c, 0, -0.2], [0, 0, 1, 0.1], [0, 0, 0, 1.0]])
    tool = np.eye(4)
    tool[:3, 3] = [0.0, 0.0, 0.15]
    r = Robot.from_dh(*PUMA, degrees=True, base=base, tool=tool)
    rng = np.random.default_rng(32)
    for q in ref.random_q("puma560", rng, 20):
        want = base @ kernel.forward("puma560", q) @ tool
        np.testing.assert_allclose(kernel.forward(r, q), want, atol=1e-12)
    # and the kernel is still exact there, with h = 0.15 m
    q = np.array([0.3, 0.7, -1.2, 0.4, 1.1, -0.5])
    x = rng.normal(size=6)
    qdot, regions = kernel.lsvd_solve(r, q, x)
    assert regions == 0
    np.testing.assert_allclose(qdot, np.linalg.solve(kernel.jacobian(r, q), x), rtol=1e-10)


def test_dh_scara_with_a_prismatic_joint():
    """Corke's Cobra 600 geometry with a spherical wrist, built from DH, is a SCARA."""
    r = Robot.from_dh(
        d=[0.387, 0, 0, 0, 0, 0.1],
        a=[0.325, 0.275, 0, 0, 0, 0],
        alpha=[0, 0, 0, 90, -90, 0],
        prismatic=[False, False, True, False, False, False],
        degrees=True,
    )
    q = np.array([0.3, 1.0, -0.1, 0.4, 1.0, 0.2])
    x = np.random.default_rng(33).normal(size=6)
    qdot, regions = kernel.lsvd_solve(r, q, x)
    assert regions == 0
    np.testing.assert_allclose(qdot, np.linalg.solve(kernel.jacobian(r, q), x), rtol=1e-10)


@pytest.mark.parametrize(
    ("dh", "kwargs", "condition"),
    [
        # UR5: the wrist axes do not meet
        (
            (
                [0.089159, 0, 0, 0.10915, 0.09465, 0.0823],
                [0, -0.425, -0.39225, 0, 0, 0],
                [90, 0, 0, 90, -90, 0],
            ),
            {},
            "wrist axes 4, 5 and 6 do not meet in one point",
        ),
        # joints 2 and 3 not parallel
        (
            ([0.4, 0, 0, 0.5, 0, 0], [0, 0.5, 0, 0, 0, 0], [90, 30, -90, 90, -90, 0]),
            {},
            "joint 3 is not parallel to joint 2",
        ),
        # joint 2 parallel to joint 1
        (
            ([0.4, 0, 0, 0.5, 0, 0], [0.1, 0.5, 0, 0, 0, 0], [0, 0, -90, 90, -90, 0]),
            {},
            "joint 2 is not perpendicular to joint 1",
        ),
        # wrist axes 4 and 5 not perpendicular
        (
            ([0.4, 0, 0, 0.5, 0, 0], [0, 0.5, 0, 0, 0, 0], [90, 0, -90, 60, -90, 0]),
            {},
            "wrist axes are not 4 perpendicular to 5 perpendicular to 6",
        ),
        # prismatic joint 2
        (
            PUMA,
            {"prismatic": [False, True, False, False, False, False]},
            "prismatic joint where the structure needs a revolute one",
        ),
    ],
)
def test_arms_outside_the_family_are_refused(dh, kwargs, condition):
    r = Robot.from_dh(*dh, degrees=True, **kwargs)
    with pytest.raises(ValueError, match=condition):
        kernel.forward(r, np.zeros(6))


def test_bad_dh_arguments():
    with pytest.raises(ValueError, match="6 values"):
        Robot.from_dh([0] * 5, [0] * 6, [0] * 6)
    with pytest.raises(ValueError, match="finite"):
        Robot.from_dh([0, 0, np.nan, 0, 0, 0], [0] * 6, [0] * 6)
    with pytest.raises(ValueError, match="4x4"):
        Robot.from_dh(*PUMA, degrees=True, tool=np.eye(3))


@pytest.mark.parametrize("robot", ["puma560", "irb140", "kr5"])
def test_presets_have_limits(robot):
    lim = kernel.limits(robot)
    assert np.all(lim["q_min"] < lim["q_max"])
    assert np.all(lim["qdot_max"] > 0)


def test_puma560_has_the_lateral_offset():
    """d3 = 0.15005 m: the wrist centre stays that far from the arm plane through joint 1."""
    L = ref.arm_lengths("puma560")
    assert L["lateral"] == pytest.approx(0.15005, abs=1e-12)
    for robot in ("irb140", "kr5"):
        assert ref.arm_lengths(robot)["lateral"] == pytest.approx(0.0, abs=1e-12)
