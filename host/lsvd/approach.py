"""``lsvd.approach``: the move that brings the arm from where it stands to an absolute path's
start, streamed before the path (``lsvd.stream``).

    limits = Limits.of("irb2000", settings)            # the node's, or the firmware's defaults
    move = plan("irb2000", q_now, start_pose, limits)  # None: the arm is already there
    target = move.target(t)                            # FK(q(t)), J(q(t)) qdot(t)

The move is a joint-space one, from ``q_now`` to the solution of the closed-form IK
(``kernel.ik``) of the start pose nearest ``q_now``: q(t) = q_now + (q_goal - q_now) s(t / T)
with the septic s(u) = 35 u^4 - 84 u^5 + 70 u^6 - 20 u^7, at rest at both ends with zero
acceleration and jerk there, so that the joints' jerk limits never make the arm lag it. Every
joint moves on one straight line in joint space, so the move stays within the joint limits (a
box holding both ends). Its duration T comes from the limits: a time scaling by T divides the
joint and tool speeds by T, the accelerations by T^2 and the jerks by T^3, so each limit gives
the shortest T that keeps its peak, sampled along the move at T = 1, within ``MARGIN`` of the
limit: the joint speeds, accelerations and jerks (the robot's qdot_max, qddot_max, qdddot_max)
and the tool's |J(q) qdot| and its time derivative, linear and angular (the controller's
tool_speed_max, tool_angular_speed_max, tool_accel_max, tool_angular_accel_max); then T is
rounded up to whole periods. Each target is the pose FK(q(t)) with the feed-forward twist
J(q(t)) qdot(t), world frame (eq. 2), so the controller's checks (the jump and turn bounds, the
feed-forward within the tool speed limits) pass along the whole move."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from . import kernel, settings
from .errors import PathError
from .paths import Target
from .robot import Robot

ArrayF = npt.NDArray[np.float64]
MARGIN = 0.5  # the fraction of each limit the move uses at its peak
SAMPLES = 512  # points along the move where its tool speed and acceleration are sampled
START_POSITION_TOLERANCE = 1e-3  # m: nearer than this (and turned less than the next) ...
START_TURN_TOLERANCE = 1e-2  # rad: ... the arm is at the start, and no approach is needed
# the peaks of |s'|, |s''|, |s'''| over [0, 1]: at u = 1/2, at u = (5 - sqrt 5) / 10 (a root
# of s'''), at u = 1/2
S_PEAKS = (35.0 / 16.0, 420.0 * 0.2**2 * (5.0**0.5 / 5.0), 52.5)


def septic(u: ArrayF) -> tuple[ArrayF, ArrayF, ArrayF]:
    """s(u), s'(u), s''(u) of the septic rest-to-rest profile at ``u`` in [0, 1] (clipped)."""
    u = np.clip(u, 0.0, 1.0)
    w = u * (1.0 - u)
    s = u**4 * (35.0 - 84.0 * u + 70.0 * u**2 - 20.0 * u**3)
    return s, 140.0 * w**3, 420.0 * w**2 * (1.0 - 2.0 * u)


@dataclass(frozen=True)
class Limits:
    """What the move keeps within: the joints' ``qdot``, ``qddot``, ``qdddot`` ``(6,)`` (rad/s,
    rad/s^2, rad/s^3; m for a prismatic joint) and the tool's ``speed`` (m/s), ``angular_speed``
    (rad/s), ``accel`` (m/s^2) and ``angular_accel`` (rad/s^2); a tool limit of 0 is none."""

    qdot: ArrayF
    qddot: ArrayF
    qdddot: ArrayF
    speed: float
    angular_speed: float
    accel: float
    angular_accel: float

    @classmethod
    def of(cls, robot: str | Robot, node: settings.NodeSettings | None = None) -> Limits:
        """The limits of ``robot``'s controller: the node's settings where it gave them (read
        by SDO before NMT start, ``lsvd.settings``: 0x2100:8..11, 0x2101..0x2103), else the
        firmware's (``kernel.limits``, ``kernel.defaults``)."""
        joints = kernel.limits(robot)
        d = kernel.defaults(robot)
        tool = [d.tool_speed_max, d.tool_angular_speed_max, d.tool_accel_max]
        tool.append(d.tool_angular_accel_max)
        rates = [joints["qdot_max"].copy(), joints["qddot_max"].copy(), joints["qdddot_max"].copy()]
        if node is not None:
            for i, sub in enumerate(range(8, 12)):
                tool[i] = _setting(node, 0x2100, sub, tool[i])
            for index, held in zip((0x2101, 0x2102, 0x2103), rates, strict=True):
                for j in range(6):
                    held[j] = _setting(node, index, j + 1, float(held[j]))
        return cls(*rates, *tool)


def _setting(node: settings.NodeSettings, index: int, sub: int, otherwise: float) -> float:
    """The node's value of ``index:sub``, or ``otherwise`` where it lacks the entry."""
    for s in settings.SETTINGS:
        if s.index == index and s.sub == sub:
            value = node.value(s)
            return otherwise if value is None else float(value)
    return otherwise


