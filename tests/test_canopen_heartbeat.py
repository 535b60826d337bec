"""A node that knows its master is alive: the consumer heartbeat (0x1016) against a master whose
heartbeat stops, canopen's own producer (LocalNode) and lsvd-host's, and the host process killed;
the error behaviour 0x1029; a SYNC of a wrong length answered with EMCY 0x8240 (CiA 301). Real
processes; times are the bus's timestamps (the socketcand server's clock)."""

from __future__ import annotations

import csv
import signal
import struct
import time
from pathlib import Path

import can
import canopen
import numpy as np
from cansim import SimProcess, start_host
from lsvd import kernel, protocol
from lsvd.host import Host

EDS = str(protocol.eds_path())
DT = 1 / 140
CONSUMER_S = 0.3  # the consumer heartbeat time the tests set: three periods of 100 ms
HOST_ID = 0x7F


def emcy_of(msg: can.Message) -> tuple[int, int, int, int]:
    """(error code, fault, cycle, detail) of an EMCY frame (the DBC's layout)."""
    code, _, fault, cycle, detail = struct.unpack("<HBBHH", bytes(msg.data))
    return code, fault, cycle, detail


class Recorder:
    """Every frame the host sends or receives (its on_message), with the bus's timestamps."""

    def __init__(self) -> None:
        self.frames: list[can.Message] = []

    def __call__(self, msg: can.Message) -> None:
        self.frames.append(msg)

    def of(self, ident: int) -> list[can.Message]:
        return [m for m in self.frames if m.arbitration_id == ident]


def _stream(host: Host, k0: int, seconds: float, p0: np.ndarray, R: np.ndarray) -> int:
    """Targets on a line along y at 5 cm/s from p0 (with its feed-forward), one per period, for
    seconds; returns the next counter."""
    v = np.array([0.0, 0.05, 0.0])
    k, start = k0, time.monotonic()
    while time.monotonic() - start < seconds:
        host.send_target(k, p0 + v * k * DT, R, np.r_[v, np.zeros(3)])
        host.poll(0.0)
        k += 1
        time.sleep(max(0.0, start + (k - k0) * DT - time.monotonic()))
    return k


def _log(path: Path) -> list[dict[str, float]]:
    with path.open() as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def test_the_motion_stops_when_the_masters_heartbeat_stops(tmp_path):
    """lsvd's host with a heartbeat of its own (node 127) sets 0x1016:1 to three of its periods
    and streams a moving target; its heartbeat then stops while the targets go on. The node sends
    EMCY 0x8130 (fault 0, detail 127) no earlier than the consumer time after the last heartbeat
    and within it and a cycle (and the scheduling's slack), goes pre-operational (0x1029 = 0),
    and its controller stops the motion from the cycle of the event on: the joint rates fall to
    zero under control while the targets that follow are refused."""
    log = tmp_path / "sim.csv"
    sim = SimProcess(
        *("--clock", "realtime", "--duration", "0", "--scenario", "stream", "--log", str(log))
    )
    rec = Recorder()
    with can.Bus(**sim.bus_kwargs()) as bus:
        host = Host(bus, heartbeat_timeout=CONSUMER_S, on_message=rec, host_id=HOST_ID)
        assert host.watch_me() == 1
        host.start()
        first = host.wait_first_command()
        T = kernel.forward("irb2000", first.q)
        k = _stream(host, 0, 0.6, T[:3, 3], T[:3, :3])
        host.producer = None  # the master's heartbeat stops, its stream goes on
        _stream(host, k, 1.0, T[:3, 3], T[:3, :3])
        host.poll(0.2)
    summary = sim.stop()
    last_beat = rec.of(0x700 + HOST_ID)[-1].timestamp
    events = [(m, emcy_of(m)) for m in rec.of(0x81) if emcy_of(m)[:2] == (0x8130, 0)]
    assert len(events) == 1, events
    msg, (_, _, cycle, detail) = events[0]
    assert detail == HOST_ID
    late = msg.timestamp - last_beat
    print(f"EMCY {late * 1e3:.1f} ms after the last heartbeat")
    assert CONSUMER_S <= late <= CONSUMER_S + DT + 0.05, late
    states = [m.data[0] for m in rec.of(0x701) if m.timestamp >= msg.timestamp]
    assert states and states[0] == protocol.NMT_STATE_PREOPERATIONAL
    assert summary["can"]["heartbeat_events"] == 1
    assert summary["can"]["rejected"]["not_operational"] > 0  # the targets after the event
    rows = _log(log)
    speed = {int(r["cycle"]): max(abs(r[f"qd{j}"]) for j in range(1, 7)) for r in rows}
    status = {int(r["cycle"]): int(r["status"]) for r in rows}
    assert speed[cycle - 2] > 0 and status[cycle - 2] == 0  # moving, tracking, before it
    stopping = [c for c in sorted(status) if c >= cycle and status[c] == 4]
    assert stopping[0] <= cycle + 1  # the stop begins within a cycle of the event
    after = [c for c in sorted(status) if c >= stopping[0]]
    assert all(status[c] == 4 for c in after)  # the targets after it are not taken
    assert speed[after[-1]] == 0.0 and max(speed[c] for c in after) <= speed[cycle - 2] * 1.01


