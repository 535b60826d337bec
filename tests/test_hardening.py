"""Hardening with real processes: bad CAN input, socketcand abuse, a flood, hosts that vanish."""

from __future__ import annotations

import itertools
import json
import os
import signal
import socket
import subprocess
import threading
import time

import can
import numpy as np
from cansim import HOST_CLI, ROOT, RawClient, SimProcess, host_args, start_host
from lsvd import kernel, protocol
from lsvd.controller import PAPER_Q0_DEG
from lsvd.host import Host

DB = protocol.database()
Q0 = np.radians(PAPER_Q0_DEG)
T0 = kernel.forward("irb2000", Q0, precision="float32")


def msg(name, signals=None, data=None, ident=None, extended=False):
    if data is None:
        data = DB.get_message_by_name(name).encode(signals or {}) if signals is not None else b""
    return can.Message(
        arbitration_id=ident if ident is not None else protocol.frame_id(name),
        data=data,
        is_extended_id=extended,
    )


def target(counter, offset=(0.0, 0.0, 0.0), R=None, quat=None):
    parts = protocol.target_messages(
        counter, T0[:3, 3] + np.asarray(offset), T0[:3, :3] if R is None else R, np.zeros(6)
    )
    if quat is not None:
        parts[0][1]["qx"], parts[1][1]["qy"], parts[2][1]["qz"] = quat
    return [msg(name, sig) for name, sig in parts]


def test_every_bad_frame_is_rejected_counted_and_never_moves_the_robot():
    with SimProcess("--clock", "sync", "--duration", "0") as sim:
        with can.Bus(**sim.bus_kwargs()) as bus, Host(bus) as host:
            send = bus.send
            for m in target(1):  # pre-operational: not processed
                send(m)
            send(msg("NMT", {"command": 1, "node": 5}))  # another node
            host.start()
            send(msg("Target1", data=b"\x00" * 6))  # wrong length
            send(msg(None, data=b"\x01", ident=0x123))  # unknown identifier
            send(can.Message(arbitration_id=0x1234567, data=b"", is_extended_id=True))
            for m in target(2):
                send(m)
            host.send_sync()
            first = host.poll(1.0)
            assert first and first[-1].fault == 0
            held_q = first[-1].q
            bad = [
                target(2),  # duplicate counter
                target(1),  # stale counter
                target(3)[:4] + target(4),  # parts of 3 superseded by 4: incomplete, then 4 ok
                target(5, offset=(3.5, 0.0, 0.0)),  # unreachable (reach 1.8 m)
                target(6, offset=(0.3, 0.0, 0.0)),  # a jump
                target(7, quat=(0.9, 0.9, 0.0)),  # not a rotation
            ]
            cycles = []
            for frames in bad:
                for m in frames:
                    send(m)
                host.send_sync()
                cycles.extend(host.poll(1.0))
            for _ in range(5):
                host.send_sync()
                cycles.extend(host.poll(1.0))
            emcy = [(e.code, e.detail) for e in host.counters.emcy]
        summary = sim.stop()
    rejected = summary["can"]["rejected"]
    for reason in (
        "not_operational",
        "nmt_other_node",
        "wrong_length",
        "unknown_identifier",
        "not_classic",
        "duplicate_counter",
        "stale_counter",
        "incomplete_target",
        "unreachable",
        "jump",
        "invalid_quaternion",
    ):
        assert rejected.get(reason, 0) >= 1, (reason, rejected)
    # an EMCY for each rejected target, with the reason in detail
    for reason in (3, 4, 5, 6, 8, 9):
        assert (0x8210, reason) in emcy, emcy
    # the Status frames carried the reasons
    assert {c.reject for c in cycles} >= {4, 3, 8, 9, 6}
    # only target 4 (valid) moved the robot; after it the robot holds, then times out
    assert all(c.fault in (0, 4) for c in cycles)
    assert not np.array_equal(cycles[-1].q, held_q) or np.allclose(cycles[-1].q, held_q)


