"""The second-order CLIK (Caccavale et al., the paper's eqs. (19)-(21); controller.h,
clik_order 2): Jdot qdot in closed form against central differences of an independent Jacobian
and against Pinocchio; the error's decay from an offset against the designed double pole
exp(-K dt); the joints' acceleration and jerk limits; the paper's path and a line through a
wrist singularity, with every method; the settings' ranges, the simulator's option and the
object dictionary's entries, stored and restored."""

from __future__ import annotations

import math
import struct
import subprocess
from pathlib import Path

import numpy as np
import pinocchio
import pytest
import reference_kinematics as ref
import rtbdata
from lsvd import Robot, controller, eds, kernel, robot_cli
from lsvd.controller import Controller
from lsvd.tools import compare
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

PRESETS = ("irb2000", "puma560", "kr5", "zebra0", "scara", "irb140")
URDFS = {
    "kr16_2": "kuka_kr16/urdf/kr16_2.urdf",
    "kr210l150": "kuka_kr210/urdf/kr210l150.urdf",
}
KUKA = Path(rtbdata.__file__).parent / "xacro" / "kuka_description"
CEILING = (np.array([[1.0, 0, 0], [0, -1, 0], [0, 0, -1]]), np.array([0.4, -0.3, 3.2]))
TILT = (Rotation.from_rotvec([0.3, -0.5, 0.8]).as_matrix(), np.array([0.3, 0.8, -0.6]))
# start poses: each preset's home moved off it, inside the joint limits and the regions' bounds
OFFSET = {
    "irb2000": [0.1, -0.2, 0.3, 0.2, 0.4, 0.1],
    "puma560": [0.1, -0.2, -0.3, 0.2, 0.4, 0.1],
    "kr5": [0.1, -0.2, -0.3, 0.2, 0.4, 0.1],
    "zebra0": [0.1, -0.6, 0.3, 0.2, 0.4, 0.1],
    "scara": [0.1, -0.2, -0.05, 0.2, 0.3, 0.1],
    "irb140": [0.1, -0.2, -0.3, 0.2, 0.4, 0.1],
}


def fd_jdot_qdot(jac, q: np.ndarray, qd: np.ndarray, h: float = 1e-5) -> np.ndarray:
    """d/dt J(q + qdot t) qdot at t = 0, a central difference."""
    return (jac(q + h * qd) - jac(q - h * qd)) @ qd / (2.0 * h)


@pytest.mark.parametrize("robot", PRESETS)
def test_jdot_qdot_is_the_derivative_of_an_independent_jacobian(robot):
    """Against the numpy Jacobian of reference_kinematics (written from the paper, not from the
    firmware), differenced along qdot; the structured and the generic pose alike."""
    rng = np.random.default_rng(11)
    qs = ref.random_q(robot, rng, 40)
    qds = rng.uniform(-1.5, 1.5, (40, 6))
    got = kernel.jdot_qdot(robot, qs, qds)
    generic = kernel.jdot_qdot(robot, qs, qds, generic=True)
    for q, qd, a, g in zip(qs, qds, got, generic, strict=True):
        want = fd_jdot_qdot(lambda x: ref.jacobian(robot, x), q, qd)
        scale = 1.0 + np.abs(want).max()
        assert np.abs(a - want).max() < 1e-7 * scale
        assert np.abs(g - want).max() < 1e-7 * scale
    # the float build to its rounding
    f32 = kernel.jdot_qdot(robot, qs, qds, precision="float32")
    assert np.abs(f32 - got).max() < 2e-5 * (1.0 + np.abs(got).max())


@pytest.mark.parametrize("mount", [CEILING, TILT], ids=["ceiling", "tilt"])
@pytest.mark.parametrize("robot", ["irb2000", "puma560", "scara"])
def test_jdot_qdot_of_a_mounted_robot_is_in_the_world_frame(robot, mount):
    placed = Robot.preset(robot).mounted(*mount)
    rng = np.random.default_rng(5)
    qs = ref.random_q(robot, rng, 10)
    qds = rng.uniform(-1.0, 1.0, (10, 6))
    got = kernel.jdot_qdot(placed, qs, qds)
    upright = kernel.jdot_qdot(robot, qs, qds)
    R = mount[0]
    for q, qd, a, u in zip(qs, qds, got, upright, strict=True):
        want = fd_jdot_qdot(lambda x: kernel.jacobian(placed, x), q, qd)
        assert np.abs(a - want).max() < 1e-7 * (1.0 + np.abs(want).max())
        assert np.allclose(a, np.r_[R @ u[:3], R @ u[3:]], atol=1e-12)


