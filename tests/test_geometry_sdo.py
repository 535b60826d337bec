"""A robot downloaded to a running node over SDO (lsvd.geometry, `lsvd-robot download`; the
node's objects 0x2300-0x230C): against the real simulator node, with the canopen library (an
independent master) beside it. The proof that the node runs the robot: its joint commands, cycle
by cycle in sync mode, equal those of a node started with that robot."""

from __future__ import annotations

import json
import struct
import time
from pathlib import Path

import can
import canopen
import numpy as np
import pytest
from cansim import SimProcess
from lsvd import Robot, geometry, kernel, robot_cli, robotfile
from lsvd.cycles import Cycle
from lsvd.errors import RobotRefused
from lsvd.host import Host
from lsvd.sdo import SdoClient
from test_canopen import Master

HOME = "0,120,-60,0,0,0"  # the irb2000's home, within the kr5's limits too


def _run(sim: SimProcess, robot: str | Robot, cycles: int = 15) -> np.ndarray:
    """NMT start, then `cycles` SYNC-driven cycles of a still target 2 cm from the tool (by the
    robot's own kinematics, as the node holds it in float): the joint commands of each cycle."""

    def answer(host: Host, cycle: int | None) -> Cycle:
        """The cycle the node ran for the SYNC just sent: the one numbered `cycle` (the first
        one when None), however late the frames of an earlier one come."""
        while True:
            for c in host.poll(0.5):
                if cycle is None or c.cycle == cycle:
                    return c

    with can.Bus(**sim.bus_kwargs()) as bus, Host(bus) as host:
        host.start()
        host.send_sync()
        first = answer(host, None)
        T = kernel.forward(robot, first.q, precision="float32")
        goal = T[:3, 3] + np.array([0.0, 0.02, 0.0])
        commands = []
        for k in range(cycles):
            host.send_target(k, goal, T[:3, :3], np.zeros(6))
            host.send_sync()
            commands.append(answer(host, (first.cycle + k + 1) & 0xFFFF).q)
    return np.array(commands)


def _robot_file(g: geometry.RobotGeometry, path: Path) -> Path:
    """A robot file (version 1) of the geometry: the TCP as the flange, no tool."""
    joints = [
        {
            "name": f"joint_{i + 1}",
            "type": "prismatic" if g.prismatic >> i & 1 else "revolute",
            "axis": g.axes[i].tolist(),
            "point": g.points[i].tolist(),
            "lower": float(g.lower[i]),
            "upper": float(g.upper[i]),
            "velocity": float(g.velocity[i]),
            "acceleration": None,  # the firmware's default, velocity over 0.1 s
        }
        for i in range(6)
    ]
    identity = {"rotation": np.eye(3).tolist(), "position": [0.0, 0.0, 0.0]}
    path.write_text(
        json.dumps(
            {
                "format": "lsvd-robot",
                "version": 1,
                "name": g.name,
                "structure": ["pks", "scara"][g.structure],
                "joints": joints,
                "flange": {
                    "rotation": g.tool_rotation.tolist(),
                    "position": g.tool_position.tolist(),
                },
                "tool": identity,
                "mount": identity,
            }
        )
    )
    return path


def test_a_kr5_node_given_the_irb2000_runs_the_irb2000(tmp_path, capsys):
    """`lsvd-robot download` puts an operational kr5 node in pre-operational, writes the irb2000
    (from the firmware's own model of it), commits and reads back; the node's joint commands are
    then, bit for bit, those of a node started as irb2000 from the same pose."""
    arm = _robot_file(geometry.from_firmware("irb2000"), tmp_path / "irb2000.json")
    sim_args = ("--clock", "sync", "--duration", "0", "--q0-deg", HOME)
    with SimProcess(*sim_args, "--robot", "kr5") as sim:
        m = Master(sim)
        m.node.nmt.state = "OPERATIONAL"
        m.node.nmt.wait_for_heartbeat(1.0)
        # one SDO client at a time: canopen's would keep the tool's answers (0x581 is one
        # channel) and take one of them for the answer to its own next request
        m.close()
        status = geometry.download_main(
            [str(arm), *sim.bus_args(), "--node", "1", "--pre-operational"]
        )
        out = capsys.readouterr()
        assert status == 0, out.err
        assert "node 1 runs irb2000: 92 entries written, committed, read back equal" in out.out
        m = Master(sim)
        sdo = m.node.sdo
        assert sdo[0x2300][2].raw == 0 and sdo[0x2300][4].raw == 1 and sdo[0x2300][3].raw == 0
        limits = kernel.limits("irb2000", precision="float32")
        assert [sdo[0x2101][j].raw for j in range(1, 7)] == pytest.approx(limits["qdot_max"])
        m.close()
        downloaded = _run(sim, "irb2000")
    with SimProcess(*sim_args, "--robot", "irb2000") as sim:
        native = _run(sim, "irb2000")
    np.testing.assert_array_equal(downloaded, native)
    assert np.linalg.norm(downloaded[-1] - downloaded[0]) > 1e-3  # it moved