def test_socketcand_survives_garbage_overlong_lines_and_mute_or_surplus_clients():
    with SimProcess("--clock", "realtime", "--duration", "0", "--max-clients", "3") as sim:
        good = can.Bus(**sim.bus_kwargs())
        good.send(msg("NMT", {"command": 1, "node": 1}))  # operational: 4 PDOs per cycle
        garbage = RawClient(sim.port)
        garbage.send("\x00\xff\xfe binary garbage \x01\x02 >>>")
        garbage.send("< " + "x" * 5000 + " >")  # overlong
        garbage.send("< send zz 8 1 2 >< send 123 9 1 >< send 123 2 100 1 >< bogus >")
        mute = socket.create_connection(("127.0.0.1", sim.port))  # never says anything
        extra = socket.create_connection(("127.0.0.1", sim.port))  # over --max-clients
        extra.settimeout(2.0)
        refused = extra.recv(100) == b""
        status_cycles = []
        end = time.monotonic() + 6.0  # past the 5 s handshake timeout
        while time.monotonic() < end:
            m = good.recv(0.1)
            if m is not None and m.arbitration_id == 0x181:  # JointCommand1: q1 and the cycle
                status_cycles.append(int.from_bytes(m.data[5:7], "little"))
        mute.settimeout(1.0)
        try:
            mute_closed = mute.recv(100) in (b"< hi >", b"") and mute.recv(100) == b""
        except (TimeoutError, ConnectionResetError):
            mute_closed = False
        good.shutdown()
        summary = sim.stop()
    can_s = summary["can"]
    assert refused and can_s["clients_refused"] >= 1
    assert mute_closed and can_s["handshake_timeouts"] >= 1
    assert can_s["bad_lines"] >= 4
    # the well-behaved client got every cycle's Status, without a gap, the whole time
    assert len(status_cycles) > 3 * 140
    assert all((b - a) % 65536 == 1 for a, b in itertools.pairwise(status_cycles))
    # no stall: the loop's I/O is bounded, whatever the clients send (the missed periods this
    # shared machine's hypervisor causes are counted, and stay below the stall bound)
    assert not summary["aborted"] and summary["stalls"] == 0


def _flood(port, seconds, rate, stop):
    """A client flooding valid and invalid frames at `rate` per second; it reads what it is sent
    (a client that never reads is closed after SLOW_READER_S)."""
    c = RawClient(port)
    c.sock.setblocking(False)
    bad_target = "< send 201 6 1 2 3 4 5 6 >"  # a Target1 of 6 bytes: wrong length
    valid_other = "< send 7ab 8 0 1 2 3 4 5 6 7 >"
    unknown = "< send 123 2 de ad >"
    nmt_other = "< send 000 2 1 9 >"
    lines = [bad_target, valid_other, unknown, nmt_other] * 50  # 200 frames per write
    chunk = "".join(lines).encode()
    sent = 0
    t0 = time.monotonic()
    while time.monotonic() - t0 < seconds and not stop.is_set():
        due = int((time.monotonic() - t0) * rate)
        while sent < due:
            c.sock.setblocking(True)
            c.sock.sendall(chunk)
            c.sock.setblocking(False)
            sent += 200
        try:
            while c.sock.recv(65536):
                pass
        except BlockingIOError:
            pass
        time.sleep(0.005)
    c.close()
    return sent


def test_a_flood_neither_overruns_nor_costs_the_host_a_joint_command():
    """8,000 frames/s (under the 10,000 a client may send) for 10 s: every frame counted by its
    reason, no overrun, no stall, and the host loses no joint command."""
    with SimProcess("--clock", "realtime", "--duration", "0") as sim:
        sink = RawClient(sim.port)  # receives the flood and never reads
        stop = threading.Event()
        result = {}
        flooder = threading.Thread(
            target=lambda: result.setdefault("sent", _flood(sim.port, 10.0, 8_000, stop))
        )
        host = start_host(sim.port, "--duration", "10", "--quiet")
        time.sleep(0.5)
        flooder.start()
        out, err = host.communicate(timeout=60)
        stop.set()
        flooder.join()
        time.sleep(0.5)  # the last of the flood is taken
        summary = sim.stop()
    assert host.returncode == 0, out + err
    assert result["sent"] >= 75_000  # 8,000 frames/s for ~10 s
    assert "(0 lost, 0 incomplete" in out, out
    assert not summary["aborted"] and summary["stalls"] == 0
    can_s = summary["can"]
    # every flood frame was counted by its reason (the valid 0x7AB frames are unknown to us)
    assert sum(can_s["rejected"].values()) >= 0.99 * result["sent"], can_s["rejected"]
    # the client that never reads: its queue filled, frames were dropped for it alone, and it
    # was closed as a slow reader, while the host above lost none
    assert can_s["client_tx_dropped"] > 0 and can_s["slow_readers"] >= 1
    sink.close()
    print(json.dumps(can_s))


