"""The Python API: shapes, batches, precision, and clear errors for bad arguments."""

from __future__ import annotations

import numpy as np
import pytest
from lsvd import PRESETS, Robot, kernel

Q = np.array([0.3, 0.7, -1.2, 0.4, 1.1, -0.5])
X = np.array([0.05, 0.2, 0.2, 0.1, -0.3, 0.2])


def test_shapes_single_and_batch():
    assert kernel.forward("irb2000", Q).shape == (4, 4)
    assert kernel.forward("irb2000", np.tile(Q, (5, 1))).shape == (5, 4, 4)
    assert kernel.jacobian("irb2000", np.tile(Q, (5, 1))).shape == (5, 6, 6)
    qdot, regions = kernel.lsvd_solve("irb2000", Q, X)
    assert qdot.shape == (6,) and isinstance(regions, int)
    qdot, regions = kernel.lsvd_solve("irb2000", np.tile(Q, (5, 1)), X)
    assert qdot.shape == (5, 6) and regions.shape == (5,)
    assert kernel.dlsi_solve("irb2000", np.tile(Q, (3, 1)), np.tile(X, (3, 1))).shape == (3, 6)
    assert kernel.pinv_solve("irb2000", Q, X).shape == (6,)


@pytest.mark.parametrize("precision", ["float64", "float32"])
@pytest.mark.parametrize("robot", PRESETS)
def test_batch_equals_loop(robot, precision):
    """A batch is solved bit for bit as its rows one at a time. The batch takes its sines and
    cosines a block of eight configurations at a time, once in AVX2 (where the CPU has it; else
    both passes take SSE2) and once in SSE2; a single row, and the rows after the last whole
    block, go through the firmware's own lsvd_pose_eval_factors. Rows in the elbow and wrist
    regions (and the shoulder's, on the arms that have one) and rows with angles far beyond the
    reduction's range (the C library's sine there) are among them."""
    rng = np.random.default_rng(0)
    qs = rng.uniform(-3, 3, (203, 6))
    qs[:40:4, 4] = 0.0  # toward the wrist region
    qs[1:40:4, 2] = qs[1:40:4, 2] * 1e-3  # toward the elbow's
    far = 3.0e9 if precision == "float64" else 3.0e6
    qs[50, 3] = far  # one angle beyond the reduction's range in a whole block
    qs[201, 5] = -far  # and in the rows after the last one
    xs = rng.normal(size=(203, 6))
    mod = kernel._module(precision)
    had_avx2 = mod.lib.lsvdpy_batch_avx2(-1)
    try:
        for use in (1, 0):
            mod.lib.lsvdpy_batch_avx2(use)
            batch, regions = kernel.lsvd_solve(robot, qs, xs, precision=precision)
            for q, x, b, r in zip(qs, xs, batch, regions, strict=True):
                one, r1 = kernel.lsvd_solve(robot, q, x, precision=precision)
                np.testing.assert_array_equal(one, b)
                assert r1 == r
    finally:
        mod.lib.lsvdpy_batch_avx2(had_avx2)
    assert (regions & kernel.REGION_ELBOW).any() and (regions & kernel.REGION_WRIST).any()


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: kernel.forward("nope", Q), "unknown robot preset 'nope'"),
        (lambda: kernel.forward("irb2000", Q[:5]), r"shape \(6,\) or \(N, 6\)"),
        (lambda: kernel.forward("irb2000", np.zeros((2, 3, 6))), "shape"),
        (lambda: kernel.jacobian("irb2000", [0, 0, np.nan, 0, 0, 0]), "finite"),
        (lambda: kernel.lsvd_solve("irb2000", Q, [0, 0, np.inf, 0, 0, 0]), "finite"),
        (lambda: kernel.lsvd_solve("irb2000", Q, X, eps=0.0), "eps must be finite and > 0"),
        (lambda: kernel.lsvd_solve("irb2000", Q, X, eps=float("nan")), "eps"),
        (lambda: kernel.lsvd_solve("irb2000", Q, X, method="dlsi"), "method"),
        (lambda: kernel.lsvd_solve("irb2000", np.zeros((3, 6)), np.zeros((2, 6))), "rows"),
        (lambda: kernel.forward("irb2000", Q, precision="float16"), "precision"),
        (lambda: kernel.forward(42, Q), "preset name or an lsvd.Robot"),
        (lambda: kernel.forward("irb2000", "abc"), "numeric"),
        (lambda: kernel.forward(Robot.pks(0.5, -1.0, 0.5, 0.1), Q), "refused"),
        (lambda: Robot.pks(0.5, 1.0, 0.5, 0.1, q_min=[0, 0]), "6 values"),
        (lambda: Robot.pks(0.5, 1.0, 0.5, 0.1, qdddot_max=[1] * 5), "qdddot_max needs 6"),
        (lambda: Robot.scara(0.3, 0.3, 0.3, 0.1, qdddot_max=[np.inf] * 6), "finite"),
    ],
)
def test_bad_arguments_raise_value_error(call, message):
    with pytest.raises(ValueError, match=message):
        call()


