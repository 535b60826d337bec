"""lsvd-sim's contact and force sensor (sim/contact.h, sim/ftsensor.h), run as a process on the
paper's robot: the log's contact force at every cycle against the force law computed here in
numpy from the logged joints (the tool point by kernel.forward, its velocity by the difference
of two samples), the sensor's reading against the wrench turned into the tool frame here, the
noise's statistics, the saturation, each fault, and the options' refusals."""

from __future__ import annotations

import csv
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest
from lsvd import kernel
from simrun import log_rows, sim

ROBOT = "irb2000"
RATE = 140.0  # irb2000's default rate, Hz
G = 9.81  # m/s^2 along the world's -z (ftsensor.h)
READING = ["fx", "fy", "fz", "tx", "ty", "tz"]
CONTACT = ["cfx", "cfy", "cfz"]
TIMING = {"exec_ns", "exec_cycles"}
Q0 = "10,100,-70,20,40,0"  # away from the singular regions: the tool follows a line smoothly
HOLD = ["--scenario", "line", "--path-velocity", "0,0,0"]  # the robot holds its start
QUIET = ["--ft-noise", "0,0", "--ft-bias", "0,0,0,0,0,0"]  # an ideal sensor
Array = npt.NDArray[np.float64]


@dataclass
class Obj:
    """A contact object as the test sees it: a plane (point, unit normal) or a box (lo, hi)."""

    k: float
    c: float
    mu: float
    vs: float = 1e-3
    point: Array | None = None
    normal: Array | None = None
    lo: Array | None = None
    hi: Array | None = None

    def depth(self, p: Array) -> tuple[float, Array]:
        """The penetration of p and the outward normal."""
        if self.point is not None and self.normal is not None:
            return float((self.point - p) @ self.normal), self.normal
        assert self.lo is not None and self.hi is not None
        faces = [(p[i] - self.lo[i], -np.eye(3)[i]) for i in range(3)]
        faces += [(self.hi[i] - p[i], np.eye(3)[i]) for i in range(3)]
        inside = all(d > 0 for d, _ in faces)
        d, n = min(faces, key=lambda f: f[0])  # the nearest face
        return (d if inside else -1.0), n


def force_law(objects: Sequence[Obj], p: Array, v: Array) -> tuple[Array, float]:
    """The contact force on a tool point p moving at v, and the deepest penetration."""
    total = np.zeros(3)
    deepest = 0.0
    for o in objects:
        d, n = o.depth(p)
        if d <= 0:
            continue
        deepest = max(deepest, d)
        normal = max(0.0, o.k * d + o.c * float(-(v @ n)))
        vt = v - (v @ n) * n
        total += normal * n - o.mu * normal * vt / max(float(np.linalg.norm(vt)), o.vs)
    return total, deepest


def run(tmp_path: Path, *args: str, name: str = "run") -> tuple[dict, list[dict[str, float]]]:
    log = tmp_path / f"{name}.csv"
    robot = [] if "--robot-file" in args else ["--robot", ROBOT]
    r = sim(*robot, "--quiet", "--log", str(log), *args)
    assert r.code == 0, r.stderr
    return r.summary, log_rows(log)


def column(rows: list[dict[str, float]], *names: str) -> Array:
    return np.array([[row[n] for n in names] for row in rows])


def poses(rows: list[dict[str, float]]) -> Array:
    """The tool's poses (N, 4, 4) in the world at the logged joints."""
    return kernel.forward(ROBOT, column(rows, *[f"q{i}" for i in range(1, 7)]))


def velocities(p: Array) -> Array:
    """The tool point's velocity from the previous sample (0 at the first), as the plant's."""
    v = np.zeros_like(p)
    v[1:] = (p[1:] - p[:-1]) * RATE
    return v


def start_point(q0_deg: str | None = None) -> Array:
    """The tool point at the start: the preset's home, or q0_deg as --q0-deg takes it."""
    q = kernel.home(ROBOT) if q0_deg is None else np.radians([float(x) for x in q0_deg.split(",")])
    return kernel.forward(ROBOT, q)[:3, 3]


