"""The CAN link with real processes: lsvd-sim's socketcand server, python-can clients, the host."""

from __future__ import annotations

import contextlib
import errno
import functools
import re
import signal
import socket
import subprocess
import time
from collections.abc import Iterator

import can
import numpy as np
import pytest
from cansim import HOST_CLI, ROOT, RawClient, SimProcess, start_host
from lsvd import kernel, protocol
from lsvd.controller import PAPER_Q0_DEG, Controller
from lsvd.host import Host, open_bus


def paper_targets(n: int):
    q0 = np.radians(PAPER_Q0_DEG)
    T = kernel.forward("irb2000", q0, precision="float32")
    p0, R0 = T[:3, 3], T[:3, :3]
    for k in range(n):
        t = k / 140
        v = np.array([0.05, 0.2, 0.2]) * np.cos(np.pi * t / 2)
        p = p0 + np.array([0.05, 0.2, 0.2]) * np.sin(np.pi * t / 2) / (np.pi / 2)
        yield k, p, R0, np.concatenate([v, np.zeros(3)])


def run_sync(n: int, targets=None, gaps=()):
    """Sync mode: target k then SYNC k; returns the cycles received and the EMCYs."""
    targets = list(targets or paper_targets(n))
    with SimProcess("--clock", "sync", "--duration", "0") as sim:
        with can.Bus(**sim.bus_kwargs()) as bus, Host(bus) as host:
            host.start()
            cycles = []
            for k, p, R, v in targets:
                if k not in gaps:
                    host.send_target(k, p, R, v)
                host.send_sync()
                got = []
                end = time.monotonic() + 2.0
                while not got and time.monotonic() < end:
                    got = host.poll(0.05)
                assert got, f"no joint command for cycle {k}"
                cycles.extend(got)
            emcy = list(host.counters.emcy)
        sim.stop()
    return cycles, emcy, targets


def reference(targets, gaps=()):
    """The same targets through the firmware's own codec and controller, in-process (cffi)."""
    db = protocol.database()
    asm = protocol.FirmwareCodec("float32").assembler()
    ctrl = Controller("irb2000", scenario="stream", precision="float32")
    q = np.radians(PAPER_Q0_DEG).astype(np.float32).astype(np.float64)
    out = []
    for k, p, R, v in targets:
        if k not in gaps:
            for name, signals in protocol.target_messages(k, p, R, v):
                msg = db.get_message_by_name(name)
                values = db.decode_message(msg.frame_id, msg.encode(signals), decode_choices=False)
                rc, t = asm.feed(name, [values[s.name] for s in msg.signals])
            assert rc == 1
            ctrl.set_target(t["position"], t["rotation"], t["velocity"])
        code, q = ctrl.step(q)
        out.append((code, q.copy()))
    return out


def test_joint_commands_over_can_equal_the_in_process_controller():
    cycles, emcy, targets = run_sync(300)
    ref = reference(targets)
    assert len(cycles) == 300
    got = np.array([c.q for c in cycles])
    want = np.array([q for _, q in ref])
    # the joint command travels as 28-bit integers of 2^-24 rad: 3e-8 rad of rounding
    np.testing.assert_allclose(got, want, rtol=0, atol=2**-24)
    assert [c.fault for c in cycles] == [code for code, _ in ref]
    assert [c.cycle for c in cycles] == list(range(300))
    assert emcy == []


def test_sync_mode_is_deterministic():
    a, _, _ = run_sync(150)
    b, _, _ = run_sync(150)
    np.testing.assert_array_equal(np.array([c.q for c in a]), np.array([c.q for c in b]))