@pytest.mark.parametrize("solve", [kernel.lsvd_solve, kernel.dlsi_solve, kernel.pinv_solve])
@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_a_non_finite_value_anywhere_in_a_batch_is_refused_and_named(solve, precision):
    """The batched solvers refuse a NaN or an infinity in any row, the last one included, with
    the array named (q first when both are bad), and solve nothing."""
    qs = np.tile(Q, (40, 1))
    xs = np.tile(X, (40, 1))
    for row, col, bad in ((0, 0, np.nan), (17, 4, np.inf), (39, 5, -np.inf)):
        q_bad = qs.copy()
        q_bad[row, col] = bad
        x_bad = xs.copy()
        x_bad[row, col] = bad
        with pytest.raises(ValueError, match=r"^q must be finite"):
            solve("irb2000", q_bad, xs, precision=precision)
        with pytest.raises(ValueError, match=r"^xdot must be finite"):
            solve("irb2000", qs, x_bad, precision=precision)
        with pytest.raises(ValueError, match=r"^q must be finite"):
            solve("irb2000", q_bad, x_bad, precision=precision)
    # one xdot for every row, and one for none
    with pytest.raises(ValueError, match=r"^xdot must be finite"):
        solve("irb2000", qs, np.full(6, np.nan), precision=precision)
    with pytest.raises(ValueError, match=r"^xdot must be finite"):
        solve("irb2000", np.zeros((0, 6)), np.full(6, np.nan), precision=precision)
    empty = solve("irb2000", np.zeros((0, 6)), X, precision=precision)
    assert (empty[0] if isinstance(empty, tuple) else empty).shape == (0, 6)
    # finite values whose squares overflow (the check's fast path) are finite: the same
    # solution as where they are in a row of their own
    huge = xs.copy()
    huge[3, 2] = 1e200
    big = solve("irb2000", qs, huge, precision=precision)
    alone = solve("irb2000", qs[3], huge[3], precision=precision)
    big_q = big[0] if isinstance(big, tuple) else big
    alone_q = alone[0] if isinstance(alone, tuple) else alone
    np.testing.assert_array_equal(big_q[3], alone_q)


def test_custom_robot_equals_preset():
    """Robot.pks with the irb2000 lengths is the irb2000 kinematics."""
    custom = Robot.pks(0.75, 0.85, 0.85, 0.10)
    np.testing.assert_array_equal(kernel.jacobian(custom, Q), kernel.jacobian("irb2000", Q))
    scara = Robot.scara(0.3, 0.325, 0.275, 0.1)
    np.testing.assert_array_equal(kernel.forward(scara, Q), kernel.forward("scara", Q))


def test_limits_are_the_presets_and_custom_ones_apply():
    lim = kernel.limits("irb2000")
    np.testing.assert_allclose(lim["qdot_max"], [2.01, 2.01, 2.01, 4.89, 5.24, 5.24])
    custom = Robot.pks(0.75, 0.85, 0.85, 0.10, qdot_max=[1, 1, 1, 2, 2, 2])
    np.testing.assert_allclose(kernel.limits(custom)["qdot_max"], [1, 1, 1, 2, 2, 2])
    bad = Robot.pks(0.75, 0.85, 0.85, 0.10, qdot_max=[1, 1, 1, 2, 2, 0])
    with pytest.raises(ValueError, match="speed or acceleration limit"):
        kernel.limits(bad)
    # accelerations: the speed limits over 0.1 s; jerks: the accelerations over 0.01 s
    np.testing.assert_allclose(lim["qddot_max"], [20.1, 20.1, 20.1, 48.9, 52.4, 52.4])
    np.testing.assert_allclose(lim["qdddot_max"], [2010, 2010, 2010, 4890, 5240, 5240])
    # jerk limits not given follow the acceleration limits used, as the firmware's default
    accel = Robot.pks(0.75, 0.85, 0.85, 0.10, qddot_max=[15, 15, 15, 30, 30, 30])
    np.testing.assert_allclose(
        kernel.limits(accel)["qdddot_max"], [1500, 1500, 1500, 3000, 3000, 3000]
    )
    f32 = kernel.limits(accel, precision="float32")["qdddot_max"]
    np.testing.assert_array_equal(f32, np.float32([15, 15, 15, 30, 30, 30]) / np.float32(0.01))
    jerk = Robot.pks(0.75, 0.85, 0.85, 0.10, qdddot_max=[100, 200, 300, 400, 500, 600])
    np.testing.assert_allclose(kernel.limits(jerk)["qdddot_max"], [100, 200, 300, 400, 500, 600])
    np.testing.assert_allclose(kernel.limits(jerk)["qddot_max"], [50] * 6)  # the default
    for robot in (
        Robot.scara(0.3, 0.325, 0.275, 0.1, qdddot_max=[7] * 6),
        Robot.from_dh(
            [0.5] + [0] * 5,
            [0, 0.5, 0.5, 0, 0, 0],
            [90, 0, 90, -90, 90, 0],
            degrees=True,
            qdddot_max=[7] * 6,
        ),
    ):
        assert robot.qdddot_max == (7.0,) * 6
    with pytest.raises(ValueError, match="speed or acceleration limit"):
        kernel.limits(Robot.pks(0.75, 0.85, 0.85, 0.10, qdddot_max=[1, 1, 1, 1, 1, 0]))
