"""The controller behind next_path_point, in-process (cffi): limits and faults."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import reference_kinematics as ref
from lsvd import Robot, kernel
from lsvd import controller as C
from lsvd.controller import PAPER_Q0_DEG, Controller

Q0 = np.radians(PAPER_Q0_DEG)
DT = 1 / 140


# the Cartesian limits and target checks off: what the joint limits alone do
NO_TOOL_LIMITS = {k: 0.0 for k in C.LIMIT_FIELDS if k != "limit_tolerance"}


def stream_controller(**kw) -> Controller:
    return Controller("irb2000", scenario="stream", **kw)


def jerk_free(robot: str) -> Robot:
    """A preset with joint jerk limits that never bind (1e7 rad/s^3, the top of their range):
    for the properties of the Cartesian limits alone."""
    return dataclasses.replace(Robot.preset(robot), qdddot_max=(1e7,) * 6)


def target_at(q, offset=(0.0, 0.0, 0.0), robot="irb2000"):
    T = kernel.forward(robot, q)
    return T[:3, 3] + np.asarray(offset), T[:3, :3], np.zeros(6)


def test_nan_angle_holds_without_nan():
    c = Controller()
    code, q1 = c.step(Q0)
    assert code == C.OK
    bad = q1.copy()
    bad[2] = np.nan
    code, q2 = c.step(bad)
    assert code == C.ERR_INVALID_INPUT
    assert np.all(np.isfinite(q2))
    np.testing.assert_array_equal(np.delete(q2, 2), np.delete(q1, 2).astype(np.float32))
    assert q2[2] == np.float32(q1[2])  # the last command for the unreadable joint
    assert np.all(c.status.qdot == 0)


def test_nan_before_any_command_gives_zero_and_the_fault():
    c = Controller()
    code, q = c.step(np.full(6, np.inf))
    assert code == C.ERR_INVALID_INPUT and np.all(q == 0)


def test_nan_force_is_a_sensor_fault_that_holds_at_rest():
    # the joints read well: a controlled stop (force.h), which at rest holds exactly
    c = Controller()
    code, q = c.step(Q0, [0, 0, np.nan, 0, 0, 0])
    assert code == C.ERR_FORCE_SENSOR
    np.testing.assert_array_equal(q, Q0.astype(np.float32))


def test_outside_joint_limits_holds():
    c = Controller()
    q = Q0.copy()
    q[2] = math.radians(-5)  # irb2000: q3 in [-163, -17] deg
    code, nxt = c.step(q)
    assert code == C.ERR_JOINT_LIMIT
    np.testing.assert_array_equal(nxt, q.astype(np.float32))


def test_commands_are_clipped_to_the_position_limits():
    lim = kernel.limits("irb2000", precision="float32")
    q = Q0.copy()
    q[2] = lim["q_max"][2] - 1e-4
    c = stream_controller()
    # ask for a motion that folds the elbow further (q3 up)
    p, R, v = target_at(q)
    v = np.zeros(6)
    J = kernel.jacobian("irb2000", q)
    v[:3] = (J @ np.array([0, 0, 1.0, 0, 0, 0]))[:3]
    c.set_target(p, R, v)
    code, nxt = c.step(q)
    assert code == C.OK
    assert nxt[2] <= np.float32(lim["q_max"][2])
    assert c.status.limited & C.LIMIT_POSITION


@pytest.mark.parametrize("robot", ["irb2000", "zebra0", "scara", "puma560", "irb140", "kr5"])
def test_random_targets_never_take_a_joint_past_its_limits(robot):
    """Closed loop, every preset: targets 4 cm from the tool in random directions, the robot
    following each command exactly. No command leaves the position limits (where a braking
    zone is wider than half a joint's range too: the SCARA's), and a reading just outside the
    tolerance is a fault on every joint."""
    rng = np.random.default_rng(11)
    lim = kernel.limits(robot, precision="float32")
    lo, hi = lim["q_min"], lim["q_max"]
    c = Controller(robot, scenario="stream")
    q = rng.uniform(lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo))
    for _ in range(1500):
        T = kernel.forward(robot, q)
        d = rng.normal(size=3)
        c.set_target(T[:3, 3] + 0.04 * d / np.linalg.norm(d), T[:3, :3], np.zeros(6))
        code, nxt = c.step(q)
        assert np.all(nxt >= lo) and np.all(nxt <= hi), (code, nxt, lo, hi)
        q = nxt.astype(np.float64)
    for j in range(6):
        for side, bound in ((-1, lo[j]), (1, hi[j])):
            bad = q.copy()
            bad[j] = bound + side * 2e-3  # past the 1e-4 tolerance
            assert Controller(robot, scenario="stream").step(bad)[0] == C.ERR_JOINT_LIMIT, j


def _turned(rng, angle: float) -> np.ndarray:
    """A rotation by a random axis and `angle` rad (Rodrigues)."""
    k = rng.normal(size=3)
    k /= np.linalg.norm(k)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def _step_toward_random_target(rng, robot, c, q):
    """One step toward a target 4 cm and up to 0.2 rad from the tool at q, in a random direction."""
    T = kernel.forward(robot, q)
    d = rng.normal(size=3)
    R = T[:3, :3] @ _turned(rng, rng.uniform(0, 0.2))
    c.set_target(T[:3, 3] + 0.04 * d / np.linalg.norm(d), R, np.zeros(6))
    return c.step(q)


@pytest.mark.parametrize("robot", ["irb2000", "zebra0", "scara", "puma560", "irb140", "kr5"])
def test_the_commanded_twist_keeps_the_acceleration_limits(robot):
    """Closed loop, every preset: random targets 4 cm and up to 0.2 rad from the tool, through
    singular regions and up to the joint limits (where the joints brake). The commanded twist
    J q-dot keeps the speed limits and changes by at most a_max dt and alpha_max dt per sample,
    except where the joints' limits come first (controller.h's order): near the joint limits,
    where several joints brake at once and the Jacobian changes within a sample, and in the
    singular regions, where no step within the joints' jerk limits turns the tool as fast as the
    random targets ask (the SCARA and the kr5, up to 26% above alpha_max, measured)."""
    rng = np.random.default_rng(3)
    lim = kernel.limits(robot, precision="float32")
    lo, hi = lim["q_min"], lim["q_max"]
    worst = np.zeros(2)
    for _ in range(3):
        c = Controller(
            robot,
            scenario="stream",
            tool_speed_max=0.5,
            tool_angular_speed_max=2.0,
            tool_accel_max=10.0,
            tool_angular_accel_max=30.0,
        )
        q = rng.uniform(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo))
        prev = None
        for _ in range(600):
            code, nxt = _step_toward_random_target(rng, robot, c, q)
            twist = np.array(c.status.twist)
            if prev is not None and code == C.OK:
                change = [
                    np.linalg.norm(twist[:3] - prev[:3]),
                    np.linalg.norm(twist[3:] - prev[3:]),
                ]
                worst = np.maximum(worst, np.array(change) / (np.array([10.0, 30.0]) * DT))
            assert np.linalg.norm(twist[:3]) <= 0.5 * (1 + 1e-4)
            assert np.linalg.norm(twist[3:]) <= 2.0 * (1 + 1e-4)
            prev = twist if code == C.OK else None
            q = nxt.astype(np.float64)
    assert worst[0] <= 1.2 and worst[1] <= 1.3, worst


@pytest.mark.parametrize("robot", ["irb2000", "zebra0", "scara", "puma560", "irb140", "kr5"])
def test_the_commanded_twist_is_j_qdot(robot):
    """The twist the controller checks against the limits is J(q) q-dot of the command, J from
    the reference kinematics (numpy), in every case the runs meet: the step exact, the local
    inverse clamped in the arm or the wrist block only (where the controller takes the other
    block's motion from the command itself), in both, and joints at their bounds (the joints'
    jerk limits off, which random targets would meet in every step)."""
    rng = np.random.default_rng(7)
    lim = kernel.limits(robot, precision="float32")
    lo, hi = lim["q_min"], lim["q_max"]
    arm = kernel.REGION_SHOULDER | kernel.REGION_ELBOW
    joint = C.LIMIT_SPEED | C.LIMIT_STEP | C.LIMIT_POSITION | C.LIMIT_ACCEL
    met = set()
    for start in range(4):
        c = Controller(
            jerk_free(robot), scenario="stream", tool_speed_max=0.5, tool_angular_speed_max=2.0
        )
        q = rng.uniform(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo))
        # start where the wrist (start 1, 3) or the arm (2, 3) is singular: the first q5, the
        # elbow's joint (q3; the SCARA's q2) or q2 (the shoulder) in the joint's range that the
        # inverse calls so
        elbow = 1 if robot == "scara" else 2
        for bit, j, region in (
            (1, 4, kernel.REGION_WRIST),
            (2, elbow, kernel.REGION_ELBOW),
            (2, 1, kernel.REGION_SHOULDER),
        ):
            already = kernel.lsvd_solve(robot, q, np.zeros(6))[1] & (region | arm * (bit == 2))
            if start & bit and not already:
                keep = q[j]
                for qj in np.linspace(lo[j], hi[j], 721):
                    q[j] = qj
                    if kernel.lsvd_solve(robot, q, np.zeros(6))[1] & region:
                        break
                else:
                    q[j] = keep
        for _ in range(300):
            code, nxt = _step_toward_random_target(rng, robot, c, q)
            if code == C.OK:
                s = c.status
                met.add(
                    (
                        s.regions & arm != 0,
                        s.regions & kernel.REGION_WRIST != 0,
                        s.limited & joint != 0,
                    )
                )
                want = ref.jacobian(robot, q) @ np.array(s.qdot, dtype=np.float64)
                np.testing.assert_allclose(np.array(s.twist), want, atol=2e-5)
            q = nxt.astype(np.float64)
    # (arm region, wrist region, a joint bound): exact steps, each block-only case (what the
    # shortcuts are for), both blocks clamped, and a joint bound cutting the step
    for case in ((False, False, False), (False, True, False), (True, False, False)):
        assert case in met, (case, met)
    assert (True, True, False) in met and (False, False, True) in met, met
    assert (False, False, False) in met, met


def test_next_path_point_steps_by_the_inverse_not_the_transpose():
    """docs/errata.md#e9: next_path_point computes next_angle = current_angle + J+(q) (xdot_d +
    K e) dt, J+ the local SVD inverse (the exact inverse outside the singular regions), where the
    paper prints J^T(q). One step of the controller (double build; the irb2000's geometry with
    accelerations high enough, and the Cartesian limits off, for nothing else to shape the
    step) toward a streamed target 1 cm and 0.05 rad from the tool with a feed-forward twist,
    against numpy: J from the reference kinematics, e = [p_d - p; theta k] with theta k the
    rotation vector of R_d R^T (the turn the target is built from), K = 20, dt = 1/140. The
    step is J^-1 (xdot_d + K e) dt, and the tool moves by (xdot_d + K e) dt; J^T (xdot_d + K e) dt
    is another step, which moves the tool elsewhere."""
    l1, l2, l3, l5 = ref.PRESET_LENGTHS["irb2000"]
    robot = Robot.pks(l1, l2, l3, l5, qddot_max=[1e5] * 6)
    c = Controller(robot, scenario="stream", precision="float64", **NO_TOOL_LIMITS)
    q = REGULAR_Q
    fr = ref.skeleton("irb2000", q)
    np.testing.assert_allclose(kernel.forward(robot, q)[:3, 3], fr["o6"], atol=1e-12)
    p, R = fr["o6"], fr["R"]
    turn = np.array([0.03, -0.02, 0.035])  # 0.05 rad about a fixed axis, as a rotation matrix
    angle = np.linalg.norm(turn)
    k = np.array([[0, -turn[2], turn[1]], [turn[2], 0, -turn[0]], [-turn[1], turn[0], 0]])
    k /= angle
    R_d = (np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k) @ R
    p_d = p + np.array([0.006, -0.005, 0.006])
    xdot_d = np.array([0.02, 0.01, -0.03, 0.05, -0.02, 0.04])
    assert c.set_target(p_d, R_d, xdot_d) == C.OK
    code, nxt = c.step(q)
    assert code == C.OK and c.status.regions == 0 and c.status.limited == 0
    e_o = turn  # R_d R^T = exp([turn]x): its logarithm
    xdot = xdot_d + 20.0 * np.concatenate([p_d - p, e_o])
    J = ref.jacobian("irb2000", q)
    inverse_step = np.linalg.solve(J, xdot) * DT
    transpose_step = J.T @ xdot * DT
    np.testing.assert_allclose(nxt - q, inverse_step, rtol=1e-9, atol=1e-13)
    np.testing.assert_allclose(J @ (nxt - q), xdot * DT, rtol=1e-9, atol=1e-13)
    assert np.linalg.norm(transpose_step - inverse_step) > 0.5 * np.linalg.norm(inverse_step)
    assert np.linalg.norm(J @ transpose_step - xdot * DT) > 0.5 * np.linalg.norm(xdot * DT)


def test_speed_and_step_limits_bound_every_joint():
    # joint accelerations high enough for the first step from rest to reach the speed limits
    zebra = kernel.limits("zebra0")
    fast_start = Robot.pks(
        0.1875,
        0.2125,
        0.2125,
        0.025,
        q_min=zebra["q_min"],
        q_max=zebra["q_max"],
        qdot_max=zebra["qdot_max"],
        qddot_max=[1e5] * 6,
    )
    # and the jerk limits follow them (over 0.01 s): nothing else shapes the first step
    np.testing.assert_allclose(kernel.limits(fast_start)["qdddot_max"], 1e7)
    c = Controller(
        fast_start, scenario="stream", gain=500.0, step_max=math.radians(1.0), **NO_TOOL_LIMITS
    )
    vmax = kernel.limits("zebra0", precision="float32")["qdot_max"]
    q = Q0.copy()
    p, R, _ = target_at(q, robot="zebra0")
    assert c.set_target(p + np.array([0.05, -0.05, 0.0]), R, np.zeros(6)) == 0  # huge rates
    code, nxt = c.step(q)
    assert code == C.OK
    step = np.abs(nxt - q)
    assert np.all(step <= np.minimum(vmax * DT, math.radians(1.0)) + 1e-6)
    assert c.status.limited & (C.LIMIT_SPEED | C.LIMIT_STEP)


def test_step_limit_alone():
    """With speed limits far above 1 degree per step, the step limit is what binds."""
    fast = Robot.pks(0.1875, 0.2125, 0.2125, 0.025, qdot_max=[50.0] * 6, qddot_max=[1e5] * 6)
    c = Controller(
        fast, scenario="stream", gain=500.0, step_max=math.radians(1.0), **NO_TOOL_LIMITS
    )
    T = kernel.forward(fast, Q0)
    c.set_target(T[:3, 3] + np.array([0.05, -0.05, 0.0]), T[:3, :3], np.zeros(6))
    code, nxt = c.step(Q0)
    assert code == C.OK and c.status.limited & C.LIMIT_STEP
    assert np.abs(nxt - Q0).max() == pytest.approx(math.radians(1.0), rel=1e-5)


def test_stream_target_timeout_and_recovery():
    c = stream_controller(target_timeout_cycles=3)
    code, q = c.step(Q0)
    assert code == C.ERR_TARGET_TIMEOUT  # none yet
    np.testing.assert_array_equal(q, Q0.astype(np.float32))
    assert c.set_target(*target_at(Q0, (0.01, 0, 0))) == 0
    codes = []
    for _ in range(5):
        code, q = c.step(q)
        codes.append(code)
    assert codes == [0, 0, 0, 4, 4]  # three cycles on one target, then a controlled stop
    for _ in range(30):  # to rest (an S-curve of the joints' jerk limits), then a hold
        if np.all(c.status.qdot == 0):
            break
        code, q = c.step(q)
    assert np.all(c.status.qdot == 0)
    held = q.copy()
    code, q = c.step(q)
    np.testing.assert_array_equal(q, held.astype(np.float32))
    assert c.set_target(*target_at(Q0, (0.01, 0, 0))) == 0
    code, q = c.step(q)
    assert code == C.OK


def test_invalid_target_is_refused_and_the_previous_kept():
    c = stream_controller()
    p, R, v = target_at(Q0)
    assert c.set_target(p, R, v) == 0
    assert c.set_target([np.nan, 0, 0], R, v) == C.ERR_INVALID_TARGET
    code, _ = c.step(Q0)
    assert code == C.OK


def test_elbow_restricted_inside_the_elbow_region_faults():
    free = Robot.pks(0.75, 0.85, 0.85, 0.10)  # default limits: the elbow region is reachable
    c = Controller(free, method="lsvd-elbow-restricted")
    q = np.array([0.1, 0.5, 0.05, 0.2, 0.7, 0.1])
    code, nxt = c.step(q)
    assert code == C.ERR_SOLVER
    np.testing.assert_array_equal(nxt, q.astype(np.float32))


def test_faults_do_not_latch():
    c = Controller()
    code, q = c.step(Q0)
    c.step(np.full(6, np.nan))
    code, _ = c.step(q)
    assert code == C.OK


def test_fault_texts_and_bad_configuration():
    assert "timeout" in C.fault_text(C.ERR_TARGET_TIMEOUT) or "target" in C.fault_text(4)
    with pytest.raises(ValueError, match="method"):
        Controller(method="newton")
    with pytest.raises(ValueError, match="scenario"):
        Controller(scenario="circle")
    with pytest.raises(ValueError, match="refused"):
        Controller(gain=-1.0)
    # the robot's jerk limits go through the same validation: [0.1, 1e7] rad/s^3
    pks = (0.75, 0.85, 0.85, 0.10)
    with pytest.raises(ValueError, match=r"refused the configuration: .* above its range"):
        Controller(Robot.pks(*pks, qdddot_max=[2e7] * 6))
    with pytest.raises(ValueError, match=r"refused the configuration: .* below its range"):
        Controller(Robot.pks(*pks, qdddot_max=[0.05] * 6))


def test_unreachable_and_jumping_targets_are_refused():
    c = stream_controller()
    p, R, v = target_at(Q0)
    assert c.set_target(p + np.array([5.0, 0.0, 0.0]), R, v) == C.ERR_TARGET_UNREACHABLE
    code, q = c.step(Q0)
    assert code == C.ERR_TARGET_TIMEOUT  # the refused target was never used
    np.testing.assert_array_equal(q, Q0.astype(np.float32))
    # after a sample the tool is known: a target 0.2 m from it is a jump
    assert c.set_target(p + np.array([0.2, 0.0, 0.0]), R, v) == C.ERR_TARGET_JUMP
    assert c.set_target(p + np.array([0.01, 0.0, 0.0]), R, v) == 0
    # measured against the tool, not the previous target: 0.045 m from the tool is accepted,
    # though 0.035 m from the previous target, and 0.055 m is not, whatever came before
    assert c.set_target(p + np.array([0.045, 0.0, 0.0]), R, v) == 0
    assert c.set_target(p + np.array([0.055, 0.0, 0.0]), R, v) == C.ERR_TARGET_JUMP
    code, _ = c.step(q)
    assert code == C.OK


# The Cartesian limits (controller.h): what bounds the motion, whatever the targets say.
REGULAR_Q = np.array([0.3, 1.0, -1.2, 0.3, 0.8, 0.2])  # irb2000, outside every region


def tool_speeds(robot, qs):
    """Linear and angular tool speeds of successive joint positions (the commanded motion)."""
    T = kernel.forward(robot, qs)
    v = np.linalg.norm(np.diff(T[:, :3, 3], axis=0), axis=1) / DT
    R = T[:, :3, :3]
    rel = np.einsum("nji,njk->nik", R[:-1], R[1:])
    angle = np.arccos(np.clip((np.trace(rel, axis1=1, axis2=2) - 1) / 2, -1, 1))
    return v, angle / DT


def run_stream(c, q0, targets_of, cycles):
    """Closed loop on the ideal plant; targets_of(k, q) gives the target to set before step k,
    from the joint angles the controller measured last (as a host reading its commands would)."""
    q = np.asarray(q0, dtype=np.float64)
    measured = q
    qs, codes, twists = [q.copy()], [], []
    for k in range(cycles):
        t = targets_of(k, measured)
        measured = q
        if t is not None:
            c.set_target(*t)
        code, q = c.step(q)
        qs.append(q.copy())
        codes.append(code)
        twists.append(c.status.twist.copy())
    return np.array(qs), codes, np.array(twists)


def test_defaults_fit_each_preset():
    # a_max = K v_max / 2 (no overshoot); the zebra0 is a quarter of the irb2000
    c = Controller("irb2000", scenario="stream")
    assert c.set_target(*target_at(Q0, (0.0, 0.0, 0.0))) == 0
    for robot, vmax in (("irb2000", 1.0), ("zebra0", 0.25), ("puma560", 1.0)):
        # a target that asks 2 m/s of feed-forward is refused as above the speed limit
        c = Controller(robot, scenario="stream")
        q = Q0 if robot != "puma560" else np.radians([0, 30, 30, 0, 45, 0])
        c.step(q)
        p, R, _ = target_at(q, robot=robot)
        assert c.set_target(p, R, [1.01 * vmax, 0, 0, 0, 0, 0]) == C.ERR_TARGET_FEEDFORWARD
        assert c.set_target(p, R, [0.99 * vmax, 0, 0, 0, 0, 0]) == 0
        assert c.set_target(p, R, [0, 0, 0, 0, 3.1, 0]) == C.ERR_TARGET_FEEDFORWARD


def test_a_ratcheting_target_cannot_drive_the_tool_faster_than_the_limit():
    """A target 4.9 cm ahead of the measured tool every cycle (each within the 5 cm jump bound):
    the tool moves at the speed limit, not at K * 4.3 cm = 0.86 m/s (what it does unlimited)."""
    for vmax in (0.5, 0.3, 0.0):
        c = stream_controller(tool_speed_max=vmax, tool_accel_max=10.0 * vmax)
        direction = np.array([0.6, 0.0, 0.8])

        def ratchet(k, q, direction=direction):
            p, R, _ = target_at(q)
            return p + 0.049 * direction, R, np.zeros(6)

        qs, codes, twists = run_stream(c, REGULAR_Q, ratchet, 70)
        assert all(code == C.OK for code in codes)
        v, _ = tool_speeds("irb2000", qs)
        if vmax == 0.0:
            assert v[-20:].min() > 0.8  # no limit: the ratchet drives the tool fast
            continue
        assert v.max() <= vmax * 1.02, v.max()  # the first-order guarantee, plus 2% curvature
        assert v[-20:].min() > 0.98 * vmax  # and it does move, at the limit
        assert np.linalg.norm(twists[:, :3], axis=1).max() <= vmax * (1 + 1e-5)


def test_the_speed_limit_holds_inside_the_singular_regions():
    """From the paper's singular start (shoulder and wrist), hostile targets in every direction:
    the tool twist of every step stays within the limits although the inverse is clamped."""
    rng = np.random.default_rng(7)
    c = stream_controller(tool_speed_max=0.2, tool_angular_speed_max=0.5)

    def hostile(k, q):
        p, R, _ = target_at(q)
        axis = rng.normal(size=3)
        angle = rng.uniform(0, 0.45)
        axis /= np.linalg.norm(axis)
        K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        Rt = (np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K) @ R
        ff = np.concatenate([rng.normal(size=3) * 0.1, rng.normal(size=3) * 0.25])
        ff[:3] *= min(1.0, 0.19 / np.linalg.norm(ff[:3]))
        ff[3:] *= min(1.0, 0.49 / np.linalg.norm(ff[3:]))
        return p + rng.uniform(-0.049, 0.049, 3) / np.sqrt(3), Rt, ff

    qs, codes, twists = run_stream(c, Q0, hostile, 420)
    assert all(code == C.OK for code in codes)
    assert np.linalg.norm(twists[:, :3], axis=1).max() <= 0.2 * (1 + 1e-5)
    assert np.linalg.norm(twists[:, 3:], axis=1).max() <= 0.5 * (1 + 1e-5)
    v, w = tool_speeds("irb2000", qs)
    assert v.max() <= 0.2 * 1.05 and w.max() <= 0.5 * 1.05, (v.max(), w.max())


@pytest.mark.parametrize("amax", [3.0, 1.0])
def test_the_acceleration_limit_ramps_the_command(amax):
    """From rest, a still target 4 cm away: outside the regions the commanded tool velocity
    grows by at most a_max dt per cycle and reaches the speed limit; with a_max >= K v_max / 2
    (3 here, the default's ratio) it does not overshoot, below that it does (controller.h). The
    joints' jerk limits off: they lag a command whose acceleration starts at once."""
    c = Controller(jerk_free("irb2000"), scenario="stream", tool_speed_max=0.3, tool_accel_max=amax)
    p, R, _ = target_at(REGULAR_Q)
    goal = p + np.array([0.0, 0.045, 0.0])
    qs, _, twists = run_stream(c, REGULAR_Q, lambda k, q: (goal, R, np.zeros(6)), 280)
    dv = np.linalg.norm(np.diff(np.vstack([np.zeros(6), twists])[:, :3], axis=0), axis=1)
    assert dv.max() <= amax * DT * (1 + 1e-3), dv.max() / DT  # float32 J qdot vs the command
    assert c.status.pos_err < 1e-4  # it arrives
    T = kernel.forward("irb2000", qs)
    overshoot = ((T[:, :3, 3] - p) @ np.array([0.0, 1.0, 0.0]) - 0.045).max()
    if amax >= 20.0 * 0.3 / 2:
        assert np.linalg.norm(twists[:, :3], axis=1).max() == pytest.approx(0.3, rel=1e-3)
        assert overshoot < 2e-4, overshoot
    else:
        assert overshoot > 1e-3, overshoot


def test_a_gap_restarts_the_command_from_zero():
    c = stream_controller(tool_speed_max=0.5, tool_accel_max=2.0)
    p, R, _ = target_at(REGULAR_Q)
    goal = p + np.array([0.0, 0.04, 0.0])
    q = REGULAR_Q
    for _ in range(30):
        c.set_target(goal, R, np.zeros(6))
        _, q = c.step(q)
    moving = np.linalg.norm(c.status.twist[:3])
    assert moving > 0.1
    c.missed(10)  # the loop stalled: the robot stood still at its last command
    c.set_target(goal, R, np.zeros(6))
    _, q = c.step(q)
    assert np.linalg.norm(c.status.twist[:3]) <= 2.0 * DT * (1 + 1e-4)


def test_a_gap_ages_the_streamed_target():
    c = stream_controller(target_timeout_cycles=3)
    c.step(Q0)
    assert c.set_target(*target_at(Q0)) == 0
    c.missed(5)
    code, _ = c.step(Q0)
    assert code == C.ERR_TARGET_TIMEOUT


def test_an_orientation_flip_and_a_non_rotation_are_refused():
    c = stream_controller()
    c.step(REGULAR_Q)
    p, R, v = target_at(REGULAR_Q)
    flip = np.array([[1, 0, 0], [0, np.cos(1.5), -np.sin(1.5)], [0, np.sin(1.5), np.cos(1.5)]])
    assert c.set_target(p, flip @ R, v) == C.ERR_TARGET_TURN
    small = np.array([[1, 0, 0], [0, np.cos(0.3), -np.sin(0.3)], [0, np.sin(0.3), np.cos(0.3)]])
    assert c.set_target(p, small @ R, v) == 0
    assert c.set_target(p, 1.1 * R, v) == C.ERR_INVALID_TARGET
    assert c.set_target(p, np.zeros((3, 3)), v) == C.ERR_INVALID_TARGET


def test_a_target_set_before_any_sample_is_checked_at_its_first_use():
    c = stream_controller()
    p, R, v = target_at(REGULAR_Q)
    assert c.set_target(p + np.array([0.2, 0.0, 0.0]), R, v) == 0  # no tool measured yet
    code, q = c.step(REGULAR_Q)
    assert code == C.ERR_TARGET_JUMP
    np.testing.assert_array_equal(q, REGULAR_Q.astype(np.float32))
    code, _ = c.step(REGULAR_Q)
    assert code == C.ERR_TARGET_TIMEOUT  # dropped, not used later


def test_the_limit_tolerance_covers_quantised_readings():
    """A reading 0.28 degrees outside q3's limit (an encoder of 1000 counts quantises to 0.36
    degrees) is a fault with the default tolerance and a valid sample with the encoder's."""
    q = REGULAR_Q.copy()
    lim = kernel.limits("irb2000", precision="float32")
    q[2] = lim["q_max"][2] + math.radians(0.28)
    assert Controller().step(q)[0] == C.ERR_JOINT_LIMIT
    c = Controller(limit_tolerance=2 * math.pi / 1000)
    code, nxt = c.step(q)
    assert code == C.OK and nxt[2] <= np.float32(lim["q_max"][2])
    with pytest.raises(TypeError, match="unknown limits"):
        Controller(tool_speed=1.0)


@pytest.mark.parametrize("method", list(kernel.METHODS))
@pytest.mark.parametrize("robot", ["irb2000", "scara", "puma560"])
def test_every_method_keeps_the_joint_acceleration_limits(robot, method):
    """Random targets 4 cm and up to 0.2 rad from the tool every cycle, from a singular start
    (the wrist region; for the skeleton the shoulder too) through the regions and up to the joint
    limits: each joint's commanded rate changes by at most qddot_max dt per sample, and that
    change by at most qdddot_max dt^2, in every method, except in a sample where the tool's
    speed limits came first (LIMIT_TOOL_FIRST) and the samples after it that start outside the
    limits (their changes come back at the jerk limit); those are counted, and rare."""
    rng = np.random.default_rng(11)
    lim = kernel.limits(robot, precision="float32")
    rate = lim["qddot_max"] * DT
    jerk = lim["qdddot_max"] * DT * DT
    tool_first = 0
    samples = 0
    start = np.radians(PAPER_Q0_DEG) if robot == "irb2000" else None
    worst = 0.0
    steps_in_regions = 0
    for run in range(2):
        c = Controller(robot, method=method, scenario="stream")
        if start is not None and run == 0:
            q = start.copy()
        else:
            q = rng.uniform(lim["q_min"] * 0.8, lim["q_max"] * 0.8)
            q[4] = 0.02  # the wrist region
        prev = np.zeros(6)
        prev_change = np.zeros(6)
        after_first = False
        for _ in range(250):
            code, nxt = _step_toward_random_target(rng, robot, c, q)
            qdot = np.array(c.status.qdot, dtype=np.float64)
            change = qdot - prev
            first = bool(c.status.limited & C.LIMIT_TOOL_FIRST)
            tool_first += first
            samples += 1
            if not (first or after_first):
                worst = max(worst, float(np.max(np.abs(change) / rate)))
                worst = max(worst, float(np.max(np.abs(change - prev_change) / jerk)))
            # a sample that starts outside the limits (after one where the tool speed came
            # first) brings its change back at the jerk limit: not measured
            after_first = first or bool(np.any(np.abs(change) > rate * (1 + 1e-4)))
            prev_change = change
            # the elbow-restricted variant refuses the elbow region: a controlled stop there
            steps_in_regions += c.status.regions != 0 or code == C.ERR_SOLVER
            prev = qdot
            q = nxt.astype(np.float64)
            assert code in (C.OK, C.ERR_SOLVER), code
    assert steps_in_regions > 20
    print(
        f"{robot} {method}: worst joint acceleration or jerk {worst:.4f} of its limit; "
        f"the tool speed first in {tool_first} of {samples} samples"
    )
    assert worst <= 1.001, worst
    assert tool_first <= samples // 50, tool_first


def _moving_then(c, q, cycles=60):
    """Stream a target 3 cm ahead of the tool along y for `cycles`: the arm moves at the tool
    speed limit's order; returns the reading and the last joint rates."""
    for _ in range(cycles):
        p, R, v = target_at(q, (0.0, 0.03, 0.0))
        assert c.set_target(p, R, v) == 0
        code, nxt = c.step(q)
        assert code == C.OK
        q = nxt.astype(np.float64)
    return q


def _stop_profile(c, q, cycles=40):
    """Steps until rest; the joint rates and tool positions of each sample, and the codes."""
    rates, tool, codes = [np.array(c.status.qdot)], [kernel.forward("irb2000", q)[:3, 3]], []
    for _ in range(cycles):
        code, nxt = c.step(q)
        codes.append(code)
        q = nxt.astype(np.float64)
        rates.append(np.array(c.status.qdot, dtype=np.float64))
        tool.append(kernel.forward("irb2000", q)[:3, 3])
    return np.array(rates), np.array(tool), codes


@pytest.mark.parametrize("how", ["timeout", "stop"])
def test_a_stop_decelerates_within_the_joint_and_tool_limits(how):
    """A target timeout, or lsvd_controller_stop (what NMT stop and pre-operational call): the
    arm decelerates to rest within every joint's qddot_max and the tool's a_max (10 m/s^2),
    keeping its direction, then holds; the stopping distance is about v^2 / (2 a_max)."""
    lim = kernel.limits("irb2000", precision="float32")
    c = Controller("irb2000", scenario="stream", target_timeout_cycles=1)
    q = np.radians([10, 100, -60, 10, 40, 0])  # a regular pose
    q = _moving_then(c, q)
    speed = np.linalg.norm(c.status.twist[:3])
    assert speed > 0.5  # moving at the order of the 1 m/s limit
    if how == "stop":
        c.stop()
    rates, tool, codes = _stop_profile(c, q)
    assert set(codes) == {C.ERR_TARGET_TIMEOUT}
    joint_accel = np.abs(np.diff(rates, axis=0)) / DT
    assert np.all(joint_accel <= lim["qddot_max"] * (1 + 1e-4))
    # the tool, from its positions: second differences, within 10% (the path's curvature)
    accel = np.linalg.norm(np.diff(tool, 2, axis=0), axis=1) / DT**2
    assert accel.max() <= 10.0 * 1.1, accel.max()
    # monotonic: every rate shrinks toward 0 and keeps its sign, then the command holds
    assert np.all(np.abs(rates[1:]) <= np.abs(rates[:-1]) + 1e-6)
    assert np.all(rates[1:] * rates[:-1] >= -1e-12)
    at_rest = int(np.argmax(np.all(rates == 0, axis=1)))
    assert at_rest > 1 and np.all(rates[at_rest:] == 0) and c.at_rest
    distance = np.linalg.norm(tool[at_rest] - tool[0])
    assert 0.5 * speed**2 / 20.0 < distance < 1.5 * speed**2 / 20.0 + speed * DT, distance


def test_a_stop_resumes_from_the_motion_it_reached():
    """A target that returns mid-stop: the next step starts from the decelerating rates (within
    the joint acceleration limit), not from rest or from the old speed."""
    lim = kernel.limits("irb2000", precision="float32")
    c = Controller("irb2000", scenario="stream", target_timeout_cycles=1)
    q = _moving_then(c, np.radians([10, 100, -60, 10, 40, 0]))
    c.stop()
    for _ in range(2):
        _, nxt = c.step(q)
        q = nxt.astype(np.float64)
    before = np.array(c.status.qdot, dtype=np.float64)
    assert 0 < np.linalg.norm(before)
    p, R, v = target_at(q, (0.0, 0.03, 0.0))
    assert c.set_target(p, R, v) == 0
    code, _ = c.step(q)
    after = np.array(c.status.qdot, dtype=np.float64)
    assert code == C.OK
    assert np.all(np.abs(after - before) <= lim["qddot_max"] * DT * (1 + 1e-4))


def test_an_invalid_reading_still_holds_at_once():
    """A reading that cannot be trusted (NaN) is a category 0 stop: the command holds the
    reading in that sample, whatever the motion was."""
    c = Controller("irb2000", scenario="stream")
    q = _moving_then(c, np.radians([10, 100, -60, 10, 40, 0]))
    bad = q.copy()
    bad[2] = math.nan
    code, nxt = c.step(bad)
    assert code == C.ERR_INVALID_INPUT
    assert np.all(nxt[[0, 1, 3, 4, 5]] == q[[0, 1, 3, 4, 5]].astype(np.float32))
    assert c.at_rest


def test_a_ceiling_mounted_robot_reaches_a_world_target():
    """Targets and status are in the world frame (controller.h, frames): an irb2000 hung from a
    ceiling 3 m up (Rx(pi)) reaches a target set in world coordinates 4 cm below its tool (up in
    its own base frame), in the same steps as the upright robot given that target in its base
    frame, and reports its world position and twist."""
    R = np.diag([1.0, -1.0, -1.0])
    t = np.array([0.2, -0.1, 3.0])
    ceiling = Robot.preset("irb2000").mounted(R, t)
    T = kernel.forward(ceiling, Q0)
    goal = T[:3, 3] + np.array([0.0, 0.0, -0.04])
    mounted = Controller(ceiling, scenario="stream", precision="float64")
    upright = Controller("irb2000", scenario="stream", precision="float64")
    goal_base = R.T @ (goal - t)
    qs, codes, twists = run_stream(mounted, Q0, lambda k, q: (goal, T[:3, :3], np.zeros(6)), 210)
    qu, codes_u, twists_u = run_stream(
        upright, Q0, lambda k, q: (goal_base, R.T @ T[:3, :3], np.zeros(6)), 210
    )
    assert codes == [C.OK] * 210 and codes_u == codes
    np.testing.assert_allclose(qs, qu, atol=1e-9)
    np.testing.assert_allclose(twists[:, :3], twists_u[:, :3] @ R.T, atol=1e-9)
    np.testing.assert_allclose(twists[:, 3:], twists_u[:, 3:] @ R.T, atol=1e-9)
    end = kernel.forward(ceiling, qs[-1])
    assert np.linalg.norm(end[:3, 3] - goal) < 1e-4
    np.testing.assert_allclose(end[:3, :3], T[:3, :3], atol=1e-4)
    # the status: the world position of the last reading; the tool went down in the world
    np.testing.assert_allclose(mounted.status.position, kernel.forward(ceiling, qs[-2])[:3, 3])
    assert twists[5, 2] < -0.5 * np.linalg.norm(twists[5, :3])
