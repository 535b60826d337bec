"""The node's own traffic first, with real processes: a storm of SDO requests from one client
cannot crowd out the node's heartbeat, EMCY and PDOs (they have their own queue in the node),
nor hand its answers to another SDO client (the socketcand server gives an SDO answer to the
client that asked, and to the clients that never ask); an operational node refuses to slow
down or stop its heartbeat, on which a host depends (docs/safety.md)."""

from __future__ import annotations

import logging
import re
import threading
import time

import can
import canopen
import pytest
from cansim import SimProcess, socketcand_config, start_host
from lsvd import protocol, wire

EDS = str(protocol.eds_path())
ABORT_STATE = 0x08000022


def _sdo_upload(index: int, sub: int = 0) -> can.Message:
    """An SDO initiate-upload request to node 1 (0x601), as a raw frame."""
    data = bytes([0x40, index & 0xFF, index >> 8, sub, 0, 0, 0, 0])
    return can.Message(arbitration_id=0x601, data=data, is_extended_id=False)


def _flood(port: int, rate: float, stop: threading.Event, counts: list[int]) -> None:
    """SDO upload requests of 0x1001 (the error register) at `rate` a second from one python-can
    client until `stop`, reading what the bus sends it meanwhile, then its last answers (until
    none has come for 2 s); the requests sent and the SDO answers received into `counts`."""
    logging.getLogger("can.interfaces.socketcand.socketcand").setLevel(logging.ERROR)
    request = _sdo_upload(0x1001)
    sent = answers = 0
    with can.Bus(**socketcand_config(port)) as bus:

        def read(timeout: float) -> can.Message | None:
            nonlocal answers
            m = bus.recv(timeout)
            answers += m is not None and m.arbitration_id == 0x581
            return m

        t0 = time.monotonic()
        while not stop.is_set():
            due = int((time.monotonic() - t0) * rate)
            while sent < due:
                bus.send(request)
                sent += 1
            while read(0.0) is not None:
                pass
            time.sleep(0.002)
        # closing with answers unread would reset the connection, and the server would lose
        # the requests it has not read yet
        last = time.monotonic()
        while answers < sent and time.monotonic() - last < 2.0:
            before = answers
            read(0.1)
            last = time.monotonic() if answers > before else last
    counts.extend((sent, answers))


class Master:
    """canopen's Network and RemoteNode 1 on the simulator's bus."""

    def __init__(self, sim: SimProcess) -> None:
        self.network = canopen.Network()
        self.network.connect(**socketcand_config(sim.port))
        self.node = canopen.RemoteNode(1, EDS)
        self.network.add_node(self.node)

    def close(self) -> None:
        self.network.disconnect()


def _storm(sim: SimProcess, rate: float) -> tuple[threading.Event, threading.Thread, list[int]]:
    stop = threading.Event()
    counts: list[int] = []
    flood = threading.Thread(target=_flood, args=(sim.port, rate, stop, counts))
    flood.start()
    return stop, flood, counts


def test_an_sdo_storm_does_not_crowd_out_the_nodes_own_traffic():
    """One client sends SDO requests at its full 10,000 frames/s for 3 s while lsvd-host streams
    the paper's path: every request is answered, no heartbeat, EMCY or PDO frame is dropped
    (0x2200:12 and the summary), and the host's run is unaffected (exit 0, no cycle lost)."""
    with SimProcess("--clock", "realtime", "--duration", "0") as sim:
        host = start_host(sim.port, "--duration", "6", "--quiet")
        time.sleep(1.5)
        stop, flood, counts = _storm(sim, 10_000)
        time.sleep(3.0)
        stop.set()
        flood.join()
        out, err = host.communicate(timeout=60)
        master = Master(sim)
        out_dropped = master.node.sdo[0x2200][12].raw
        sdo_dropped = master.node.sdo[0x2200][14].raw
        master.close()
        summary = sim.stop()
    can_s = summary["can"]
    assert host.returncode == 0, out + err
    assert "(0 lost, 0 incomplete" in out and "0 conflicting" in out, out
    assert out_dropped == 0 and can_s["node_out_dropped"] == 0, can_s
    assert sdo_dropped == 0 and can_s["node_sdo_dropped"] == 0, can_s
    # every request of the storm reached the node (as did the two reads above) and its answer
    # the client that sent it
    requests, answers = counts
    assert requests > 0 and answers == requests, counts
    # the host reads the node's settings before and after its run, one request per value
    host_sdo = 2 * int(re.search(r"settings: (\d+) read before NMT start and after", out).group(1))
    assert host_sdo > 0, out
    # and sets the node's consumer heartbeat to watch its own: 0x1016:0 and its entries read, one
    # written
    assert "watches the host's heartbeat" in out, out
    host_sdo += 1 + wire.CONSUMER_HEARTBEATS + 1
    assert can_s["sdo_requests"] == requests + 2 + host_sdo, (counts, can_s, host_sdo)
    assert can_s["sdo_aborts"] == 0 and can_s["rx_dropped"] == 0, can_s


