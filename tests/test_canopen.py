"""The node as a standard CANopen master sees it: the `canopen` library (an independent master)
with the shipped EDS against lsvd-sim over python-can's socketcand interface; real processes."""

from __future__ import annotations

import time
from pathlib import Path

import can
import canopen
import cantools
import numpy as np
import pytest
from cansim import SIM, SimProcess, host_args
from lsvd import eds, protocol, wire
from lsvd.host import Host

EDS = str(protocol.eds_path())


class Master:
    """canopen's Network and RemoteNode on the simulator's bus."""

    def __init__(self, sim: SimProcess, node_id: int = 1) -> None:
        self.network = canopen.Network()
        self.network.connect(
            interface="socketcand", channel="vcan0", host="127.0.0.1", port=sim.port, tcp_tune=True
        )
        self.node = canopen.RemoteNode(node_id, EDS)
        # canopen sends a request again after 0.3 s without an answer: on a loaded machine the
        # first answer then comes too, and the next transfer reads it ("another SDO client");
        # wait long enough for the simulated node instead
        self.node.sdo.RESPONSE_TIMEOUT = 5.0
        self.network.add_node(self.node)

    def close(self) -> None:
        self.network.disconnect()


@pytest.fixture
def master():
    with SimProcess("--clock", "sync", "--duration", "0") as sim:
        m = Master(sim)
        yield m, sim
        m.close()


def test_the_shipped_eds_is_the_one_the_firmware_describes():
    """firmware/lsvd.eds is generated from firmware/src/od.c (`make eds`); they must agree."""
    assert protocol.eds_path().read_text() == eds.generate()


def test_identity_device_type_and_name_by_sdo(master):
    m, _ = master
    sdo = m.node.sdo
    assert sdo[0x1000].raw == 0
    assert sdo[0x1008].raw == "lsvd controller"  # segmented: longer than 4 bytes
    assert sdo[0x1009].raw.startswith("lsvd-sim")
    assert sdo[0x100A].raw.startswith("lsvd ")
    assert sdo[0x1018][2].raw == 0x4C535644 and sdo[0x1018][0].raw == 4
    assert sdo[0x1005].raw == 0x80 and sdo[0x1017].raw == 100
    # the PDO parameters describe the real frames: COB-IDs of the predefined set
    assert [sdo[0x1800 + k][1].raw for k in range(4)] == [0x181, 0x281, 0x381, 0x481]
    assert [sdo[0x1400 + k][1].raw for k in range(4)] == [0x201, 0x301, 0x401, 0x501]


def _heartbeats(bus: can.BusABC, seconds: float) -> int:
    n = 0
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        m = bus.recv(0.05)
        if m is not None and m.arbitration_id == 0x701:
            n += 1
    return n


def test_the_heartbeat_period_written_by_sdo_takes_effect():
    with SimProcess("--clock", "sync", "--duration", "0") as sim:
        m = Master(sim)
        with can.Bus(**sim.bus_kwargs()) as bus:
            before = _heartbeats(bus, 2.0)
            m.node.sdo[0x1017].raw = 50
            after = _heartbeats(bus, 2.0)
        assert m.node.sdo[0x1017].raw == 50
        m.close()
    # twice as many in the same time, measured side by side (about 20 and 40)
    assert 1.6 < after / before < 2.4, (before, after)


