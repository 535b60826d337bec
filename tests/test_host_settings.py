"""lsvd-host reads the node's settings by SDO before NMT start, prints them, and fails a run during
which they changed (exit 6): real processes (lsvd-sim, lsvd-host, a canopen master)."""

from __future__ import annotations

import re
import struct
import subprocess
import time

import can
import canopen
import pytest
from cansim import HOST_CLI, ROOT, SimProcess, start_host
from lsvd import eds, protocol, settings


def _host(*args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*HOST_CLI, *args], capture_output=True, text=True, timeout=timeout, cwd=ROOT
    )


def _block(stdout: str) -> str:
    """The settings block the host printed (before its summary)."""
    start = stdout.index("lsvd-host: node 1's settings")
    return stdout[start : stdout.index("lsvd-host:", start + 1)]


def test_the_settings_printed_are_those_the_simulator_was_given():
    with SimProcess(
        "--clock", "sync", "--duration", "0", "--gain", "15", "--tool-speed-max", "0.5"
    ) as sim:
        r = _host(*sim.host_args(), "--sync", "--duration", "1", "--quiet")
        summary = sim.stop()
    assert r.returncode == 0, r.stdout + r.stderr
    block = _block(r.stdout)
    assert "read by SDO before NMT start" in block
    assert "method lsvd," in block and "gain 15," in block and "tool speed 0.5 m/s," in block
    # the acceleration limits follow from them: K v_max / 2, K w_max / 2
    assert "tool accel 3.75 m/s2," in block and "tool angular accel 22.5 rad/s2," in block
    assert "target timeout 3 cycles," in block and "eps 0.04," in block
    assert re.search(r"Joint speed limits \(0x2101, rad/s.*\): 2\.01 2\.01 2\.01 4\.89", block)
    assert all(len(line) <= settings.WIDTH for line in block.splitlines())
    assert "settings: " in r.stdout and "unchanged" in r.stdout
    assert "0 not for us, 0 conflicting" in r.stdout
    assert summary["can"]["sdo_requests"] >= 2 * 21  # before NMT start and after the run


@pytest.mark.parametrize(
    "options, accel, jerk",
    [
        # the jerk limits follow the acceleration limits given: 10 rad/s^2 over 0.01 s
        (["--joint-accel-max", "10"], "10 10 10 10 10 10", "1000 1000 1000 1000 1000 1000"),
        (
            ["--joint-jerk-max", "50,60,70,80,90,100"],
            "20.1 20.1 20.1 48.9 52.4 52.4",
            "50 60 70 80 90 100",
        ),
    ],
)
def test_the_joint_limits_printed_are_those_the_simulator_was_given(options, accel, jerk):
    with SimProcess("--clock", "sync", "--duration", "0", *options) as sim:
        r = _host(*sim.host_args(), "--sync", "--duration", "0.3", "--quiet")
        sim.stop()
    assert r.returncode == 0, r.stdout + r.stderr
    block = _block(r.stdout)
    assert f"Joint acceleration limits (0x2102, rad/s2; joint 3: rad/s2, m/s2): {accel}" in block
    assert f"Joint jerk limits (0x2103, rad/s3; joint 3: rad/s3, m/s3): {jerk}" in block


def _adversary(port: int, delay: float) -> None:
    """Another master, with the canopen library: pre-operational, the gain and the tool speed
    written by SDO, NMT start again, `delay` seconds into the host's run."""
    time.sleep(delay)
    network = canopen.Network()
    network.connect(
        interface="socketcand", channel="vcan0", host="127.0.0.1", port=port, tcp_tune=True
    )
    try:
        node = canopen.RemoteNode(1, str(protocol.eds_path()))
        network.add_node(node)
        node.nmt.state = "PRE-OPERATIONAL"
        # the node takes a setting only with the arm at rest: pre-operational mid-motion first
        # brings it to a controlled stop (an S-curve of the joints' jerk limits), and a write
        # before that is refused with 0x08000022, so the master writes again until it is taken
        deadline = time.monotonic() + 2.0
        while True:
            try:
                node.sdo[0x2100][3].raw = 30.0
                break
            except canopen.SdoAbortedError as e:
                if e.code != 0x08000022 or time.monotonic() > deadline:
                    raise
                time.sleep(0.01)
        node.sdo[0x2100][8].raw = 0.8
        node.nmt.state = "OPERATIONAL"
    finally:
        network.disconnect()