def assert_force_law(rows: list[dict[str, float]], objects: Sequence[Obj]) -> None:
    """Every cycle's contact force and depth in the log are the force law's. The tolerances: a
    micrometre of position (the float geometry the simulator's robot has against the double
    one here), and a few micrometres per second of the sliding velocity, which the float joint
    commands make jitter by about 1e-5 m/s and which the friction below the slip speed feels
    (mu N 5e-3 at v_s = 1 mm/s)."""
    p = poses(rows)[:, :3, 3]
    v = velocities(p)
    k_max, mu_max = max(o.k for o in objects), max(o.mu for o in objects)
    for k, row in enumerate(rows):
        want, deepest = force_law(objects, p[k], v[k])
        atol = k_max * 1e-6 + mu_max * 5e-3 * float(np.linalg.norm(want))
        np.testing.assert_allclose(column([row], *CONTACT)[0], want, atol=atol, rtol=1e-4)
        assert row["depth"] == pytest.approx(deepest, abs=1e-6)


def contact_damping(k: float) -> float:
    return 2.0 * np.sqrt(k * 1.0)  # contact.h: critical for 1 kg


def test_a_still_tool_below_a_plane_is_pushed_by_k_times_the_depth(tmp_path):
    z = start_point()[2] + 0.002
    summary, rows = run(
        tmp_path, *HOLD, "--duration", "0.5", "--contact", f"plane:z={z},k=20000,mu=0"
    )
    p = poses(rows)[:, :3, 3]
    assert np.abs(p - p[0]).max() < 1e-5  # the robot holds
    np.testing.assert_allclose(column(rows, "cfz")[:, 0], 20000 * (z - p[:, 2]), atol=0.02)
    assert np.abs(column(rows, "cfx", "cfy")).max() == 0.0  # no friction asked for
    assert summary["contact_cycles"] == len(rows)
    assert summary["contact_force_max"] == pytest.approx(column(rows, *CONTACT).max(), rel=1e-6)


def test_pressing_in_is_damped_and_pulling_out_never_pulls(tmp_path):
    p0 = start_point(Q0)
    z = p0[2] - 0.01  # the tool goes 3.2 cm down and back: 2.2 cm into the plane
    obj = Obj(k=5e4, c=5000.0, mu=0.3, point=np.array([0.0, 0.0, z]), normal=np.eye(3)[2])
    down = [
        "--q0-deg",
        Q0,
        "--scenario",
        "line",
        "--path-velocity",
        "0,0,-0.05",
        "--duration",
        "2.2",
    ]
    # a sensor whose range holds the 1.1 kN push (at the default 500 N it saturates, a sensor
    # fault that stops the arm before it leaves)
    wide = ["--ft-range", "1e4,1e3"]
    summary, rows = run(tmp_path, *down, *wide, "--contact", f"plane:z={z},c=5000")
    assert_force_law(rows, [obj])
    p = poses(rows)[:, :3, 3]
    vz = velocities(p)[:, 2]
    cfz, depth = column(rows, "cfz")[:, 0], column(rows, "depth")[:, 0]
    inside = depth > 0
    pressing, leaving = inside & (vz < -1e-3), inside & (vz > 1e-3)
    assert pressing.sum() > 10 and leaving.sum() > 10
    assert np.all(cfz[pressing] > 5e4 * depth[pressing])  # damping adds while pressing in
    assert np.all(cfz[leaving] < 5e4 * depth[leaving])  # and takes off while leaving
    assert np.all(cfz >= 0)
    released = inside & (cfz == 0)  # separating faster than k d / c: no pull, no force
    assert released.sum() >= 1
    assert summary["contact_depth_max"] == pytest.approx(depth.max(), rel=1e-8)  # 9 digits
    assert summary["contact_cycles"] == int(inside.sum())


def test_friction_opposes_sliding_and_is_bounded_by_mu_n(tmp_path):
    p0 = start_point(Q0)
    z = p0[2] + 0.001
    obj = Obj(k=5e4, c=contact_damping(5e4), mu=0.4, point=np.array([0, 0, z]), normal=np.eye(3)[2])
    slide = [
        "--q0-deg",
        Q0,
        "--scenario",
        "line",
        "--path-velocity",
        "0.02,0.01,0",
        "--duration",
        "2.5",
    ]
    _, rows = run(tmp_path, *slide, "--contact", f"plane:z={z},mu=0.4")
    assert_force_law(rows, [obj])
    p = poses(rows)[:, :3, 3]
    v = velocities(p)
    cf = column(rows, *CONTACT)
    normal, tangential = cf[:, 2], cf[:, :2]
    vt = v[:, :2]
    speed = np.linalg.norm(vt, axis=1)
    assert np.all(np.einsum("ij,ij->i", tangential, vt) <= 1e-9)  # opposes the sliding
    magnitude = np.linalg.norm(tangential, axis=1)
    assert np.all(magnitude <= 0.4 * normal * (1 + 1e-9))
    sliding = speed > 2e-3
    assert sliding.sum() > 100
    np.testing.assert_allclose(magnitude[sliding], 0.4 * normal[sliding], rtol=1e-6)
    slow = (speed > 0) & (speed < 0.7e-3)  # viscous below the slip speed (at the turn, t = 1 s)
    assert slow.sum() >= 2
    np.testing.assert_allclose(magnitude[slow], 0.4 * normal[slow] * speed[slow] / 1e-3, rtol=1e-3)


