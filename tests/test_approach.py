"""The approach to an absolute path's start (lsvd.approach, lsvd.stream): its profile against the
joint and tool limits, sampled finely and differentiated with numpy from the forward kinematics
alone; its end at the IK solution nearest where the arm stands; the refusal of a start out of
reach; and, with real processes, runs one after another against one simulator, each from where
the last left the arm, a simulator started far from the path, and a cell."""

from __future__ import annotations

import itertools
import math
import os
import re
import signal
import struct
import subprocess
import time

import numpy as np
import pytest
from cansim import BUS, HOST_CLI, ROOT, SIM, SimProcess
from lsvd import kernel, paths, protocol, settings
from lsvd.approach import MARGIN, Limits, plan
from lsvd.errors import PathError
from lsvd.simulator import BusServer, Simulator

DT = 1.0 / kernel.defaults().rate_hz
H = 1e-4  # s: the sampling of the profile's check
# (robot, offset of the arm from its home, offset of the start from its home) in rad
MOVES = (
    ("irb2000", (0.0,) * 6, (0.2, -0.1, 0.1, 0.3, 0.4, -0.2)),
    ("irb2000", (0.2, -0.1, 0.1, 0.3, 0.4, -0.2), (-0.3, 0.1, -0.1, -0.4, -0.5, 0.6)),
    ("kr5", (0.0,) * 6, (0.6, -0.2, 0.3, -0.5, 0.4, 0.9)),
    ("irb140", (0.1, 0.0, 0.0, 0.0, 0.3, 0.0), (-0.8, 0.3, -0.2, 1.0, -0.6, -1.2)),
)


def start_of(robot: str, offset) -> tuple[np.ndarray, np.ndarray]:
    """The pose of the arm at its home plus `offset` (a pose it reaches within its limits)."""
    T = kernel.forward(robot, kernel.home(robot) + np.asarray(offset))
    return T[:3, 3].copy(), T[:3, :3].copy()


def vee_log(R: np.ndarray) -> np.ndarray:
    """The rotation vectors of the rotations `R` (N, 3, 3) (small angles: below pi)."""
    c = np.clip((np.trace(R, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0)
    angle = np.arccos(c)
    axis = np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], 1)
    scale = np.where(angle > 1e-12, angle / (2.0 * np.sin(np.maximum(angle, 1e-12))), 0.5)
    return axis * scale[:, None]


def sampled(robot: str, move) -> dict[str, np.ndarray]:
    """The move every H s: the joints, and the tool's pose from kernel.forward, with their time
    derivatives by central differences (the tool's angular velocity from the rotations)."""
    t = np.arange(-3 * H, move.duration + 3 * H, H)
    q = move.at(t)[0]
    T = kernel.forward(robot, q)
    p, R = T[:, :3, 3], T[:, :3, :3]
    d = {"t": t, "q": q, "p": p}
    d["qdot"] = np.gradient(q, H, axis=0)
    d["qddot"] = np.gradient(d["qdot"], H, axis=0)
    d["qdddot"] = np.gradient(d["qddot"], H, axis=0)
    d["v"] = np.gradient(p, H, axis=0)
    d["a"] = np.gradient(d["v"], H, axis=0)
    w = np.zeros_like(p)  # R(t + H) R(t - H)^T = exp(2 H [w]x)
    w[1:-1] = vee_log(R[2:] @ np.transpose(R[:-2], (0, 2, 1))) / (2 * H)
    d["w"] = w
    d["alpha"] = np.gradient(w, H, axis=0)
    inner = slice(4, -4)  # the one-sided differences at the ends left out
    return {k: v[inner] for k, v in d.items()}


