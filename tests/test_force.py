"""The end-effector force (force.h): its reading (the tool's gravity against numpy, the tare),
its guard and sensor faults (a controlled stop in the sample of the reading), and the hybrid
force/position law against a spring wall modelled here: F = k * penetration along the wall's
normal, turned into the sensor (tool) frame with numpy from kernel.forward."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pytest
from lsvd import controller as C
from lsvd import kernel
from lsvd.controller import Controller, Force

ROBOT = "irb2000"
G = 9.80665
RATE = 140.0


def gravity_wrench(R: np.ndarray, mass: float, com: np.ndarray) -> np.ndarray:
    """The tool's weight as the sensor reads it: f = m R^T (0, 0, -g), tau = c x f."""
    f = R.T @ np.array([0.0, 0.0, -G * mass])
    return np.concatenate([f, np.cross(com, f)])


@dataclass
class Wall:
    """A plane of stiffness k through `point` whose normal `inward` points into the material."""

    point: np.ndarray
    inward: np.ndarray
    k: float

    def reading(self, q: np.ndarray) -> tuple[np.ndarray, float]:
        """The sensor's wrench at q (the wall's push on the tool, at the tool point: no torque)
        and the true contact force k * penetration."""
        T = kernel.forward(ROBOT, q)
        pen = max(0.0, float(self.inward @ (T[:3, 3] - self.point)))
        f_world = -self.k * pen * self.inward
        return np.concatenate([T[:3, :3].T @ f_world, np.zeros(3)]), self.k * pen


def start():
    q = np.radians([10.0, 110.0, -70.0, 20.0, 40.0, 10.0])  # outside the singular regions
    T = kernel.forward(ROBOT, q)
    return q, T[:3, 3].copy(), T[:3, :3].copy()


PRESS = Force(
    select=4,
    setpoint=(0.0, 0.0, 10.0),
    gain=1e-3,
    stiffness_max=1e5,
    approach_speed=0.01,
    contact_force=2.0,
    release_force=0.5,
    release_cycles=5,
)


def run_press(k: float, cycles: int, slide: float = 0.0, noise: float = 0.1, seed: int = 3):
    """Press along the tool's z against a wall 3 mm ahead while the target slides along the
    tool's x at `slide` m/s. Returns the true forces, the contact flags, the tangential errors
    (m) and the codes, per cycle."""
    q, p0, R0 = start()
    wall = Wall(p0 + 0.003 * R0[:, 2], R0[:, 2], k)
    c = Controller(ROBOT, scenario="stream", force=PRESS, precision="float64")
    rng = np.random.default_rng(seed)
    out = []
    for n in range(cycles):
        f, true = wall.reading(q)
        target = p0 + slide * (n / RATE) * R0[:, 0]
        assert c.set_target(target, R0, np.concatenate([slide * R0[:, 0], np.zeros(3)])) == 0
        code, q = c.step(q, f + rng.normal(0.0, noise, 6))
        p = kernel.forward(ROBOT, q)[:3, 3]
        across = (p - target) - R0[:, 2] * float(R0[:, 2] @ (p - target))
        out.append((true, c.force[1], float(np.linalg.norm(across)), code))
    return out


@pytest.mark.parametrize("k", [1e4, 1e5])
def test_steady_contact_reaches_the_setpoint_and_follows_the_path(k):
    out = run_press(k, 700, slide=0.01)
    codes = [o[3] for o in out]
    assert all(code == C.OK for code in codes)
    onset = next(n for n, o in enumerate(out) if o[1])
    assert all(o[1] for o in out[onset:]), "contact lost after its onset"
    settled = np.array([o[0] for o in out[onset + 200 :]])
    rms = float(np.sqrt(np.mean((settled - 10.0) ** 2)))
    assert rms < 0.05 * 10.0, rms
    assert max(o[2] for o in out[onset:]) < 1e-3


def test_the_approach_is_at_its_speed_and_touches_without_losing_contact():
    q, p0, R0 = start()
    wall = Wall(p0 + 0.003 * R0[:, 2], R0[:, 2], 1e5)
    c = Controller(ROBOT, scenario="stream", force=PRESS, precision="float64")
    speeds, touching = [], []
    for _ in range(200):
        f, true = wall.reading(q)
        c.set_target(p0, R0, np.zeros(6))
        p = kernel.forward(ROBOT, q)[:3, 3]
        code, q = c.step(q, f)
        assert code == C.OK
        speeds.append(float(R0[:, 2] @ (kernel.forward(ROBOT, q)[:3, 3] - p)) * RATE)
        touching.append(true > 0.0)
    onset = touching.index(True)
    assert max(speeds) <= PRESS.approach_speed * (1 + 1e-6)
    assert all(touching[onset:])