def test_a_tilted_plane_and_a_box_follow_the_same_law(tmp_path):
    p0 = start_point(Q0)
    n = np.array([0.3, -0.4, 0.5])
    plane = Obj(k=3e4, c=100.0, mu=0.2, point=p0 + 0.003 * n / np.linalg.norm(n))
    plane.normal = n / np.linalg.norm(n)
    box = Obj(
        k=1e4,
        c=50.0,
        mu=0.1,
        lo=p0 + np.array([-0.1, -0.05, -0.2]),
        hi=p0 + np.array([0.004, 0.3, 0.3]),
    )
    pp = ",".join(f"{x:.17g}" for x in plane.point)
    texts = [
        f"plane:p={pp},n=0.3,-0.4,0.5,k=3e4,c=100,mu=0.2",
        "box:min={},max={},k=1e4,c=50,mu=0.1".format(
            ",".join(f"{x:.17g}" for x in box.lo), ",".join(f"{x:.17g}" for x in box.hi)
        ),
    ]
    line = [
        "--q0-deg",
        Q0,
        "--scenario",
        "line",
        "--path-velocity",
        "-0.01,0.02,-0.01",
        "--duration",
        "2",
    ]
    summary, rows = run(tmp_path, *line, "--contact", texts[0], "--contact", texts[1])
    assert_force_law(rows, [plane, box])
    p = poses(rows)[:, :3, 3]
    inside = np.array([[o.depth(pk)[0] > 0 for o in (plane, box)] for pk in p])
    assert inside.all(axis=1).sum() > 100  # the forces of both objects add
    assert summary["contact_force_max"] == pytest.approx(
        np.linalg.norm(column(rows, *CONTACT), axis=1).max(), rel=1e-6
    )


def test_contact_z_is_still_the_pure_spring(tmp_path):
    z = start_point(Q0)[2] + 0.003
    slide = [
        "--q0-deg",
        Q0,
        "--scenario",
        "line",
        "--path-velocity",
        "0.1,0,-0.05",
        "--duration",
        "1",
    ]
    _, rows = run(tmp_path, *slide, "--contact-z", str(z), "--contact-k", "20000")
    assert_force_law(
        rows, [Obj(k=2e4, c=0.0, mu=0.0, point=np.array([0, 0, z]), normal=np.eye(3)[2])]
    )
    assert np.abs(column(rows, "cfx", "cfy")).max() == 0.0


def expected_reading(
    R: Array, F: Array, *, mass: float, com: Array, tool: Array, bias: Array
) -> Array:
    """The sensor's wrench: the contact at the tool point and the tool's weight turned into the
    tool frame R (world <- sensor), plus the bias."""
    f_c, f_g = R.T @ F, R.T @ np.array([0.0, 0.0, -G * mass])
    return np.concatenate([f_c + f_g, np.cross(tool, f_c) + np.cross(com, f_g)]) + bias


@pytest.mark.parametrize("seed", range(6))
def test_the_reading_is_the_contact_wrench_in_the_tool_frame(tmp_path, seed):
    rng = np.random.default_rng(seed)
    lim = kernel.limits(ROBOT)
    mid, half = (lim["q_max"] + lim["q_min"]) / 2, (lim["q_max"] - lim["q_min"]) / 2
    q = mid + rng.uniform(-0.8, 0.8, 6) * half
    T = kernel.forward(ROBOT, q)
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    point = T[:3, 3] + 0.002 * n
    mass, com, tool = rng.uniform(0.2, 3), rng.uniform(-0.1, 0.1, 3), rng.uniform(-0.2, 0.2, 3)
    bias = rng.uniform(-2, 2, 6)
    fmt = lambda a: ",".join(f"{x:.17g}" for x in a)  # noqa: E731
    _, rows = run(
        tmp_path,
        *HOLD,
        *("--q0-deg", fmt(np.degrees(q)), "--duration", "0.05"),
        *("--contact", f"plane:p={fmt(point)},n={fmt(n)}"),
        *("--ft-noise", "0,0", "--ft-range", "1e5,1e4", "--tool-mass", f"{mass:.17g}"),
        *("--tool-com", fmt(com), "--ft-tool-point", fmt(tool), "--ft-bias", fmt(bias)),
    )
    Rs = poses(rows)[:, :3, :3]
    cf = column(rows, *CONTACT)
    assert np.linalg.norm(cf[0]) > 50  # pressed: k d = 100 N along n
    for k, row in enumerate(rows):
        want = expected_reading(Rs[k], cf[k], mass=mass, com=com, tool=tool, bias=bias)
        np.testing.assert_allclose(column([row], *READING)[0], want, rtol=1e-5, atol=1e-4)