@pytest.mark.parametrize(("robot", "here", "there"), MOVES)
def test_the_approach_keeps_the_joint_and_tool_limits_and_ends_at_the_ik_solution(
    robot, here, there
):
    limits = Limits.of(robot)
    q_now = kernel.home(robot) + np.asarray(here)
    start = start_of(robot, there)
    move = plan(robot, q_now, start, limits, DT)
    assert move is not None
    assert move.duration == pytest.approx(round(move.duration / DT) * DT, abs=1e-12)
    # the end: a configuration that puts the tool at the start, the one nearest where the arm
    # stands of every solution, within the joint limits
    T = kernel.forward(robot, move.q_to)
    np.testing.assert_allclose(T[:3, 3], start[0], atol=1e-9)
    np.testing.assert_allclose(T[:3, :3], start[1], atol=1e-9)
    others = [s.q for s in kernel.ik(robot, (start[1], start[0]))]
    assert np.sum((move.q_to - q_now) ** 2) <= min(np.sum((o - q_now) ** 2) for o in others) + 1e-9
    end = move.target(move.duration)
    np.testing.assert_allclose(end.position, start[0], atol=1e-9)
    assert np.all(end.velocity == 0)
    s = sampled(robot, move)
    lim = kernel.limits(robot)
    assert np.all(s["q"] >= lim["q_min"] - 1e-12) and np.all(s["q"] <= lim["q_max"] + 1e-12)
    ratios = {}
    for name, bound in (("qdot", limits.qdot), ("qddot", limits.qddot), ("qdddot", limits.qdddot)):
        ratios[name] = float(np.max(np.abs(s[name]) / bound))
    for name, bound in (
        ("v", limits.speed),
        ("w", limits.angular_speed),
        ("a", limits.accel),
        ("alpha", limits.angular_accel),
    ):
        ratios[name] = float(np.max(np.linalg.norm(s[name], axis=1)) / bound)
    # every peak within MARGIN of its limit (the sampled check, 2 % for the differences), and
    # the binding one near it: the duration is the shortest the limits allow, to a period
    assert max(ratios.values()) <= MARGIN * 1.02, ratios
    assert max(ratios.values()) >= MARGIN * 0.9, ratios
    # the feed-forward of each target is the derivative of its pose
    for i in range(0, len(s["t"]), 97):
        tg = move.target(float(s["t"][i]))
        np.testing.assert_allclose(tg.position, s["p"][i], atol=1e-12)
        np.testing.assert_allclose(tg.velocity[:3], s["v"][i], atol=1e-6)
        np.testing.assert_allclose(tg.velocity[3:], s["w"][i], atol=1e-5)


def test_the_node_limits_set_the_duration():
    """Limits.of takes the node's settings (read by SDO) over the firmware's defaults: a tool
    speed limit a tenth of the default's makes the move slower, and within it."""
    robot, here, there = MOVES[0]
    tool_speed = next(s for s in settings.SETTINGS if (s.index, s.sub) == (0x2100, 8))
    node = settings.NodeSettings({tool_speed: struct.pack("<f", 0.1)})
    limits = Limits.of(robot, node)
    assert limits.speed == pytest.approx(0.1) and limits.accel == Limits.of(robot).accel
    q_now = kernel.home(robot) + np.asarray(here)
    fast = plan(robot, q_now, start_of(robot, there), Limits.of(robot), DT)
    slow = plan(robot, q_now, start_of(robot, there), limits, DT)
    assert fast is not None and slow is not None and slow.duration > fast.duration
    s = sampled(robot, slow)
    peak = float(np.max(np.linalg.norm(s["v"], axis=1)))
    assert 0.9 * MARGIN * 0.1 <= peak <= 1.02 * MARGIN * 0.1


def test_no_approach_when_the_arm_is_at_the_start():
    robot, _, there = MOVES[0]
    q = kernel.home(robot) + np.asarray(there)
    assert plan(robot, q, start_of(robot, there), Limits.of(robot), DT) is None
    # another configuration of the same pose is at the start too: the path is Cartesian
    other = kernel.ik(robot, kernel.forward(robot, q))[-1].q
    assert np.max(np.abs(other - q)) > 0.1
    assert plan(robot, other, start_of(robot, there), Limits.of(robot), DT) is None


def test_a_start_out_of_reach_is_refused():
    robot = "irb2000"
    _, R = start_of(robot, (0.0,) * 6)
    with pytest.raises(PathError, match="no joint configuration within the joint limits"):
        plan(robot, kernel.home(robot), (np.array([5.0, 0.0, 1.0]), R), Limits.of(robot), DT)


def write_csv(path, robot: str, offset, shift, seconds: float = 2.0) -> tuple[np.ndarray, ...]:
    """A CSV path of robot's poses: a straight line `shift` (m) from the pose at its home plus
    `offset`, orientation held; returns its first and last positions and its rotation."""
    p0, R = start_of(robot, offset)
    qw, qx, qy, qz = protocol.quaternion_from_rotation(R)
    rows = ["t,x,y,z,qw,qx,qy,qz"]
    for k in range(21):
        p = p0 + np.asarray(shift) * k / 20
        rows.append(",".join(f"{v:.12g}" for v in (seconds * k / 20, *p, qw, qx, qy, qz)))
    path.write_text("\n".join(rows) + "\n")
    return p0, p0 + np.asarray(shift), R