def test_joint_2_parallel_to_joint_1_is_refused_and_the_kr5_runs_on(tmp_path, capsys):
    """The commit checks the whole set as one robot: joint 2 parallel to joint 1 aborts with
    0x06090030, 0x2300:3 holds the firmware's code (LSVD_ERR_SHOULDER) and the node runs the kr5
    it had, cycle for cycle as a node that was never written to. Operational, every write and the
    commit abort with 0x08000022, and the tool says the node is not pre-operational."""
    bad = geometry.from_firmware("irb2000")
    bad.axes[1] = bad.axes[0]
    with SimProcess("--clock", "sync", "--duration", "0", "--robot", "kr5") as sim:
        with can.Bus(**sim.bus_kwargs()) as bus:
            geometry.ensure_pre_operational(bus, 1, put=False)
            with pytest.raises(RobotRefused) as info:
                geometry.download(SdoClient(bus, 1), bad)
        text = str(info.value)
        assert "0x06090030" in text and "joint 2 is not perpendicular to joint 1" in text
        assert info.value.exit_code == 2
        m = Master(sim)
        sdo = m.node.sdo
        assert sdo[0x2300][3].raw == kernel.ERR_SHOULDER and sdo[0x2300][2].raw == 2
        assert [sdo[0x2302][s].raw for s in (4, 5, 6)] == [0.0, 0.0, 1.0]  # the staged set
        kr5 = kernel.limits("kr5", precision="float32")
        assert [sdo[0x2101][j].raw for j in range(1, 7)] == pytest.approx(kr5["qdot_max"])
        kept = _run(sim, "kr5")
        # operational now: no write, no commit
        for index, sub, data in ((0x2302, 1, struct.pack("<f", 1.0)), (0x2300, 1, b"load")):
            with pytest.raises(canopen.SdoAbortedError) as aborted:
                sdo.download(index, sub, data)
            assert aborted.value.code == 0x08000022
        arm = _robot_file(geometry.from_firmware("irb2000"), tmp_path / "irb2000.json")
        status = geometry.download_main([str(arm), *sim.bus_args(), "--node", "1"])
        err = capsys.readouterr().err
        assert status == 2 and "node 1 is operational, not pre-operational" in err, err
        assert sdo[0x2300][4].raw == 0  # nothing was committed
        m.close()
    with SimProcess("--clock", "sync", "--duration", "0", "--robot", "kr5") as sim:
        never_written = _run(sim, "kr5")
    np.testing.assert_array_equal(kept, never_written)


def test_a_node_that_does_not_answer_is_unreachable(tmp_path, capsys):
    """Nothing listens at the bus address: exit status 3, before anything is written."""
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # free, and nothing listens once closed
    arm = _robot_file(geometry.from_firmware("kr5"), tmp_path / "kr5.json")
    bus = ["-i", "socketcand", "-c", "vcan0", "--bus-kwargs", "host=127.0.0.1", f"port={port}"]
    started = time.monotonic()
    assert geometry.download_main([str(arm), *bus]) == 3
    assert "not reachable" in capsys.readouterr().err and time.monotonic() - started < 10


def test_the_robot_file_reading_composes_flange_and_tool(tmp_path):
    """The TCP the node takes is flange x tool (the robot file's terms); a file that is not a
    robot file is refused with a line that says what is wrong (exit status 2)."""
    arm = json.loads(
        _robot_file(geometry.from_firmware("irb2000"), tmp_path / "a.json").read_text()
    )
    turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # Rz(90 deg)
    arm["tool"] = {"rotation": turn.tolist(), "position": [0.0, 0.0, 0.1]}
    g = geometry.from_description(robotfile.from_json(arm))
    flange_r = np.array(arm["flange"]["rotation"])
    flange_p = np.array(arm["flange"]["position"])
    np.testing.assert_allclose(g.tool_rotation, flange_r @ turn)
    np.testing.assert_allclose(g.tool_position, flange_p + 0.1 * flange_r[:, 2])
    assert g.acceleration.tolist() == [0.0] * 6 and g.jerk.tolist() == [0.0] * 6
    arm["joints"] = arm["joints"][:5]
    (tmp_path / "five.json").write_text(json.dumps(arm))
    status = geometry.download_main([str(tmp_path / "five.json"), "-i", "virtual"])
    assert status == 2


def test_a_ceiling_mounted_arm_from_its_urdf_downloaded_runs_as_its_robot_file(tmp_path, capsys):
    """The KUKA KR 16-2 from its URDF (rtb-data), hung from the ceiling: downloaded to a kr5
    node, whose commit builds it with the mount (joint 1 along -z in the URDF, turned by the
    firmware's constructor), the node's joint commands for world-frame targets equal, cycle for
    cycle, those of a node started with the robot file."""
    import rtbdata

    urdf = Path(rtbdata.__file__).parent / "xacro/kuka_description/kuka_kr16/urdf/kr16_2.urdf"
    arm = tmp_path / "kr16.json"
    assert (
        robot_cli.main(
            ["import", str(urdf), "--mount", "0,0,3,3.141592653589793,0,0", "-o", str(arm)]
        )
        == 0
    )
    capsys.readouterr()
    robot = Robot.load(arm)
    home = ",".join(f"{np.degrees(v):.6f}" for v in robotfile.load(arm).home or ())
    sim_args = ("--clock", "sync", "--duration", "0", "--q0-deg", home)
    with SimProcess(*sim_args, "--robot", "kr5") as sim:
        status = robot_cli.main(["download", str(arm), *sim.bus_args(), "--pre-operational"])
        out = capsys.readouterr()
        assert status == 0, out.err
        assert "node 1 runs kuka_kr16_2: 92 entries written" in out.out
        downloaded = _run(sim, robot)
    with SimProcess(*sim_args, "--robot-file", str(arm)) as sim:
        native = _run(sim, robot)
    np.testing.assert_allclose(downloaded, native, atol=1e-6)
    assert np.linalg.norm(downloaded[-1] - downloaded[0]) > 1e-3  # it moved
