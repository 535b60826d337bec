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