@dataclass(frozen=True)
class Approach:
    """The move of ``robot`` from ``q_from`` to ``q_to`` ``(6,)`` (rad, m) in ``duration`` s;
    ``distance`` (m) and ``turn`` (rad): how far the tool's start pose is from where it
    stood."""

    robot: str | Robot
    q_from: ArrayF
    q_to: ArrayF
    duration: float
    distance: float
    turn: float

    def at(self, t: float | ArrayF) -> tuple[ArrayF, ArrayF, ArrayF]:
        """q, qdot, qddot at time ``t`` (s) of the move (``(6,)``, or ``(N, 6)`` for ``N``
        times); held at the ends outside ``0 .. duration``."""
        u = np.asarray(t, dtype=np.float64) / self.duration
        s, ds, dds = septic(u)
        dq = self.q_to - self.q_from
        q = self.q_from + np.multiply.outer(s, dq)
        return (
            q,
            np.multiply.outer(ds, dq) / self.duration,
            np.multiply.outer(dds, dq) / (self.duration**2),
        )

    def target(self, t: float) -> Target:
        """The target at time ``t`` (s): FK(q(t)) and the twist J(q(t)) qdot(t) (world frame);
        at and after the end, the start pose itself, at rest."""
        q, qdot, _ = self.at(min(t, self.duration))
        T = kernel.forward(self.robot, q)
        twist = kernel.jacobian(self.robot, q) @ qdot if t < self.duration else np.zeros(6)
        return Target(T[:3, 3].copy(), T[:3, :3].copy(), twist)

    def cycles(self, dt: float) -> int:
        """The periods of ``dt`` s the move takes (its duration is a whole number of them)."""
        return max(1, round(self.duration / dt))


def turn_angle(Ra: ArrayF, Rb: ArrayF) -> float:
    """The angle (rad) of the rotation that turns ``Ra`` into ``Rb``."""
    c = (float(np.trace(Ra.T @ Rb)) - 1.0) / 2.0
    return math.acos(min(1.0, max(-1.0, c)))


def peaks(robot: str | Robot, q_from: ArrayF, q_to: ArrayF) -> ArrayF:
    """The move's peak tool speed, angular speed, acceleration and angular acceleration at
    T = 1 s, sampled at ``SAMPLES`` points (the acceleration by central differences of the
    twist J(q) qdot): T divides the first two, T^2 the last two."""
    u = np.linspace(0.0, 1.0, SAMPLES + 1)
    s, ds, _ = septic(u)
    dq = q_to - q_from
    q = q_from + np.outer(s, dq)
    twist = np.einsum("nij,nj->ni", kernel.jacobian(robot, q), np.outer(ds, dq))
    accel = np.gradient(twist, u, axis=0)
    return np.array(
        [
            np.linalg.norm(twist[:, :3], axis=1).max(),
            np.linalg.norm(twist[:, 3:], axis=1).max(),
            np.linalg.norm(accel[:, :3], axis=1).max(),
            np.linalg.norm(accel[:, 3:], axis=1).max(),
        ]
    )


def duration(
    robot: str | Robot, q_from: ArrayF, q_to: ArrayF, limits: Limits, margin: float = MARGIN
) -> float:
    """The shortest duration (s) that keeps every peak of the move within ``margin`` of its
    limit (see the module's text), before rounding to whole periods."""
    dq = np.abs(q_to - q_from)
    need = [0.0]
    for order, (peak, bound) in enumerate(
        zip(S_PEAKS, (limits.qdot, limits.qddot, limits.qdddot), strict=True), start=1
    ):
        need.append(float(np.max(peak * dq / (margin * bound))) ** (1.0 / order))
    tool = peaks(robot, q_from, q_to)
    bounds = (limits.speed, limits.angular_speed, limits.accel, limits.angular_accel)
    for order, peak, bound in zip((1, 1, 2, 2), tool, bounds, strict=True):
        if bound > 0:
            need.append(float(peak / (margin * bound)) ** (1.0 / order))
    return max(need)


def plan(
    robot: str | Robot,
    q_now: npt.ArrayLike,
    start: tuple[ArrayF, ArrayF],
    limits: Limits,
    dt: float,
    margin: float = MARGIN,
) -> Approach | None:
    """The approach of ``robot``, standing at ``q_now`` (rad, m), to the pose ``start``
    (position (m), rotation) in periods of ``dt`` s; None when the tool is already within
    ``START_POSITION_TOLERANCE`` and ``START_TURN_TOLERANCE`` of it. Raises PathError when the
    start pose has no IK solution within the joint limits."""
    q_now = np.asarray(q_now, dtype=np.float64)
    p, R = start
    here = kernel.forward(robot, q_now)
    distance = float(np.linalg.norm(here[:3, 3] - p))
    turn = turn_angle(here[:3, :3], R)
    if distance < START_POSITION_TOLERANCE and turn < START_TURN_TOLERANCE:
        return None
    solutions = kernel.ik(robot, (R, p), q_near=q_now)
    if not solutions:
        raise PathError(
            f"the path's start at {np.array2string(np.asarray(p), precision=4)} m has no joint "
            "configuration within the joint limits: the arm cannot approach it"
        )
    q_to = np.asarray(solutions[0].q, dtype=np.float64)
    T = duration(robot, q_now, q_to, limits, margin)
    T = max(1, math.ceil(T / dt - 1e-9)) * dt
    return Approach(robot, q_now, q_to, T, distance, turn)