def help_default(option: str) -> Array:
    """The default --help states for an option (the numbers in its parentheses)."""
    text = " ".join(sim("--help").stdout.split())
    m = re.search(re.escape(option) + r" \S+ [^(]*\(([-0-9.e,]+)\)", text)
    assert m, option
    return np.array([float(x) for x in m.group(1).split(",")])


def test_at_rest_the_reading_is_the_weight_plus_the_bias_to_the_noise(tmp_path):
    """No contact, the robot still, the stated defaults: the mean reading less the tool's weight
    is the bias, and the spread is the noise's sigma."""
    summary, rows = run(tmp_path, *HOLD, "--duration", "20")
    assert summary["contact_cycles"] == 0 and summary["contact_force_max"] == 0
    mass, com = help_default("--tool-mass")[0], help_default("--tool-com")
    bias, (sf, st) = help_default("--ft-bias"), help_default("--ft-noise")
    R = poses(rows)[:, :3, :3]
    weight = np.array(
        [
            expected_reading(
                Ri, np.zeros(3), mass=mass, com=com, tool=np.zeros(3), bias=np.zeros(6)
            )
            for Ri in R
        ]
    )
    residual = column(rows, *READING) - weight
    n = len(rows)
    assert n == 2800
    sigma = np.array([sf] * 3 + [st] * 3)
    assert np.all(np.abs(residual.mean(axis=0) - bias) < 5 * sigma / np.sqrt(n))
    np.testing.assert_allclose(residual.std(axis=0, ddof=1), sigma, rtol=0.1)
    corr = np.corrcoef(residual.T)
    assert np.abs(corr - np.eye(6)).max() < 0.1  # independent channels
    lag = [np.corrcoef(residual[1:, i], residual[:-1, i])[0, 1] for i in range(6)]
    assert np.abs(lag).max() < 0.1  # and independent samples


WALL = [[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]]  # not symmetric: M, not M^T


@pytest.mark.parametrize("mount", ["ceiling", "wall"])
def test_a_mount_turns_the_weight_and_places_the_contact(tmp_path, mount):
    """The weight is along the world's -z and the objects are in the world: a mounted arm in the
    pose of the upright one has its tool turned and moved by the mount M, t, and its sensor
    reads the weight and the contact turned accordingly."""
    from test_robotfile_sim import CEILING, robot_doc, write

    M = np.array(CEILING if mount == "ceiling" else WALL)
    t = np.array([0.3, -0.2, 2.5])
    doc = robot_doc(ROBOT)
    doc["mount"] = {"rotation": M.tolist(), "position": t.tolist()}
    path = write(tmp_path / f"{mount}.json", doc)
    q0 = ["--q0-deg", Q0, "--duration", "0.1", *HOLD, *QUIET]
    _, upright = run(tmp_path, *q0, name="upright")
    T0 = poses(upright)[0]  # the preset: its base frame is its world
    R, p = M @ T0[:3, :3], M @ T0[:3, 3] + t
    plane = f"plane:z={p[2] + 0.002:.17g},mu=0"
    _, rows = run(tmp_path, "--robot-file", str(path), *q0, "--contact", plane)
    cf = column(rows, *CONTACT)[0]
    assert rows[0]["depth"] == pytest.approx(0.002, abs=1e-6)
    np.testing.assert_allclose(cf, [0, 0, 5e4 * rows[0]["depth"]], atol=1e-6)
    still = {"mass": 1.0, "com": np.array([0, 0, -0.05]), "tool": np.zeros(3)}
    want = expected_reading(R, cf, **still, bias=np.zeros(6))
    np.testing.assert_allclose(column(rows, *READING)[0], want, atol=1e-4)
    up = expected_reading(T0[:3, :3], np.zeros(3), **still, bias=np.zeros(6))
    np.testing.assert_allclose(column(upright, *READING)[0], up, atol=1e-4)
    turned = expected_reading(R, np.zeros(3), **still, bias=np.zeros(6))
    assert np.abs(turned - up).max() > 1.0  # the mount did turn the weight