def test_a_master_that_changes_the_settings_during_a_run_fails_it():
    with SimProcess("--clock", "realtime", "--duration", "0") as sim:
        host = start_host(sim.port, "--duration", "4", "--quiet")
        _adversary(sim.port, 1.5)
        out, err = host.communicate(timeout=60)
        sim.stop()
    assert host.returncode == 6, out + err
    assert "gain 20," in _block(out) and "Traceback" not in err
    assert (
        "the node's settings changed during the run: gain 20 -> 30, tool speed 1 -> 0.8 m/s"
    ) in out
    # socketcand gives each SDO client its own answers only: the adversary's acknowledgements
    # do not reach the host here (on SocketCAN they would, and would be named too)
    assert "settings changes 0 -> 2" in out
    # the summary is printed, and the other master's frames are no conflict
    assert "targets streamed" in out and "0 conflicting" in out
    assert "settings: changed during the run (3 values; counter of changes 2)" in out


def test_no_settings_skips_the_reading():
    with SimProcess("--clock", "sync", "--duration", "0") as sim:
        r = _host(*sim.host_args(), "--sync", "--duration", "1", "--quiet", "--no-settings")
        summary = sim.stop()
    assert r.returncode == 0, r.stdout + r.stderr
    assert "node 1's settings" not in r.stdout and "settings: not read" in r.stdout
    assert summary["can"]["sdo_requests"] == 0
    help_text = " ".join(_host("run", "--help").stdout.split())
    assert "--no-settings" in help_text and "without an SDO server" in help_text


def test_a_node_that_does_not_answer_sdo_is_a_clear_error():
    """Node 2 is not there (the simulator is node 1): no SDO answer is exit 3, as for a node
    that sends no joint command, with what to do; the summary is printed."""
    with SimProcess("--clock", "sync", "--duration", "0") as sim:
        r = _host(*sim.host_args(), "--node-id", "2", "--sync", "--duration", "1", "--quiet")
    assert r.returncode == 3, r.stdout + r.stderr
    assert "node 2 does not answer SDO" in r.stderr and "--no-settings" in r.stderr
    assert "Traceback" not in r.stderr
    assert "exit 3: the simulator is not reachable" in r.stdout


def test_a_stopped_node_is_read_once_pre_operational():
    """A stopped node answers no SDO (CiA 301): the host, which starts the node anyway, sends it
    to pre-operational when its heartbeat says stopped, and reads the settings then."""
    with SimProcess("--clock", "sync", "--duration", "0") as sim:
        with can.Bus(**sim.bus_kwargs()) as bus:
            bus.send(
                can.Message(arbitration_id=0, data=[protocol.NMT_STOP, 1], is_extended_id=False)
            )
            time.sleep(0.3)
        r = _host(*sim.host_args(), "--sync", "--duration", "1", "--quiet")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "gain 20," in _block(r.stdout)


def test_the_host_reads_every_setting_of_the_object_dictionary():
    """Every writable entry of 0x2100..0x21FF in the firmware's table is one the host reads,
    with the type the table gives it; and what it prints comes from the table's names."""
    types = {"method": 0x0005, "u8": 0x0005, "u32": 0x0007, "real32": 0x0008}
    read = {(s.index, s.sub): s for s in settings.SETTINGS}
    for e in eds.entries():
        if 0x2100 <= e.index <= 0x21FF and e.sub > 0 and e.flags & eds.OD_WRITE:
            assert (e.index, e.sub) in read, f"0x{e.index:04X}:{e.sub} {e.name} is not read"
            assert types[read[e.index, e.sub].kind] == e.data_type, e.name
            assert settings.name(read[e.index, e.sub]) == e.name
        if (e.index, e.sub) == (0x2200, 13):
            assert e.data_type == 0x0007 and settings.name(settings.COUNTER) == e.name
    gain = read[0x2100, 3]
    assert settings.name(gain) == "Feedback gain K" and settings.unit(gain) == ""
    assert settings.unit(read[0x2100, 8]) == "m/s"