def imported(tmp_path: Path, name: str, *extra: str) -> tuple[Robot, Path]:
    urdf_path = KUKA / URDFS[name]
    out = tmp_path / f"{name}.json"
    assert robot_cli.main(["import", str(urdf_path), *extra, "-o", str(out)]) == 0
    return Robot.load(out), urdf_path


def pinocchio_jdot_qdot(urdf_path: Path, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """tool0's classical acceleration with qddot = 0, [a; alpha] in the base axes."""
    model = pinocchio.buildModelFromUrdf(str(urdf_path))
    data = model.createData()
    frame = model.getFrameId("tool0")
    out = np.empty((len(q), 6))
    for i, (qi, vi) in enumerate(zip(q, qd, strict=True)):
        pinocchio.forwardKinematics(model, data, qi, vi, np.zeros(6))
        pinocchio.updateFramePlacements(model, data)
        acc = pinocchio.getFrameClassicalAcceleration(
            model, data, frame, pinocchio.LOCAL_WORLD_ALIGNED
        )
        out[i] = np.r_[acc.linear, acc.angular]
    return out


@pytest.mark.parametrize("name", sorted(URDFS))
def test_jdot_qdot_of_an_imported_arm_is_pinocchios(tmp_path, name):
    robot, urdf_path = imported(tmp_path, name)
    rng = np.random.default_rng(8)
    lo, hi = kernel.limits(robot)["q_min"], kernel.limits(robot)["q_max"]
    q = rng.uniform(np.maximum(lo, -3.0), np.minimum(hi, 3.0), (200, 6))
    qd = rng.uniform(-1.5, 1.5, (200, 6))
    want = pinocchio_jdot_qdot(urdf_path, q, qd)
    assert np.abs(kernel.jdot_qdot(robot, q, qd) - want).max() < 1e-9 * (1 + np.abs(want).max())


def test_jdot_qdot_of_a_ceiling_mounted_arm_with_a_tool_is_pinocchios_moved(tmp_path):
    """The TCP's acceleration from tool0's: a + alpha x r + w x (w x r), then the mount."""
    tool = (0.01, -0.02, 0.2, 0.1, -0.2, 0.3)
    mount = (0.5, 0.2, 3.0, math.pi, 0.0, 0.4)
    robot, urdf_path = imported(
        tmp_path, "kr16_2", "--mount", ",".join(map(str, mount)), "--tool", ",".join(map(str, tool))
    )
    model = pinocchio.buildModelFromUrdf(str(urdf_path))
    data = model.createData()
    frame = model.getFrameId("tool0")
    M = Rotation.from_euler("xyz", mount[3:]).as_matrix()
    rng = np.random.default_rng(9)
    for _ in range(50):
        q, qd = rng.uniform(-1.5, 1.5, 6), rng.uniform(-1.5, 1.5, 6)
        pinocchio.forwardKinematics(model, data, q, qd, np.zeros(6))
        pinocchio.updateFramePlacements(model, data)
        world = pinocchio.LOCAL_WORLD_ALIGNED
        acc = pinocchio.getFrameClassicalAcceleration(model, data, frame, world)
        vel = pinocchio.getFrameVelocity(model, data, frame, world)
        r = data.oMf[frame].rotation @ np.array(tool[:3])
        w = vel.angular
        a = acc.linear + np.cross(acc.angular, r) + np.cross(w, np.cross(w, r))
        want = np.r_[M @ a, M @ acc.angular]
        got = kernel.jdot_qdot(robot, q, qd)
        assert np.abs(got - want).max() < 1e-9 * (1 + np.abs(want).max())


def test_the_default_gains_put_a_double_pole_at_the_first_orders_decay():
    """lsvd_clik_gains_default: K_D dt = 1 - z^2, K_P dt^2 = (1 - z)^2, z = exp(-K dt); the
    error dynamics' matrix (v' = v - dt (K_D v + K_P e), e' = e + dt v') then has z twice."""
    d = kernel.defaults("irb2000")
    dt = 1.0 / d.rate_hz
    z = math.exp(-d.gain * dt)
    assert d.clik_order == 1
    assert d.kd == pytest.approx((1 - z * z) / dt, rel=1e-12)
    assert d.kp == pytest.approx((1 - z) ** 2 / dt**2, rel=1e-12)
    A = np.array([[1 - dt**2 * d.kp, dt * (1 - dt * d.kd)], [-dt * d.kp, 1 - dt * d.kd]])
    assert np.trace(A) == pytest.approx(2 * z, rel=1e-12)
    assert np.linalg.det(A) == pytest.approx(z * z, rel=1e-12)
    # the Python API's defaults follow the gain and rate given
    c = Controller("irb2000", gain=30.0, rate_hz=250.0, clik_order=2, precision="float64")
    assert c.rate_hz == 250.0


def orientation_error(R: np.ndarray, Rd: np.ndarray) -> np.ndarray:
    """e_o = 1/2 (n x n_d + s x s_d + a x a_d) (Chiaverini), the controller's."""
    return 0.5 * sum(np.cross(R[:, i], Rd[:, i]) for i in range(3))


def decay_from_offset(robot, precision: str, scale: float = 1.0, cycles: int = 100):
    """A streamed still target a few mm and mrad from the start pose; the error vectors
    [p_d - p; e_o] at each sample and the joint readings."""
    c = Controller(robot, scenario="stream", clik_order=2, precision=precision)
    name = Robot.of(robot).name
    q = kernel.home(name) + np.array(OFFSET[name])
    T = kernel.forward(robot, q)
    p = T[:3, 3] + scale * np.array([0.003, -0.002, 0.004])
    R = Rotation.from_rotvec(scale * np.array([0.003, 0.002, -0.004])).as_matrix() @ T[:3, :3]
    errors, qs = [], []
    for _ in range(cycles):
        assert c.set_target(p, R, np.zeros(6)) == 0
        Tk = kernel.forward(robot, q)
        errors.append(np.r_[p - Tk[:3, 3], orientation_error(Tk[:3, :3], R)])
        qs.append(q)
        rc, q = c.step(q)
        assert rc == controller.OK and c.status.regions == 0  # eq. (21) holds outside them
    return np.array(errors), np.array(qs)


def fitted_pole(e: np.ndarray, cycles: int = 60) -> float:
    """z of (c1 + c2 k) z^k fitted to the norms e (least squares, relative to e[0])."""
    k = np.arange(cycles)

    def residual(x: np.ndarray) -> np.ndarray:
        return ((x[0] + x[1] * k) * x[2] ** k - e[:cycles]) / e[0]

    return float(least_squares(residual, [e[0], 0.0, 0.8]).x[2])


@pytest.mark.parametrize("precision", ["float64", "float32"])
@pytest.mark.parametrize("robot", PRESETS)
def test_the_error_decays_with_the_designed_double_pole(robot, precision):
    """Eq. (21) sampled: from e_0 with edot_0 = 0 the discrete dynamics give
    e_k = (1 + (1 - z) k) z^k e_0; the logged error follows it and its fitted pole is z. The
    zebra0 (a quarter-size arm) starts a quarter as far, within its joints' accelerations."""
    d = kernel.defaults(robot)
    dt = 1.0 / d.rate_hz
    z = math.exp(-d.gain * dt)
    errors, qs = decay_from_offset(robot, precision, 0.25 if robot == "zebra0" else 1.0)
    k = np.arange(60)
    predicted = (1 + (1 - z) * k) * z**k
    # the float build's floor: its kinematics' rounding, a few float ulps of a metre
    floor = 1e-6 if precision == "float32" else 0.0
    for part in (slice(0, 3), slice(3, 6)):
        norm = np.linalg.norm(errors[:, part], axis=1)
        assert abs(fitted_pole(norm) - z) < 2e-4
        assert np.abs(norm[:60] / norm[0] - predicted).max() < 5e-4
        assert norm[-1] < 1e-4 * norm[0] + floor
    within_joint_limits(robot, qs, dt)


def within_joint_limits(robot, qs: np.ndarray, dt: float, tol: float = 1e-6) -> None:
    """The joints' speeds, accelerations and jerks of the readings' differences within the
    robot's limits (to the differences' rounding), and the positions within their limits."""
    lim = kernel.limits(robot)
    qd = np.diff(qs, axis=0) / dt
    qdd = np.diff(qd, axis=0) / dt
    qddd = np.diff(qdd, axis=0) / dt
    assert np.all(np.isfinite(qs))
    assert np.all(qs >= lim["q_min"] - 1e-9) and np.all(qs <= lim["q_max"] + 1e-9)
    assert np.all(np.abs(qd) <= lim["qdot_max"] * (1 + tol))
    assert np.all(np.abs(qdd) <= lim["qddot_max"] * (1 + tol))
    assert np.all(np.abs(qddd) <= lim["qdddot_max"] * (1 + tol))


def test_a_mounted_robot_decays_alike():
    placed = Robot.preset("irb2000").mounted(*TILT)
    z = math.exp(-20.0 / 140.0)
    errors, qs = decay_from_offset(placed, "float64")
    within_joint_limits("irb2000", qs, 1 / 140)
    assert abs(fitted_pole(np.linalg.norm(errors[:, :3], axis=1)) - z) < 2e-4
    assert abs(fitted_pole(np.linalg.norm(errors[:, 3:], axis=1)) - z) < 2e-4


def run(c: Controller, q: np.ndarray, cycles: int, targets=None):
    """Closed loop on the ideal plant; the readings, codes and (pos_err, ori_err, tool speed)."""
    qs, codes, status = [q], [], []
    for k in range(cycles):
        if targets is not None:
            codes.append(c.set_target(*targets(k)))
        rc, q = c.step(q)
        s = c.status
        codes.append(rc)
        status.append((s.pos_err, s.ori_err, np.linalg.norm(s.twist[:3]), s.regions))
        qs.append(q)
    return np.array(qs), np.array(codes), np.array(status)


@pytest.mark.parametrize("method", list(kernel.METHODS))
def test_the_papers_path_through_the_wrist_singularity_with_every_method(method):
    """The paper's Section 3 path from its shoulder- and wrist-singular start, 8 s, in double.
    Bound: the second order loses the directions the inverse clamps as the first order does,
    and adds the path's acceleration and the rates' damping; so its largest errors are at most
    the first order's on the same path (10% margin). Every command is finite, within the joint
    limits (speed, acceleration, jerk, position) and the tool speed limit."""
    q0 = np.radians([0.0, 120.0, -60.0, 0.0, 0.0, 0.0])
    out = {}
    for order in (1, 2):
        c = Controller("irb2000", method=method, clik_order=order, precision="float64")
        out[order] = run(c, q0, 8 * 140)
    qs, codes, status = out[2]
    assert set(codes.tolist()) == {controller.OK}
    assert np.all(status[:, 3].astype(int) & kernel.REGION_WRIST)  # in the wrist region
    within_joint_limits("irb2000", qs, 1 / 140)
    assert status[:, 2].max() <= kernel.defaults("irb2000").tool_speed_max * (1 + 1e-9)
    first = out[1][2]
    assert status[:, 0].max() <= 1.1 * first[:, 0].max() + 1e-6
    assert status[:, 1].max() <= 1.1 * first[:, 1].max() + 1e-6
    if method == "lsvd":
        assert status[:, 0].max() < 0.0125 and status[:, 1].max() < 0.12  # observed 0.0104, 0.109


def line_targets(scenario: compare.Scenario):
    """compare.py's line from rest as streamed targets: p0 + v (1 - cos wt) / w, its velocity."""
    q0 = np.radians(scenario.q0_deg)
    T0 = kernel.forward(scenario.robot, q0)
    v, w = np.array(scenario.velocity), scenario.omega

    def at(k: int):
        t = k / 140.0
        p = T0[:3, 3] + v * (1 - math.cos(w * t)) / w
        return p, T0[:3, :3], np.r_[v * math.sin(w * t), 0.0, 0.0, 0.0]

    return q0, at


@pytest.mark.parametrize("method", [m for m in kernel.METHODS if m != "servo"])
def test_a_streamed_line_through_the_puma560s_wrist_singularity(method):
    """compare.py's puma560-wrist line (through a q5 = 0 pose), streamed: the feed-forward
    acceleration from the targets' differences. Bound: the error stays below the distance the
    target moves in one sample at the line's top speed, |v| dt (observed some 2e-5 m and rad
    with the local inverse, |v| dt = 0.56 mm). (servo halts in the region and the target runs
    away from it, as in the first order: compare.py's rows show it.)"""
    scenario = {s.name: s for s in compare.scenarios()}["puma560-wrist"]
    q0, targets = line_targets(scenario)
    c = Controller("puma560", scenario="stream", method=method, clik_order=2, precision="float64")
    qs, codes, status = run(c, q0, int(scenario.duration * 140), targets)
    assert set(codes.tolist()) == {controller.OK}
    bound = np.linalg.norm(scenario.velocity) / 140.0
    assert status[:, 0].max() < bound and status[:, 1].max() < bound
    within_joint_limits("puma560", qs, 1 / 140)
    # the line passes through the singular pose itself: q5 changes sign
    q5 = qs[:, 4]
    assert q5.min() < 0.0 < q5.max()


def test_the_first_order_is_the_default_and_unchanged_by_the_order_field():
    """clik_order 1 given is the default: bit for bit the same commands on the paper's path."""
    q0 = np.radians([0.0, 120.0, -60.0, 0.0, 0.0, 0.0])
    a = run(Controller("irb2000"), q0, 300)[0]
    b = run(Controller("irb2000", clik_order=1), q0, 300)[0]
    assert np.array_equal(a, b)
    assert not np.array_equal(a, run(Controller("irb2000", clik_order=2), q0, 300)[0])


@pytest.mark.parametrize(
    ("settings", "what"),
    [
        ({"clik_order": 3}, "above"),
        ({"clik_order": 2, "kd": 281.0}, "above"),  # kd dt < 2
        ({"clik_order": 2, "kp": 4 * 140.0**2}, "above"),  # kp dt^2 < 4 - 2 kd dt
        ({"clik_order": 2, "kp": 0.0}, "below"),
        ({"clik_order": 2, "kd": -1.0}, "below"),
    ],
)
def test_unstable_or_unknown_settings_are_refused(settings, what):
    with pytest.raises(ValueError, match=what):
        Controller("irb2000", precision="float64", **settings)


def test_the_eds_gets_the_gains_ranges_and_the_orders():
    entries = {(e.index, e.sub): e for e in eds.entries()}
    order, kp, kd = (entries[(0x2100, s)] for s in (19, 20, 21))
    assert (order.low, order.high) == (1, 2)
    assert eds.real_range(kp) == (0.0, 1e8) and eds.real_range(kd) == (0.0, 1e5)
    text = protocol_eds_text()
    assert "[2100sub13]" in text and "CLIK order" in text and "K_P (1/s2)" in text


def protocol_eds_text() -> str:
    from lsvd import protocol

    return Path(protocol.eds_path()).read_text()


def sim_summary(root: Path, *args: str) -> dict:
    import json

    r = subprocess.run(
        [str(root / "build/lsvd-sim"), "--quiet", *args], capture_output=True, text=True
    )
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_lsvd_sim_runs_the_second_order_and_refuses_unstable_gains(root):
    first = sim_summary(root, "--duration", "8")
    second = sim_summary(root, "--duration", "8", "--clik", "2")
    assert (first["clik_order"], second["clik_order"]) == (1, 2)
    assert second["exit_reason"] == "completed"
    assert second["pos_err_max"] <= 1.1 * first["pos_err_max"]
    r = subprocess.run(
        [str(root / "build/lsvd-sim"), "--clik", "2", "--kd", "400"], capture_output=True, text=True
    )
    assert r.returncode == 2 and "--kd 400 is outside the controller's range (0, 280]" in r.stderr


def test_the_order_and_gains_are_settings_stored_and_restored(tmp_path):
    """0x2100:19..21 by SDO (canopen's master), stored, the simulator killed and restarted:
    the node has them; an unstable K_D is refused with the abort "value too high"."""
    import signal

    import canopen
    from test_canopen_nvm import Master, start

    path = tmp_path / "node1.nvm"
    with start(path) as sim:
        m = Master(sim)
        m.node.sdo[0x2100][19].raw = 2
        m.node.sdo[0x2100][20].raw = 300.0
        m.node.sdo[0x2100][21].raw = 30.0
        with pytest.raises(canopen.SdoAbortedError) as refused:
            m.node.sdo[0x2100][21].raw = 300.0
        assert refused.value.code == 0x06090031
        m.node.store()
        m.close()
        sim.stop(signal.SIGKILL)
    with start(path) as sim:
        m = Master(sim)
        assert m.node.sdo[0x2100][19].raw == 2
        assert m.node.sdo[0x2100][20].raw == struct.unpack("<f", struct.pack("<f", 300.0))[0]
        assert m.node.sdo[0x2100][21].raw == 30.0
        m.close()
        sim.stop()


def test_the_servo_methods_halt_stops_the_second_order_too():
    """Servo's singularity scale multiplies the rates kept as well as the change: where it halts
    on the puma560-wrist line the arm stops as in the first order (the target then runs away
    from it and is refused), within the joint limits, instead of coasting at its last rates."""
    scenario = {s.name: s for s in compare.scenarios()}["puma560-wrist"]
    q0, targets = line_targets(scenario)
    seen = {}
    for order in (1, 2):
        c = Controller("puma560", scenario="stream", method="servo", clik_order=order)
        qs, codes, _ = run(c, q0, int(scenario.duration * 140), targets)
        within_joint_limits("puma560", qs, 1 / 140, tol=1e-3)
        seen[order] = set(codes.tolist())
        assert c.at_rest
    assert seen[2] == seen[1] and controller.ERR_TARGET_JUMP in seen[2]


@pytest.mark.parametrize("source", ["path", "stream"])
def test_the_path_is_tracked_to_the_half_sample_lag_of_its_feed_forward(source):
    """The paper's path from a regular pose (outside the regions, no limit acting after the
    start), from the path source (xddot_d in closed form) and streamed (xddot_d from the
    targets' velocities). After the start's transient the error is the sampling's own: the
    rates hold over a sample what J qdot measured at its start, half a sample behind the desired
    velocity, so K_P e balances K_D |xddot_d| dt / 2: |e| <= (K_D / K_P) |xdot_p| omega dt / 2
    (the first order's is |xdot_p| omega dt / (2 K)). Without the acceleration feed-forward it
    would be |xddot_d| / K_P, some eight times more (2 / (K_D dt))."""
    q0 = np.array([0.1, 1.9, -1.2, 0.2, 0.5, 0.1])
    T0 = kernel.forward("irb2000", q0)
    v, w, dt = np.array([0.05, 0.2, 0.2]), math.pi / 2, 1 / 140
    d = kernel.defaults("irb2000")

    def targets(k: int):
        t = k * dt
        return T0[:3, 3] + v * math.sin(w * t) / w, T0[:3, :3], np.r_[v * math.cos(w * t), 0, 0, 0]

    scenario = "paper" if source == "path" else "stream"
    c = Controller("irb2000", scenario=scenario, clik_order=2, precision="float64")
    qs, codes, status = run(c, q0, 8 * 140, targets if source == "stream" else None)
    assert set(codes.tolist()) == {controller.OK}
    assert np.all(status[:, 3] == 0)
    bound = d.kd / d.kp * np.linalg.norm(v) * w * dt / 2
    assert status[140:, 0].max() <= 1.05 * bound  # observed 1.604e-4, the bound 1.611e-4
    assert bound < np.linalg.norm(v) * w / d.kp / 7
    within_joint_limits("irb2000", qs, dt)
