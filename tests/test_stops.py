"""Settings a bus client cannot loosen, and stops that decelerate: the `canopen` library as an
adversary on the bus, against lsvd-sim in sync mode (one cycle per SYNC, so every figure is
exact whatever the machine's load), the motion measured from the simulator's own log."""

from __future__ import annotations

import struct
import subprocess
import time
from pathlib import Path

import can
import canopen
import numpy as np
import pytest
from cansim import HOST_CLI, SimProcess
from lsvd import kernel, protocol
from lsvd.host import Host
from simrun import log_rows

EDS = str(protocol.eds_path())
DT = 1 / 140
LOW, HIGH, MAX_MIN, STATE = 0x06090032, 0x06090031, 0x06090036, 0x08000022


class Master:
    """canopen's Network and RemoteNode on the simulator's bus."""

    def __init__(self, sim: SimProcess) -> None:
        self.network = canopen.Network()
        self.network.connect(
            interface="socketcand", channel="vcan0", host="127.0.0.1", port=sim.port, tcp_tune=True
        )
        self.node = canopen.RemoteNode(1, EDS)
        self.network.add_node(self.node)

    def close(self) -> None:
        self.network.disconnect()


def _abort(call) -> int:
    with pytest.raises(canopen.SdoAbortedError) as info:
        call()
    return int(info.value.code)


def _real(x: float) -> bytes:
    return struct.pack("<f", x)


@pytest.fixture
def adversary():
    with SimProcess("--clock", "sync", "--duration", "0") as sim:
        m = Master(sim)
        yield m
        m.close()


def test_a_negative_joint_speed_limit_is_refused_and_the_old_one_stays(adversary):
    sdo = adversary.node.sdo
    before = sdo[0x2101][1].raw
    assert _abort(lambda: sdo.download(0x2101, 1, _real(-1.0))) == LOW
    assert sdo[0x2101][1].raw == before == pytest.approx(2.01)


def test_no_bus_client_loosens_or_removes_a_limit(adversary):
    """Every safety limit of the dictionary, written 0 (off) or looser than at power-on: refused
    with the side it fails on, the value kept; tighter: accepted and counted."""
    sdo = adversary.node.sdo
    limits = [(0x2100, s) for s in (5, 6, 8, 9, 10, 11)]
    limits += [(index, j) for index in (0x2101, 0x2102, 0x2103) for j in range(1, 7)]
    for index, sub in limits:
        power_on = sdo[index][sub].raw
        assert power_on > 0, (hex(index), sub)
        assert _abort(lambda i=index, s=sub: sdo.download(i, s, _real(0.0))) == LOW
        assert _abort(lambda i=index, s=sub, v=power_on: sdo.download(i, s, _real(2 * v))) == HIGH
        assert sdo[index][sub].raw == power_on
    changes = sdo[0x2200][13].raw
    sdo[0x2100][8].raw = 0.5  # the tool speed, tightened
    sdo[0x2102][1].raw = 5.0  # joint 1's acceleration, tightened
    sdo[0x2103][1].raw = 100.0  # joint 1's jerk, tightened
    assert sdo[0x2100][8].raw == 0.5 and sdo[0x2102][1].raw == 5.0
    assert sdo[0x2103][1].raw == 100.0
    assert sdo[0x2200][13].raw == changes + 3
    sdo[0x2100][8].raw = 0.8  # back toward the description's 1 m/s: allowed
    assert _abort(lambda: sdo.download(0x2100, 8, _real(1.2))) == HIGH  # never past it


