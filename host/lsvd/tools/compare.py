"""``lsvd-compare`` (``make compare``): every method of the controller through the shoulder,
elbow and wrist singularities of the same arms on the same paths, side by side.

Each scenario is one ``lsvd-sim`` run per row of METHODS (fast clock, the same controller, gain,
limits and plant; only ``--method`` and that method's own settings differ: KDL's WDLS schedule,
singular-value filtering, Servo with its defaults and with thresholds tuned per arm by
servo_thresholds), logged per cycle. The scenarios are lines at constant
orientation started at rest, ``p(t) = p0 + v (1 - cos(omega t)) / omega`` (out in 4 s, back in
4 s), whose start pose and velocity are computed here from the robot's own kinematics so that the
path meets the singularity it is named for (at t = 2 s and t = 6 s, at full speed):

- ``wrist``: the tool's line passes through a configuration with q5 = 0 at the start's
  orientation (found by Newton's method on the orientation with q5 held at 0);
- ``wrist-near``: the same line moved NEAR_M sideways, in the direction that changes q5 fastest,
  so that it misses the singular set and q4, q6 must turn fast past it;
- ``shoulder``: the wrist centre's line passes SHOULDER_M from the base axis (a skeleton), or,
  with a lateral offset d (the PUMA 560), is tangent to the cylinder of radius d about it;
- ``elbow``: the wrist centre runs radially out from the shoulder until 5 mm past the arm's
  reach (the target is briefly unreachable) and back;

plus the paper's Section 3 path (a shoulder- and wrist-singular start) and the Zebra-0's.
Every run's command line is in the JSON, so each can be repeated by hand.

Writes ``OUT/compare.json`` (every figure; the tuned thresholds and the half-widths of each
method's region about the wrist singularity, wrist_widths, with the rules that gave them),
``OUT/compare-SCENARIO.png`` (the position error over time, one line per row, the lsvd run's
singular regions shaded) and the two tables of docs/compare.md.
"""

from __future__ import annotations

import argparse
import csv
import functools
import json
import math
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from .. import kernel
from ..controller import LIMIT_TOOL_FIRST as TOOL_FIRST
from ..robot import Robot
from . import docblock, need_matplotlib

ArrayF = npt.NDArray[np.float64]

METHODS = (
    "lsvd",
    "lsvd-elbow-restricted",
    "dlsi",
    "pinv",
    "wdls",
    "wdls-kdl",
    "svf",
    "servo",
    "servo-tuned",
    "lsvd-clik2",
    "dlsi-clik2",
)
"""The rows of each scenario: a controller method (lsvd-sim --method), or one with settings of
its own (ROW_ARGS; servo-tuned: servo_thresholds per robot; the -clik2 rows: the second-order
CLIK of eq. (19) over that method's inverse, with its default gains)."""
# the firmware's defaults, every arm's alike (only the step and tool speed limits are a preset's)
FIRMWARE = kernel.defaults()
EPS = FIRMWARE.eps  # the controller's region bound, and DLSI's
KDL_EPS = FIRMWARE.eps  # wdls-kdl: ChainIkSolverVel_wdls's setEps, the region bound
KDL_LAMBDA = FIRMWARE.wdls_lambda  # ... and its setLambda, the controller's wdls damping
SVF_EPS = FIRMWARE.svf_eps  # svf: Chiaverini's bound on sigma_min
SVF_LAMBDA_MAX = FIRMWARE.svf_lambda_max  # ... and its largest damping
ROW_ARGS: dict[str, tuple[str, list[str]]] = {
    "wdls-kdl": ("wdls", ["--wdls-eps", f"{KDL_EPS:g}", "--wdls-lambda", f"{KDL_LAMBDA:g}"]),
    "svf": ("svf", ["--svf-eps", f"{SVF_EPS:g}", "--svf-lambda-max", f"{SVF_LAMBDA_MAX:g}"]),
    "servo-tuned": ("servo", []),  # + --servo-lower, --servo-hard-stop: servo_thresholds()
    "lsvd-clik2": ("lsvd", ["--clik", "2"]),
    "dlsi-clik2": ("dlsi", ["--clik", "2"]),
}
SECOND_ORDER = tuple(r for r in METHODS if r.endswith("-clik2"))
"""The second-order rows; each also fits eq. (21)'s decay (decay_fit)."""
DECAY_OFFSET_M = 0.002  # decay_fit's still target: this far from the tool, per axis of OFFSET_DIR
DECAY_OFFSET_RAD = 0.002  # and turned this much
DECAY_CYCLES = 70  # the cycles it follows (0.5 s: the error falls by about 1e-3)
DECAY_CANDIDATES = 8  # configurations of the run tried for a fit outside the regions
SERVO_SAMPLES = 10_000  # configurations per arm for the tuned thresholds
SERVO_SEED = 0
SERVO_PERCENTILES = (75.0, 95.0)  # lower, hard stop: percentiles of the condition number
WIDTH_SAMPLES = 200  # configurations per arm for the wrist half-widths
WIDTH_SEED = 1
WIDTH_STEP_DEG = 0.1  # the q5 grid of the half-widths, out to WIDTH_MAX_DEG
WIDTH_MAX_DEG = 90.0
RATE_HZ = FIRMWARE.rate_hz  # lsvd-sim runs the controller at its default rate
OMEGA = math.pi / 4.0  # from rest: out in 4 s, back in 4 s
REACHED_M = 0.005  # the run reached its end: the final position error below this
BEYOND_M = 0.005  # the elbow scenarios go this far past the reach
NEAR_M = 0.01  # the wrist-near scenarios miss the singular pose by this much
SHOULDER_M = 0.03  # the skeleton's shoulder line passes this far from the base axis
REACHED_DEG = 1.0  # ... and the final orientation error below this
DOCS = docblock.DOCS / "compare.md"


