"""Property tests (hypothesis) through cffi: the kernel's outputs are finite and bounded for every
finite input; the controller's limits hold, and it never answers NaN, for every input."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from lsvd import controller, kernel
from lsvd.controller import Controller
from test_regions import bound

ROBOTS = ("irb2000", "zebra0", "scara", "puma560", "irb140", "kr5")
angles = st.floats(-1e4, 1e4, allow_nan=False, allow_infinity=False)
speeds = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
anything = st.floats(allow_nan=True, allow_infinity=True, width=32)


@settings(max_examples=400, deadline=None)
@given(
    robot=st.sampled_from(ROBOTS),
    q=st.lists(angles, min_size=6, max_size=6),
    x=st.lists(speeds, min_size=6, max_size=6),
    precision=st.sampled_from(["float32", "float64"]),
)
def test_kernel_finite_and_bounded_for_every_finite_input(robot, q, x, precision):
    qdot, regions = kernel.lsvd_solve(robot, q, x, precision=precision)
    assert np.all(np.isfinite(qdot)) and 0 <= regions <= 7
    # the bound of tests/test_regions.py, with slack for float32 trigonometry of large angles
    assert np.linalg.norm(qdot) <= 1.01 * bound(robot, np.asarray(x)) + 1e-9
    for fn in (kernel.dlsi_solve, kernel.pinv_solve):
        assert np.all(np.isfinite(fn(robot, q, x, precision=precision)))


@settings(max_examples=300, deadline=None)
@given(
    robot=st.sampled_from(ROBOTS),
    method=st.sampled_from(["lsvd", "dlsi", "pinv"]),
    fractions=st.lists(st.floats(0, 1), min_size=6, max_size=6),
    offset=st.lists(st.floats(-0.2, 0.2), min_size=3, max_size=3),
    velocity=st.lists(st.floats(-5, 5), min_size=6, max_size=6),
    gain=st.floats(0.1, 2000),
)
def test_controller_limits_hold_for_every_input(robot, method, fractions, offset, velocity, gain):
    lim = kernel.limits(robot, precision="float32")
    q = lim["q_min"] + np.asarray(fractions) * (lim["q_max"] - lim["q_min"])
    c = Controller(robot, method=method, scenario="stream", gain=gain)
    T = kernel.forward(robot, q)
    c.set_target(T[:3, 3] + np.asarray(offset), T[:3, :3], velocity)
    for _ in range(3):
        _code, nxt = c.step(q)
        assert np.all(np.isfinite(nxt))
        step = np.abs(nxt - q.astype(np.float32))
        assert np.all(step <= lim["qdot_max"] / 140 * (1 + 1e-5) + 1e-6)
        if robot == "zebra0":
            assert np.all(step <= math.radians(1.0) + 1e-6)
        assert np.all(nxt >= lim["q_min"] - 1e-6) and np.all(nxt <= lim["q_max"] + 1e-6)
        q = nxt


@settings(max_examples=300, deadline=None)
@given(
    q=st.lists(anything, min_size=6, max_size=6), force=st.lists(anything, min_size=6, max_size=6)
)
def test_controller_never_answers_nan(q, force):
    c = Controller("irb2000")
    code, nxt = c.step(q, force)
    assert np.all(np.isfinite(nxt))
    if not np.all(np.isfinite(q)):
        assert code == controller.ERR_INVALID_INPUT  # the readings cannot be trusted: a hold
    elif not np.all(np.isfinite(force)):
        # good readings and a faulty sensor: the joint limits first, then the sensor fault, a
        # controlled stop; never a command as if nothing were wrong
        assert code in (controller.ERR_JOINT_LIMIT, controller.ERR_FORCE_SENSOR)