def host(bus_args: list[str], *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*HOST_CLI, "run", *bus_args, "--quiet", *args],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
    )


APPROACH = re.compile(  # the summary's line
    r"  approach: ([\d.]+) s joint move to the path's start, ([\d.]+) mm and ([\d.]+) degrees "
    r"away"
)
HELD = re.compile(r"; (\d+) targets, (\d+) cycles \(not in the path's figures\)")
STDERR = re.compile(r"approach of node (\d+): ([\d.]+) s joint move to the path's start")


def test_runs_one_after_another_against_one_simulator_each_start_from_where_the_last_left(
    tmp_path,
):
    """Three `lsvd-host run --path FILE.csv --sync` against one running simulator, the
    paths' starts more than 0.1 m and 0.5 rad apart: each approaches its start from where the
    previous run left the arm (the previous path's end, as far from this start as the CSVs say)
    and exits 0; the path's own figures do not count the approach."""
    robot = "irb2000"
    specs = [MOVES[0][2], MOVES[1][2], (0.5, 0.2, 0.0, 0.8, 0.3, -0.6)]
    shifts = [(0.0, 0.1, 0.0), (0.1, 0.0, 0.0), (0.0, 0.0, 0.1)]
    files, poses = [], []
    for i, (offset, shift) in enumerate(zip(specs, shifts, strict=True)):
        files.append(tmp_path / f"path{i}.csv")
        poses.append(write_csv(files[-1], robot, offset, shift))
    for (_, end, Ra), (start, _, Rb) in itertools.pairwise(poses):
        assert np.linalg.norm(start - end) > 0.1
        assert math.acos((np.trace(Ra.T @ Rb) - 1) / 2) > 0.5
    home = kernel.forward(robot, kernel.home(robot))
    was = (home[:3, 3], home[:3, :3])
    with SimProcess("--scenario", "stream", "--clock", "sync", "--duration", "0") as sim:
        runs = [
            host(sim.bus_args(), "--path", str(f), "--sync", "--duration", "2.5") for f in files
        ]
        sim.stop()
    for r, (start, end, R) in zip(runs, poses, strict=True):
        assert r.returncode == 0, r.stdout + r.stderr
        assert STDERR.search(r.stderr), r.stderr
        m = APPROACH.search(r.stdout)
        assert m, r.stdout
        # where the arm stood: the previous path's end (or the simulator's home), to the
        # tracking error and the wire's rounding
        assert float(m.group(2)) == pytest.approx(np.linalg.norm(start - was[0]) * 1e3, abs=1.0)
        turn = math.degrees(math.acos(np.clip((np.trace(was[1].T @ R) - 1) / 2, -1, 1)))
        assert float(m.group(3)) == pytest.approx(turn, abs=1.0)
        assert "350 of 350 targets streamed" in r.stdout, r.stdout
        counted = HELD.search(r.stdout)
        assert counted is not None and counted.group(1) == counted.group(2), r.stdout
        n = int(counted.group(1))  # the approach's periods, every one answered
        assert n / 140 == pytest.approx(float(m.group(1)), abs=0.006)
        assert f"{350 + n + 1} cycles received (0 lost, 0 incomplete" in r.stdout, r.stdout
        worst = re.search(r"tracking error \|[^|]*\|: max ([\d.]+) mm", r.stdout)
        assert worst is not None and float(worst.group(1)) < 5.0, r.stdout
        was = (end, R)


@pytest.mark.parametrize("approach", [True, False])
def test_a_simulator_that_stands_far_from_the_path(tmp_path, approach):
    """The simulator at its home, the path's start 0.15 m and 0.5 rad away, in real time: the
    approach brings the arm there and the run follows the path (exit 0); without it
    (--no-approach) the controller refuses the path's targets as jumps (exit 6)."""
    robot = "irb2000"
    csv = tmp_path / "far.csv"
    start, _, _ = write_csv(csv, robot, (0.3, -0.2, 0.2, 0.3, 0.4, -0.2), (0.0, 0.1, 0.0))
    home = kernel.forward(robot, kernel.home(robot))[:3, 3]
    assert np.linalg.norm(start - home) > 0.1
    args = ["--path", str(csv), "--duration", "2.5"] + ([] if approach else ["--no-approach"])
    with SimProcess("--scenario", "stream", "--clock", "realtime", "--duration", "0") as sim:
        r = host(sim.bus_args(), *args)
        sim.stop()
    if approach:
        assert r.returncode == 0, r.stdout + r.stderr
        assert STDERR.search(r.stderr) and APPROACH.search(r.stdout), r.stdout + r.stderr
    else:
        assert r.returncode == 6, r.stdout + r.stderr
        assert "targets rejected by the controller (jump" in r.stdout, r.stdout
        assert "approach" not in r.stderr, r.stderr