def test_a_good_sdo_client_gets_only_its_own_answers_during_a_storm():
    """Another client sends 2,000 SDO requests a second (for 0x1001) while a canopen master
    reads 0x1018:2 and 0x1000 forty times each: every read gets its own answer, none the
    storm's (canopen fails a read whose answer quotes another object). The master reads once
    before the storm: until the server has seen a client's first SDO request it is a listener,
    which sees all traffic (as on a CAN bus), and a storm answer relayed to it in that moment
    would be taken for the answer to its first request (1 run in 5 under load)."""
    with SimProcess("--clock", "realtime", "--duration", "0") as sim:
        master = Master(sim)
        assert master.node.sdo[0x1000].raw == 0
        stop, flood, counts = _storm(sim, 2_000)
        time.sleep(0.3)
        right = 0
        failures: list[str] = []
        try:
            for _ in range(40):
                try:
                    product = master.node.sdo[0x1018][2].raw
                    device = master.node.sdo[0x1000].raw
                except (canopen.SdoCommunicationError, canopen.SdoAbortedError) as exc:
                    failures.append(str(exc))
                    continue
                right += product == 0x4C535644 and device == 0
        finally:
            stop.set()
            flood.join()
            master.close()
        summary = sim.stop()
    assert right == 40, failures[:3]
    # the storm's client got the answers to its own requests, each once
    assert counts[1] == counts[0] > 0, counts
    assert summary["can"]["sdo_requests"] == counts[0] + 81, (counts, summary["can"])


def _heartbeats(bus: can.BusABC, seconds: float) -> list[int]:
    """The states of node 1's heartbeats within the time."""
    states = []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        m = bus.recv(0.05)
        if m is not None and m.arbitration_id == 0x701:
            states.append(m.data[0])
    return states


def test_an_operational_node_refuses_to_slow_or_stop_its_heartbeat():
    """0x1017 = 0 (no heartbeat) or a longer period while operational: refused with 0x08000022,
    the heartbeat goes on; a shorter period is taken; in pre-operational, 0 is taken as before."""
    with SimProcess("--clock", "realtime", "--duration", "0") as sim:
        master = Master(sim)
        sdo = master.node.sdo
        try:
            master.node.nmt.state = "OPERATIONAL"
            for period in (b"\x00\x00", b"\xc8\x00"):  # 0 and 200 ms, over 100
                with pytest.raises(canopen.SdoAbortedError) as info:
                    sdo.download(0x1017, 0, period)
                assert info.value.code == ABORT_STATE
            assert sdo[0x1017].raw == 100
            with can.Bus(**sim.bus_kwargs()) as bus:  # from now on: after the start
                states = _heartbeats(bus, 1.0)
            assert len(states) >= 3 and set(states) == {5}, states  # 5: operational
            sdo[0x1017].raw = 50  # more often: a host watching it loses nothing
            assert sdo[0x1017].raw == 50
            master.node.nmt.state = "PRE-OPERATIONAL"
            time.sleep(0.1)
            sdo[0x1017].raw = 0
            assert sdo[0x1017].raw == 0
        finally:
            master.close()
        sim.stop()


def test_the_host_tells_a_silent_heartbeat_from_a_dead_link():
    """The node's heartbeat switched off in pre-operational (0x1017 = 0), then lsvd-host runs:
    the heartbeat is missing while the node's cycles still arrive, and the host says so (exit
    4), instead of blaming the link."""
    with SimProcess("--clock", "realtime", "--duration", "0") as sim:
        master = Master(sim)
        master.node.sdo[0x1017].raw = 0
        master.close()
        host = start_host(sim.port, "--duration", "3", "--quiet")
        out, err = host.communicate(timeout=60)
        sim.stop()
    assert host.returncode == 4, out + err
    assert "heartbeat lost while its cycles still arrive" in err, err
    assert "Traceback" not in err