def test_target_timeout_holds_sends_emcy_and_recovers():
    gaps = set(range(40, 50))
    cycles, emcy, targets = run_sync(80, gaps=gaps)
    faults = [c.fault for c in cycles]
    # the last target came with cycle 39; the third cycle without a new one (42) stops the arm
    # under control, until targets return at 50: the steps scale toward 0 together (they may
    # grow for the first samples, while the joints' jerk limits end an acceleration; they
    # never reverse) and, once at rest, the command holds
    assert faults[:42] == [0] * 42 and faults[42:50] == [4] * 8 and faults[50:] == [0] * 30
    steps = np.diff(np.array([c.q for c in cycles[41:50]]), axis=0)
    assert np.any(steps[0] != 0)  # moving when the stop began
    size = np.abs(steps).max(axis=1)
    peak = int(np.argmax(size))
    assert peak <= 2 and np.all(size[peak + 1 :] <= size[peak:-1] + 2**-23), size
    assert np.all(steps[1:] * steps[:-1] >= -(2.0**-46))
    assert np.all(steps[-1] == 0)  # at rest, and held
    assert [e.code for e in emcy] == [0x8130, 0x0000]
    assert emcy[0].fault == 4 and emcy[0].cycle == 42
    ref = reference(targets, gaps)
    np.testing.assert_allclose(
        np.array([c.q for c in cycles]), np.array([q for _, q in ref]), rtol=0, atol=2**-24
    )


def test_a_second_client_sees_and_decodes_the_traffic():
    db = protocol.database()
    with SimProcess("--clock", "realtime", "--duration", "0") as sim:
        with can.Bus(**sim.bus_kwargs()) as watcher, can.Bus(**sim.bus_kwargs()) as bus:
            with Host(bus) as host:
                host.start()
                for k, p, R, v in paper_targets(70):
                    host.send_target(k, p, R, v)
                    host.poll(1 / 140)
            seen: dict[str, int] = {}
            end = time.monotonic() + 1.0
            while time.monotonic() < end:
                msg = watcher.recv(0.05)
                if msg is None:
                    continue
                decoded = db.decode_message(msg.arbitration_id, msg.data)
                name = db.get_message_by_frame_id(msg.arbitration_id).name
                seen[name] = seen.get(name, 0) + 1
                assert isinstance(decoded, dict)
        sim.stop()
    for name in ("NMT", *protocol.TARGET_PARTS, *protocol.CYCLE_PARTS, "Heartbeat"):
        assert seen.get(name, 0) > 0, (name, seen)


def test_handshake_works_every_time():
    """python-can reads each handshake reply with one recv(): 30 connections in a row."""
    with SimProcess("--clock", "realtime", "--duration", "0") as sim:
        for _ in range(30):
            with can.Bus(**sim.bus_kwargs()) as bus:
                msg = bus.recv(1.0)  # frames flow only after the handshake
                assert msg is not None and not msg.is_error_frame
        summary = sim.stop()
    assert summary["can"]["clients_accepted"] == 30


def test_zero_length_frames_lenient_parsing_echo_and_fan_out():
    with SimProcess("--clock", "sync", "--duration", "0", "--heartbeat-ms", "0") as sim:
        a, b = RawClient(sim.port), RawClient(sim.port)
        time.sleep(0.1)  # past the hold after raw mode
        a.send("< send 080 0  >")  # python-can's SYNC
        a.send("< send 7ff 3 a B 0c >")  # lower case, unpadded bytes
        a.send("< echo >")
        seen_b = b.lines(0.5)
        seen_a = a.lines(0.2)
        sim.stop()
    sync = [ln for ln in seen_b if ln.startswith("< frame 080 ")]
    assert sync and re.fullmatch(r"< frame 080 \d+\.\d{6}  >", sync[0]), sync
    assert any(re.fullmatch(r"< frame 7FF \d+\.\d{6} 0A0B0C >", ln) for ln in seen_b), seen_b
    assert "< echo >" in seen_a
    # a client does not get its own frames back
    assert not any(ln.startswith("< frame 080 ") or ln.startswith("< frame 7FF ") for ln in seen_a)