def log_text(path: Path) -> list[list[str]]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    keep = [k for k, name in enumerate(rows[0]) if name not in TIMING]
    return [[row[k] for k in keep] for row in rows]


def test_one_seed_repeats_a_run_to_the_last_digit(tmp_path):
    args = ["--duration", "1", "--contact", "plane:z=2.35"]
    a, b, c = (tmp_path / f"{n}.csv" for n in "abc")
    for path, seed in ((a, "7"), (b, "7"), (c, "8")):
        assert sim("--quiet", "--log", str(path), "--ft-seed", seed, *args).code == 0
    assert log_text(a) == log_text(b)
    ra, rc = log_rows(a), log_rows(c)
    assert column(ra, "fx")[:, 0].tolist() != column(rc, "fx")[:, 0].tolist()
    assert column(ra, *CONTACT).tolist() == column(rc, *CONTACT).tolist()  # the noise alone


def test_a_reading_beyond_the_range_clips(tmp_path):
    z = start_point()[2] + 0.02  # k d = 1000 N up
    # a sensor 0.1 m behind the tool point, so that the push has a moment about it
    args = [*HOLD, *QUIET, "--duration", "0.1", "--contact", f"plane:z={z}"]
    args += ["--ft-tool-point", "0,0,0.1"]
    _, wide = run(tmp_path, *args, "--ft-range", "1e5,1e4", name="wide")
    _, clipped = run(tmp_path, *args, "--ft-range", "300,5", name="clipped")
    true = column(wide, *READING)
    assert np.abs(true[:, :3]).max() > 300 and np.abs(true[:, 3:]).max() > 5
    limit = np.array([300.0] * 3 + [5.0] * 3)
    np.testing.assert_allclose(column(clipped, *READING), np.clip(true, -limit, limit), rtol=1e-6)
    _, default = run(tmp_path, *args, name="default")
    stated = help_default("--ft-range")
    assert np.abs(column(default, *READING)).max(axis=0).tolist() == pytest.approx(
        np.minimum(np.abs(true).max(axis=0), np.repeat(stated, 3))
    )


@pytest.mark.parametrize("kind", ["nan", "saturate", "freeze", "step"])
def test_each_fault_acts_from_its_time(tmp_path, kind):
    at = 0.5
    args = [*HOLD, "--duration", "1", "--ft-range", "2000,20"]
    summary, faulty = run(tmp_path, *args, "--ft-fault", f"{kind}@{at}", name="faulty")
    _, healthy = run(tmp_path, *args, name="healthy")
    assert summary["cycles"] == 140  # the run goes on (what the firmware does is its own)
    t = column(faulty, "t")[:, 0]
    after = t >= at - 1e-12
    first = int(np.argmax(after))
    assert t[first] == pytest.approx(at, abs=1 / RATE) and t[first] >= at
    bad, good = column(faulty, *READING), column(healthy, *READING)
    assert bad[~after].tolist() == good[~after].tolist()  # before it, the healthy sensor
    if kind == "nan":
        assert np.isnan(bad[after]).all()
    elif kind == "saturate":
        limit = np.array([2000.0] * 3 + [20.0] * 3)
        assert np.array_equal(np.abs(bad[after]), np.broadcast_to(limit, bad[after].shape))
        assert np.array_equal(np.sign(bad[after]), np.where(good[after] < 0, -1.0, 1.0))
    elif kind == "freeze":
        assert (bad[after] == good[first]).all()
        assert np.ptp(good[after], axis=0).min() > 0  # the healthy one varies (its noise)
    else:
        np.testing.assert_allclose(bad[after][:, 2] - good[after][:, 2], 1000.0, atol=1e-3)
        assert np.array_equal(np.delete(bad[after], 2, axis=1), np.delete(good[after], 2, axis=1))