@pytest.mark.parametrize("k", [1e4, 1e5])
def test_a_damped_surface_touched_at_20_mm_s_keeps_the_contact(k):
    """A wall with the simulator's default damper, c = 2 sqrt(k 1 kg), N = max(0, k d + c
    d_dot), approached at 20 mm/s with K_f half the stiffness bound: the touch's reading is the
    spring's at up to one sample's travel plus the damper's at the approach speed (at 1e5 N/m up
    to 14.3 + 12.6 N, above the 10 N setpoint), which the admittance alone would answer with a
    retreat off the surface. The touch's sample stops the axis, and from the touch on the wall
    never lets go, no later force exceeds the touch's, which is within k v dt + c v; the force
    settles at the setpoint."""
    q, p0, R0 = start()
    wall = Wall(p0 + 0.003 * R0[:, 2], R0[:, 2], k)
    damping = 2.0 * np.sqrt(k * 1.0)
    v = 0.02
    law = replace(PRESS, approach_speed=v, gain=0.5 * RATE / PRESS.stiffness_max)
    c = Controller(ROBOT, scenario="stream", force=law, precision="float64")
    before = float(R0[:, 2] @ kernel.forward(ROBOT, q)[:3, 3])
    rate, forces, speeds = 0.0, [], []
    for _ in range(300):
        _, spring = wall.reading(q)
        normal = max(0.0, spring + damping * rate) if spring > 0.0 else 0.0
        R = kernel.forward(ROBOT, q)[:3, :3]
        c.set_target(p0, R0, np.zeros(6))
        code, q = c.step(q, np.concatenate([R.T @ (-normal * R0[:, 2]), np.zeros(3)]))
        assert code == C.OK
        now = float(R0[:, 2] @ kernel.forward(ROBOT, q)[:3, 3])
        rate, before = (now - before) * RATE, now
        forces.append(normal)
        speeds.append(rate)
    onset = next(n for n, f in enumerate(forces) if f > 0.0)
    assert PRESS.contact_force <= forces[onset] <= k * v / RATE + damping * v + 1e-9
    assert abs(speeds[onset]) < 1e-9, "the touch's sample stops the axis"
    assert all(f > 0.0 for f in forces[onset:]), "contact lost after the touch"
    assert max(forces[onset + 1 :]) <= forces[onset] or max(forces) <= 10.0 * 1.3
    assert abs(np.mean(forces[-50:]) - 10.0) < 0.1


def test_contact_lost_goes_back_to_the_approach_without_a_lunge():
    q, p0, R0 = start()
    wall = Wall(p0 + 0.002 * R0[:, 2], R0[:, 2], 1e5)
    c = Controller(ROBOT, scenario="stream", force=PRESS, precision="float64")
    speeds, contact, forces = [], [], []
    for n in range(500):
        if n == 250:
            wall.point = wall.point + 0.004 * R0[:, 2]  # the surface falls away
        f, true = wall.reading(q)
        c.set_target(p0, R0, np.zeros(6))
        p = kernel.forward(ROBOT, q)[:3, 3]
        code, q = c.step(q, f)
        assert code == C.OK
        speeds.append(float(R0[:, 2] @ (kernel.forward(ROBOT, q)[:3, 3] - p)) * RATE)
        contact.append(c.force[1])
        forces.append(true)
    assert contact[249] and not contact[260]
    assert max(speeds[250:]) <= PRESS.approach_speed * (1 + 1e-6)
    assert contact[-1] and abs(forces[-1] - 10.0) < 0.5  # touched again and pressing


def test_the_stability_bound_is_refused():
    # K_f k dt < 1: at 140 Hz and k = 1e5 N/m, K_f < 1.4e-3 m/(N s)
    Controller(ROBOT, scenario="stream", force=replace(PRESS, gain=1.39e-3))
    with pytest.raises(ValueError, match="above its range"):
        Controller(ROBOT, scenario="stream", force=replace(PRESS, gain=1.41e-3))
    with pytest.raises(ValueError):
        Controller(ROBOT, scenario="stream", force=replace(PRESS, release_force=3.0))


def moving_into_wall(force: Force, k: float = 1e5, speed: float = 0.05):
    """A streamed target moving along the tool's z into a wall 1 mm ahead, no hybrid law: the
    guard's test. Returns the controller, the wall, the start and a target function."""
    q, p0, R0 = start()
    wall = Wall(p0 + 0.001 * R0[:, 2], R0[:, 2], k)
    c = Controller(ROBOT, scenario="stream", force=force, precision="float64")

    def target(n: int) -> None:
        v = speed * R0[:, 2]
        assert c.set_target(p0 + v * n / RATE, R0, np.concatenate([v, np.zeros(3)])) == 0

    return c, wall, q, target