def test_several_python_can_clients_share_the_bus():
    with SimProcess("--clock", "sync", "--duration", "0", "--heartbeat-ms", "0") as sim:
        buses = [can.Bus(**sim.bus_kwargs()) for _ in range(3)]
        time.sleep(0.1)
        buses[0].send(can.Message(arbitration_id=0x7AB, data=[1, 2, 3], is_extended_id=False))
        got = []
        for bus in buses:
            msgs = []
            end = time.monotonic() + 0.5
            while time.monotonic() < end:
                m = bus.recv(0.05)
                if m is not None and m.arbitration_id == 0x7AB:
                    msgs.append(bytes(m.data))
            got.append(msgs)
        for bus in buses:
            bus.shutdown()
        sim.stop()
    assert got == [[], [b"\x01\x02\x03"], [b"\x01\x02\x03"]]


def _host_cli(*args, timeout=60):
    return subprocess.run(
        [*HOST_CLI, *args], capture_output=True, text=True, timeout=timeout, cwd=ROOT
    )


def test_host_reports_an_injected_overrun_and_exits_non_zero(tmp_path):
    with SimProcess("--clock", "realtime", "--duration", "0", "--inject-overrun-at", "150") as sim:
        r = _host_cli(
            *sim.host_args(),
            "--duration",
            "5",
            "--quiet",
        )
        summary = sim.stop()
    assert r.returncode == 5, r.stdout + r.stderr
    assert "deadline overrun" in r.stderr and "Traceback" not in r.stderr
    assert summary["aborted"] and sim.returncode == 3
    # the summary is printed on this exit too, and says why
    assert "targets streamed" in r.stdout and "exit 5: deadline overrun" in r.stdout


def test_host_detects_heartbeat_loss_when_the_simulator_dies(tmp_path):
    with SimProcess("--clock", "realtime", "--duration", "0") as sim:
        host = start_host(sim.port, "--duration", "20", "--quiet")
        time.sleep(2.0)
        sim.proc.send_signal(signal.SIGKILL)
        killed = time.monotonic()
        out, err = host.communicate(timeout=20)
        took = time.monotonic() - killed
    assert host.returncode == 4, out + err
    assert "heartbeat lost" in err and "Traceback" not in err
    assert took < 3.0  # three 100 ms periods, plus the process exit
    assert "targets streamed" in out and "exit 4: heartbeat lost" in out


def _sync_run(tmp_path, name: str, pause: bool) -> tuple[subprocess.Popen, str, list[dict]]:
    """lsvd-host --sync, 3 s of the paper's path, beside a sync simulator, heartbeat 1 s on both
    sides. With `pause`, mid-stream (the simulator has logged its first cycles), the simulator
    and then the host are each stopped (SIGSTOP) for 0.8 s."""
    import csv

    log, sim_log = tmp_path / f"{name}.csv", tmp_path / f"{name}-sim.csv"
    with SimProcess(
        "--clock", "sync", "--duration", "0", "--heartbeat-ms", "1000", "--log", str(sim_log)
    ) as sim:
        host = start_host(
            sim.port,
            "--sync",
            "--duration",
            "3",
            "--heartbeat-ms",
            "1000",
            "--quiet",
            "--log",
            str(log),
        )
        if pause:
            end = time.monotonic() + 60
            while (not sim_log.exists() or sim_log.stat().st_size == 0) and time.monotonic() < end:
                time.sleep(0.02)
            for proc in (sim.proc, host):
                proc.send_signal(signal.SIGSTOP)
                time.sleep(0.8)
                proc.send_signal(signal.SIGCONT)
                time.sleep(0.2)
        out, err = host.communicate(timeout=120)
        sim.stop()
    with open(log, newline="") as f:
        return host, out + err, list(csv.DictReader(f))


