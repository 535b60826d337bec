"""The measured wrench on the bus and a host run that presses: Wrench1..2 (TPDO7-8)
decoded by cantools and read through canopen's PDO API from a real lsvd-sim, and `lsvd-host run
--force 10` against the simulator's table, its law written by SDO before NMT start."""

from __future__ import annotations

import csv
import json
import re
import subprocess
import time

import can
import canopen
import numpy as np
import pytest
from cansim import HOST_CLI, ROOT, SimProcess
from lsvd import kernel, protocol, wire

ROBOT = "irb2000"
EDS = str(ROOT / "firmware" / "lsvd.eds")


def test_the_wrench_tpdos_decode_with_cantools_and_canopen():
    """In sync mode, a 2 kg tool the simulator tells the controller of, no noise: each cycle's
    Wrench1..2 decode with the DBC into the sensor's bias (--ft-bias's default), the wrench
    left after the tool's gravity, to half the wire's step, the same every cycle; canopen's
    tpdo.read() of the node's own mapping names the same objects, and its raw values are
    cantools' integers."""
    args = ["--clock", "sync", "--duration", "0", "--ft-noise", "0,0", "--tool-mass", "2"]
    with SimProcess(*args) as sim:
        network = canopen.Network()
        network.connect(**sim.bus_kwargs())
        node = network.add_node(1, EDS)
        node.tpdo.read()
        names = [[v.od.index, v.od.subindex] for v in node.tpdo[7].map]
        assert names == [[0x2002, 1], [0x2004, 1], [0x2004, 2], [0x2004, 3]]
        assert [v.od.subindex for v in node.tpdo[8].map] == [1, 4, 5, 6]
        with can.Bus(**sim.bus_kwargs()) as watcher:
            node.nmt.state = "OPERATIONAL"
            time.sleep(0.2)
            for _ in range(20):
                network.sync.transmit()
                time.sleep(0.01)
            time.sleep(0.2)
            seen = list(iter(lambda: watcher.recv(0.05), None))
            node.tpdo[7].wait_for_reception(1.0)
            via_canopen = [node.tpdo[7].map[k].raw for k in range(1, 4)]
        network.disconnect()
    db = protocol.database()
    ids = {db.get_message_by_name(n).frame_id: n for n in ("Wrench1", "Wrench2")}
    assert set(ids) == {0x3C1, 0x4C1}
    frames = [m for m in seen if m.arbitration_id in ids]
    decoded = [db.decode_message(m.arbitration_id, m.data) for m in frames]
    forces = np.array([[d["fx"], d["fy"], d["fz"]] for d in decoded if "fx" in d])
    torques = np.array([[d["tx"], d["ty"], d["tz"]] for d in decoded if "tx" in d])
    assert len(forces) >= 15 and len(torques) >= 15
    # the arm holds still: the same reading each cycle, to the wire's step
    assert (
        np.ptp(forces, axis=0).max() <= wire.FORCE and np.ptp(torques, axis=0).max() <= wire.TORQUE
    )
    # the controller knows the tool (the simulator tells it): the compensated wrench is the bias,
    # to half the wire's step and the two gravities' difference (the simulator's 9.81 m/s^2,
    # the firmware's standard 9.80665) on the 2 kg at its 5 cm
    dg = 2 * (9.81 - 9.80665)
    assert forces[-1] == pytest.approx([0.8, -0.5, 1.2], abs=wire.FORCE / 2 + dg)
    assert torques[-1] == pytest.approx([0.02, -0.01, 0.03], abs=wire.TORQUE / 2 + 0.05 * dg)
    raw = [v / wire.FORCE for v in forces[-1]]
    assert raw == [round(r) for r in raw]
    assert via_canopen == [round(v / wire.FORCE) for v in forces[-1]]  # the raw integers


Q0 = np.radians([0, 120, -60, 0, 40, 0])  # away from the singularities (lsvd.tools.touch)


