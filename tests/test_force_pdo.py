"""The measured wrench on the bus and a host run that presses (issue 33): Wrench1..2 (TPDO7-8)
decoded by cantools and read through canopen's PDO API from a real lsvd-sim, and `lsvd-host run
--force 10` against the simulator's table, its law written by SDO before NMT start."""

from __future__ import annotations

import csv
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