def test_a_sync_run_does_not_depend_on_the_speed_of_either_side(tmp_path):
    """SYNC-driven, the node runs one cycle per SYNC and the host records each cycle against the
    target it ran on. With the simulator and then the host each stopped for 0.8 s mid-stream, as
    a loaded or emulated machine pauses processes, the run exits 0 with nothing lost, and its
    joint commands and tracking errors are those of an undisturbed run, to the last digit.
    Paired with the target newest when it arrives, the backlog read after the simulator's pause
    would count as errors of 0.1 m and more, and fail the run on --max-error."""
    runs = {
        name: _sync_run(tmp_path, name, pause)
        for name, pause in (("calm", False), ("paused", True))
    }
    for name, (host, text, _) in runs.items():
        assert host.returncode == 0, f"{name}: {text}"
        assert "420 of 420 targets streamed" in text and "(0 lost, 0 incomplete" in text, text
    received = [float(r["t"]) for r in runs["paused"][2]]
    gaps = np.diff(received)
    assert np.sum(gaps > 0.6) >= 1, gaps.max()  # the pauses fell within the stream
    columns = [f"q{j}" for j in range(1, 7)] + ["cycle", "fault", "pos_err"]
    calm, paused = ([[r[c] for c in columns] for r in run[2]] for run in runs.values())
    assert len(calm) == 420 and paused == calm


def test_host_full_run_writes_its_outputs(tmp_path):
    with SimProcess("--clock", "sync", "--duration", "0") as sim:
        r = _host_cli(
            *sim.host_args(),
            "--duration",
            "2",
            "--sync",
            "--log",
            str(tmp_path / "run.csv"),
            "--can-log",
            str(tmp_path / "run.log"),
            "--plot",
            str(tmp_path / "run.png"),
            "--quiet",
        )
        sim.stop()
    assert r.returncode == 0, r.stdout + r.stderr
    assert "280 of 280 targets streamed" in r.stdout and "0 lost" in r.stdout
    assert "exit 0: the robot followed the stream" in r.stdout
    assert (tmp_path / "run.png").stat().st_size > 10_000
    rows = (tmp_path / "run.csv").read_text().splitlines()
    assert len(rows) >= 281
    # python-can's own reader and cantools read the log
    frames = list(can.LogReader(str(tmp_path / "run.log")))
    assert len(frames) > 280 * 8
    # the first 40 frames the DBC describes: the SDO of the settings' reading, before NMT start,
    # is CANopen's own service and not in it
    lines = (tmp_path / "run.log").read_text().splitlines()
    sdo = [ln for ln in lines if re.search(r" (601|581)#", ln)]
    assert len(sdo) >= 2 * 21  # the settings, read by SDO before NMT start and after the run
    dec = subprocess.run(
        [str(ROOT / ".venv" / "bin" / "cantools"), "decode", str(ROOT / "firmware" / "lsvd.dbc")],
        input="\n".join([ln for ln in lines if ln not in sdo][:40]),
        capture_output=True,
        text=True,
    )
    assert "JointCommand1(" in dec.stdout and "Target1(" in dec.stdout


def test_host_unreachable_simulator_fails_fast():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()  # nothing listens there now
    t0 = time.monotonic()
    r = _host_cli(
        "run",
        "-i",
        "socketcand",
        "-c",
        "vcan0",
        "--bus-kwargs",
        "host=127.0.0.1",
        f"port={port}",
        "--duration",
        "1",
    )
    assert r.returncode == 3
    assert "not reachable" in r.stderr and "Traceback" not in r.stderr
    assert time.monotonic() - t0 < 8


def _path_csv(tmp_path, rows, velocity=False):
    f = tmp_path / "path.csv"
    head = "t,x,y,z,qw,qx,qy,qz" + (",vx,vy,vz,wx,wy,wz" if velocity else "")
    f.write_text(head + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")
    return str(f)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--path", "/nonexistent.csv"], "cannot read the path file"),
        (["--robot", "ur5"], "unknown robot preset"),
        (["--duration", "-1"], "--duration: must be a finite number > 0"),
        (["--heartbeat-ms", "nan"], "--heartbeat-ms: must be a finite number > 0"),
        (["--node-id", "200"], "a CANopen node id is 1..127"),
        (["--max-error", "-1"], "--max-error: must be a finite number >= 0"),
    ],
)
def test_host_bad_arguments(args, message):
    r = _host_cli("run", "-i", "socketcand", "--bus-kwargs", "host=127.0.0.1", "port=1", *args)
    assert r.returncode == 2 and message in r.stderr and "Traceback" not in r.stderr


