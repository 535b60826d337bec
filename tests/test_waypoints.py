"""Waypoints files (lsvd.waypoints, docs/waypoints.md): parsing, every refusal, the limits of the
Ruckig-timed trajectory by finite differences at 140 Hz, blends, slerp, re-targeting, the CLI's
refusal before any motion, and a closed-loop run through a wrist singularity on the simulator."""

from __future__ import annotations

import csv
import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest
from cansim import ROOT, SimProcess, start_host
from lsvd import kernel
from lsvd.errors import PathError
from lsvd.waypoints import (
    HEADROOM,
    Limits,
    Waypoint,
    WaypointPath,
    blend_factor,
    read,
)

ROBOT = "irb2000"
DT = 1.0 / kernel.defaults(ROBOT).rate_hz
# six configurations of irb2000 (deg); the segment from the second to the third crosses q5 = 0.
# Joint 1 turns little, so that the accelerations the tool's limits allow stay within its joint
# acceleration limit (the trajectory bounds the tool's motion, not the joints': docs/waypoints.md)
Q_DEG = [
    [0, 110, -50, 0, 25, 0],
    [5, 115, -55, 10, 20, 0],
    [5, 115, -55, 10, -20, 0],
    [-5, 105, -45, 0, -25, 20],
    [-5, 100, -60, -10, 10, 0],
    [0, 110, -50, 0, 25, 0],
]


def _poses(q_deg=Q_DEG):
    T = kernel.forward(ROBOT, np.radians(q_deg))
    return T[:, :3, 3], T[:, :3, :3]


def _waypoints(speed=None, blend=0.0, q_deg=Q_DEG):
    p, R = _poses(q_deg)
    n = len(p)
    return [
        Waypoint(p[i], R[i], speed if i else None, blend if 0 < i < n - 1 else 0.0)
        for i in range(n)
    ]


def _json(tmp_path, waypoints, name="w.json", **top):
    f = tmp_path / name
    f.write_text(
        json.dumps({"format": "lsvd-waypoints", "version": 1, **top, "waypoints": waypoints})
    )
    return f


def _sample(path, tail=0.1):
    t = np.arange(0.0, path.duration + tail, DT)
    tg = [path.target(float(x), np.zeros(3), np.eye(3)) for x in t]
    return (
        t,
        np.array([g.position for g in tg]),
        np.array([g.rotation for g in tg]),
        np.array([g.velocity for g in tg]),
    )


def _angle(Ra, Rb):
    return math.acos(max(-1.0, min(1.0, (np.trace(Ra.T @ Rb) - 1) / 2)))


def _norm_diffs(P, order):
    d = P
    for _ in range(order):
        d = np.diff(d, axis=0) / DT
    return np.linalg.norm(d, axis=1)


# parsing


def test_the_three_orientations_of_json_and_the_csv_give_the_same_rotation(tmp_path):
    """A quaternion, a matrix and roll-pitch-yaw (deg, Rz Ry Rx) of one rotation, and the CSV's
    quaternion columns, read to the same rotation; rpy against numpy's product of axis
    rotations."""
    roll, pitch, yaw = 20.0, -35.0, 110.0

    def axis(k, deg):
        c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
        i, j = [(1, 2), (2, 0), (0, 1)][k]
        M = np.eye(3)
        M[i, i] = M[j, j] = c
        M[i, j], M[j, i] = -s, s
        return M

    R = axis(2, yaw) @ axis(1, pitch) @ axis(0, roll)
    w = math.sqrt(1 + np.trace(R)) / 2
    q = [
        w,
        (R[2, 1] - R[1, 2]) / (4 * w),
        (R[0, 2] - R[2, 0]) / (4 * w),
        (R[1, 0] - R[0, 1]) / (4 * w),
    ]
    p = [0.8, 0.1, 1.5]
    f = _json(
        tmp_path,
        [
            {"position": p, "quaternion": q},
            {"position": p, "rotation": R.tolist(), "speed": 0.1},
            {"position": p, "rpy": [roll, pitch, yaw], "blend": 0.0},
        ],
    )
    got = read(f)
    for wp in got:
        assert np.allclose(wp.rotation, R, atol=1e-12)
        assert np.allclose(wp.position, p)
    assert got[1].speed == 0.1 and got[0].speed is None and got[2].blend == 0.0
    c = tmp_path / "w.csv"
    c.write_text(
        "# a comment\nx,y,z,qw,qx,qy,qz,speed,blend\n"
        + f"{p[0]},{p[1]},{p[2]},{','.join(map(str, q))},,\n"
        + f"{p[0]},{p[1]},{p[2]},{','.join(str(2 * v) for v in q)},0.3,0.01\n"
    )
    rows = read(c)
    assert len(rows) == 2 and np.allclose(rows[1].rotation, R)  # normalised
    assert rows[0].speed is None and rows[1].speed == 0.3 and rows[1].blend == 0.01