def test_the_force_guard_stops_in_the_cycle_the_limit_is_exceeded_under_control():
    c, wall, q, target = moving_into_wall(Force(force_max=50.0))
    lim = kernel.limits(ROBOT, precision="float64")
    codes, qs, forces = [], [q], []
    for n in range(200):
        f, _ = wall.reading(q)
        target(n)
        code, q = c.step(q, f)
        codes.append(code)
        qs.append(q)
        forces.append(np.linalg.norm(f[:3]))
        if code != C.OK:
            break
    first = next(n for n, f in enumerate(forces) if f > 50.0)
    assert codes[first] == C.ERR_FORCE_LIMIT and all(x == C.OK for x in codes[:first])
    # the stop goes on (the streamed target is forgotten) to rest, within the joint limits
    for _ in range(100):
        code, q = c.step(q, wall.reading(q)[0])
        qs.append(q)
        assert code in (C.ERR_FORCE_LIMIT, C.ERR_TARGET_TIMEOUT)
    assert c.at_rest
    qdd = np.diff(np.asarray(qs), n=2, axis=0) * RATE**2
    assert np.all(np.abs(qdd) <= lim["qddot_max"] * (1 + 1e-6))


def test_the_force_stop_latches_until_resumed_at_rest():
    """After the guard trips, the targets that go on streaming into the wall are not followed:
    every step stops (then holds) with FORCE_LIMIT, the force never rises above the first
    stop's; resume() is refused while the arm still moves, taken at rest: pressed above the
    limit the arm trips again at once, and with the wall gone the next target is followed."""
    c, wall, q, target = moving_into_wall(Force(force_max=50.0), k=2e4, speed=0.3)
    n = 0
    while True:
        target(n)
        code, q = c.step(q, wall.reading(q)[0])
        n += 1
        if code != C.OK:
            break
    assert code == C.ERR_FORCE_LIMIT and not c.at_rest
    assert c.resume() == kernel.ERR_ARGUMENT  # still stopping
    peak, codes = 0.0, []
    for _ in range(60):
        target(n)  # the master goes on streaming its path into the wall
        f = wall.reading(q)[0]
        code, q = c.step(q, f)
        codes.append(code)
        peak = max(peak, float(np.linalg.norm(f[:3])))
    assert set(codes) == {C.ERR_FORCE_LIMIT} and c.at_rest
    held = peak
    for _ in range(20):
        target(n)
        code, q = c.step(q, wall.reading(q)[0])
        assert code == C.ERR_FORCE_LIMIT
    assert np.linalg.norm(wall.reading(q)[0][:3]) <= held + 1e-9
    # pressed above the limit, a resumed arm trips again at once: it holds
    assert c.resume() == 0
    target(n)
    code, q_next = c.step(q, wall.reading(q)[0])
    assert code == C.ERR_FORCE_LIMIT and np.array_equal(q_next, q)
    # the obstacle taken away: resumed, the next target is followed again
    assert c.resume() == 0
    target(n)
    code, q_next = c.step(q, np.zeros(6))
    assert code == C.OK and not np.array_equal(q_next, q), "followed again"


@pytest.mark.parametrize(
    ("name", "settings"),
    [
        ("nan", Force()),
        ("saturated", Force(saturation_force=200.0)),
        ("frozen", Force(frozen_cycles=5)),
        ("step", Force(step_max=300.0)),
    ],
)
def test_each_sensor_fault_stops_as_a_controlled_stop_and_nothing_else(name, settings):
    """At cycle 40 of a motion the sensor fails: the step returns ERR_FORCE_SENSOR and commands
    what a controlled stop (lsvd_controller_stop, a target timeout) commands; a twin controller
    fed the same, and stopped by hand, is the reference."""
    q, p0, R0 = start()
    a = Controller(ROBOT, scenario="stream", force=settings, precision="float64")
    b = Controller(
        ROBOT, scenario="stream", force=replace(settings, frozen_cycles=0), precision="float64"
    )
    rng = np.random.default_rng(7)
    readings = [rng.normal(0.0, 0.1, 6) for _ in range(40)]
    if name == "frozen":  # the last reading four more times: five in a row at the fault
        readings += [readings[-1].copy() for _ in range(3)]
    bad = {
        "nan": np.array([0, 0, np.nan, 0, 0, 0]),
        "saturated": np.array([0, 250.0, 0, 0, 0, 0]),
        "frozen": readings[-1].copy(),
        "step": readings[-1] + np.array([1000.0, 0, 0, 0, 0, 0]),
    }[name]
    qa = qb = q
    v = np.concatenate([0.05 * R0[:, 0], np.zeros(3)])
    for n, f in enumerate(readings):
        for c in (a, b):
            c.set_target(p0 + v[:3] * n / RATE, R0, v)
        ca, qa = a.step(qa, f)
        cb, qb = b.step(qb, f)
        assert ca == cb == C.OK
        np.testing.assert_array_equal(qa, qb)
    b.stop()
    ca, qa = a.step(qa, bad)
    cb, qb = b.step(qb, rng.normal(0.0, 0.1, 6))
    assert ca == C.ERR_FORCE_SENSOR and cb == C.ERR_TARGET_TIMEOUT
    np.testing.assert_array_equal(qa, qb)
    np.testing.assert_array_equal(a.status.qdot, b.status.qdot)
    assert not a.at_rest  # a stop that decelerates, not a hold