@pytest.mark.parametrize(
    ("port", "message"),
    [("29631abc", "must be a whole number"), ("99999", "must be 1..65535")],
)
def test_host_refuses_a_bad_port_with_its_summary(port, message):
    r = _host_cli("run", "-i", "socketcand", "--bus-kwargs", "host=127.0.0.1", f"port={port}")
    assert r.returncode == 2 and message in r.stderr and "Traceback" not in r.stderr
    assert "exit 2: bad arguments" in r.stdout and "targets streamed" in r.stdout, r.stdout


@pytest.mark.parametrize(
    ("rows", "velocity", "message"),
    [
        # 5 m/s of feed-forward: more than the wire's 4 m/s
        (
            [(0, 0.5, 0.5, 1.2, 1, 0, 0, 0, 5, 0, 0, 0, 0, 0), (1, 0.5, 0.5, 1.2, 1, 0, 0, 0)],
            True,
            "linear velocity at t = 0.0000 s is 5 m/s",
        ),
        # 1 cm in 1 ms: 10 m/s from the finite differences
        (
            [(0, 0.5, 0.5, 1.2, 1, 0, 0, 0), (0.001, 0.51, 0.5, 1.2, 1, 0, 0, 0)],
            False,
            "are two poses too close in time?",
        ),
        (
            [(0, 130.5, 0.5, 1.2, 1, 0, 0, 0), (1, 0.5, 0.5, 1.2, 1, 0, 0, 0)],
            False,
            "position at t = 0.0000 s is 130.5 m",
        ),
    ],
)
def test_host_checks_the_path_against_the_wire_before_sending(tmp_path, rows, velocity, message):
    if velocity:
        rows = [r if len(r) == 14 else (*r, 0, 0, 0, 0, 0, 0) for r in rows]
    path = _path_csv(tmp_path, rows, velocity)
    r = _host_cli(
        "run", "-i", "socketcand", "--bus-kwargs", "host=127.0.0.1", "port=1", "--path", path
    )
    assert r.returncode == 2, r.stderr
    assert message in r.stderr and "Traceback" not in r.stderr


def test_a_tool_down_quaternion_fits_the_wire():
    """qw = 0, qx = 1 (a half turn about x: the tool pointing down) encodes as (-1, 0, 0) with
    w = 0 implied, the same rotation; no EncodeError."""
    R = np.diag([1.0, -1.0, -1.0])
    assert protocol.wire_quaternion(R) == (-1.0, 0.0, 0.0)
    db = protocol.database()
    frames = protocol.target_messages(1, [0.5, 0.5, 1.2], R, np.zeros(6))
    data = {name: db.get_message_by_name(name).encode(sig, strict=True) for name, sig in frames}
    assert len(data) == 5
    # and near a half turn, where +1 does not fit, the rotation sent is within 0.7 degree
    worst = 0.0
    for angle in np.pi - np.linspace(0.0, 0.05, 501):
        c, s_ = np.cos(angle), np.sin(angle)
        Rx = np.array([[1, 0, 0], [0, c, -s_], [0, s_, c]])
        q = protocol.quaternion_from_rotation(Rx)
        x, y, z = protocol.wire_quaternion(Rx)
        sent = np.array([np.sqrt(max(0.0, 1 - x * x - y * y - z * z)), x, y, z])
        worst = max(worst, 2 * np.arccos(min(1.0, abs(sent @ q) / np.linalg.norm(sent))))
    assert worst < np.radians(0.7), np.degrees(worst)