def test_canopens_own_heartbeat_producer_watched_by_the_node():
    """canopen's LocalNode as the master (node 127) producing its heartbeat every 50 ms, the
    node told by canopen's SDO to watch it (0x1016:1, 300 ms): operational while it beats; when
    it stops, EMCY 0x8130 with the producer's node id and the node pre-operational; 0x2200:16
    counts the event."""
    with SimProcess("--clock", "sync", "--duration", "0") as sim:
        network = canopen.Network()
        network.connect(**sim.bus_kwargs())
        master = canopen.LocalNode(HOST_ID, canopen.ObjectDictionary())
        network.add_node(master)
        node = canopen.RemoteNode(1, EDS)
        network.add_node(node)
        node.sdo[0x1016][1].raw = HOST_ID << 16 | int(CONSUMER_S * 1e3)
        assert node.sdo[0x1029][1].raw == 0
        master.nmt.start_heartbeat(50)
        node.nmt.state = "OPERATIONAL"
        time.sleep(1.0)
        node.nmt.wait_for_heartbeat(1.0)
        assert node.nmt.state == "OPERATIONAL" and node.sdo[0x2200][16].raw == 0
        master.nmt.stop_heartbeat()
        emcy = node.emcy.wait(0x8130, 2.0)
        assert emcy is not None and emcy.data[0] == 0  # fault 0: not the target stream's
        assert int.from_bytes(emcy.data[3:5], "little") == HOST_ID
        node.nmt.wait_for_heartbeat(1.0)
        assert node.nmt.state == "PRE-OPERATIONAL" and node.sdo[0x2200][16].raw == 1
        network.disconnect()


def test_the_node_leaves_operational_when_lsvd_host_is_killed():
    """lsvd-host run (its heartbeat as node 127, 0x1016 set before NMT start) killed with
    SIGKILL mid-run: the node's target timeout first (EMCY 0x8130, fault 4), then the heartbeat
    event (EMCY 0x8130, fault 0, detail 127) and pre-operational."""
    with SimProcess("--clock", "realtime", "--duration", "0", "--scenario", "stream") as sim:
        with can.Bus(**sim.bus_kwargs()) as watcher:
            host = start_host(sim.port, "--duration", "20", "--quiet")
            assert host.stdout is not None
            for line in host.stdout:
                if "watches the host's heartbeat" in line:
                    break
            time.sleep(0.5)
            host.send_signal(signal.SIGKILL)
            host.wait(10)
            killed = time.time()
            frames = []
            while time.time() < killed + 1.5:
                m = watcher.recv(0.05)
                if m is not None and m.arbitration_id in (0x81, 0x701):
                    frames.append(m)
        summary = sim.stop()
    emcys = [emcy_of(m) for m in frames if m.arbitration_id == 0x81]
    timeouts = [(fault, detail) for code, fault, _, detail in emcys if code == 0x8130]
    assert timeouts[:2] == [(4, 0), (0, HOST_ID)], emcys
    assert frames[-1].arbitration_id == 0x701
    assert frames[-1].data[0] == protocol.NMT_STATE_PREOPERATIONAL
    assert summary["can"]["heartbeat_events"] == 1


def test_a_sync_of_a_wrong_length_is_answered_with_emcy_0x8240():
    """A SYNC of DLC 2 and of DLC 8 runs no cycle and is answered with EMCY 0x8240 (detail: the
    length), once for a run of them until a SYNC of a right length (a storm of wrong SYNCs gives
    one EMCY); the DBC names the code."""
    db = protocol.database()
    with SimProcess("--clock", "sync", "--duration", "0") as sim:
        with can.Bus(**sim.bus_kwargs()) as bus:

            def sync(dlc: int, count: int = 1) -> list[can.Message]:
                for _ in range(count):
                    bus.send(
                        can.Message(arbitration_id=0x80, data=bytes(dlc), is_extended_id=False)
                    )
                got, end = [], time.monotonic() + 0.3
                while time.monotonic() < end:
                    m = bus.recv(0.05)
                    if m is not None and m.arbitration_id == 0x81:
                        got.append(m)
                return got

            first = sync(2)
            storm = sync(8, 30)
            sync(0)
            again = sync(8)
        summary = sim.stop()
    assert [emcy_of(m)[0::3] for m in first] == [(0x8240, 2)]
    assert storm == []
    assert [emcy_of(m)[0::3] for m in again] == [(0x8240, 8)]
    assert db.decode_message(0x81, first[0].data)["error_code"] == "sync_length"
    assert summary["can"]["syncs"] == 1 and summary["can"]["rejected"]["wrong_length"] == 32