def _voluntary_switches(pid: int) -> int:
    """How often the process has given up the CPU to wait (Linux's /proc/PID/status)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("voluntary_ctxt_switches:"):
            return int(line.split()[1])
    raise AssertionError("no voluntary_ctxt_switches in /proc")


def test_an_idle_node_sleeps_until_its_next_heartbeat():
    """Waiting for a SYNC, the simulator sleeps until a frame arrives or the node's next event is
    due (lsvd_node_process's next_us) instead of polling: the heartbeats keep their 100 ms,
    never early and on time by the socketcand server's timestamps, and the process wakes about
    once per heartbeat (a poll every 5 ms would wake it 200 times a second)."""
    with SimProcess("--clock", "sync", "--duration", "0") as sim:
        with can.Bus(**sim.bus_kwargs()) as bus:
            _heartbeats(bus, 0.3)  # past the connection's first frames
            before = _voluntary_switches(sim.proc.pid)
            stamps = []
            end = time.monotonic() + 1.5
            while time.monotonic() < end:
                m = bus.recv(0.05)
                if m is not None and m.arbitration_id == 0x701:
                    stamps.append(m.timestamp)
            woke = _voluntary_switches(sim.proc.pid) - before
    gaps = np.diff(stamps) * 1e3
    assert len(gaps) >= 12, stamps
    assert gaps.min() > 99.0 and np.median(gaps) < 102.0 and gaps.max() < 150.0, gaps
    assert woke < 60, woke


def _run_sync(sim, master, gain=None, cycles=60):
    """Pre-operational: optionally write the gain; then start, and 60 cycles of a still target
    2 cm from the tool, one SYNC each; the tracking error of each cycle (from 0x2200/0x2002 and
    the host's decoding)."""
    if gain is not None:
        master.node.sdo[0x2100][3].raw = gain
    with can.Bus(**sim.bus_kwargs()) as bus, Host(bus) as host:
        host.start()
        host.send_sync()
        first = None
        while first is None:
            got = host.poll(0.5)
            first = got[-1] if got else None
        from lsvd import kernel

        T = kernel.forward("irb2000", first.q, precision="float32")
        goal = T[:3, 3] + np.array([0.0, 0.02, 0.0])
        errors = []
        for k in range(cycles):
            host.send_target(k, goal, T[:3, :3], np.zeros(6))
            host.send_sync()
            got = []
            while not got:
                got = host.poll(0.5)
            q = got[-1].q
            errors.append(np.linalg.norm(kernel.forward("irb2000", q)[:3, 3] - goal))
    return np.array(errors)


def test_the_gain_written_in_pre_operational_changes_the_closed_loop():
    """K = 20 (the default) and K = 5 written by SDO: the smaller gain closes the same 2 cm
    more slowly (after 10 cycles: e^(-K t) of it left)."""
    results = {}
    for gain in (None, 5.0):
        with SimProcess("--clock", "sync", "--duration", "0") as sim:
            m = Master(sim)
            results[gain] = _run_sync(sim, m, gain)
            m.close()
    fast, slow = results[None], results[5.0]
    assert slow[10] > 1.5 * fast[10], (fast[10], slow[10])
    assert fast[-1] < 1e-3 and slow[-1] < fast[10] * 5


def test_every_refused_write_gets_its_own_abort_code_and_the_node_goes_on(master):
    m, sim = master
    sdo = m.node.sdo

    def abort_of(call):
        with pytest.raises(canopen.SdoAbortedError) as info:
            call()
        return info.value.code

    assert abort_of(lambda: sdo.download(0x1000, 0, b"\x01\x00\x00\x00")) == 0x06010002
    assert abort_of(lambda: sdo.upload(0x3000, 0)) == 0x06020000
    assert abort_of(lambda: sdo.upload(0x1018, 9)) == 0x06090011
    assert abort_of(lambda: sdo.download(0x1017, 0, b"\x01")) == 0x06070010  # 1 byte for a u16
    assert abort_of(lambda: sdo.download(0x2100, 1, b"\x09")) == 0x06090031  # method 9: high
    assert abort_of(lambda: sdo.download(0x2100, 3, b"\x00\x00\x80\xbf")) == 0x06090032  # K -1
    assert abort_of(lambda: sdo.download(0x1019, 0, b"\x01")) == 0x06090030
    m.node.nmt.state = "OPERATIONAL"
    time.sleep(0.1)
    assert abort_of(lambda: sdo.download(0x2100, 3, b"\x00\x00\x20\x41")) == 0x08000022
    # and it goes on: the diagnostics count the aborts, a SYNC still runs a cycle
    assert sdo[0x2200][11].raw == 8
    with can.Bus(**sim.bus_kwargs()) as bus, Host(bus) as host:
        host.send_sync()
        got = []
        end = time.monotonic() + 2
        while not got and time.monotonic() < end:
            got = host.poll(0.1)
    assert got


def test_the_eds_decodes_the_pdos_as_cantools_decodes_the_dbc(master):
    """canopen maps the TPDOs from the EDS (their mapping read by SDO from the node itself); the
    same frames decoded by cantools with the DBC give the same values (canopen's raw integers
    times the object's scale, the unit in its name)."""
    m, sim = master
    node = m.node
    node.tpdo.read()  # by SDO: the node's own description of its PDOs
    node.nmt.state = "OPERATIONAL"
    seen: list[can.Message] = []
    with can.Bus(**sim.bus_kwargs()) as bus:
        for _ in range(3):
            m.network.sync.transmit()
            time.sleep(0.1)
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            msg = bus.recv(0.05)
            if msg is not None and msg.arbitration_id in [p.cob_id(1) for p in wire.TPDOS]:
                seen.append(msg)
    db = cantools.database.load_file(str(protocol.dbc_path()))
    checked = 0
    for msg in seen[-len(wire.TPDOS) :]:
        pdo = next(p for p in node.tpdo.values() if p.cob_id == msg.arbitration_id)
        pdo.data = bytearray(msg.data)
        want = db.decode_message(msg.arbitration_id, msg.data, decode_choices=False)
        for var, (_, value) in zip(pdo.map, want.items(), strict=True):
            scale = wire.obj(var.od.index, var.od.subindex).scale
            assert var.raw * scale == pytest.approx(value, abs=1e-9), var.name
            checked += 1
    assert checked == sum(len(p.entries) for p in wire.TPDOS)  # every variable of the TPDOs


def test_reset_node_and_reset_communication_each_give_a_boot_up(master):
    m, _ = master
    node = m.node
    node.sdo[0x1017].raw = 500
    node.sdo[0x2100][3].raw = 7.0
    node.nmt.state = "RESET COMMUNICATION"
    node.nmt.wait_for_bootup(2.0)
    assert node.sdo[0x1017].raw == 100  # communication parameters of power-on
    assert node.sdo[0x2100][3].raw == 7.0  # the application's are kept
    node.nmt.state = "RESET"
    node.nmt.wait_for_bootup(2.0)
    assert node.sdo[0x2100][3].raw == 20.0  # reset node: the application's too
    node.nmt.wait_for_heartbeat(1.0)
    assert node.nmt.state == "PRE-OPERATIONAL"


def test_a_sync_with_a_counter_drives_sync_mode_as_an_empty_one():
    """CiA 301's SYNC may carry one byte, the counter: it runs a cycle exactly as the empty SYNC
    does, with the same joint commands."""
    runs = []
    for counter in (False, True):
        with SimProcess("--clock", "sync", "--duration", "0") as sim:
            with can.Bus(**sim.bus_kwargs()) as bus, Host(bus) as host:
                host.start()
                cycles = []
                for k in range(40):
                    data = bytes([k % 240 + 1]) if counter else b""
                    bus.send(can.Message(arbitration_id=0x80, data=data, is_extended_id=False))
                    got = []
                    end = time.monotonic() + 2
                    while not got and time.monotonic() < end:
                        got = host.poll(0.05)
                    cycles.extend(got)
            summary = sim.stop()
        assert "wrong_length" not in summary["can"]["rejected"]
        runs.append(np.array([c.q for c in cycles]))
    assert len(runs[0]) == len(runs[1]) == 40
    np.testing.assert_array_equal(runs[0], runs[1])


@pytest.mark.parametrize("node_id", [1, 2, 127])
def test_any_node_id_end_to_end_with_the_host(node_id):
    import subprocess

    from cansim import HOST_CLI, ROOT

    with SimProcess("--clock", "sync", "--duration", "0", "--node-id", str(node_id)) as sim:
        r = subprocess.run(
            [
                *HOST_CLI,
                *host_args(sim.port),
                "--node-id",
                str(node_id),
                "--sync",
                "--duration",
                "1",
                "--quiet",
            ],
            capture_output=True,
            text=True,
            timeout=60,
            cwd=ROOT,
        )
        summary = sim.stop()
    assert r.returncode == 0, r.stdout + r.stderr
    assert "140 of 140 targets streamed" in r.stdout and "0 lost" in r.stdout
    assert summary["can"]["node_id"] == node_id and summary["can"]["targets"] == 140


@pytest.mark.parametrize("node_id", ["0", "128"])
def test_node_ids_outside_1_to_127_are_refused(node_id):
    import subprocess

    from cansim import HOST_CLI, ROOT

    sim = subprocess.run(
        [str(SIM), "--can", "socketcand:127.0.0.1:0", "--node-id", node_id],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert sim.returncode == 2 and "--node-id" in sim.stderr and "[1, 127]" in sim.stderr
    host = subprocess.run(
        [*HOST_CLI, "run", "-i", "socketcand", "--node-id", node_id],
        capture_output=True,
        text=True,
        timeout=30,
        cwd=ROOT,
    )
    assert host.returncode == 2 and "1..127" in host.stderr and "Traceback" not in host.stderr


def test_a_dbc_for_node_5_decodes_its_frames(tmp_path):
    import subprocess

    from cansim import HOST_CLI, ROOT

    out = tmp_path / "node5.dbc"
    r = subprocess.run(
        [*HOST_CLI, "dbc", "--node-id", "5", "-o", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert r.returncode == 0, r.stderr
    db = cantools.database.load_file(str(out))
    assert db.get_message_by_name("JointCommand4").frame_id == 0x485
    assert db.get_message_by_name("JointCommand5").frame_id == 0x1C5
    assert db.get_message_by_name("SYNC").frame_id == 0x080
    assert db.get_message_by_name("NMT").frame_id == 0x000


@pytest.mark.parametrize("doc", ["docs/canopen.md", "README.md"])
def test_the_documented_session_runs(doc, tmp_path):
    """The canopen session shown in the docs, run as it is written (against node 5, with a file
    of non-volatile memory, where its store goes)."""
    import re

    from cansim import ROOT

    text = (ROOT / doc).read_text()
    code = next(b for b in re.findall(r"```python\n(.*?)```", text, re.S) if "canopen" in b)
    nvm = tmp_path / "node5.nvm"
    with SimProcess(
        "--clock", "sync", "--duration", "0", "--node-id", "5", "--nvm", str(nvm)
    ) as sim:
        scope: dict = {}
        import os

        cwd = os.getcwd()
        os.chdir(ROOT)
        try:
            exec(code.replace("port=29536", f"port={sim.port}"), scope)
        finally:
            os.chdir(cwd)
            scope["network"].disconnect()
        summary = sim.stop()
    assert summary["can"]["sdo_requests"] > 10 and summary["can"]["node_id"] == 5
    assert summary["can"]["nvm"]["stores"] == 1 and nvm.read_bytes()[:4] == b"LSVD"


def test_the_package_carries_the_dbc_and_the_eds(tmp_path):
    """setup.py's build step copies firmware/lsvd.dbc and lsvd.eds into the package (lsvd/data),
    where lsvd.protocol looks first once installed."""
    import subprocess
    import sys

    from cansim import ROOT

    r = subprocess.run(
        [sys.executable, "setup.py", "-q", "build_py", "--build-lib", str(tmp_path)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    for name in ("lsvd.dbc", "lsvd.eds"):
        assert (tmp_path / "lsvd" / "data" / name).read_bytes() == (
            ROOT / "firmware" / name
        ).read_bytes()
    probe = subprocess.run(
        [
            sys.executable,
            "-c",
            "import lsvd.protocol as p; print(p.eds_path()); print(p.dbc_path())",
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
        env={"PYTHONPATH": str(tmp_path), "PATH": "/usr/bin:/bin"},
    )
    assert probe.returncode == 0, probe.stderr
    assert probe.stdout.split() == [
        str(tmp_path / "lsvd" / "data" / "lsvd.eds"),
        str(tmp_path / "lsvd" / "data" / "lsvd.dbc"),
    ]