def test_nonsense_settings_are_refused_with_their_abort_codes(adversary):
    """The adversary's values of the issue: K = 1e30, eps 3.4e38, a tiny speed or acceleration
    limit (the arm would freeze while reporting tracking), a timeout of 1e6 cycles, a Servo
    hard stop below its lower threshold."""
    sdo = adversary.node.sdo
    assert _abort(lambda: sdo.download(0x2100, 3, _real(1e30))) == HIGH
    assert _abort(lambda: sdo.download(0x2100, 2, _real(3.4e38))) == HIGH
    assert _abort(lambda: sdo.download(0x2101, 1, _real(1e-45))) == LOW
    assert _abort(lambda: sdo.download(0x2100, 8, _real(1e-45))) == LOW
    assert _abort(lambda: sdo.download(0x2100, 10, _real(1e-45))) == LOW
    assert _abort(lambda: sdo.download(0x2100, 4, struct.pack("<I", 1_000_000))) == HIGH
    assert _abort(lambda: sdo.download(0x2100, 14, _real(5.0))) == MAX_MIN
    assert _abort(lambda: sdo.download(0x2100, 1, b"\x09")) == HIGH  # method 9
    assert sdo[0x2100][3].raw == 20.0 and sdo[0x2100][4].raw == 3


def _cycles(master: Master) -> int:
    return int(master.node.sdo[0x2200][1].raw)


def _syncs(master: Master, host: Host, n: int) -> None:
    """n cycles, each confirmed by the node's own cycle counter before the next SYNC."""
    for _ in range(n):
        want = _cycles(master) + 1
        host.send_sync()
        end = time.monotonic() + 5.0
        while _cycles(master) < want:
            assert time.monotonic() < end, "the node ran no cycle"
        host.poll(0.0)


def _move(master: Master, host: Host, cycles: int = 70) -> tuple[int, np.ndarray]:
    """Operational, then a target moving at 0.5 m/s along y (with its feed-forward) for
    `cycles` SYNCs; returns the next counter and the last joint command."""
    host.start()
    host.send_sync()
    first = []
    while not first:
        first = host.poll(0.5)
    T = kernel.forward("irb2000", first[-1].q, precision="float32")
    v = np.array([0.0, 0.5, 0.0])
    q = first[-1].q
    for k in range(cycles):
        host.send_target(k, T[:3, 3] + v * (k + 1) * DT, T[:3, :3], np.r_[v, 0, 0, 0])
        host.send_sync()
        got = []
        while not got:
            got = host.poll(0.5)
        q = got[-1].q
    return cycles, q


def _motion(log: Path) -> dict[str, np.ndarray]:
    rows = log_rows(log)
    qd = np.array([[r[f"qd{j}"] for j in range(1, 7)] for r in rows])
    xyz = np.array([[r["x"], r["y"], r["z"]] for r in rows])
    return {"qd": qd, "xyz": xyz}


def _check_bounded(log: Path, after: int) -> dict[str, float]:
    """The whole run within the joint accelerations and jerks (the commanded rates' first and
    second differences) and the tool's 10 m/s^2 (second differences of the logged tool
    positions, 10% for the path's curvature); the arm at rest at the end. Returns the
    figures."""
    lim = kernel.limits("irb2000", precision="float32")
    m = _motion(log)
    joint = np.abs(np.diff(m["qd"], axis=0)) / DT
    jerk = np.abs(np.diff(m["qd"], 2, axis=0)) / DT**2
    assert np.all(jerk <= lim["qdddot_max"] * (1 + 1e-3)), (jerk / lim["qdddot_max"]).max()
    tool = np.linalg.norm(np.diff(m["xyz"], 2, axis=0), axis=1) / DT**2
    speed = np.linalg.norm(np.diff(m["xyz"], axis=0), axis=1) / DT
    assert np.all(joint <= lim["qddot_max"] * (1 + 1e-4)), (joint / lim["qddot_max"]).max()
    assert tool.max() <= 10.0 * 1.1, tool.max()
    assert np.all(m["qd"][-5:] == 0), "not at rest at the end"
    moving = speed[after - 1]
    rest = after + int(np.argmax(np.all(m["qd"][after:] == 0, axis=1)))
    distance = float(np.linalg.norm(m["xyz"][rest] - m["xyz"][after]))
    return {
        "speed": float(moving),
        "cycles_to_rest": float(rest - after),
        "distance": distance,
        "tool_accel_max": float(tool[after - 2 :].max()),
        "joint_accel_ratio": float((joint[after - 1 :] / lim["qddot_max"]).max()),
        "joint_jerk_ratio": float((jerk[after - 2 :] / lim["qdddot_max"]).max()),
    }