def _line(T: np.ndarray, seconds: float, path) -> None:
    """A CSV path: 3 cm along the world's y from the pose T in ``seconds``, T's orientation
    (radial at Q0, whose wrist centre is above the base: along x the shoulder region acts)."""
    from scipy.spatial.transform import Rotation

    qx, qy, qz, qw = Rotation.from_matrix(T[:3, :3]).as_quat()
    x0, y0, z = T[:3, 3]
    with open(path, "w") as f:
        f.write("t,x,y,z,qw,qx,qy,qz\n")
        for t in np.arange(0.0, seconds + 1e-9, 0.05):
            y = y0 - 0.03 * t / seconds
            f.write(f"{t:.3f},{x0:.6f},{y:.6f},{z:.6f},{qw:.9f},{qx:.9f},{qy:.9f},{qz:.9f}\n")


@pytest.mark.parametrize("frame", ["world", "tool"])
def test_a_force_run_presses_the_surface_at_ten_newtons(tmp_path, frame):
    """The arm at rest at Q0 with the sensor's default bias; a surface 5 mm away along the push
    (a spring of 50 kN/m): the world's -z, a table below the tool point, or the tool's z, a
    plane ahead of it, normal -z6; a path 3 cm along y from there. `lsvd-host run --force 10`
    tares the sensor (done at the node's first reading), writes the law, approaches, presses:
    the summary's mean push over the cycles in contact is within 10 % of 10 N, the CSV's wrench
    columns give the same push over the last two seconds (the sensor frame's reading turned
    into the world's by the commands' forward kinematics, independently of the host's sum),
    and the simulator's own contact force agrees; the path's error across the push is below
    1 mm; exit 0."""
    T = kernel.forward(ROBOT, Q0)
    p, z6 = T[:3, 3], T[:3, 2]
    if frame == "world":
        surface = f"plane:z={p[2] - 0.005:.9f}"
        d = np.array([0, 0, -1.0])
    else:
        q = p + 0.005 * z6
        surface = "plane:p={:.9f},{:.9f},{:.9f},n={:.9f},{:.9f},{:.9f}".format(*q, *-z6)
        d = z6
    path = tmp_path / "line.csv"
    _line(T, 6.0, path)
    log = tmp_path / "run.csv"
    sim_log = tmp_path / "sim.csv"
    q0 = ",".join(f"{v:g}" for v in np.degrees(Q0))
    sim_args = ["--clock", "sync", "--duration", "0", "--q0-deg", q0, "--contact", surface]
    with SimProcess(*sim_args, "--log", str(sim_log)) as sim:
        r = subprocess.run(
            [
                *HOST_CLI,
                *sim.host_args(),
                "--path",
                str(path),
                "--sync",
                "--duration",
                "6",
                "--force",
                "10",
                "--force-frame",
                frame,
                "--log",
                str(log),
                "--quiet",
            ],
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=120,
        )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "tared (0x2401)" in r.stdout, r.stdout
    m = re.search(r"mean ([\d.]+) N of 10 N, RMS error ([\d.]+) N, peak ([\d.]+) N", r.stdout)
    assert m, r.stdout
    assert abs(float(m[1]) - 10.0) <= 1.0
    # the path's error across the push (the 5 mm to the surface are the force's)
    across = re.search(r"across the push: max ([\d.]+) mm", r.stdout)
    assert across and float(across[1]) < 1.0, r.stdout
    rows = list(csv.DictReader(open(log)))
    q = np.array([[float(row[f"q{k}"]) for k in range(1, 7)] for row in rows])
    f = np.array([[float(row[a]) for a in ("fx", "fy", "fz")] for row in rows])
    world = np.einsum("nij,nj->ni", kernel.forward(ROBOT, q)[:, :3, :3], f)
    push = -world @ d  # the tool's push is the reading's opposite
    last = push[-len(push) // 3 :]  # the last two seconds: pressing
    assert abs(last.mean() - 10.0) <= 1.0
    sim_rows = list(csv.DictReader(open(sim_log)))
    contact = np.array([[float(row[f"cf{a}"]) for a in "xyz"] for row in sim_rows])
    assert abs(-(contact[-len(contact) // 3 :] @ d).mean() - 10.0) <= 1.0


def _press(tmp_path, path_args: list[str], *surfaces: str, extra: tuple[str, ...] = ()):
    """`lsvd-host run --force 10` (world frame) from Q0 against the simulator's `surfaces`, sync
    mode; the completed process and the simulator's CSV rows."""
    sim_log = tmp_path / "sim.csv"
    q0 = ",".join(f"{v:g}" for v in np.degrees(Q0))
    contacts = [a for s in surfaces for a in ("--contact", s)]
    sim_args = ["--clock", "sync", "--duration", "0", "--q0-deg", q0, *contacts]
    with SimProcess(*sim_args, "--log", str(sim_log)) as sim:
        r = subprocess.run(
            [*HOST_CLI, *sim.host_args(), *path_args, "--sync", "--force", "10", *extra],
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=120,
        )
    return r, list(csv.DictReader(open(sim_log)))


def test_a_box_on_the_pressed_path_trips_the_guard_and_the_arm_stays_stopped(tmp_path):
    """Pressing 10 N on the table along -y at 5 mm/s into a box (50 kN/m) half way, with the
    host's --force-max 30: the guard trips (EMCY 0xFF0C), the stop latches while the host goes
    on streaming the path into the box (the tool moves no further, no push above the trip's
    reading and one sample's rise), and the run exits 6 naming the guard."""
    T = kernel.forward(ROBOT, Q0)
    p = T[:3, 3]
    table = f"plane:z={p[2] - 0.005:.9f}"
    face = p[1] - 0.015  # the box's +y face, across the path
    lo = f"{p[0] - 0.05:.9f},{face - 0.1:.9f},{p[2] - 0.05:.9f}"
    hi = f"{p[0] + 0.05:.9f},{face:.9f},{p[2] + 0.05:.9f}"
    path = tmp_path / "line.csv"
    _line(T, 6.0, path)
    args = ["--path", str(path), "--duration", "6", "--force-max", "30", "--quiet"]
    r, rows = _press(tmp_path, args, table, f"box:min={lo},max={hi}")
    assert r.returncode == 6, r.stdout + r.stderr
    assert "guard 30 N (0x2400:6)" in r.stdout
    assert "the force guard tripped 1 times (EMCY 0xFF0C" in r.stdout, r.stdout
    # the guard reads |f|: the table's normal force and friction and the box's push together
    push = np.array([np.linalg.norm([float(row[f"cf{a}"]) for a in "xyz"]) for row in rows])
    y = np.array([float(row["y"]) for row in rows])
    status = np.array([int(row["status"]) for row in rows])
    trip = int(np.argmax(status == 12))
    assert status[trip] == 12 and push[trip - 1] <= 30.0 < push[trip]
    assert (status[trip:] == 12).all(), "the stop latches"
    rise = 5e4 * 0.005 / 140  # N: the box's spring over one sample at the path's 5 mm/s
    assert push.max() <= push[trip] + rise
    assert np.ptp(y[trip + 2 :]) < 1e-6, "the tool moves no further"


def test_waypoints_press_as_a_path_does(tmp_path):
    """A waypoints file (the same 3 cm along -y, one segment at 5 mm/s) pressed with --force 10:
    the push over the cycles in contact is within 10 % of 10 N, the path across the push within
    1 mm, exit 0."""
    from scipy.spatial.transform import Rotation

    T = kernel.forward(ROBOT, Q0)
    p = T[:3, 3]
    qx, qy, qz, qw = Rotation.from_matrix(T[:3, :3]).as_quat()
    wp = tmp_path / "press.json"
    wp.write_text(
        json.dumps(
            {
                "format": "lsvd-waypoints",
                "version": 1,
                "waypoints": [
                    {"position": list(p), "quaternion": [qw, qx, qy, qz]},
                    {
                        "position": [p[0], p[1] - 0.03, p[2]],
                        "quaternion": [qw, qx, qy, qz],
                        "speed": 0.005,
                    },
                ],
            }
        )
    )
    r, rows = _press(tmp_path, ["--waypoints", str(wp)], f"plane:z={p[2] - 0.005:.9f}")
    assert r.returncode == 0, r.stdout + r.stderr
    m = re.search(r"mean ([\d.]+) N of 10 N", r.stdout)
    assert m and abs(float(m[1]) - 10.0) <= 1.0, r.stdout
    across = re.search(r"across the push: max ([\d.]+) mm", r.stdout)
    assert across and float(across[1]) < 1.0, r.stdout
    normal = np.array([float(row["cfz"]) for row in rows])
    assert abs(normal[-len(normal) // 3 :].mean() - 10.0) <= 1.0