def test_a_cell_approaches_each_start_and_starts_the_paths_together(tmp_path):
    """Three arms on one bus, two of them given CSV paths whose starts are far from where they
    stand, the third the paper's (relative) path: each CSV node makes its own approach, of its
    own duration; every path starts after the longest, the others holding their pose, so every
    node streams the same number of approach targets; each exits 0."""
    arms = ((5, "irb2000", (0.2, -0.1, 0.1, 0.3, 0.4, -0.2)), (6, "kr5", (0.6, -0.2, 0.3, 0, 0, 0)))
    given = []
    for n, robot, offset in arms:
        f = tmp_path / f"node{n}.csv"
        write_csv(f, robot, offset, (0.0, 0.05, 0.0))
        given += ["--node-id", str(n), "--robot", robot, "--path", str(f)]
    given += ["--node-id", "7", "--robot", "irb140", "--path", "paper"]
    with BusServer(exe=BUS) as server:
        sims = [
            Simulator(
                [
                    *server.join_args(),
                    *("--node-id", str(n), "--robot", robot, "--scenario", "stream"),
                    *("--clock", "sync", "--duration", "0", "--heartbeat-ms", "1000"),
                ],
                sim=SIM,
            )
            for n, robot in ((5, "irb2000"), (6, "kr5"), (7, "irb140"))
        ]
        r = host(server.bus_args(), *given, "--sync", "--duration", "1", "--heartbeat-ms", "1000")
        for s in sims:
            s.stop()
        server.stop()
    assert r.returncode == 0, r.stdout + r.stderr
    assert "3 nodes on one bus, exit 0 (node 5 0, node 6 0, node 7 0)" in r.stdout, r.stdout
    moves = {int(n): float(t) for n, t in STDERR.findall(r.stderr)}
    assert sorted(moves) == [5, 6] and moves[5] != moves[6], r.stderr
    held = HELD.findall(r.stdout)
    assert len(held) == 3 and len(set(held)) == 1 and held[0][0] == held[0][1], r.stdout
    assert int(held[0][0]) / 140 == pytest.approx(max(moves.values()), abs=0.006)
    assert r.stdout.count("140 of 140 targets streamed") == 3, r.stdout


def test_an_absolute_path_names_its_start(tmp_path):
    """The start pose: a CSV path's first pose (its target at t = 0, also when its first time
    is later); an absolute path without start_pose() its target at t = 0; a relative path
    none."""
    f = tmp_path / "p.csv"
    f.write_text("t,x,y,z,qw,qx,qy,qz\n0.5,0.1,0.2,1.3,0,1,0,0\n1.5,0.2,0.2,1.3,0,1,0,0\n")
    csv = paths.CsvPath(f)
    p, R = paths.start_pose(csv)
    np.testing.assert_array_equal(p, [0.1, 0.2, 1.3])
    np.testing.assert_array_equal(R, np.diag([1.0, -1.0, -1.0]))
    first = csv.target(0.0, np.zeros(3), np.eye(3))
    np.testing.assert_array_equal(first.position, p)

    class Fixed:
        absolute = True

        def target(self, t, p0, R0):
            return paths.Target(np.array([0.3, 0.0, 1.0 + t]), np.eye(3), np.zeros(6))

    p, R = paths.start_pose(Fixed())
    np.testing.assert_array_equal(p, [0.3, 0.0, 1.0])
    assert paths.start_pose(paths.PAPER) is None