@pytest.mark.parametrize("how", ["timeout", "refused", "nmt-stop", "pre-operational"])
def test_every_stop_decelerates_within_the_limits(tmp_path, how):
    """A target timeout (the end of a host's stream: the same), a stream of refused targets
    (10 cm jumps: the last accepted one times out), NMT stop and NMT pre-operational, each
    mid-motion at 0.5 m/s: the arm comes to rest within the joint and tool acceleration limits
    (IEC 60204-1 category 2), then holds; about v^2 / (2 a_max) = 12.5 mm of travel."""
    log = tmp_path / "run.csv"
    with SimProcess("--clock", "sync", "--duration", "0", "--log", str(log)) as sim:
        master = Master(sim)
        with can.Bus(**sim.bus_kwargs()) as bus, Host(bus) as host:
            k, q = _move(master, host)
            moving_at = _cycles(master)
            if how == "refused":
                T = kernel.forward("irb2000", q, precision="float32")
                for j in range(40):
                    host.send_target(k + j, T[:3, 3] + [0.1, 0, 0], T[:3, :3], np.zeros(6))
                    _syncs(master, host, 1)
            elif how == "nmt-stop":
                master.node.nmt.state = "STOPPED"
                time.sleep(0.05)
                _syncs_stopped(master, host, moving_at + 40)
            elif how == "pre-operational":
                master.node.nmt.state = "PRE-OPERATIONAL"
                _syncs(master, host, 40)
            else:
                _syncs(master, host, 40)
        master.close()
    figures = _check_bounded(log, moving_at)
    assert figures["speed"] > 0.4
    assert 5 <= figures["cycles_to_rest"] <= 30, figures
    assert 0.006 < figures["distance"] < 0.03, figures
    print(how, figures)


def _syncs_stopped(master: Master, host: Host, until: int) -> None:
    """SYNCs to a stopped node (it serves no SDO then, CiA 301) until its cycle counter, read
    in pre-operational afterwards, reaches `until`."""
    done = until - 40
    while done < until:
        host.send_sync()
        time.sleep(0.01)
        done += 1
    master.node.nmt.state = "PRE-OPERATIONAL"
    end = time.monotonic() + 5.0
    while _cycles(master) < until:
        assert time.monotonic() < end, "the node ran fewer cycles than SYNCs"


def test_settings_change_only_with_the_arm_at_rest(tmp_path):
    """NMT pre-operational mid-motion stops the arm under control; a setting written before it
    is at rest is refused (0x08000022), the same write once it is at rest is accepted."""
    with SimProcess("--clock", "sync", "--duration", "0") as sim:
        master = Master(sim)
        sdo = master.node.sdo
        with can.Bus(**sim.bus_kwargs()) as bus, Host(bus) as host:
            _move(master, host)
            master.node.nmt.state = "PRE-OPERATIONAL"
            time.sleep(0.05)
            assert _abort(lambda: sdo.download(0x2100, 3, _real(10.0))) == STATE
            _syncs(master, host, 40)
            sdo[0x2100][3].raw = 10.0
            assert sdo[0x2100][3].raw == 10.0
        master.close()


def test_the_end_of_a_host_run_decelerates(tmp_path):
    """`lsvd-host run` streams the paper's path (as `make run` does, here SYNC by SYNC) and
    stops: the target times out and the arm comes to rest within the joint and tool
    acceleration limits, from the path's end speed."""
    log = tmp_path / "sim.csv"
    with SimProcess("--clock", "sync", "--duration", "0", "--log", str(log)) as sim:
        r = subprocess.run(
            [*HOST_CLI, *sim.host_args(), "--duration", "8", "--sync", "--quiet"],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert r.returncode == 0, r.stdout + r.stderr
        master = Master(sim)
        with can.Bus(**sim.bus_kwargs()) as bus, Host(bus) as host:
            end = _cycles(master)
            _syncs(master, host, 20)
        master.close()
    figures = _check_bounded(log, end)
    assert figures["speed"] > 0.1, figures  # the path still moved at its end
    print(figures)
