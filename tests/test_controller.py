"""The controller behind next_path_point, in-process (cffi): limits and faults."""

from __future__ import annotations

import math

import numpy as np
import pytest
from lsvd import Robot, kernel
from lsvd import controller as C
from lsvd.controller import PAPER_Q0_DEG, Controller

Q0 = np.radians(PAPER_Q0_DEG)
DT = 1 / 140


def stream_controller(**kw) -> Controller:
    return Controller("irb2000", scenario="stream", **kw)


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


def test_nan_force_holds_exactly():
    c = Controller()
    code, q = c.step(Q0, [0, 0, np.nan, 0, 0, 0])
    assert code == C.ERR_INVALID_INPUT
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


def test_speed_and_step_limits_bound_every_joint():
    c = Controller("zebra0", scenario="stream", gain=500.0)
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
    fast = Robot.pks(0.1875, 0.2125, 0.2125, 0.025, qdot_max=[50.0] * 6)
    c = Controller(fast, scenario="stream", gain=500.0, step_max=math.radians(1.0))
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
    assert codes == [0, 0, 0, 4, 4]  # three cycles on one target, then hold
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


def test_unreachable_and_jumping_targets_are_refused():
    c = stream_controller()
    p, R, v = target_at(Q0)
    assert c.set_target(p + np.array([5.0, 0.0, 0.0]), R, v) == C.ERR_TARGET_UNREACHABLE
    code, q = c.step(Q0)
    assert code == C.ERR_TARGET_TIMEOUT  # the refused target was never used
    np.testing.assert_array_equal(q, Q0.astype(np.float32))
    # after a sample the tool is known: a first target 0.2 m away is a jump
    assert c.set_target(p + np.array([0.2, 0.0, 0.0]), R, v) == C.ERR_TARGET_JUMP
    assert c.set_target(p + np.array([0.01, 0.0, 0.0]), R, v) == 0
    assert c.set_target(p + np.array([0.09, 0.0, 0.0]), R, v) == C.ERR_TARGET_JUMP
    assert c.set_target(p + np.array([0.05, 0.0, 0.0]), R, v) == 0
    code, _ = c.step(q)
    assert code == C.OK