@dataclass
class Scenario:
    """One path on one robot: where it starts, how it moves, what it meets."""

    name: str
    robot: str
    singularity: str  # what the path meets, in words
    q0_deg: list[float]  # start (degrees; metres for a prismatic joint)
    velocity: list[float] | None  # the line's v, m/s (None: the named path)
    path: str = "line"  # "line", "paper" or "zebra"
    omega: float = OMEGA
    duration: float = 8.0

    def sim_args(self, row: str) -> list[str]:
        method, extra = ROW_ARGS.get(row, (row, []))
        if row == "servo-tuned":
            lower, hard = servo_thresholds(self.robot)
            extra = ["--servo-lower", f"{lower:g}", "--servo-hard-stop", f"{hard:g}"]
        robot = FILES.get(self.robot)
        args = ["--robot-file", str(robot.file)] if robot else ["--robot", self.robot]
        args += ["--method", method, "--duration", f"{self.duration:g}"]
        args += extra
        args += ["--q0-deg", ",".join(f"{v:.6f}" for v in self.q0_deg)]
        if self.path == "line":
            assert self.velocity is not None
            args += ["--scenario", "line", "--path-from-rest", "--path-omega", f"{self.omega:.9g}"]
            args += ["--path-velocity", ",".join(f"{v:.9g}" for v in self.velocity)]
        else:
            args += ["--scenario", self.path]
        return args


FILES: dict[str, Robot] = {}
"""The robot files of this run (lsvd-compare --robot-file), by their names: a scenario names its
robot, and ``model`` gives the kernel the robot itself."""


def model(robot: str) -> str | Robot:
    """The kernel's robot of a scenario's robot name: a robot file's, or the preset."""
    return FILES.get(robot, robot)


def is_scara(robot: str) -> bool:
    return bool(kernel.geometry(model(robot))["structure"] == "scara")


def _prismatic(robot: str) -> list[bool]:
    """Which joints are prismatic: their Jacobian columns have no angular part."""
    J = kernel.jacobian(model(robot), np.zeros(6))
    return [bool(np.allclose(J[3:, j], 0.0)) for j in range(6)]


def _to_rad(robot: str, q_deg: npt.ArrayLike) -> ArrayF:
    q = np.asarray(q_deg, dtype=np.float64).copy()
    for j, p in enumerate(_prismatic(robot)):
        if not p:
            q[j] = math.radians(q[j])
    return q


def _to_deg(robot: str, q: ArrayF) -> list[float]:
    return [float(v if p else math.degrees(v)) for v, p in zip(q, _prismatic(robot), strict=True)]


def wrist_centre(robot: str, q: ArrayF) -> ArrayF:
    """The point the wrist axes 4, 5, 6 meet: from the tool Jacobian's columns 4..6, which are
    z_i x (p - c) for the wrist centre c (a least-squares solve of [z_i]x (p - c) = J_i)."""
    J = kernel.jacobian(model(robot), q)
    p = kernel.forward(model(robot), q)[:3, 3]
    rows, rhs = [], []
    for i in (3, 4, 5):
        z = J[3:, i]
        rows.append(np.array([[0, -z[2], z[1]], [z[2], 0, -z[0]], [-z[1], z[0], 0]]))
        rhs.append(J[:3, i])
    r, *_ = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)
    return np.asarray(p - r)


def _axis_point(robot: str, q: ArrayF, i: int) -> tuple[ArrayF, ArrayF]:
    """A point on joint i's axis and its direction, from the Jacobian (revolute joints)."""
    J = kernel.jacobian(model(robot), q)
    p = kernel.forward(model(robot), q)[:3, 3]
    z = J[3:, i] / np.linalg.norm(J[3:, i])
    return p - np.cross(J[:3, i], z), z


def shoulder_point(robot: str, q: ArrayF) -> ArrayF:
    """Where the arm's reach is measured from: the meeting point of axes 1 and 2 (the closest
    point between them), or for the SCARA the point of axis 1 level with the wrist centre."""
    a1, z1 = _axis_point(robot, q, 0)
    if is_scara(robot):
        c = wrist_centre(robot, q)
        return np.asarray(a1 + z1 * float(np.dot(c - a1, z1)))
    a2, z2 = _axis_point(robot, q, 1)
    # closest points of the two lines a1 + s z1, a2 + t z2
    w = a1 - a2
    b = float(np.dot(z1, z2))
    d, e = float(np.dot(z1, w)), float(np.dot(z2, w))
    den = 1.0 - b * b
    s = (b * e - d) / den if den > 1e-12 else 0.0
    t = (e - b * d) / den if den > 1e-12 else e
    return np.asarray(0.5 * (a1 + s * z1 + a2 + t * z2))


def _orientation_error(R: ArrayF, Rd: ArrayF) -> ArrayF:
    return 0.5 * sum(np.cross(R[:, k], Rd[:, k]) for k in range(3))


def wrist_singular_point(robot: str, q0: ArrayF) -> ArrayF:
    """A configuration with q5 = 0 and the orientation of q0 (Newton on the orientation, q5
    held at 0, minimum-norm steps from q0)."""
    Rd = kernel.forward(model(robot), q0)[:3, :3]
    q = q0.copy()
    q[4] = 0.0
    cols = [0, 1, 2, 3, 5]
    for _ in range(50):
        e = _orientation_error(kernel.forward(model(robot), q)[:3, :3], Rd)
        if np.linalg.norm(e) < 1e-12:
            break
        Jw = kernel.jacobian(model(robot), q)[3:, cols]
        q[cols] += np.linalg.pinv(Jw) @ e
    return q


def _line(amplitude: ArrayF, omega: float = OMEGA) -> list[float]:
    """The line's v for a largest displacement `amplitude` (m, a 3-vector): from rest,
    |p - p0| <= 2 |v| / omega, and half of it is passed at t = pi / (2 omega), at full speed."""
    return [float(v) for v in amplitude * omega / 2.0]


def scenarios() -> list[Scenario]:
    """The scenarios of the comparison, computed from the robots' kinematics."""
    paper_q0 = [0.0, 120.0, -60.0, 0.0, 0.0, 0.0]
    start = "shoulder and wrist (singular start)"
    out = [
        Scenario("paper", "irb2000", start, paper_q0, None, path="paper"),
        Scenario("zebra", "zebra0", start, paper_q0, None, path="zebra"),
    ]
    # start poses (degrees), chosen so that each line is a few tens of centimetres long
    starts: dict[str, dict[str, list[float]]] = {
        "irb2000": {
            "wrist": [10, 100, -70, 20, 8, 0],
            "wrist-near": [10, 100, -70, 20, 8, 0],
            "shoulder": [0, 110, -32, 0, 45, 0],
        },
        "zebra0": {"elbow": [0, 100, -60, 0, 45, 0]},
        "puma560": {
            "wrist": [10, 40, -160, 20, 10, 0],
            "wrist-near": [10, 40, -160, 20, 10, 0],
            "shoulder": [0, 0, 30, 0, 45, 0],
            "elbow": [0, 30, -150, 0, 45, 0],
        },
        "scara": {"elbow": [0, 60, -0.1, 0, 30, 0]},
    }
    for robot, kinds in starts.items():
        for kind, start in kinds.items():
            q0 = _to_rad(robot, start)
            out.append(_design(robot, kind, q0))
    return out