def test_host_help_states_every_exit_code():
    r = _host_cli("run", "--help")
    assert r.returncode == 0 and "--bus-kwargs" in r.stdout and "--can-log" in r.stdout
    text = " ".join(r.stdout.split())
    for code in range(8):
        assert f"{code} " in text.split("Exit status:")[1]
    assert "did not follow the stream" in text and "conflicting frames" in text


def _has_socketcan() -> tuple[bool, str]:
    try:
        s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    except OSError as exc:
        return False, (
            f"this kernel has no SocketCAN (socket(AF_CAN): errno {exc.errno}); `make vcan-test` "
            "runs the SocketCAN tests in a virtual machine with Debian's kernel"
        )
    s.close()
    try:
        socket.if_nametoindex("vcan0")
    except OSError:
        return False, "SocketCAN exists but there is no vcan0 (ip link add dev vcan0 type vcan)"
    return True, ""


def test_socketcan_transport():
    ok, why = _has_socketcan()
    if not ok:
        # the transport is compiled in and says clearly why it cannot run here
        r = subprocess.run(
            [str(ROOT / "build" / "lsvd-sim"), "--can", "socketcan:vcan0", "--duration", "0.1"],
            capture_output=True,
            text=True,
        )
        assert r.returncode == 4
        assert (
            "SocketCAN is not available" in r.stderr and "errno 97" in r.stderr
        ) or "no CAN interface" in r.stderr
        pytest.skip(why)
    sim = subprocess.Popen(
        [
            str(ROOT / "build" / "lsvd-sim"),
            "--can",
            "socketcan:vcan0",
            "--clock",
            "realtime",
            "--duration",
            "0",
            "--quiet",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        with open_bus("socketcan", "vcan0") as bus, Host(bus) as host:
            host.start()
            assert host.wait_first_command().q.shape == (6,)
    finally:
        sim.send_signal(signal.SIGTERM)
        sim.communicate(timeout=10)
    assert errno.EAFNOSUPPORT == 97


def test_a_late_answer_to_an_nmt_command_is_no_conflict_a_forged_heartbeat_is():
    """On python-can's virtual bus: the node answers the host's NMT start 150 ms late (a node
    slowed by its machine), 40 ms after its last regular heartbeat; that is the answer, not
    another transmitter. A heartbeat saying another state with no command pending is."""
    channel = "lsvd-nmt-answer"
    with (
        can.Bus(interface="virtual", channel=channel) as bus,
        can.Bus(interface="virtual", channel=channel, preserve_timestamps=True) as node,
    ):
        host = Host(bus, node=1, heartbeat_timeout=0.3)
        heartbeat = 0x700 + 1

        def beat(state: int, at: float) -> None:
            node.send(
                can.Message(
                    arbitration_id=heartbeat, data=[state], timestamp=at, is_extended_id=False
                )
            )
            host.poll(0.05)

        host.start()
        t0 = host.heartbeat.nmt_stamp
        pre_operational = 127
        beat(pre_operational, t0 + 0.11)  # the regular one, sent before the command was read
        beat(protocol.NMT_STATE_OPERATIONAL, t0 + 0.15)  # the answer, late
        assert host.counters.conflicts == 0, host.counters.conflict_texts
        assert host.heartbeat_state == protocol.NMT_STATE_OPERATIONAL
        beat(protocol.NMT_STATE_OPERATIONAL, t0 + 0.25)
        beat(protocol.NMT_STATE_STOPPED, t0 + 0.27)  # nothing asked for it
        assert host.counters.conflicts == 1, host.counters.conflict_texts
        assert host.heartbeat_state == protocol.NMT_STATE_OPERATIONAL


@contextlib.contextmanager
def _host_and_node(channel: str) -> Iterator[tuple[Host, can.BusABC]]:
    """A Host for node 1 on python-can's virtual bus `channel`, and the bus that node 1's
    frames are sent on (their timestamps kept, so that a test sets the bus's clock)."""
    with (
        can.Bus(interface="virtual", channel=channel) as bus,
        can.Bus(interface="virtual", channel=channel, preserve_timestamps=True) as node,
    ):
        yield Host(bus, node=1, heartbeat_timeout=30.0), node


def _send_part(
    node: can.BusABC, name: str, signals: dict[str, float], at: float, *, counter: int
) -> None:
    """One of node 1's cycle frames (DBC message `name`) of cycle counter `counter`, sent with
    bus time `at`."""
    message = protocol.database(1).get_message_by_name(name)
    node.send(
        can.Message(
            arbitration_id=message.frame_id,
            data=message.encode({"counter": counter, **signals}),
            timestamp=at,
            is_extended_id=False,
        )
    )


def _parts(cycle: int, q1: float = 0.1) -> dict[str, dict[str, float]]:
    """The signals (but the counter) of each part of a cycle: q = q1, 0.2 .. 0.6, tracking, no
    wrench."""
    values = {f"q{k}": k / 10 for k in range(1, 7)} | {"q1": q1, "cycle": cycle}
    values |= {"exec_time": 1, "fault": 0, "regions": 0, "reject": 0, "state": 1, "limited": 0}
    values |= dict.fromkeys(("fx", "fy", "fz", "tx", "ty", "tz"), 0.0)  # Wrench1..2
    db = protocol.database()
    return {
        name: {s.name: values[s.name] for s in db.get_message_by_name(name).signals[1:]}
        for name in protocol.CYCLE_PARTS
    }


def test_a_backlog_read_at_once_keeps_cycles_256_apart_apart():
    """On python-can's virtual bus: two parts of a cycle, then, 256 cycles later by the bus's
    clock (the counter has wrapped to the same value), the six parts of another. Read at once,
    as after this process was stopped, they are two cycles: the first incomplete, the second
    whole; not one cycle with a part twice, which would be another transmitter's."""
    channel = "lsvd-backlog"
    with _host_and_node(channel) as (host, node):
        send = functools.partial(_send_part, node, counter=10)
        t0 = time.time()
        early = _parts(1000)
        send("JointCommand1", early["JointCommand1"], t0)
        send("JointCommand2", early["JointCommand2"], t0)
        later = t0 + 256 / 140.0
        for name, signals in _parts(1000 + 256).items():
            send(name, signals, later)
        cycles = host.poll(0.2)
        assert host.counters.conflicts == 0, host.counters.conflict_texts
        assert [c.cycle for c in cycles] == [1256]
        assert host.counters.incomplete == 1

        # the same with the cycle's number among the early parts: the late parts would
        # complete the early cycle, joint values 1.8 s apart in one record
        t1 = later + 1.0
        send("JointCommand1", _parts(1396, q1=-0.1)["JointCommand1"], t1)
        again = t1 + 256 / 140.0
        for name, signals in _parts(1652).items():
            send(name, signals, again)
        cycles = host.poll(0.2)
        assert host.counters.conflicts == 0, host.counters.conflict_texts
        assert [c.cycle for c in cycles] == [1652]
        assert cycles[0].q[:2].tolist() == pytest.approx([0.1, 0.2], abs=1e-3)


def test_a_stall_between_two_parts_of_a_cycle_keeps_it_whole():
    """On python-can's virtual bus: two parts of a cycle read, then a pause of this process
    longer than half the counter's wrap before its other four (sent a millisecond later by the
    bus's clock) are read. They are one cycle, not two incomplete ones."""
    channel = "lsvd-stall-between-parts"
    with _host_and_node(channel) as (host, node):
        send = functools.partial(_send_part, node, counter=7)
        t0 = time.time()
        parts = list(_parts(500).items())
        for name, signals in parts[:2]:
            send(name, signals, t0)
        assert host.poll(0.1) == []
        for name, signals in parts[2:]:
            send(name, signals, t0 + 0.001)
        time.sleep(128 / 140.0 + 0.1)  # the pause, with the two parts waiting
        cycles = host.poll(0.2)
        assert [c.cycle for c in cycles] == [500]
        assert host.counters.incomplete == 0 and host.counters.conflicts == 0