def test_the_node_settings_set_the_approach_over_can(tmp_path):
    """The approach keeps the node's own limits, read by SDO before NMT start: a simulator given
    --tool-speed-max 0.2 (and so a tool acceleration limit of K 0.2 / 2) gets the approach that
    plan() gives for those limits, slower than the firmware defaults' one."""
    robot = "irb2000"
    csv = tmp_path / "p.csv"
    start, _, R = write_csv(csv, robot, MOVES[0][2], (0.0, 0.1, 0.0))
    with SimProcess(
        "--scenario", "stream", "--clock", "sync", "--duration", "0", "--tool-speed-max", "0.2"
    ) as sim:
        r = host(sim.bus_args(), "--path", str(csv), "--sync", "--duration", "2.5")
        sim.stop()
    assert r.returncode == 0, r.stdout + r.stderr
    m = APPROACH.search(r.stdout)
    counted = HELD.search(r.stdout)
    assert m and counted, r.stdout
    d = Limits.of(robot)
    slow = Limits(d.qdot, d.qddot, d.qdddot, 0.2, d.angular_speed, 20 * 0.2 / 2, d.angular_accel)
    q = kernel.home(robot)
    want = plan(robot, q, (start, R), slow, DT)
    fast = plan(robot, q, (start, R), d, DT)
    assert want is not None and fast is not None and want.duration > fast.duration * 1.5
    assert int(counted.group(1)) == pytest.approx(round(want.duration / DT), abs=1)


def test_a_start_out_of_reach_ends_the_run_with_exit_2(capsys):
    """An absolute path whose start no joint configuration reaches (a path that was not checked
    pose by pose, as a CSV is before the bus is opened): the stream refuses it when it begins,
    before any target, with exit 2 and the reason in the summary."""
    from lsvd import session
    from lsvd.host import open_bus

    class Far:
        absolute = True

        def start_pose(self):
            return np.array([5.0, 0.0, 1.0]), np.eye(3)

        def target(self, t, p0, R0):
            return paths.Target(np.array([5.0, 0.0, 1.0]), np.eye(3), np.zeros(6))

    options = session.RunOptions(sync=True, duration=1.0, quiet=True)
    arm = session.Arm(1, "irb2000", "far")
    with SimProcess("--scenario", "stream", "--clock", "sync", "--duration", "0") as sim:
        config = sim.bus_kwargs()
        with session.Session(options, [(arm, Far())]) as s:
            s.stream(lambda: open_bus(**config))
        status = s.finish()
        sim.stop()
    out = capsys.readouterr().out
    assert status == 2, out
    assert "0 of 140 targets streamed" in out and "no joint configuration" in out, out


def test_the_help_names_the_option():
    r = subprocess.run(
        [*HOST_CLI, "run", "--help"], capture_output=True, text=True, cwd=ROOT, timeout=60
    )
    assert r.returncode == 0 and "--no-approach" in r.stdout
    assert "IK solution nearest" in " ".join(r.stdout.split())


def test_a_stall_of_the_node_in_the_approach_starts_it_again_from_the_robot(tmp_path):
    """The simulator stopped (SIGSTOP) for 0.8 s in the approach, in real time: the robot stood
    while the approach's clock went on, farther from its next target than --resume-max; the
    approach starts again from where the robot is (an absolute path would stop the stream), and
    the path is followed after it. Exit 6 all the same: the node's loop stalled (EMCY 0x6110),
    a problem of the run. The low tool angular speed limit makes the approach long enough to
    be stopped in."""
    robot = "irb2000"
    csv = tmp_path / "p.csv"
    write_csv(csv, robot, MOVES[1][2], (0.0, 0.1, 0.0))
    with SimProcess(
        *("--scenario", "stream", "--clock", "realtime", "--duration", "0"),
        *("--heartbeat-ms", "1000", "--tool-angular-speed-max", "1"),
    ) as sim:
        args = ["--quiet", "--heartbeat-ms", "1000", "--resume-max", "0.01", "--path", str(csv)]
        proc = subprocess.Popen(
            [*HOST_CLI, "run", *sim.bus_args(), *args, "--duration", "2.5"],
            cwd=ROOT,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        assert proc.stderr is not None
        first = proc.stderr.readline()  # the approach's line, said as it starts
        m = STDERR.search(first)
        assert m, first
        time.sleep(float(m.group(2)) / 4)
        os.kill(sim.proc.pid, signal.SIGSTOP)
        time.sleep(0.8)
        os.kill(sim.proc.pid, signal.SIGCONT)
        out, err = proc.communicate(timeout=120)
        sim.stop()
    assert proc.returncode == 6, out + first + err
    assert "the node's control loop stalled (EMCY 0x6110)" in err, err
    assert "the approach of node 1 starts again from where the robot is" in err, err
    assert re.search(r"started again 1 times", out), out
    assert "350 of 350 targets streamed" in out, out
    final = re.search(r"tracking error \|[^|]*\|: max [\d.]+ mm, final ([\d.]+) mm", out)
    assert final is not None and float(final.group(1)) < 1.0, out