FILE_KINDS = ("wrist", "wrist-near", "elbow")
"""The scenarios of a robot file's arm, designed from its home as the presets' are."""
FILE_Q5_DEG = 10.0
"""The wrist scenarios of a robot file's arm start from its home with q5 this far from 0, as the
presets' start 8 to 10 degrees from it: the line to the q5 = 0 pose stays a few tens of cm."""


def file_scenarios(path: Path) -> list[Scenario]:
    """The scenarios of the arm of a robot file (registered in FILES under its name), from its
    home (the file's, or lsvd.importer.default_home)."""
    from .. import importer, robotfile

    desc = robotfile.load(path)
    robot = Robot.of_description(desc, file=str(path))
    FILES[desc.name] = robot
    lower = np.array([j.lower for j in desc.joints])
    upper = np.array([j.upper for j in desc.joints])
    home = np.array(desc.home or importer.default_home(robot, lower, upper), dtype=np.float64)
    near = home.copy()
    near[4] = math.copysign(math.radians(FILE_Q5_DEG), home[4])
    return [_design(desc.name, k, near if k.startswith("wrist") else home) for k in FILE_KINDS]


def _design(robot: str, kind: str, q0: ArrayF) -> Scenario:
    c0 = wrist_centre(robot, q0)
    if kind in ("wrist", "wrist-near"):
        qs = wrist_singular_point(robot, q0)
        d = kernel.forward(model(robot), qs)[:3, 3] - kernel.forward(model(robot), q0)[:3, 3]
        what = "wrist (the line passes through a q5 = 0 pose)"
        if kind == "wrist-near":
            d = _miss_sideways(robot, q0, d)
            what = f"wrist (the line passes {NEAR_M * 1e3:.0f} mm beside a q5 = 0 pose)"
        # |displacement| reaches 2 d: the singular pose is passed at sin(w t) = 1/2, twice
        return Scenario(f"{robot}-{kind}", robot, what, _to_deg(robot, q0), _line(2 * d))
    if kind == "shoulder":
        a1, z1 = _axis_point(robot, q0, 0)
        radial = (c0 - a1) - z1 * float(np.dot(c0 - a1, z1))
        r0 = float(np.linalg.norm(radial))
        e_r = radial / r0
        e_t = np.cross(z1, e_r)
        offset = _lateral_offset(robot, q0)
        closest = SHOULDER_M if offset < 1e-6 else offset
        # the horizontal line from the wrist centre that passes `closest` from the axis: it
        # touches the circle of that radius at T = closest n, with n . e_r = closest / r0
        n = (closest / r0) * e_r + math.sqrt(1.0 - (closest / r0) ** 2) * e_t
        touch = closest * n - radial
        if offset < 1e-6:
            # inside the shoulder region (|alpha| < eps), slowly enough (out only, in 8 s) that
            # the swing of q1 past the axis stays within its speed limit
            what = f"shoulder (the wrist centre passes {closest * 1e3:.0f} mm from the base axis)"
            omega = OMEGA / 2.0
        else:
            what = f"shoulder (the wrist centre grazes the {offset * 1e3:.0f} mm offset cylinder)"
            omega = OMEGA
        return Scenario(
            f"{robot}-shoulder",
            robot,
            what,
            _to_deg(robot, q0),
            _line(2.0 * touch, omega),
            omega=omega,
        )
    s = shoulder_point(robot, q0)
    u = (c0 - s) / np.linalg.norm(c0 - s)
    reach = _reach(robot, q0, s)
    amp = reach - float(np.linalg.norm(c0 - s)) + BEYOND_M
    return Scenario(
        f"{robot}-elbow",
        robot,
        f"elbow (reach {reach:.3f} m, {BEYOND_M * 1e3:.0f} mm past it and back)",
        _to_deg(robot, q0),
        _line(u * amp),
    )


def _min_q5_along(robot: str, q0: ArrayF, d: ArrayF, steps: int = 200) -> float:
    """The smallest |q5| (rad) of the exact solution along p0 -> p0 + 2 d at q0's orientation,
    integrated with the pseudo-inverse in small steps with a position and orientation fix."""
    T0 = kernel.forward(model(robot), q0)
    q = q0.copy()
    least = abs(float(q[4]))
    for k in range(1, steps + 1):
        target = T0[:3, 3] + 2.0 * d * k / steps
        for _ in range(3):
            T = kernel.forward(model(robot), q)
            e = np.concatenate([target - T[:3, 3], _orientation_error(T[:3, :3], T0[:3, :3])])
            q = q + kernel.pinv_solve(model(robot), q, e)
        least = min(least, abs(float(q[4])))
    return least