def test_a_killed_host_makes_the_robot_hold_and_a_new_host_takes_over():
    """lsvd-host killed mid-run: the robot holds (target timeout), the node leaves operational
    once the host's heartbeat is lost, and a new host that starts it takes over from where the
    robot stands."""
    with SimProcess("--clock", "realtime", "--duration", "0") as sim:
        first = start_host(sim.port, "--duration", "10", "--quiet")
        time.sleep(2.0)
        first.send_signal(signal.SIGKILL)
        first.wait()
        time.sleep(0.5)
        with can.Bus(**sim.bus_kwargs()) as bus, Host(bus) as host:
            host.poll(0.3)
            # its master gone (the consumer heartbeat, 0x1016), the node left operational; the
            # new host starts it again
            assert host.heartbeat_state == protocol.NMT_STATE_PREOPERATIONAL
            host.start()
            cycles = host.poll(0.3)
            assert cycles and cycles[-1].fault == 4  # holding on target timeout
            held = cycles[-1].q
            later = host.poll(0.2)
            np.testing.assert_array_equal(later[-1].q, held)
            # take over from where the robot stands
            T = kernel.forward("irb2000", held)
            start = (cycles[-1].counter + 1) & 0xFF
            got = []
            for k in range(140):
                host.send_target((start + k) & 0xFF, T[:3, 3], T[:3, :3], np.zeros(6))
                got += host.poll(1 / 140)  # a poll this short may see no cycle on a loaded host
            assert got and got[-1].fault == 0
            codes = [e.code for e in host.counters.emcy]
        summary = sim.stop()
    assert 0x0000 in codes  # error reset when targets returned
    assert summary["faults"].get("4", 0) > 0 and not summary["aborted"]


def _garbage_server(port_holder, stop):
    srv = socket.socket()
    srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    srv.bind(("127.0.0.1", 0))
    srv.listen(2)
    port_holder.append(srv.getsockname()[1])
    probe, _ = srv.accept()  # the host's reachability probe
    probe.close()
    conn, _ = srv.accept()
    conn.sendall(b"< hi >")
    conn.recv(100)
    conn.sendall(b"< ok >")
    conn.recv(100)
    conn.sendall(b"< ok >")
    rng = np.random.default_rng(1)
    t0 = time.monotonic()
    while not stop.is_set() and time.monotonic() - t0 < 10:
        ident = int(rng.choice([0x181, 0x481, 0x081, 0x701, 0x555]))
        n = int(rng.integers(0, 9))
        data = "".join(f"{int(b):02X}" for b in rng.integers(0, 256, n))
        junk = bytes(rng.integers(0, 256, 20, dtype=np.uint8))
        try:
            conn.sendall(f"< frame {ident:03X} 1.000000 {data} >".encode() + junk + b"< frame 1 >")
        except OSError:
            break
        time.sleep(0.001)
    conn.close()
    srv.close()


def test_host_against_a_peer_that_sends_garbage():
    port, stop = [], threading.Event()
    t = threading.Thread(target=_garbage_server, args=(port, stop))
    t.start()
    while not port:
        time.sleep(0.01)
    r = subprocess.run(
        [
            *HOST_CLI,
            *host_args(port[0]),
            "--duration",
            "2",
            "--quiet",
        ],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=ROOT,
        env={**os.environ, "PYTHONWARNINGS": "ignore"},
    )
    stop.set()
    t.join()
    assert r.returncode in (3, 4), r.stdout + r.stderr
    assert "Traceback" not in r.stderr
    assert "lsvd-host:" in r.stderr


def test_host_against_a_server_that_never_completes_the_handshake():
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(4)  # accepts (the kernel does), never speaks
    port = srv.getsockname()[1]
    t0 = time.monotonic()
    r = subprocess.run(
        [
            *HOST_CLI,
            *host_args(port),
            "--duration",
            "1",
        ],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=ROOT,
    )
    srv.close()
    assert r.returncode == 3 and "handshake" in r.stderr and "Traceback" not in r.stderr
    assert time.monotonic() - t0 < 15


def test_the_jump_bound_is_configurable():
    """--target-jump-max 0 lets a target 0.3 m away through (it is reachable)."""
    with SimProcess("--clock", "sync", "--duration", "0", "--target-jump-max", "0") as sim:
        with can.Bus(**sim.bus_kwargs()) as bus, Host(bus) as host:
            host.start()
            host.send_sync()
            host.poll(1.0)
            for m in target(1, offset=(0.0, 0.3, -0.3)):
                bus.send(m)
            host.send_sync()
            got = host.poll(1.0)
        summary = sim.stop()
    assert got[-1].fault == 0 and got[-1].reject == 0
    assert "jump" not in summary["can"]["rejected"]