def test_a_step_beyond_the_range_reads_the_range(tmp_path):
    _, rows = run(tmp_path, *HOLD, "--duration", "0.2", "--ft-fault", "step@0")
    assert (column(rows, "fz")[:, 0] == 500.0).all()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--contact", "plane:z=abc"], "--contact plane:z=abc: z needs 1 finite number"),
        (["--contact", "plane:"], "a plane needs z=Z, or p=X,Y,Z and n=NX,NY,NZ"),
        (["--contact", "plane:z=1,p=0,0,0,n=0,0,1"], "a plane needs z=Z, or p="),
        (["--contact", "plane:p=0,0,1"], "a plane needs z=Z, or p="),
        (["--contact", "plane:p=0,0,1,n=0,0,0"], "the normal n must have a finite length"),
        (["--contact", "plane:z=1,k=-1"], "k -1 must be in [0, 1e+09]"),
        (["--contact", "plane:z=1,mu=11"], "mu 11 must be in [0, 10]"),
        (["--contact", "plane:z=1,vs=0"], "vs 0 must be in (0, 1]"),
        (["--contact", "plane:z=1,c=1e8"], "c 1e+08 must be in [0, 1e+07]"),
        (["--contact", "plane:z=1,z=2"], "z given twice"),
        (["--contact", "plane:z=1,"], "a comma at the end"),
        (["--contact", "plane:z=1,q=2"], "unknown key at 'q=2'"),
        (["--contact", "plane:z=1e4"], "z 10000 must be in [-1000, 1000]"),
        (["--contact", "box:min=0,0,0"], "a box needs min=X,Y,Z and max=X,Y,Z"),
        (["--contact", "box:min=0,0,0,max=1,0,1"], "min must be below max on every axis (axis y"),
        (["--contact", "box:min=0,0,max=1,1,1"], "min needs 3 finite numbers, comma-separated"),
        (["--contact", "sphere:r=1"], "an object is plane:... or box:..."),
        (["--contact", "plane:z=nan"], "z needs 1 finite number"),
        ([a for _ in range(9) for a in ("--contact", "plane:z=0")], "given more than 8 times"),
        (
            ["--contact-z", "0", *[a for _ in range(8) for a in ("--contact", "plane:z=0")]],
            "at most 8 objects",
        ),
        (
            ["--ft-noise", "-1,0"],
            "--ft-noise -1,0: needs 2 comma-separated finite numbers, each in [0, 1e+06]",
        ),
        (["--ft-noise", "1"], "--ft-noise 1: needs 2"),
        (["--ft-bias", "1,2,3"], "--ft-bias 1,2,3: needs 6"),
        (
            ["--ft-range", "0,1"],
            "--ft-range 0,1: needs 2 comma-separated finite numbers, each in (0,",
        ),
        (["--tool-com", "1,2"], "--tool-com 1,2: needs 3"),
        (["--tool-com", "0,0,11"], "each in [-10, 10]"),
        (["--ft-tool-point", "a,b,c"], "--ft-tool-point a,b,c: needs 3"),
        (["--tool-mass", "-1"], "--tool-mass -1: must be in [0, 1000]"),
        (["--ft-seed", "-1"], "--ft-seed -1: must be in [0, 9.0072e+15]"),
        (["--ft-seed", "1.5"], "--ft-seed 1.5: not a whole number"),
        (
            ["--ft-fault", "melt@1"],
            "--ft-fault melt@1: needs KIND@T, KIND nan, saturate, freeze or step",
        ),
        (["--ft-fault", "nan"], "needs KIND@T"),
        (["--ft-fault", "nan@-1"], "the time T after '@' must be a finite number of seconds >= 0"),
        (["--ft-fault", "freeze@"], "the time T after '@'"),
        (["--ft-fault", "step@1s"], "the time T after '@'"),
    ],
)
def test_bad_contact_and_sensor_options_are_refused(args, message):
    r = sim(*args)
    assert r.code == 2, r.stderr
    assert message in r.stderr, r.stderr
    assert "(try lsvd-sim --help)" in r.stderr
    assert r.stdout == ""  # nothing run, no summary


def test_the_contact_plot_draws_a_runs_log(tmp_path):
    pytest.importorskip("matplotlib", reason="the plot needs matplotlib (the tools extra)")
    from lsvd.tools.plot import plot_contact, read_log

    log = tmp_path / "press.csv"
    down = ["--scenario", "line", "--path-velocity", "0,0,-0.05", "--duration", "2"]
    assert sim("--quiet", "--log", str(log), *down, "--contact", "plane:z=2.3").code == 0
    png = plot_contact(read_log(log), tmp_path / "plots" / "press.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(KeyError):
        plot_contact({"t": np.zeros(2)}, tmp_path / "missing.png")