def _miss_sideways(robot: str, q0: ArrayF, d: ArrayF) -> ArrayF:
    """d moved NEAR_M sideways, in the direction (of twelve across d) whose line keeps the exact
    solution farthest from q5 = 0: a line beside the singular pose that really misses the
    singular set (a curve of positions at a held orientation, which a sideways move along its
    tangent would still cross)."""
    e1 = np.cross(d, [0.0, 0.0, 1.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(d / np.linalg.norm(d), e1)
    best, best_d = -1.0, d
    for phi in np.linspace(0.0, math.pi, 12, endpoint=False):
        cand = d + NEAR_M * (math.cos(phi) * e1 + math.sin(phi) * e2)
        m = _min_q5_along(robot, q0, cand)
        if m > best:
            best, best_d = m, cand
    return np.asarray(best_d)


def _lateral_offset(robot: str, q0: ArrayF) -> float:
    """The wrist centre's smallest distance from the base axis over joint 2 and 3 (0 for a
    skeleton): the offset of the shoulder singularity's cylinder."""
    a1, z1 = _axis_point(robot, q0, 0)
    best = math.inf
    lim = kernel.limits(model(robot))
    for q2 in np.linspace(lim["q_min"][1], lim["q_max"][1], 61):
        for q3 in np.linspace(lim["q_min"][2], lim["q_max"][2], 61):
            q = q0.copy()
            q[1], q[2] = q2, q3
            c = wrist_centre(robot, q) - a1
            best = min(best, float(np.linalg.norm(c - z1 * np.dot(c, z1))))
    return 0.0 if best < 0.01 else best


def _reach(robot: str, q0: ArrayF, s: ArrayF) -> float:
    """The largest distance from s of the wrist centre over the elbow joint's range."""
    j = 1 if is_scara(robot) else 2
    lim = kernel.limits(model(robot))
    best = 0.0
    for v in np.linspace(lim["q_min"][j], lim["q_max"][j], 2001):
        q = q0.copy()
        q[j] = v
        c = wrist_centre(robot, q) - s
        if is_scara(robot):
            c[2] = 0.0
        best = max(best, float(np.linalg.norm(c)))
    return best


@functools.cache
def servo_thresholds(robot: str) -> tuple[float, float]:
    """MoveIt Servo's two thresholds tuned for `robot` (servo-tuned): the SERVO_PERCENTILES (the
    75th and the 95th) of its Jacobian's condition number (the tool point's, m and rad, as servo.h
    takes it) over SERVO_SAMPLES configurations drawn uniformly within its joint limits (seeded):
    Servo then leaves three quarters of the arm's joint space unscaled and halts in the twentieth
    nearest a singularity. Rounded to three significant figures, (lower, hard_stop)."""
    lim = kernel.limits(model(robot))
    rng = np.random.default_rng(SERVO_SEED)
    q = rng.uniform(lim["q_min"], lim["q_max"], (SERVO_SAMPLES, 6))
    sv = np.linalg.svd(kernel.jacobian(model(robot), q), compute_uv=False)
    kappa = sv[:, 0] / np.maximum(sv[:, -1], 1e-300)
    lower, hard = np.percentile(kappa, SERVO_PERCENTILES)
    return float(f"{lower:.3g}"), float(f"{hard:.3g}")


def _servo_lower(row: str, robot: str) -> float:
    if row == "servo-tuned":
        return servo_thresholds(robot)[0]
    return kernel.defaults(model(robot)).servo_lower


def _servo_hard_stop(row: str, robot: str) -> float:
    if row == "servo-tuned":
        return servo_thresholds(robot)[1]
    return kernel.defaults(model(robot)).servo_hard_stop


PINV_CUTOFF = 6.0 * float(np.finfo(np.float32).eps)  # the float firmware's, times sigma_max


def base_method(row: str) -> str:
    """The inverse a row runs: its own name, or for a second-order row the method it is over."""
    return ROW_ARGS[row][0] if row in SECOND_ORDER else row


def acts(
    row: str, robot: str, q: ArrayF, sv: ArrayF, regions: npt.NDArray[Any] | None = None
) -> npt.NDArray[np.bool_]:
    """Where the row's method departs from the exact inverse (its singular region), for joint
    angles q (N, 6) with their Jacobians' singular values sv (N, 6, descending): lsvd and its
    variant, a region of theirs active (`regions`, else kernel.lsvd_solve's at EPS); dlsi,
    sigma_min < EPS; wdls-kdl, sigma_min < KDL_EPS; svf, sigma_min < SVF_EPS; wdls, everywhere
    (its lambda damps every singular value); pinv, a singular value at or below its cut-off;
    servo, the condition number above its lower threshold (where it scales the command, in
    either direction). A boolean array (N,)."""
    smin, smax = sv[:, -1], sv[:, 0]
    row = base_method(row)
    if row in ("lsvd", "lsvd-elbow-restricted"):
        if regions is None:
            _, regions = kernel.lsvd_solve(model(robot), q, np.zeros(6), eps=EPS)
        return np.asarray(regions) != 0
    if row == "dlsi":
        return np.asarray(smin < EPS)
    if row == "wdls-kdl":
        return np.asarray(smin < KDL_EPS)
    if row == "svf":
        return np.asarray(smin < SVF_EPS)
    if row == "wdls":
        return np.ones(len(q), dtype=bool)
    if row == "pinv":
        return np.asarray(smin <= PINV_CUTOFF * smax)
    return np.asarray(smin * _servo_lower(row, robot) < smax)


def _half_width(act: npt.NDArray[np.bool_], grid_deg: ArrayF) -> ArrayF:
    """act (M, G): acting at q5 = grid_deg[g]; the first grid value where it stops, per row
    (0 when it does not act at q5 = 0, the grid's end when it acts all along)."""
    stops = ~act
    first = np.where(stops.any(axis=1), stops.argmax(axis=1), len(grid_deg) - 1)
    return np.asarray(grid_deg[first])


def wrist_widths(robot: str, rows: tuple[str, ...] = METHODS) -> dict[str, Any]:
    """The size of each method's singular region about the wrist singularity, in degrees of q5:
    for WIDTH_SAMPLES configurations drawn uniformly within the joint limits (seeded), q5 swept
    from 0 outward on both sides (steps of WIDTH_STEP_DEG, out to WIDTH_MAX_DEG) with the other
    joints held, the half-width is the mean of the two sides' first |q5| at which the method no
    longer acts (acts()); then its median and quartiles over the configurations. For servo rows
    also the same for where they halt (the condition number at or above the hard stop)."""
    lim = kernel.limits(model(robot))
    rng = np.random.default_rng(WIDTH_SEED)
    base = rng.uniform(lim["q_min"], lim["q_max"], (WIDTH_SAMPLES, 6))
    grid = np.arange(0.0, WIDTH_MAX_DEG + WIDTH_STEP_DEG / 2, WIDTH_STEP_DEG)
    m, g = len(base), len(grid)
    out: dict[str, Any] = {}
    sides = []
    for sign in (1.0, -1.0):
        q = np.repeat(base, g, axis=0)
        q[:, 4] = sign * np.radians(np.tile(grid, m))
        sv = np.linalg.svd(kernel.jacobian(model(robot), q), compute_uv=False)
        sides.append((q, sv))
    for row in rows:
        widths = []
        halts = []
        for q, sv in sides:
            widths.append(_half_width(acts(row, robot, q, sv).reshape(m, g), grid))
            if row.startswith("servo"):
                halt = sv[:, -1] * _servo_hard_stop(row, robot) <= sv[:, 0]
                halts.append(_half_width(halt.reshape(m, g), grid))
        w = 0.5 * (widths[0] + widths[1])
        entry = {
            "median": float(np.median(w)),
            "p25": float(np.percentile(w, 25)),
            "p75": float(np.percentile(w, 75)),
        }
        if halts:
            h = 0.5 * (halts[0] + halts[1])
            entry["halt_median"] = float(np.median(h))
        out[row] = entry
    return out


@dataclass
class Metrics:
    """The figures of one run (SI units; degrees only where named)."""

    completed: bool  # no abort, no fault after the start
    reached_end: bool  # not halted or faulted at the end, within REACHED_M and REACHED_DEG
    pos_err_max: float
    pos_err_max_t: float  # s: when it was largest
    pos_err_rms: float
    pos_err_final: float
    ori_err_max: float  # degrees, the angle between the held and the reached orientation
    ori_err_rms: float  # degrees
    ori_err_final: float  # degrees
    qdot_max: float  # rad/s (m/s)
    qddot_max: float  # rad/s^2, from the commanded rates
    qddot_ratio: float  # the largest joint acceleration over that joint's limit (measured cycles)
    qdddot_ratio: float  # the largest joint jerk over that joint's limit (measured cycles)
    # cycles where the tool's speed limits came before a joint's acceleration or jerk bound
    # (LSVD_LIMIT_TOOL_FIRST); they and the cycles after them that start outside the limits are
    # not measured
    tool_first_cycles: int
    speed_limited_cycles: int
    scaled_cycles: int  # servo: 0 < scale < 1
    halted_cycles: int  # servo: scale 0
    region_s: float  # time inside any singular region (the controller's eps regions)
    acts_frac: float  # the fraction of the cycles in which the method acts (acts())
    two_small_cycles: int  # cycles with the two smallest singular values both below EPS
    leave_s: float  # a start at q5 = 0: when |q5| first exceeds 1 degree (NaN otherwise)
    q5_min_deg: float = math.nan  # the smallest |q5| of the run
    scale_before_halt: float = math.nan  # servo: the scale of the cycle before the first halt
    # (NaN: no halt, or one from the first cycle)
    faults: dict[str, int] = field(default_factory=dict)
    within_limits: bool = (
        True  # every sampled q within the joint limits, every rate within qdot_max, every
        # measured acceleration and jerk within qddot_max and qdddot_max
    )
    finite: bool = True
    exec_us_p50: float = math.nan
    exec_us_max: float = math.nan
    command: str = ""
    # a second-order row (decay_fit): eq. (21)'s double pole fitted outside the regions
    decay_at: str = ""  # where the fit was made: "t = 1.23 s" of the run, or the start moved
    decay_z: float = math.nan  # the pole fitted to the position error's decay
    decay_z_orientation: float = math.nan  # ... to the orientation error's
    decay_z_design: float = math.nan  # exp(-K dt): the default gains' double pole
    decay_residual: float = math.nan  # the fit's largest deviation, of the initial error


def read_csv(path: Path) -> dict[str, ArrayF]:
    """The simulator's --log CSV as columns of float64."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head, body = rows[0], np.array(rows[1:], dtype=np.float64)
    return {name: body[:, i] for i, name in enumerate(head)}


def measure(
    robot: str, log: dict[str, ArrayF], summary: dict[str, Any], row: str = "lsvd"
) -> Metrics:
    """The metrics of one run of `row` from its CSV log and JSON summary."""
    dt = 1.0 / RATE_HZ
    ok = log["status"] >= 0  # the rows of controller calls (after an abort: -1)
    pe = log["pos_err"][ok]
    qd = np.stack([log[f"qd{j}"] for j in range(1, 7)], axis=1)[ok]
    q = np.stack([log[f"q{j}"] for j in range(1, 7)], axis=1)
    # the orientation error as an angle: every path holds the start's orientation
    R = kernel.forward(model(robot), q[ok])[:, :3, :3]
    cos = (np.einsum("ij,nij->n", R[0], R) - 1.0) / 2.0
    oe = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    lim = kernel.limits(model(robot), "float32")
    tol = 1e-4
    inside = log["regions"][ok] != 0
    sv = np.linalg.svd(kernel.jacobian(model(robot), q[ok]), compute_uv=False)
    if row.startswith("servo"):
        acting = log["scale"][ok] < 1.0  # what the run's Servo did
    else:
        acting = acts(row, robot, q[ok], sv, log["regions"][ok])
    leave = math.nan
    q5 = np.abs(log["q5"])
    if not is_scara(robot) and q5[0] < math.radians(0.01):
        out = np.nonzero(q5 > math.radians(1.0))[0]
        leave = float(log["t"][out[0]]) if len(out) else math.inf
    finite = bool(np.isfinite(q).all() and np.isfinite(qd).all())
    q5_min = float(np.degrees(np.abs(log["q5"]).min()))
    halts = np.nonzero(log["scale"][ok] <= 0.0)[0]
    before_halt = float(log["scale"][ok][halts[0] - 1]) if len(halts) and halts[0] > 0 else math.nan
    change = np.diff(qd, axis=0, prepend=0.0)  # from rest at the start
    qdd = np.abs(change) / dt
    accel = qdd / lim["qddot_max"]
    jerk = np.abs(np.diff(change, axis=0, prepend=0.0)) / dt**2 / lim["qdddot_max"]
    first = (log["limited"][ok].astype(int) & TOOL_FIRST) != 0
    outside = first | (accel.max(axis=1) > 1 + tol)
    measured = ~first & ~np.r_[False, outside[:-1]]
    qddot_ratio = float(accel[measured].max(initial=0.0))
    qdddot_ratio = float(jerk[measured].max(initial=0.0))
    within = bool(
        (q >= lim["q_min"] - tol).all()
        and (q <= lim["q_max"] + tol).all()
        and (np.abs(qd) <= lim["qdot_max"] * (1 + 1e-5)).all()  # float32 rounding
        and qddot_ratio <= 1 + tol
        and qdddot_ratio <= 1 + 1e-3  # float32 rates: a jerk step is 1e-4 of a full step
    )
    return Metrics(
        completed=not summary["aborted"] and bool((log["status"] == 0).all()),
        reached_end=bool((log["status"][-1] == 0) and log["scale"][ok][-1] > 0.0)
        and float(pe[-1]) < REACHED_M
        and float(oe[-1]) < REACHED_DEG,
        pos_err_max=float(pe.max()),
        pos_err_max_t=float(log["t"][ok][int(np.argmax(pe))]),
        pos_err_rms=float(np.sqrt(np.mean(pe**2))),
        pos_err_final=float(pe[-1]),
        ori_err_max=float(oe.max()),
        ori_err_rms=float(np.sqrt(np.mean(oe**2))),
        ori_err_final=float(oe[-1]),
        qdot_max=float(np.abs(qd).max()),
        qddot_max=float(qdd[measured].max(initial=0.0)),
        qddot_ratio=qddot_ratio,
        qdddot_ratio=qdddot_ratio,
        tool_first_cycles=int(first.sum()),
        speed_limited_cycles=int(((log["limited"][ok].astype(int) & 1) != 0).sum()),
        scaled_cycles=int(((log["scale"][ok] > 0.0) & (log["scale"][ok] < 1.0)).sum()),
        halted_cycles=int((log["scale"][ok] <= 0.0).sum()),
        region_s=float(inside.sum()) * dt,
        acts_frac=float(np.mean(acting)),
        two_small_cycles=int((sv[:, -2] < EPS).sum()),
        leave_s=leave,
        faults={str(k): int(v) for k, v in summary["faults"].items()},
        within_limits=within,
        finite=finite,
        exec_us_p50=float(summary["exec_us_p50"]),
        exec_us_max=float(summary["exec_us_max"]),
        q5_min_deg=q5_min,
        scale_before_halt=before_halt,
    )


def _rotation_exp(w: ArrayF) -> ArrayF:
    """Rodrigues' formula: the rotation of the rotation vector w (rad)."""
    theta = float(np.linalg.norm(w))
    k = w / theta
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.asarray(np.eye(3) + math.sin(theta) * K + (1.0 - math.cos(theta)) * K @ K)


def fit_pole(n: ArrayF) -> tuple[float, float]:
    """The double pole z of n_k = (c1 + c2 k) z^k fitted to the norms n (least squares of
    n / n_0, c1 and c2 linear, z by golden-section search in [0.3, 0.999]); and the fit's
    largest deviation, of n_0."""
    k = np.arange(len(n), dtype=np.float64)
    y = n / n[0]

    def residual(z: float) -> ArrayF:
        A = np.stack([z**k, k * z**k], axis=1)
        c, *_ = np.linalg.lstsq(A, y, rcond=None)
        return np.asarray(A @ c - y)

    lo, hi = 0.3, 0.999
    g = (math.sqrt(5.0) - 1.0) / 2.0
    for _ in range(80):
        a, b = hi - g * (hi - lo), lo + g * (hi - lo)
        if float(residual(a) @ residual(a)) < float(residual(b) @ residual(b)):
            hi = b
        else:
            lo = a
    z = 0.5 * (lo + hi)
    return z, float(np.abs(residual(z)).max())


def _decay_from(robot: str, row: str, q: ArrayF, scale: float) -> dict[str, float] | None:
    """The second-order row's controller (the firmware's float build, in-process) at q with a
    still target DECAY_OFFSET_M and DECAY_OFFSET_RAD (times scale) from the tool: the poles
    fitted to the decay of the position and orientation errors while they stay above 2e-3 of
    their start; None when a cycle entered a singular region (the controller's, or the row's
    method acts: acts()) or a limit shaped it (eq. (21) then does not hold)."""
    from ..controller import Controller

    c = Controller(model(robot), method=ROW_ARGS[row][0], scenario="stream", clik_order=2)
    T = kernel.forward(model(robot), q)
    p = T[:3, 3] + scale * DECAY_OFFSET_M * np.array([1.0, -0.75, 0.5])
    R = _rotation_exp(scale * DECAY_OFFSET_RAD * np.array([0.5, 1.0, -0.75])) @ T[:3, :3]
    pos, ori, qs = [], [], []
    for _ in range(DECAY_CYCLES):
        if c.set_target(p, R, np.zeros(6)) != 0:
            return None
        Tk = kernel.forward(model(robot), q)
        qs.append(q)
        pos.append(float(np.linalg.norm(p - Tk[:3, 3])))
        ori.append(float(kernel.rotation_log(R @ Tk[:3, :3].T)[1]))
        rc, q = c.step(q)
        if rc != 0 or c.status.regions != 0 or c.status.limited != 0:
            return None
    sv = np.linalg.svd(kernel.jacobian(model(robot), np.array(qs)), compute_uv=False)
    if acts(row, robot, np.array(qs), sv, np.zeros(len(qs), dtype=np.int32)).any():
        return None  # the method's own region (DLSI's sigma_min < eps)
    out = {}
    residual = 0.0
    for name, n in (("decay_z", np.array(pos)), ("decay_z_orientation", np.array(ori))):
        keep = int(np.argmax(n < 2e-3 * n[0])) if (n < 2e-3 * n[0]).any() else len(n)
        out[name], r = fit_pole(n[: max(keep, 10)])
        residual = max(residual, r)
    out["decay_residual"] = residual
    return out


def decay_fit(sc: Scenario, row: str, log: dict[str, ArrayF]) -> dict[str, Any]:
    """Eq. (21) outside the singular regions for a second-order row: at up to DECAY_CANDIDATES
    configurations of its run spread over the cycles outside every region (the first is the
    earliest), a still target a few mm and mrad away (_decay_from, then a quarter as far where
    a limit shaped the full one); the first that stays outside the regions and the limits gives
    the fitted poles, beside the designed one exp(-K dt). Where none does (a run that never
    leaves the wrist region: the wrist scenarios, the paper's), the start with q5 turned away
    from 0 a degree at a time (from 10 degrees on also q2 toward the arm's front, for a start at
    the shoulder singularity) until the check stays outside the regions. NaN where none did."""
    d = kernel.defaults(model(sc.robot))
    out: dict[str, Any] = {"decay_z_design": math.exp(-d.gain / d.rate_hz)}
    q = np.stack([log[f"q{j}"] for j in range(1, 7)], axis=1)
    free = np.nonzero((log["status"] >= 0) & (log["regions"] == 0))[0]
    picks = free[np.linspace(0, len(free) - 1, min(DECAY_CANDIDATES, len(free))).astype(int)]
    tries = [(q[i], f"t = {log['t'][i]:.2f} s") for i in picks]
    if not is_scara(sc.robot):
        start = _to_rad(sc.robot, sc.q0_deg)
        for deg in range(1, 61):
            moved = start.copy()
            moved[4] = start[4] + math.copysign(math.radians(deg), start[4])
            tries.append((moved, f"the start, q5 {math.degrees(moved[4]):.0f}°"))
            if deg >= 10:  # a shoulder-singular start (the paper's): joint 2 turned too
                moved = moved.copy()
                moved[1] = start[1] - math.radians(deg - 9)
                tries.append(
                    (
                        moved,
                        f"the start, q2 {math.degrees(moved[1]):.0f}°, q5 "
                        f"{math.degrees(moved[4]):.0f}°",
                    )
                )
    for qi, where in tries:
        for scale in (1.0, 0.25):
            fit = _decay_from(sc.robot, row, qi, scale)
            if fit is not None:
                return {**out, **fit, "decay_at": where}
    return out


def run_one(sim: Path, sc: Scenario, method: str, work: Path) -> tuple[Metrics, dict[str, ArrayF]]:
    """One simulator run; raises RuntimeError when it does not exit 0."""
    log = work / f"{sc.name}-{method}.csv"
    args = [*sc.sim_args(method), "--log", str(log), "--quiet"]
    proc = subprocess.run([str(sim), *args], capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"lsvd-sim {' '.join(args)} exited {proc.returncode}: {proc.stderr}")
    summary = json.loads(proc.stdout.strip().splitlines()[-1])
    data = read_csv(log)
    m = measure(sc.robot, data, summary, method)
    m.command = "build/lsvd-sim " + " ".join(a for a in sc.sim_args(method))
    if method in SECOND_ORDER:
        for k, v in decay_fit(sc, method, data).items():
            setattr(m, k, v)
    return m, data


def plot(path: Path, sc: Scenario, logs: dict[str, dict[str, ArrayF]]) -> None:
    """The position error over time, one line per method, the lsvd run's regions shaded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 4.5))
    ref = logs.get("lsvd")
    if ref is not None:
        t, inside = ref["t"], ref["regions"] != 0
        ax.fill_between(
            t,
            0,
            1,
            where=inside,
            transform=ax.get_xaxis_transform(),
            color="0.85",
            label="singular region (lsvd's run)",
        )
    for method, log in logs.items():
        ax.semilogy(log["t"], np.maximum(log["pos_err"], 1e-7) * 1e3, label=method, lw=1.2)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("|p_d - p| (mm)")
    ax.set_title(f"{sc.name}: {sc.robot}, {sc.singularity}")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, ncol=4)
    fig.tight_layout()
    fig.savefig(path, dpi=72)
    plt.close(fig)


def _seconds(s: float) -> str:
    return "-" if math.isnan(s) else ("never" if math.isinf(s) else f"{s:.2f}")


def table(results: dict[str, Any]) -> str:
    """The Markdown table of the docs: one row per scenario and method."""
    lines = [
        "| scenario | method | max / RMS / final position error (mm) | max orientation error (°) | "
        "max joint rate (rad/s) | max joint acceleration (rad/s², of its limit), jerk (of its "
        "limit), cycles with the tool speed first | "
        "speed-limited / scaled / halted cycles | in a region (s) | acts (% of cycles) | "
        "leaves q5 = 0 (s) | reached the end | next_path_point p50 / max (µs) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, sc in results["scenarios"].items():
        for method, m in sc["methods"].items():
            leave = m["leave_s"]
            lines.append(
                f"| {name} | {method} | {m['pos_err_max'] * 1e3:.2f} / {m['pos_err_rms'] * 1e3:.2f}"
                f" / {m['pos_err_final'] * 1e3:.2f} | {m['ori_err_max']:.2f} | {m['qdot_max']:.2f} "
                f"| {m['qddot_max']:.1f} ({m['qddot_ratio'] * 100:.0f}%), "
                f"{m['qdddot_ratio'] * 100:.0f}%, {m['tool_first_cycles']} "
                f"| {m['speed_limited_cycles']} / {m['scaled_cycles']} / {m['halted_cycles']} | "
                f"{m['region_s']:.2f} | {m['acts_frac'] * 100:.0f} | {_seconds(leave)} | "
                f"{'yes' if m['reached_end'] else 'no'} | {m['exec_us_p50']:.1f} / "
                f"{m['exec_us_max']:.1f} |"
            )
    return "\n".join(lines) + "\n"


def clik2_table(results: dict[str, Any]) -> str:
    """The Markdown table of the second-order rows beside their first-order methods: one row per
    scenario and inverse, the errors, the joints' accelerations, and eq. (21)'s double pole,
    designed and fitted (decay_fit)."""
    lines = [
        "| scenario | inverse | max / RMS position error (mm), first order | second order | "
        "max joint acceleration (of its limit), first / second | double pole: designed | "
        "fitted to the position / orientation error (where; largest deviation) |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, sc in results["scenarios"].items():
        for row in SECOND_ORDER:
            first, second = sc["methods"].get(base_method(row)), sc["methods"].get(row)
            if first is None or second is None:
                continue
            fit = (
                "none outside the regions and limits"
                if math.isnan(second["decay_z"])
                else f"{second['decay_z']:.4f} / {second['decay_z_orientation']:.4f} "
                f"({second['decay_at']}; {second['decay_residual'] * 100:.2f}%)"
            )
            lines.append(
                f"| {name} | {base_method(row)} | {first['pos_err_max'] * 1e3:.2f} / "
                f"{first['pos_err_rms'] * 1e3:.2f} | {second['pos_err_max'] * 1e3:.2f} / "
                f"{second['pos_err_rms'] * 1e3:.2f} | {first['qddot_ratio'] * 100:.0f}% / "
                f"{second['qddot_ratio'] * 100:.0f}% | {second['decay_z_design']:.4f} | {fit} |"
            )
    return "\n".join(lines) + "\n"


def widths_table(results: dict[str, Any]) -> str:
    """The Markdown table of the wrist half-widths (wrist_widths) and servo-tuned's thresholds:
    one row per robot, one column per method."""
    rows = [r for r in results["methods"] if r != "lsvd-elbow-restricted" and r not in SECOND_ORDER]
    lines = [
        "| robot | " + " | ".join(f"`{r}`" for r in rows) + " | servo-tuned's thresholds |",
        "|---|" + "---|" * len(rows) + "---|",
    ]
    for robot, w in results["wrist_half_width_deg"].items():
        cells = []
        for r in rows:
            e = w[r]
            cell = f"{e['median']:.1f} ({e['p25']:.1f} to {e['p75']:.1f})"
            if "halt_median" in e:
                cell += f"; halts {e['halt_median']:.1f}"
            cells.append(cell)
        t = results["servo_tuned"][robot]
        lines.append(
            f"| {robot} | " + " | ".join(cells) + f" | {t['lower']:g} / {t['hard_stop']:g} |"
        )
    return "\n".join(lines) + "\n"


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="lsvd-compare",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--sim", type=Path, default=Path("build/lsvd-sim"), help="the simulator (build/lsvd-sim)"
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("out/compare"),
        help="where the JSON and the PNGs go (out/compare)",
    )
    parser.add_argument(
        "--scenario",
        action="append",
        metavar="NAME",
        help="only this scenario (repeatable); --list names them",
    )
    parser.add_argument(
        "--method",
        action="append",
        choices=METHODS,
        help="only this method (repeatable; all by default)",
    )
    parser.add_argument("--duration", type=float, help="seconds per run (each scenario's own)")
    parser.add_argument(
        "--robot-file",
        type=Path,
        action="append",
        metavar="FILE",
        help="the scenarios of this robot file's arm instead of the presets' (repeatable): "
        f"{', '.join(FILE_KINDS)}, from its home",
    )
    parser.add_argument("--list", action="store_true", help="list the scenarios and exit")
    parser.add_argument(
        "--docs",
        action="store_true",
        help="write the table into docs/compare.md (make compare does)",
    )
    return parser


def _settings(methods: tuple[str, ...], robots: list[str]) -> dict[str, Any]:
    """The head of compare.json: the rate, the rows, their settings, servo-tuned's thresholds
    and the wrist half-widths per robot (of the first-order rows: a second-order row's region
    is its method's), with the rules that gave them."""
    first_order = tuple(m for m in methods if m not in SECOND_ORDER)
    return {
        "rate_hz": RATE_HZ,
        "methods": methods,
        "settings": {
            "eps": EPS,
            "wdls-kdl": {"eps": KDL_EPS, "lambda": KDL_LAMBDA},
            "svf": {"eps": SVF_EPS, "lambda_max": SVF_LAMBDA_MAX},
        },
        "servo_tuned_rule": (
            f"lower and hard stop: the {SERVO_PERCENTILES[0]:g}th and {SERVO_PERCENTILES[1]:g}th "
            f"percentiles of the condition number over {SERVO_SAMPLES} configurations uniform "
            f"within the joint limits (numpy default_rng({SERVO_SEED})), 3 significant figures"
        ),
        "servo_tuned": {
            r: dict(zip(("lower", "hard_stop"), servo_thresholds(r), strict=True)) for r in robots
        },
        "wrist_half_width_rule": (
            f"{WIDTH_SAMPLES} configurations uniform within the joint limits (numpy "
            f"default_rng({WIDTH_SEED})), q5 swept from 0 in steps of {WIDTH_STEP_DEG:g} degrees "
            f"to {WIDTH_MAX_DEG:g} on both sides, the other joints held: the mean of the two "
            "sides' first |q5| where the method no longer acts; median and quartiles"
        ),
        "wrist_half_width_deg": {r: wrist_widths(r, first_order) for r in robots},
        "scenarios": {},
        "date": time.strftime("%Y-%m-%d"),
    }


def _run_scenarios(
    args: argparse.Namespace,
    chosen: list[Scenario],
    methods: tuple[str, ...],
    results: dict[str, Any],
) -> int:
    """Every chosen scenario with every method, its metrics into results["scenarios"] and its
    PNG into args.out; 1 when a run failed (the others go on), else 0."""
    status = 0
    with tempfile.TemporaryDirectory() as tmp:
        for sc in chosen:
            if args.duration is not None:
                sc.duration = args.duration
            logs: dict[str, dict[str, ArrayF]] = {}
            entry: dict[str, Any] = {**asdict(sc), "methods": {}}
            for method in methods:
                print(f"lsvd-compare: {sc.name} with {method}", file=sys.stderr, flush=True)
                try:
                    m, log = run_one(args.sim, sc, method, Path(tmp))
                except RuntimeError as exc:
                    print(f"lsvd-compare: {exc}", file=sys.stderr)
                    status = 1
                    continue
                logs[method] = log
                entry["methods"][method] = asdict(m)
            results["scenarios"][sc.name] = entry
            plot(args.out / f"compare-{sc.name}.png", sc, logs)
    return status


def main(argv: list[str] | None = None) -> int:
    """The ``lsvd-compare`` command (see the module docstring); ``argv`` defaults to
    ``sys.argv[1:]``. Returns 0, or 1 when a run failed; bad options exit 2 (argparse), and so
    does a missing matplotlib."""
    parser = _parser()
    args = parser.parse_args(argv)
    if not args.list:  # the list plots nothing
        need_matplotlib(parser.prog)
    if args.robot_file and args.docs:
        parser.error("--docs writes the presets' tables: not with --robot-file")
    try:
        all_sc = (
            [sc for f in args.robot_file for sc in file_scenarios(f)]
            if args.robot_file
            else scenarios()
        )
    except ValueError as e:  # a robot file that cannot be used
        parser.error(str(e))
    if args.list:
        for sc in all_sc:
            print(f"{sc.name:18s} {sc.robot:8s} {sc.singularity}")
        return 0
    chosen = [sc for sc in all_sc if not args.scenario or sc.name in args.scenario]
    unknown = set(args.scenario or []) - {sc.name for sc in all_sc}
    if unknown:
        parser.error(f"unknown scenario {sorted(unknown)}; --list names them")
    if not args.sim.exists():
        parser.error(f"{args.sim} not found: run `make build` first")
    methods = tuple(args.method or METHODS)
    args.out.mkdir(parents=True, exist_ok=True)
    results = _settings(methods, sorted({sc.robot for sc in chosen}))
    status = _run_scenarios(args, chosen, methods, results)
    (args.out / "compare.json").write_text(json.dumps(results, indent=1, default=float) + "\n")
    text = table(results)
    print(text)
    widths = widths_table(results)
    print(widths)
    second = clik2_table(results)
    print(second)
    if args.docs:
        docblock.replace(DOCS, "compare", text)
        docblock.replace(DOCS, "compare-regions", widths)
        docblock.replace(DOCS, "compare-clik2", second)
    print(f"lsvd-compare: wrote {args.out}/compare.json and {len(chosen)} PNGs", file=sys.stderr)
    return status


if __name__ == "__main__":
    sys.exit(main())