def _snapshot(**values: float | int | None) -> settings.NodeSettings:
    raw: dict[settings.Setting, bytes | None] = {}
    for s in settings.SETTINGS:
        v = values.get(s.label.replace(" ", "_"), 1)
        if v is None:
            raw[s] = None
        elif s.kind == "real32":
            raw[s] = struct.pack("<f", v)
        else:
            raw[s] = int(v).to_bytes(4 if s.kind == "u32" else 1, "little")
    return settings.NodeSettings(raw)


def test_changes_name_each_setting_with_both_values():
    before = _snapshot(gain=20.0, method=0, settings_changes=0)
    assert settings.changes(before, _snapshot(gain=20.0, method=0, settings_changes=0)) == []
    after = _snapshot(
        gain=1e30, method=4, settings_changes=2, joint_2_accel=None, joint_5_jerk=None
    )
    assert settings.changes(before, after) == [
        "method lsvd -> wdls",
        "gain 20 -> 1e+30",
        "joint 2 accel 1 -> absent",
        "joint 5 jerk 1 -> absent",
        "settings changes 0 -> 2",
    ]
    block = after.block(1, "now")
    assert "Joint acceleration limits (0x2102, rad/s2; joint 3: rad/s2, m/s2): 1 1 1 1 1" in block
    assert "Joint jerk limits (0x2103, rad/s3; joint 3: rad/s3, m/s3): 1 1 1 1 1" in block
    assert "Settings changes (0x2200:13): 2" in block


class _OlderNode:
    """An SDO server without the newer entries: 0x2100:16..18, 0x2102, 0x2103 and 0x2200:13."""

    def __init__(self) -> None:
        self.uploads: list[tuple[int, int]] = []

    def upload(self, index: int, sub: int) -> bytes:
        self.uploads.append((index, sub))
        if index in (0x2102, 0x2103):
            raise settings.SdoAbortedError(index, sub, settings.OBJECT_DOES_NOT_EXIST)
        if (index == 0x2100 and sub >= 16) or index == 0x2200:
            raise settings.SdoAbortedError(index, sub, settings.SUBINDEX_DOES_NOT_EXIST)
        return b"\x00" if (index, sub) == (0x2100, 1) else struct.pack("<f", 2.0)


def test_a_node_without_the_newer_entries_is_read_without_them():
    """Each object the node lacks is asked for once; its entries are absent, printed as not on
    this node; and a write to any of the settings' objects is one the host names."""
    node = _OlderNode()
    read = settings.read(node)  # type: ignore[arg-type]
    assert node.uploads.count((0x2102, 1)) == 1 and (0x2102, 2) not in node.uploads
    assert node.uploads.count((0x2103, 1)) == 1 and (0x2103, 2) not in node.uploads
    assert read.count == 15 + 6  # 0x2100:1..15 and 0x2101
    block = read.block(1, "before NMT start")
    assert "Joint acceleration limits (0x2102): not on this node" in block
    assert "Joint jerk limits (0x2103): not on this node" in block
    assert "Settings changes (0x2200:13): not on this node" in block
    # the controller's settings and the force sensor's and hybrid law's (0x2400, 0x2402)
    assert {0x2100, 0x2101, 0x2102, 0x2103, 0x2400, 0x2402} == settings.WRITABLE_OBJECTS


@pytest.mark.parametrize("kind", ["u32", "real32"])
def test_a_value_of_the_wrong_length_is_refused(kind):
    s = next(x for x in settings.SETTINGS if x.kind == kind)
    with pytest.raises(settings.SdoError, match="2 bytes where the host expects 4"):
        settings.decode(s, b"\x00\x01")