BAD_JSON = [
    ([], "empty: no waypoints"),
    ([{"position": [0.8, 0, 1.5], "quaternion": [1, 0, 0, 0]}], "only one waypoint"),
    (
        [{"position": [float("nan"), 0, 1.5], "quaternion": [1, 0, 0, 0]}],
        "waypoint 0: position must be finite",
    ),
    ([{"position": [0.8, 0, 1.5], "quaternion": [0, 0, 0, 0]}], "waypoint 0: a zero quaternion"),
    (
        [{"position": [0.8, 0, 1.5], "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1.01]]}],
        "not orthonormal",
    ),
    (
        [{"position": [0.8, 0, 1.5], "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, -1]]}],
        "determinant -1",
    ),
    (
        [{"position": [0.8, 0, 1.5], "quaternion": [1, 0, 0, 0], "rpy": [0, 0, 0]}],
        "exactly one orientation",
    ),
    (
        [{"position": [0.8, 0, 1.5], "quaternion": [1, 0, 0, 0], "sped": 0.1}],
        "unknown field 'sped'",
    ),
    (
        [{"position": [0.8, 0, 1.5], "quaternion": [1, 0, 0, 0], "speed": 0}],
        "the speed must be > 0",
    ),
    (
        [{"position": [0.8, 0, 1.5], "quaternion": [1, 0, 0, 0], "speed": -1}],
        "the speed must be > 0",
    ),
]


@pytest.mark.parametrize(("waypoints", "message"), BAD_JSON)
def test_a_bad_json_file_is_refused_naming_the_file_and_the_waypoint(tmp_path, waypoints, message):
    good = {
        "position": kernel.forward(ROBOT, np.radians(Q_DEG[0]))[:3, 3].tolist(),
        "quaternion": [1, 0, 0, 0],
    }
    if len(waypoints) == 1 and "only one" not in message:
        waypoints = [*waypoints, good]
    f = _json(tmp_path, waypoints)
    with pytest.raises(PathError) as exc:
        WaypointPath.load(f, ROBOT)
    assert message in str(exc.value) and str(f) in str(exc.value), str(exc.value)


def test_every_other_refusal_names_what_is_wrong(tmp_path):
    """Unreachable, a speed above the limit, an unknown top-level field, a blend at the end, the
    same pose twice, an empty CSV, a CSV NaN and unknown column, each with the line/index."""
    p, R = _poses()
    wp = [{"position": p[i].tolist(), "rotation": R[i].tolist()} for i in range(3)]
    far = [wp[0], {"position": [9.0, 0, 1.0], "quaternion": [1, 0, 0, 0]}]
    cases = [
        (
            _json(tmp_path, far, "far.json"),
            "waypoint 1 (at [9. 0. 1.] m) is beyond the arm's reach",
        ),
        (
            _json(tmp_path, [wp[0], {**wp[1], "speed": 5.0}], "fast.json"),
            "waypoint 1: speed 5 m/s is above",
        ),
        (_json(tmp_path, wp, "top.json", colour="red"), "unknown field 'colour'"),
        (_json(tmp_path, [wp[0], {**wp[1], "blend": 0.01}], "end.json"), "waypoint 1: a blend at"),
        (
            _json(tmp_path, [wp[0], wp[0]], "same.json"),
            "waypoint 1: the same pose as the waypoint before",
        ),
    ]
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    cases.append((empty, "empty"))
    header = tmp_path / "header.csv"
    header.write_text("x,y,z,qw,qx,qy,qz\n")
    cases.append((header, "empty: no waypoints"))
    nan = tmp_path / "nan.csv"
    nan.write_text("x,y,z,qw,qx,qy,qz\n0.8,0,1.5,1,0,0,0\n0.8,nan,1.5,1,0,0,0\n")
    cases.append((nan, f"{nan}:3: y must be finite"))
    col = tmp_path / "col.csv"
    col.write_text("x,y,z,qw,qx,qy,qz,t\n0.8,0,1.5,1,0,0,0,0\n")
    cases.append((col, f"{col}:1: unknown column t"))
    zero = tmp_path / "zero.csv"
    zero.write_text("x,y,z,qw,qx,qy,qz\n0.8,0,1.5,0,0,0,0\n0.8,0,1.5,1,0,0,0\n")
    cases.append((zero, f"{zero}:2: a zero quaternion"))
    cases.append((tmp_path / "w.yaml", "a .csv or a .json file"))
    far_csv = tmp_path / "far.csv"
    x, y, z = p[0]
    far_csv.write_text(f"x,y,z,qw,qx,qy,qz,speed\n{x},{y},{z},1,0,0,0,\n# far\n9,0,1,1,0,0,0,0.1\n")
    cases.append((far_csv, f"{far_csv}:4 (at [9. 0. 1.] m) is beyond the arm's reach"))
    fast_csv = tmp_path / "fast.csv"
    fast_csv.write_text(f"x,y,z,qw,qx,qy,qz,speed\n{x},{y},{z},1,0,0,0,\n{x},{y},0.5,1,0,0,0,2\n")
    cases.append((fast_csv, f"{fast_csv}:3: speed 2 m/s is above the trajectory's limit 0.8 m/s"))
    for f, message in cases:
        with pytest.raises(PathError) as exc:
            WaypointPath.load(f, ROBOT)
        assert message in str(exc.value), (f, str(exc.value))


def test_a_segment_that_leaves_the_workspace_is_refused():
    """Two reachable poses whose line and geodesic pass poses no configuration within the joint
    limits reaches (every sample is checked by the firmware's IK, not only the waypoints)."""
    q = np.radians(
        [[-126.7, 148.5, -63.2, 114.8, -74.0, 120.9], [-111.1, -21.2, -38.1, 144.5, 90.4, -11.2]]
    )
    T = kernel.forward(ROBOT, q)
    assert all(kernel.ik(ROBOT, T[i]) for i in range(2))  # both waypoints are reachable
    with pytest.raises(PathError, match=r"between waypoints 0 and 1, .* outside the joint limits"):
        WaypointPath([Waypoint(T[i, :3, 3], T[i, :3, :3]) for i in range(2)], ROBOT)


def test_the_cli_refuses_a_bad_file_with_exit_2_before_opening_the_bus(tmp_path):
    """Nothing listens at port 1: the refusal comes before the bus is opened (else exit 3)."""
    p, R = _poses()
    f = _json(
        tmp_path,
        [
            {"position": p[0].tolist(), "rotation": R[0].tolist()},
            {"position": [9.0, 0, 1.0], "quaternion": [1, 0, 0, 0]},
        ],
        "bad.json",
    )
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "lsvd.cli",
            "run",
            "-i",
            "socketcand",
            "--bus-kwargs",
            "host=127.0.0.1",
            "port=1",
            "--waypoints",
            str(f),
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=60,
    )
    assert r.returncode == 2, r.stderr
    assert "bad.json: waypoint 1" in r.stderr and "beyond the arm's reach" in r.stderr
    assert "Traceback" not in r.stderr
    both = subprocess.run(
        [sys.executable, "-m", "lsvd.cli", "run", "--path", "paper", "--waypoints", str(f)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=60,
    )
    assert both.returncode == 2 and "not allowed with argument" in both.stderr


# the trajectory


@pytest.mark.parametrize("blend", [0.0, 0.03])
def test_speed_acceleration_and_jerk_stay_within_the_limits(blend):
    """Finite differences of the targets at 140 Hz (each a weighted mean of the derivative, so
    bounded by its largest norm) within the limits; the angular speed from the rotations."""
    path = WaypointPath(_waypoints(blend=blend), ROBOT)
    lim = path.limits
    _, P, R, V = _sample(path)
    tol = 1 + 1e-6
    assert _norm_diffs(P, 1).max() <= lim.speed * tol
    assert _norm_diffs(P, 2).max() <= lim.accel * tol
    assert _norm_diffs(P, 3).max() <= lim.jerk * tol
    w = np.array([_angle(R[i], R[i + 1]) / DT for i in range(len(R) - 1)])
    assert w.max() <= lim.angular_speed * tol
    assert np.linalg.norm(V[:, :3], axis=1).max() <= lim.speed * tol
    assert np.linalg.norm(V[:, 3:], axis=1).max() <= lim.angular_speed * tol
    # and the limits are reached: the trajectory is time-optimal within them, not slow
    assert _norm_diffs(P, 1).max() > 0.5 * lim.speed * blend_factor(lim)
    # the limits are the controller's, with the headroom
    d = kernel.defaults(ROBOT)
    assert lim == Limits(
        0.8 * d.tool_speed_max,
        0.8 * d.tool_angular_speed_max,
        0.8 * d.tool_accel_max,
        0.8 * d.tool_angular_accel_max,
        16 * d.tool_accel_max,
        16 * d.tool_angular_accel_max,
    )


def test_the_feed_forward_is_the_mean_twist_of_the_coming_period():
    """The feed-forward of the target at t takes the pose at t to the pose at t + T (T the
    period) in one period: v T = p(t + T) - p(t), and w T the rotation vector of
    R(t + T) R(t)^T (world frame; from its angle and axis, an independent reading of log);
    and over a period it is within the period's range of the instantaneous twist (the
    central difference)."""
    path = WaypointPath(_waypoints(blend=0.03), ROBOT)
    T = path.period
    assert T == pytest.approx(DT)
    h = 1e-6
    for t in np.linspace(0.01, path.duration - 0.01, 97):
        now, nxt = (path.target(float(t) + s, None, None) for s in (0.0, T))
        assert np.allclose(now.velocity[:3] * T, nxt.position - now.position, atol=1e-12)
        M = nxt.rotation @ now.rotation.T
        angle = math.acos(min(1.0, max(-1.0, (np.trace(M) - 1) / 2)))
        axis = np.array([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])
        rotvec = axis / (2 * math.sin(angle)) * angle if angle > 1e-9 else axis / 2
        assert np.allclose(now.velocity[3:] * T, rotvec, atol=1e-9)
        a, b = (path.target(float(t) + s, None, None) for s in (-h, h))
        v = (b.position - a.position) / (2 * h)
        dv = path.limits.accel * T  # the most the velocity changes over a period
        assert np.linalg.norm(now.velocity[:3] - v) <= dv


def test_without_blend_it_stops_at_every_waypoint_and_with_one_passes_within_the_radius():
    # at a speed cap below the blend's share of the limit (blend_factor), the blend saves time
    stop = WaypointPath(_waypoints(speed=0.2), ROBOT)
    assert 0.2 < blend_factor(stop.limits) * stop.limits.speed
    _, P, R, V = _sample(stop)
    for w in stop.poses:
        i = int(np.argmin(np.linalg.norm(P - w.position, axis=1)))
        assert np.linalg.norm(P[i] - w.position) < 1e-5
        assert _angle(R[i], w.rotation) < 1e-4
        assert np.linalg.norm(V[i]) < 0.05  # at rest within a sample of the waypoint
    r = 0.03
    blended = WaypointPath(_waypoints(speed=0.2, blend=r), ROBOT)
    _, Pb, _, Vb = _sample(blended)
    assert blended.duration < stop.duration
    for w in blended.poses[1:-1]:
        d = np.linalg.norm(Pb - w.position, axis=1)
        i = int(np.argmin(d))
        assert d[i] <= r
        assert np.linalg.norm(Vb[i, :3]) > 0.01  # it does not stop there
    assert np.linalg.norm(Pb[-1] - blended.poses[-1].position) < 1e-9


def test_the_orientation_follows_the_geodesic_of_each_segment():
    """Slerp: along a segment the angle to its goal falls monotonically and the angles from the
    start and to the goal add up to the segment's (the rotation stays on the geodesic)."""
    path = WaypointPath(_waypoints(), ROBOT)
    t, _, R, _ = _sample(path)
    for pc, a, b in zip(path.pieces, path.poses, path.poses[1:], strict=False):
        inside = (t >= pc.t0) & (t <= pc.end)
        to_goal = [_angle(Rk, b.rotation) for Rk in R[inside]]
        assert np.all(np.diff(to_goal) <= 1e-9)
        total = _angle(a.rotation, b.rotation)
        for Rk in R[inside]:
            assert abs(_angle(a.rotation, Rk) + _angle(Rk, b.rotation) - total) < 1e-7


def test_a_retarget_keeps_position_velocity_and_acceleration_continuous():
    path = WaypointPath(_waypoints(blend=0.03), ROBOT)
    _, P0, _, _ = _sample(path)
    k = 95  # mid-motion
    t = k * DT
    p, R = _poses([[5, 112, -52, 0, -15, 10]])
    path.retarget(t, [Waypoint(p[0], R[0])])
    _, P, Rs, V = _sample(path)
    assert np.allclose(P[: k + 1], P0[: k + 1], atol=1e-12)  # the past unchanged
    lim = path.limits
    for order, bound in ((1, lim.speed), (2, lim.accel), (3, lim.jerk)):
        assert _norm_diffs(P[k - 5 : k + 60], order).max() <= bound * (1 + 1e-6)
    assert np.linalg.norm(P[-1] - p[0]) < 1e-9 and _angle(Rs[-1], R[0]) < 1e-7
    assert np.linalg.norm(V[k]) > 0.05  # it was moving when re-targeted
    # a second re-target, while it brakes from the first: the past again unchanged
    k2 = k + 10
    path.retarget(k2 * DT, [Waypoint(p0, R0) for p0, R0 in zip(*_poses(Q_DEG[:2]), strict=True)])
    _, P2, _, _ = _sample(path)
    assert np.allclose(P2[: k2 + 1], P[: k2 + 1], atol=1e-12)
    for order, bound in ((1, lim.speed), (2, lim.accel), (3, lim.jerk)):
        assert _norm_diffs(P2, order).max() <= bound * (1 + 1e-6)
    # after the end, to where it stands: nothing to move, the trajectory ends there
    end = path.duration
    last = path.target(end + 1.0, None, None)
    path.retarget(end + 1.0, [Waypoint(last.position, last.rotation)])
    assert path.duration == end
    with pytest.raises(PathError, match=r"retarget: waypoint 0 .* beyond the arm's reach"):
        path.retarget(t, [Waypoint(np.array([9.0, 0, 1]), np.eye(3))])


# closed loop


@pytest.mark.parametrize("speed", [None, 0.1])
def test_a_closed_loop_run_through_a_wrist_singularity(tmp_path, speed):
    """Six waypoints for irb2000 (one segment crosses q5 = 0), at the limits and at 0.1 m/s,
    streamed to the simulator in sync mode with the arm started at the first (its IK, as lsvd-run
    does). The commanded pose p(q_cmd) of cycle k is the controller's step toward target k + 1
    (it moves along the feed-forward for one period), so the tracking error is measured against
    that target, here from the trajectory and in the Record as p_d + v_d dt (the feed-forward is
    the period's mean twist): RMS under 1 mm both ways, and the commanded tool speed,
    acceleration and jerk within the trajectory's limits (the controller's step lands on the
    trajectory's samples)."""
    p, R = _poses()
    extra = {"speed": speed} if speed else {}
    wps = [
        {"position": p[i].tolist(), "rotation": R[i].tolist(), **(extra if i else {})}
        for i in range(len(p))
    ]
    f = _json(tmp_path, wps, "six.json")
    q5 = [kernel.ik(ROBOT, (R[i], p[i]), q_near=np.radians(Q_DEG[i]))[0].q[4] for i in (1, 2)]
    assert q5[0] > 0 > q5[1]  # the segment crosses the singular wrist q5 = 0
    q0 = kernel.ik(ROBOT, (R[0], p[0]), q_near=np.radians(Q_DEG[0]))[0].q
    deg = ",".join(f"{v:.9g}" for v in np.degrees(q0))
    log = tmp_path / "run.csv"
    with SimProcess("--clock", "sync", "--duration", "0", "--q0-deg", deg) as sim:
        host = start_host(sim.port, "--sync", "--waypoints", str(f), "--quiet", "--log", str(log))
        out, err = host.communicate(timeout=120)
        sim.stop()
    assert host.returncode == 0, out + err
    with open(log, newline="") as fh:
        rows = list(csv.DictReader(fh))
    path = WaypointPath.load(f, ROBOT)
    assert len(rows) >= round(path.duration / DT)  # the run lasts the trajectory's duration
    q = np.array([[float(r[f"q{j + 1}"]) for j in range(6)] for r in rows])
    cmd = kernel.forward(ROBOT, q)[:, :3, 3]
    goal = np.array([path.target((i + 1) * DT, None, None).position for i in range(len(rows))])
    rms = float(np.sqrt(np.mean(np.linalg.norm(cmd - goal, axis=1) ** 2)))
    assert rms < 1e-3
    rec = float(np.sqrt(np.mean(np.array([float(r["pos_err"]) for r in rows]) ** 2)))
    assert rec < 1e-3
    assert all(int(r["limited"]) == 0 and int(r["fault"]) == 0 for r in rows)
    # the trajectory keeps HEADROOM of the tool's limits (the controller's speed and acceleration
    # limits, the jerk the acceleration over JERK_TIME) exactly; the commands keep the limits
    # themselves: they leave the trajectory by the tracking error (the Euler step's kinematic
    # rounding, corrected by the feedback), a few per cent of the limits in these runs
    tool = Limits.of(ROBOT, headroom=1.0)
    for order, bound in ((1, tool.speed), (2, tool.accel), (3, tool.jerk)):
        assert _norm_diffs(goal, order).max() <= bound * HEADROOM * (1 + 1e-6), order
        assert _norm_diffs(cmd, order).max() <= bound, order


def _doc_block(kind: str) -> str:
    text = (ROOT / "docs" / "waypoints.md").read_text()
    start = text.index("```" + kind + "\n") + len(kind) + 4
    return text[start : text.index("```", start)]


def test_the_documented_examples_load_and_the_schema_says_the_format(tmp_path):
    """docs/waypoints.md's CSV and JSON examples are trajectories for irb2000; the JSON one and
    every JSON of these tests is valid by docs/waypoints.schema.json (jsonschema), and the
    schema refuses what the reader refuses where it can say it."""
    import jsonschema

    schema = json.loads((ROOT / "docs" / "waypoints.schema.json").read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    for kind, name in (("csv", "doc.csv"), ("json", "doc.json")):
        f = tmp_path / name
        f.write_text(_doc_block(kind))
        path = WaypointPath.load(f, ROBOT)
        assert len(path.poses) == 3 and path.duration > 0
    doc = json.loads((tmp_path / "doc.json").read_text())
    jsonschema.validate(doc, schema)
    p, R = _poses()
    good = [{"position": p[i].tolist(), "rotation": R[i].tolist()} for i in range(2)]
    jsonschema.validate({"waypoints": good}, schema)
    for bad in (
        {"waypoints": good[:1]},
        {"waypoints": [{**good[0], "sped": 1}, good[1]]},
        {"waypoints": [{**good[0], "rpy": [0, 0, 0]}, good[1]]},
        {"waypoints": [{"position": [0, 0, 1]}, good[1]]},
        {"waypoints": good, "speed": 0},
        {"waypoints": good, "colour": "red"},
    ):
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate(bad, schema)
        f = _json(
            tmp_path,
            bad["waypoints"],
            "bad.json",
            **{k: v for k, v in bad.items() if k != "waypoints"},
        )
        with pytest.raises(PathError):
            WaypointPath.load(f, ROBOT)


def test_the_stream_retargets_mid_run_from_another_thread():
    """A Streamer of the waypoints path against the simulator in sync mode, and from the test's
    thread, mid-motion, Streamer.retarget with new goals: the commands follow the new plan from
    the last target sent, as closely as the file's (the same tracking error bound), and end at
    the new goal."""
    import io
    import threading
    import time

    from lsvd.bus import open_bus
    from lsvd.host import Host
    from lsvd.outcome import Outcome
    from lsvd.record import Record
    from lsvd.stream import Streamer

    path = WaypointPath(_waypoints(), ROBOT)
    new_p, new_R = _poses([[3, 112, -52, 0, -15, 10], [0, 110, -50, 0, 25, 0]])
    goals = [Waypoint(new_p[i], new_R[i]) for i in range(2)]
    q0 = kernel.ik(ROBOT, path.start[::-1], q_near=np.radians(Q_DEG[0]))[0].q
    deg = ",".join(f"{v:.9g}" for v in np.degrees(q0))
    rows = io.StringIO()
    with SimProcess("--clock", "sync", "--duration", "0", "--q0-deg", deg) as sim:
        with open_bus(**sim.bus_config()) as bus, Host(bus, 1, heartbeat_timeout=1.0) as host:
            record = Record(ROBOT, time.monotonic(), csv_file=rows)
            streamer = Streamer(host, path, ROBOT, record, Outcome(), sync=True)
            cycles = round((path.duration + 3.0) / DT)
            runner = threading.Thread(target=streamer.run, args=(cycles,))
            runner.start()
            while streamer.k < 120:  # mid-motion: the second segment, through the singularity
                time.sleep(0.005)
            streamer.retarget(goals)
            at = streamer.k
            runner.join(timeout=120)
        sim.stop()
    assert not runner.is_alive()
    assert 110 <= at < path.duration / DT
    logged = list(csv.DictReader(io.StringIO(rows.getvalue())))
    q = np.array([[float(r[f"q{j + 1}"]) for j in range(6)] for r in logged])
    cmd = kernel.forward(ROBOT, q)[:, :3, 3]
    goal = np.array([path.target((i + 1) * DT, None, None).position for i in range(len(logged))])
    err = np.linalg.norm(cmd - goal, axis=1)
    # no jump at the re-target: within 0.2 s of it the error is what the file's motion had
    assert np.sqrt(np.mean(err**2)) < 1e-3
    assert err[at : at + 28].max() <= max(2e-3, 1.5 * err[:at].max())
    assert np.linalg.norm(cmd[-1] - new_p[-1]) < 1e-4
    assert path.duration > at * DT and len(path.poses) == len(Q_DEG) + 2


def test_the_run_options_take_waypoints_per_node_and_their_duration(tmp_path):
    """RunOptions.waypoints: loaded and checked by prepare (before any bus), one file for all
    nodes or one per node, never with --path; the run lasts the longest trajectory and SETTLE
    unless --duration says otherwise."""
    from lsvd.errors import UsageError
    from lsvd.session import RunOptions, prepare, run_duration
    from lsvd.waypoints import SETTLE

    p, R = _poses()
    short = _json(
        tmp_path, [{"position": p[i].tolist(), "rotation": R[i].tolist()} for i in (0, 1)], "a.json"
    )
    long = _json(
        tmp_path,
        [{"position": p[i].tolist(), "rotation": R[i].tolist()} for i in range(6)],
        "b.json",
    )
    loaded = prepare(RunOptions(node_id=(5, 6), waypoints=(str(short), str(long))))
    paths_ = [path for _, path in loaded]
    assert all(isinstance(x, WaypointPath) for x in paths_) and [a.node_id for a, _ in loaded] == [
        5,
        6,
    ]
    both = RunOptions(node_id=(5, 6), waypoints=(str(short), str(long)))
    assert run_duration(both, paths_) == pytest.approx(paths_[1].duration + SETTLE)
    assert run_duration(RunOptions(duration=2.0), paths_) == 2.0
    assert run_duration(RunOptions(), []) == 8.0
    with pytest.raises(UsageError, match="--path or --waypoints"):
        RunOptions(path="zebra", waypoints=str(short)).arms()
    with pytest.raises(UsageError, match="--waypoints given 2 times for 3 nodes"):
        RunOptions(node_id=(1, 2, 3), waypoints=(str(short), str(long))).arms()


def test_the_figures_of_the_document_are_the_code_s():
    """docs/waypoints.md's headroom, jerk time, settle tail, irb2000's tool limits and its blend
    share, against the constants and the firmware's defaults."""
    from lsvd import waypoints

    text = " ".join((ROOT / "docs" / "waypoints.md").read_text().split())
    d = kernel.defaults(ROBOT)
    assert f"{waypoints.HEADROOM * 100:.0f} % (`waypoints.HEADROOM`)" in text
    cycles = round(waypoints.JERK_TIME / DT)
    assert f"`--jerk-time` ({waypoints.JERK_TIME:g} s, {cycles} cycles at 140 Hz" in text
    assert f"duration and {waypoints.SETTLE:g} s" in text
    assert (
        f"irb2000: {d.tool_speed_max:g} m/s, {d.tool_angular_speed_max:g} rad/s, "
        f"{d.tool_accel_max:g} m/s², {d.tool_angular_accel_max:g} rad/s²" in text
    )
    assert f"({blend_factor(Limits.of(ROBOT)):.2f} for irb2000's)" in text


def test_three_waypoint_runs_in_a_row_against_one_simulator(tmp_path):
    """One lsvd-sim, started at the robot's home (not on any path), and three `lsvd-host run
    --waypoints` in a row, each starting where the one before left the arm: the host's approach
    brings the arm to each file's first waypoint, and every run exits 0 with its path tracked
    within 1 mm. The files: the six waypoints through the wrist singularity, the same backwards
    from its fourth, and a three-waypoint one elsewhere."""
    p, R = _poses()
    other_p, other_R = _poses(
        [[-20, 95, -40, 0, 40, 0], [-10, 100, -50, 15, 30, 0], [-15, 105, -45, 5, 35, 10]]
    )
    files = [
        [(p[i], R[i]) for i in range(6)],
        [(p[i], R[i]) for i in (3, 2, 1, 0)],
        list(zip(other_p, other_R, strict=True)),
    ]
    with SimProcess("--clock", "sync", "--duration", "0") as sim:
        for n, poses in enumerate(files):
            wps = [{"position": a.tolist(), "rotation": b.tolist()} for a, b in poses]
            f = _json(tmp_path, wps, f"run{n}.json")
            host = start_host(sim.port, "--sync", "--waypoints", str(f))
            out, err = host.communicate(timeout=120)
            assert host.returncode == 0, (n, out + err)
            assert "approach:" in out, (n, out)  # each starts away from where the last ended
            worst = re.search(r"tracking error \|[^|]*\|: max ([\d.]+) mm", out)
            assert worst is not None and float(worst.group(1)) < 1.0, (n, out)
        sim.stop()


def test_the_host_sets_the_second_order_and_it_tracks_the_waypoints(tmp_path):
    """`lsvd-host run --clik 2` writes the CLIK order by SDO before NMT start (the settings it
    then reads say so), and the six waypoints through the wrist singularity are tracked with
    the second-order CLIK too, its own write not taken for another master's: the command within
    2 mm of the trajectory at every cycle (its lag where the acceleration changes: the streamed
    acceleration is the feed-forward's backward difference)."""
    p, R = _poses()
    f = _json(tmp_path, [{"position": p[i].tolist(), "rotation": R[i].tolist()} for i in range(6)])
    with SimProcess("--clock", "sync", "--duration", "0") as sim:
        host = start_host(sim.port, "--sync", "--waypoints", str(f), "--clik", "2")
        out, err = host.communicate(timeout=120)
        summary = sim.stop()
    assert host.returncode == 0, out + err
    assert "node 1 runs the CLIK of order 2 (0x2100:19)" in out
    assert "clik order 2," in out  # the settings read after the write
    assert summary is not None and summary["clik_order"] == 1  # started with, then written
    worst = re.search(r"tracking error \|[^|]*\|: max ([\d.]+) mm", out)
    assert worst is not None and float(worst.group(1)) < 2.0, out