def test_gravity_compensation_and_tare_against_numpy():
    mass, com = 2.5, np.array([0.01, -0.02, 0.12])
    bias = np.array([1.0, -2.0, 0.5, 0.05, -0.02, 0.01])
    c = Controller(
        ROBOT,
        scenario="stream",
        force=Force(tool_mass=mass, tool_com=tuple(com)),
        precision="float64",
    )
    rng = np.random.default_rng(11)
    q0, _, _ = start()
    for _ in range(5):  # the arm at rest at several poses: each reading is a step at that pose
        q = q0 + rng.uniform(-0.3, 0.3, 6)
        R = kernel.forward(ROBOT, q)[:3, :3]
        raw = gravity_wrench(R, mass, com) + bias
        c.step(q, raw)
        np.testing.assert_allclose(c.force[0], bias, atol=1e-9)
    assert c.tare() == 0
    np.testing.assert_allclose(c.force[0], 0.0, atol=1e-12)
    q = q0 + 0.2
    R = kernel.forward(ROBOT, q)[:3, :3]
    c.step(q, gravity_wrench(R, mass, com) + bias)
    np.testing.assert_allclose(c.force[0], 0.0, atol=1e-9)


def test_the_tare_needs_rest_and_waits_for_the_first_reading():
    """Asked for before any step, the tare starts at the first step's reading (a bias of 2 N and
    0.1 N m reads 0 there); moving, a tare is refused and the readings do not join the mean."""
    c, _, q, target = moving_into_wall(Force())
    assert c.tare() == 0  # no reading yet: the first step's
    bias = np.array([0.5, -1.0, 2.0, 0.1, 0.0, -0.1])
    target(0)
    _, q = c.step(q, bias)
    np.testing.assert_allclose(c.force[0], 0.0, atol=1e-12)
    assert not c.at_rest and c.tare() == kernel.ERR_ARGUMENT
    # moving, no later reading joins the tare's mean: a push reads in full
    push = np.array([0.0, 0.0, 5.0, 0.0, 0.0, 0.0])
    target(1)
    c.step(q, bias + push)
    np.testing.assert_allclose(c.force[0], push, atol=1e-9)


def test_at_rest_the_tare_is_the_mean_of_its_readings():
    """A tare at rest averages LSVD_FORCE_TARE_SAMPLES readings (16), its first included: with
    seeded noise of 0.1 N the bias left is the mean's error, far below one reading's."""
    c, _, q, _ = moving_into_wall(Force())
    rng = np.random.default_rng(7)
    bias = np.array([0.8, -0.5, 1.2, 0.02, -0.01, 0.03])
    readings = bias + rng.normal(0.0, 0.1, (17, 6))
    assert c.tare() == 0
    for r in readings[:16]:
        assert c.step(q, r)[0] == C.ERR_TARGET_TIMEOUT  # no target: at rest
    c.step(q, readings[16])
    np.testing.assert_allclose(c.force[0], readings[16] - readings[:16].mean(axis=0), atol=1e-9)


def test_the_defaults_never_stop_an_arm_without_a_sensor():
    q, p0, R0 = start()
    plain = Controller(ROBOT, scenario="stream", precision="float64")
    forced = Controller(ROBOT, scenario="stream", force=Force(), precision="float64")
    v = np.concatenate([0.1 * R0[:, 0], np.zeros(3)])
    qa = qb = q
    for n in range(100):
        for c in (plain, forced):
            c.set_target(p0 + v[:3] * n / RATE, R0, v)
        ca, qa = plain.step(qa)
        cb, qb = forced.step(qb, np.zeros(6))
        assert ca == cb == C.OK
        np.testing.assert_array_equal(qa, qb)
