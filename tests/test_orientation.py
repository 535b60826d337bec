"""The orientation error from the rotation's logarithm (kinematics.h, lsvd_rotation_log;
controller.h): the log against numpy references, and the controller turning the tool by up to a
half turn."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import numpy.typing as npt
import pytest
from lsvd import Robot, kernel
from lsvd.controller import ERR_TARGET_TURN, OK, Controller

ArrayF = npt.NDArray[np.float64]
# exp(log R) against R: float's rounding of R and of the log, and double's
EXP_TOL = {"float32": 1e-6, "float64": 1e-12}
SERIES = 1e-4  # LSVD_LOG_SERIES (kinematics.h), rad


def skew(w: ArrayF) -> ArrayF:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def exp_so3(w: ArrayF) -> ArrayF:
    """Rodrigues' formula: exp([w]x) = I + sin(t) [k]x + (1 - cos t) [k]x^2, t = |w|."""
    t = float(np.linalg.norm(w))
    if t == 0.0:
        return np.eye(3)
    K = skew(np.asarray(w) / t)
    return np.eye(3) + math.sin(t) * K + (1.0 - math.cos(t)) * K @ K


def log_by_quaternion(R: ArrayF) -> ArrayF:
    """An independent logarithm: R's unit quaternion by Shepperd's method (the largest of its
    four squares first), then theta = 2 atan2(|q_v|, q_w) with q_w >= 0 (theta in [0, pi])."""
    tr = np.trace(R)
    squares = [1.0 + tr, 1.0 + 2 * R[0, 0] - tr, 1.0 + 2 * R[1, 1] - tr, 1.0 + 2 * R[2, 2] - tr]
    i = int(np.argmax(squares))
    s = 2.0 * math.sqrt(squares[i])  # 4 |q_i|
    if i == 0:
        q = [s / 4, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    elif i == 1:
        q = [(R[2, 1] - R[1, 2]) / s, s / 4, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s]
    elif i == 2:
        q = [(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, s / 4, (R[1, 2] + R[2, 1]) / s]
    else:
        q = [(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, s / 4]
    qa = np.array(q) * (1.0 if q[0] >= 0 else -1.0)
    n = float(np.linalg.norm(qa[1:]))
    if n == 0.0:
        return np.zeros(3)
    return 2.0 * math.atan2(n, qa[0]) * qa[1:] / n


def random_axes(rng: np.random.Generator, n: int) -> ArrayF:
    k = rng.normal(size=(n, 3))
    return k / np.linalg.norm(k, axis=1, keepdims=True)


def same_rotation_vector(w: ArrayF, want: ArrayF) -> ArrayF:
    """want, or -want where both are half turns (|w| = pi, where +-pi k are both logs) and -want
    is the nearer"""
    half = np.abs(np.linalg.norm(want, axis=-1) - math.pi) < 1e-6
    flip = half & (np.linalg.norm(w + want, axis=-1) < np.linalg.norm(w - want, axis=-1))
    return np.where(flip[..., None], -want, want)


@pytest.mark.parametrize("precision", kernel.PRECISIONS)
def test_exp_of_the_log_is_the_rotation(precision):
    """Random rotations (angles uniform on [0, pi] and a few near 0 and pi): exp(log R) = R,
    |w| = theta in [0, pi], and w the quaternion's logarithm."""
    rng = np.random.default_rng(32)
    n = 3000
    angles = rng.uniform(0.0, math.pi, n)
    angles[:200] = rng.uniform(0.0, 2 * SERIES, 200)
    angles[200:400] = math.pi - rng.uniform(0.0, 1e-3, 200)
    w_true = random_axes(rng, n) * angles[:, None]
    Rs = np.array([exp_so3(w) for w in w_true])
    w, theta = kernel.rotation_log(Rs, precision=precision)
    assert np.all((theta >= 0.0) & (theta <= math.pi + 1e-6))
    np.testing.assert_allclose(np.linalg.norm(w, axis=1), theta, atol=EXP_TOL[precision])
    back = np.array([exp_so3(x) for x in w])
    assert np.abs(back - Rs).max() < EXP_TOL[precision]
    reference = np.array([log_by_quaternion(R) for R in Rs])
    # float: the axis of a turn near pi from R's rounding, 1e-7 / sin(theta) at worst here
    tol = 1e-12 if precision == "float64" else 2e-4
    np.testing.assert_allclose(w, same_rotation_vector(w, reference), atol=tol)
    np.testing.assert_allclose(reference, w_true, atol=1e-9)  # the reference itself


AXES = {
    "x": np.array([1.0, 0.0, 0.0]),
    "y": np.array([0.0, 1.0, 0.0]),
    "z": np.array([0.0, 0.0, 1.0]),
    "diagonal": np.array([1.0, 1.0, 1.0]) / math.sqrt(3.0),
    "oblique": np.array([0.3, -0.8, 0.52]) / np.linalg.norm([0.3, -0.8, 0.52]),
    "negative": np.array([-0.2, -0.1, -0.97]) / np.linalg.norm([-0.2, -0.1, -0.97]),
}
DEGREES = (0.0, 1e-6, 5e-3, 0.01, 1.0, 45.0, 89.999, 90.0, 90.001, 170.0, 179.9, 179.999, 180.0)


@pytest.mark.parametrize("precision", kernel.PRECISIONS)
@pytest.mark.parametrize("axis", AXES)
def test_the_log_at_chosen_angles(precision, axis):
    """Each way of lsvd_rotation_log and their borders: 0, below and above the series bound,
    around 90 degrees (where the axis changes source), 170, 179.9, 179.999 and exactly 180
    degrees, about the frame's axes and oblique ones: w = theta k (either sign at 180), and
    exp(w) = R."""
    k = AXES[axis]
    for deg in DEGREES:
        t = math.radians(deg)
        R = exp_so3(t * k)
        w, theta = kernel.rotation_log(R, precision=precision)
        assert abs(theta - t) < EXP_TOL[precision] * 10, (deg, theta)
        want = same_rotation_vector(w, t * k)
        # float: R's rounding moves the axis of a turn near pi by up to 1e-7 / sin(theta)
        tol = EXP_TOL[precision] if deg < 179.0 or precision == "float64" else 2e-3
        np.testing.assert_allclose(w, want, atol=tol, err_msg=f"{deg} degrees")
        assert np.abs(exp_so3(w) - R).max() < EXP_TOL[precision], deg


@pytest.mark.parametrize("precision", kernel.PRECISIONS)
@pytest.mark.parametrize("axis", AXES)
def test_a_half_turn_takes_the_largest_component_positive(precision, axis):
    """R = 2 k k^T - I, exactly symmetric (its skew part is 0): of the two logarithms +-pi k, the
    one whose component of largest magnitude is positive (kinematics.h)."""
    k = AXES[axis]
    R = 2.0 * np.outer(k, k) - np.eye(3)
    w, theta = kernel.rotation_log(R, precision=precision)
    want = math.pi * k * np.sign(k[np.argmax(np.abs(k))])
    assert theta == pytest.approx(math.pi, abs=1e-6)
    np.testing.assert_allclose(w, want, atol=EXP_TOL[precision] * 10)
    assert w[np.argmax(np.abs(w))] > 0


@pytest.mark.parametrize("precision", kernel.PRECISIONS)
def test_small_errors_are_chiaverinis_to_first_order(precision):
    """For small angles w = v / 2 (1 + theta^2 / 6 + ...), v / 2 = 1/2 (n x n_d + s x s_d +
    a x a_d) for R = R_d R^T: the difference is of third order, and w is continuous across the
    series bound."""
    rng = np.random.default_rng(7)
    R_tool = exp_so3(random_axes(rng, 1)[0] * 1.3)
    for t in (1e-6, 0.5 * SERIES, SERIES, 2 * SERIES, 1e-3, 1e-2, 0.1):
        k = random_axes(rng, 1)[0]
        R_d = exp_so3(t * k) @ R_tool
        chiaverini = 0.5 * sum(np.cross(R_tool[:, i], R_d[:, i]) for i in range(3))
        w, _ = kernel.rotation_log(R_d @ R_tool.T, precision=precision)
        rounding = 1e-15 if precision == "float64" else 1e-7
        assert np.linalg.norm(w - chiaverini) <= t**3 / 6 * 1.01 + rounding, t
    below = exp_so3(SERIES * (1 - 1e-9) * AXES["oblique"])
    above = exp_so3(SERIES * (1 + 1e-9) * AXES["oblique"])
    w_below, _ = kernel.rotation_log(below)
    w_above, _ = kernel.rotation_log(above)
    assert np.linalg.norm(w_above - w_below) < 1e-12


def test_a_bad_rotation_is_refused():
    with pytest.raises(ValueError, match="shape"):
        kernel.rotation_log(np.eye(4))
    with pytest.raises(ValueError, match="finite"):
        kernel.rotation_log(np.full((3, 3), np.nan))


# Closed loop: the irb2000 outside every region, turned in place
Q_START = np.array([0.3, 1.0, -1.2, 0.3, 0.8, 0.2])
GAIN = 20.0
W_MAX = 3.0  # the default tool angular speed limit, rad/s
TOL = 1e-3  # rad
RATE = 140.0
# frame-0 axes of the turn: the tool's approach axis z6 (joint 6 alone), the base's y and a
# diagonal; about x6 or y6 these angles take joint 5 to its limit from here
TURN_AXES = ("z6", "y0", "diagonal")


def turn_axis(name: str, R: ArrayF) -> ArrayF:
    return {"z6": R[:, 2], "y0": AXES["y"], "diagonal": AXES["diagonal"]}[name]


def predicted_time(theta0: float, alpha: float) -> float:
    """The time to reach TOL from rest at theta0 under xdot_w = K theta k clipped to W_MAX and
    ramped at alpha >= K W_MAX (so the ramp never binds where the feedback slows: there
    d(K theta)/dt = -K w >= -alpha): the ramp to W_MAX (W_MAX / alpha, covering
    W_MAX^2 / (2 alpha)), W_MAX until K theta = W_MAX, then theta = (W_MAX / K) e^{-K t}."""
    ramp = W_MAX / alpha
    theta_ramp = W_MAX**2 / (2 * alpha)
    theta_linear = W_MAX / GAIN
    cruise = (theta0 - theta_ramp - theta_linear) / W_MAX
    return ramp + cruise + math.log(theta_linear / TOL) / GAIN


def turn_in_place(precision: str, axis: str, degrees: float, **limits: float):
    """The controller streamed a target turned by `degrees` about `axis` from the tool, at the
    tool's position, on the ideal plant (the next reading is the last command): the
    orientation errors and the first twist, the regions and the codes met."""
    robot = dataclasses.replace(
        Robot.preset("irb2000"), qddot_max=(1e4,) * 6, qdddot_max=(1e7,) * 6
    )
    c = Controller(robot, scenario="stream", precision=precision, target_turn_max=math.pi, **limits)
    T = kernel.forward("irb2000", Q_START)
    p, R = T[:3, 3], T[:3, :3]
    k = turn_axis(axis, R)
    R_d = exp_so3(math.radians(degrees) * k) @ R
    q = Q_START.copy()
    errors, regions, codes, first = [], 0, set(), None
    for _ in range(int(2.0 * RATE)):
        codes.add(c.set_target(p, R_d, np.zeros(6)))
        code, q = c.step(q)
        q = np.asarray(q, dtype=np.float64)
        codes.add(code)
        errors.append(c.status.ori_err)
        regions |= c.status.regions
        first = c.status.twist[3:].copy() if first is None else first
    return np.array(errors), first, k, regions, codes


@pytest.mark.parametrize("precision", kernel.PRECISIONS)
@pytest.mark.parametrize("axis", TURN_AXES)
@pytest.mark.parametrize("degrees", [90.0, 170.0, 179.9, 180.0])
def test_the_controller_turns_the_tool_by_up_to_a_half_turn(precision, axis, degrees):
    """The error falls monotonically below 1e-3 rad within the time the gain and the angular
    limits predict (predicted_time), at every angle up to exactly 180 degrees (where the
    skew part vanishes and the axis is lsvd_rotation_log's choice: the first twist lies along
    the turn's axis, of either sign). The joints' acceleration and jerk limits are lifted and
    alpha_max = K w_max, twice the default's ratio: at alpha_max = K w_max / 2 exactly the
    sampled loop overshoots by a few mrad (safety.md, choosing a_max), and the joints' limits
    would add their own lag to the prediction. Margin: 10% and 3 samples, for the sampling
    (a step acts on the error measured a sample before) and the position loop's share of the
    joints' motion. The turn stays outside every singular region, no fault."""
    alpha = GAIN * W_MAX
    errors, first, k, regions, codes = turn_in_place(
        precision, axis, degrees, tool_angular_accel_max=alpha
    )
    theta0 = math.radians(degrees)
    assert errors[0] == pytest.approx(theta0, abs=1e-5)
    assert codes == {OK} and regions == 0
    # the first command is along the axis, K theta0 ramped to alpha dt
    assert np.linalg.norm(np.cross(first, k)) < 1e-3 * np.linalg.norm(first)
    assert np.linalg.norm(first) == pytest.approx(alpha / RATE, rel=1e-3)
    if degrees < 180.0:
        assert first @ k > 0  # the short way round
    reached = int(np.argmax(errors < TOL))
    assert errors[reached] < TOL, errors[-1]
    assert np.all(np.diff(errors[: reached + 1]) < 0.0)
    assert errors[reached:].max() < TOL
    limit = predicted_time(theta0, alpha)
    assert reached / RATE <= 1.1 * limit + 3 / RATE, (reached / RATE, limit)


@pytest.mark.parametrize("degrees", [170.0, 180.0])
def test_the_defaults_turn_the_tool_half_round(degrees):
    """With the default angular limits (alpha_max = K w_max / 2, the joints' as above) and the
    float build the turn arrives too: below 1e-3 rad within the prediction for
    alpha_max = K w_max plus the longer ramps (W_MAX / alpha at both ends), and once within
    w_max dt (one sample at the speed limit) it stays there: at this ratio the sampled loop may
    overshoot by less than that."""
    alpha = GAIN * W_MAX / 2
    errors, _, _, regions, codes = turn_in_place("float32", "diagonal", degrees)
    assert codes == {OK} and regions == 0
    reached = int(np.argmax(errors < TOL))
    assert errors[reached] < TOL and errors[-1] < TOL
    limit = predicted_time(math.radians(degrees), GAIN * W_MAX) + 2 * W_MAX / alpha
    assert reached / RATE <= limit, (reached / RATE, limit)
    close = int(np.argmax(errors < W_MAX / RATE))
    assert np.all(np.diff(errors[: close + 1]) < 0.0)
    assert errors[close:].max() < W_MAX / RATE


@pytest.mark.parametrize("precision", kernel.PRECISIONS)
def test_the_turn_check_measures_the_angle_the_error_does(precision):
    """target_turn_max refuses a target turned beyond it from the measured tool, by the angle
    the tracking error measures (the first step's ori_err); at pi, its largest value, it accepts
    every turn, a half turn about an oblique axis included (float's rounding of the trace put
    some below -1)."""
    T = kernel.forward("irb2000", Q_START)
    p, R = T[:3, 3], T[:3, :3]
    for turn_max, degrees in ((0.5, 28.0), (0.5, 29.0), (math.pi, 179.99), (math.pi, 180.0)):
        for axis in ("diagonal", "oblique", "negative"):
            c = Controller(
                "irb2000", scenario="stream", precision=precision, target_turn_max=turn_max
            )
            assert c.set_target(p, R, np.zeros(6)) == OK
            assert c.step(Q_START)[0] == OK  # the tool measured
            R_d = exp_so3(math.radians(degrees) * AXES[axis]) @ R
            code = c.set_target(p, R_d, np.zeros(6))
            assert code == (OK if math.radians(degrees) <= turn_max else ERR_TARGET_TURN), degrees
            if code == OK:
                c.step(Q_START)
                assert c.status.ori_err == pytest.approx(math.radians(degrees), abs=1e-5)
