"""Safety of the motion and honesty of the link, with real processes: what bounds the commanded
motion whatever the bus says, a loop that no peer can starve, a host that tells the truth."""

from __future__ import annotations

import csv
import json
import math
import os
import re
import signal
import socket
import subprocess
import threading
import time
from pathlib import Path

import can
import numpy as np
import pytest
from cansim import SIM, RawClient, SimProcess, start_host
from lsvd import kernel, protocol
from lsvd.host import Host
from simrun import sim as run_sim

DB = protocol.database()
DT = 1 / 140


def target_frames(counter, p, R, v=(0.0,) * 6):
    return [
        can.Message(
            arbitration_id=protocol.frame_id(name),
            data=DB.get_message_by_name(name).encode(sig),
            is_extended_id=False,
        )
        for name, sig in protocol.target_messages(counter, p, R, v)
    ]


class SyncDriver:
    """Drives lsvd-sim in sync mode from a python-can client: frames, then a SYNC, then the
    cycle that SYNC ran."""

    def __init__(self, sim: SimProcess) -> None:
        self.bus = can.Bus(**sim.bus_kwargs())
        self.host = Host(self.bus)
        self.host.start()
        self.cycles = 0

    def step(self, frames=()):
        for m in frames:
            self.bus.send(m)
        self.host.send_sync()
        self.cycles += 1
        end = time.monotonic() + 3.0
        while time.monotonic() < end:
            got = self.host.poll(0.05)
            if got:
                self.latest = got[-1]
            if self.host.counters.cycles >= self.cycles:  # the cycle of this SYNC
                return self.latest
        raise AssertionError("no cycle after a SYNC")

    def close(self) -> None:
        self.bus.shutdown()


def logged_q(path: Path) -> np.ndarray:
    with open(path, newline="") as f:
        rows = [r for r in csv.DictReader(f) if int(r["status"]) >= 0]
    return np.array([[float(r[f"q{j}"]) for j in range(1, 7)] for r in rows])


def tool_speeds(q: np.ndarray, robot: str = "irb2000"):
    """Linear (m/s) and angular (rad/s) tool speeds between successive sampled joint positions:
    the motion the robot was commanded (the plant follows each command exactly)."""
    T = kernel.forward(robot, q)
    v = np.linalg.norm(np.diff(T[:, :3, 3], axis=0), axis=1) / DT
    rel = np.einsum("nji,njk->nik", T[:-1, :3, :3], T[1:, :3, :3])
    cos = np.clip((np.trace(rel, axis1=1, axis2=2) - 1) / 2, -1, 1)
    return v, np.arccos(cos) / DT


def rot_x(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def hostile_run(tmp_path, make_target, cycles=140, *sim_args):
    """Each cycle: the tool pose from the last joint command, a target made from it, a SYNC."""
    log = tmp_path / "sim.csv"
    with SimProcess("--clock", "sync", "--duration", "0", "--log", str(log), *sim_args) as sim:
        d = SyncDriver(sim)
        cycle = d.step()
        for k in range(1, cycles + 1):
            T = kernel.forward("irb2000", cycle.q, precision="float32")
            cycle = d.step(target_frames(k, *make_target(k, T)))
        d.close()
        summary = sim.stop()
    return summary, logged_q(log)


# 2. The jump bound does not bound the motion: the Cartesian limits do.


def test_a_ratcheting_target_moves_the_tool_at_the_configured_limit(tmp_path):
    """A target 4.5 cm ahead of the commanded tool every cycle, each within the 5 cm jump bound
    of the measured one (a cycle behind): the tool moves at --tool-speed-max (0.3 m/s here),
    not at K * 4.5 cm = 0.9 m/s."""
    step = 0.045 * np.array([0.6, 0.0, 0.8])
    summary, q = hostile_run(
        tmp_path, lambda k, T: (T[:3, 3] + step, T[:3, :3]), 100, "--tool-speed-max", "0.3"
    )
    v, _ = tool_speeds(q)
    assert summary["can"]["targets"] == 100 and not summary["can"]["rejected"]
    assert v.max() <= 0.3 * 1.03, v.max()  # the first-order bound, and 3% for the curvature
    assert np.median(v[-50:]) > 0.28  # it moves, at the limit
    assert summary["tool_speed_max_seen"] <= 0.3 * (1 + 1e-5)


def tool_accelerations(q: np.ndarray, robot: str = "irb2000") -> np.ndarray:
    """Linear tool acceleration (m/s^2) of the commanded motion, from the change of the linear
    velocity between successive commands."""
    T = kernel.forward(robot, q)
    vel = np.diff(T[:, :3, 3], axis=0) / DT
    return np.linalg.norm(np.diff(vel, axis=0), axis=1) / DT


@pytest.mark.parametrize("start", ["singular", "regular"])
def test_the_motion_itself_keeps_the_acceleration_limit(tmp_path, start):
    """The ratcheting target from the paper's singular start (in the shoulder and wrist regions,
    where the clamped inverse realises little of the command and the command may run ahead of
    the motion) and from a regular pose: the commanded tool motion accelerates at most at
    --tool-accel-max (5 m/s^2 here), not only the twist asked for. The margin covers the
    curvature of the path between samples and, from the singular start, where the clamped
    inverse's joint rates are largest, the joints' jerk limits, which come before the tool's
    acceleration limit (controller.h) where no step within them meets it: 5.94 m/s^2 measured
    there, 10% at the regular start. (4 cm ahead of the command: with the tool at the
    speed limit, 0.7 cm a cycle, the target stays within the 5 cm jump bound of the measured
    tool, a cycle behind.)"""
    step = 0.04 * np.array([0.6, 0.0, 0.8])
    # from the singular start joint 3 reaches its limit (-17 degrees) near cycle 90 and brakes;
    # from the regular one the ratchet leaves the reach after about 84 cycles
    extra = () if start == "singular" else ("--q0-deg", "10,110,-60,20,40,10")
    cycles = 140 if start == "singular" else 80
    summary, q = hostile_run(
        tmp_path, lambda k, T: (T[:3, 3] + step, T[:3, :3]), cycles, "--tool-accel-max", "5", *extra
    )
    acc = tool_accelerations(q)
    assert summary["can"]["targets"] == cycles and not summary["can"]["rejected"]
    margin = 1.2 if start == "singular" else 1.1
    assert acc.max() <= 5.0 * margin, (acc.max(), int(acc.argmax()))
    v, _ = tool_speeds(q)
    assert np.median(v[-40:]) > 0.9  # it still reaches the speed limit (1 m/s)


def test_a_hostile_random_stream_keeps_the_acceleration_limit(tmp_path):
    """Targets anywhere within the jump bound of the tool, in random directions every cycle:
    the commanded motion keeps the default acceleration limit (K v_max / 2 = 10 m/s^2)."""
    rng = np.random.default_rng(5)

    def target(k, T):
        d = rng.normal(size=3)
        return T[:3, 3] + 0.045 * d / np.linalg.norm(d), T[:3, :3]

    summary, q = hostile_run(tmp_path, target, 140, "--q0-deg", "10,110,-60,20,40,10")
    acc = tool_accelerations(q)
    assert summary["can"]["targets"] > 0
    assert acc.max() <= 10.0 * 1.1, (acc.max(), int(acc.argmax()))


def test_a_feed_forward_on_a_still_target_is_refused(tmp_path):
    """3.9 m/s of feed-forward (the wire carries 4) on a target at the tool: refused, the robot
    does not move."""
    summary, q = hostile_run(tmp_path, lambda k, T: (T[:3, 3], T[:3, :3], [3.9, 0, 0, 0, 0, 0]), 70)
    T = kernel.forward("irb2000", q)
    assert np.linalg.norm(T[-1, :3, 3] - T[0, :3, 3]) < 1e-6
    assert summary["can"]["rejected"]["feedforward"] == 70


def test_an_orientation_flip_every_cycle_is_refused(tmp_path):
    """+-86 degrees about x, alternating every cycle: refused (turned more than 28.6 degrees
    from the tool); the joints do not reverse, they do not move."""
    summary, q = hostile_run(
        tmp_path,
        lambda k, T: (T[:3, 3], rot_x(np.radians(86) * (-1) ** k) @ T[:3, :3]),
        70,
    )
    assert np.abs(np.diff(q, axis=0)).max() == 0.0
    assert summary["can"]["rejected"]["turn"] == 70


def test_hostile_targets_in_every_direction_stay_within_the_limits(tmp_path):
    """From the paper's singular start (shoulder and wrist), a random target each cycle within
    every check: 4.5 cm from the tool, turned up to 27 degrees, feed-forward up to the limits.
    The commanded tool speeds stay within 1 m/s and 3 rad/s, inside the regions too."""
    rng = np.random.default_rng(3)

    def hostile(k, T):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        a = np.radians(rng.uniform(0, 27))
        R = (np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K) @ T[:3, :3]
        d = rng.normal(size=3)
        ff = np.concatenate([rng.normal(size=3), rng.normal(size=3) * 3])
        ff[:3] *= 0.95 / max(1.0, np.linalg.norm(ff[:3]))
        ff[3:] *= 2.9 / max(2.9, np.linalg.norm(ff[3:]))
        return T[:3, 3] + 0.045 * d / np.linalg.norm(d), R, ff

    summary, q = hostile_run(tmp_path, hostile, 420)
    v, w = tool_speeds(q)
    assert summary["can"]["targets"] >= 400, summary["can"]
    assert v.max() <= 1.0 * 1.03 and w.max() <= 3.0 * 1.03, (v.max(), w.max())
    assert summary["tool_speed_max_seen"] <= 1.0 * (1 + 1e-5)
    assert summary["tool_angular_speed_max_seen"] <= 3.0 * (1 + 1e-5)


def test_a_stalled_host_resumes_without_a_burst(tmp_path):
    """lsvd-host stopped for 2 s (SIGSTOP) mid-path: it does not send the 280 overdue targets at
    once (before, all were accepted and the robot lunged: 249 mm of error, 1.7 m/s); the robot
    holds meanwhile and the path resumes where it stopped. The host sends no heartbeat of its own
    here (--host-id 0): a node that watches it leaves operational during such a stop (the next
    test), and this one is about the stream's resume."""
    log = tmp_path / "sim.csv"
    with SimProcess("--clock", "realtime", "--duration", "0", "--log", str(log)) as sim:
        host = start_host(sim.port, "--duration", "4", "--quiet", "--host-id", "0")
        time.sleep(1.5)
        host.send_signal(signal.SIGSTOP)
        time.sleep(2.0)
        host.send_signal(signal.SIGCONT)
        out, err = host.communicate(timeout=60)
        summary = sim.stop()
    assert host.returncode == 0, out + err
    overdue = [int(n) for n in re.findall(r"stalled for [\d.]+ s; (\d+) overdue targets", err)]
    stalls = re.search(r"stalls: host (\d+)", out)
    assert stalls is not None and int(stalls.group(1)) == len(overdue), out + err
    # the 2 s stop (280 periods) once; a loaded machine may add stalls of its own, shorter than
    # the stop by far (a stall is any gap of a few periods)
    assert sum(n >= 250 for n in overdue) == 1, err
    # no burst: at most the few targets of a short catch-up (5 periods) reach one cycle
    assert summary["can"]["targets_per_cycle_max"] <= 7, summary["can"]
    assert summary["faults"].get("4", 0) > 100  # it held while the host was stopped
    assert summary["pos_err_max"] < 0.03
    v, _ = tool_speeds(logged_q(log))
    assert v.max() <= 1.0 * 1.03, v.max()  # and the controller's limit holds in any case


def test_a_host_stopped_longer_than_the_consumer_time_loses_the_node(tmp_path):
    """lsvd-host with its heartbeat (node 127, watched for 300 ms through 0x1016) stopped for
    1 s (SIGSTOP): the node stops the motion, sends EMCY 0x8130 and leaves operational (0x1029 =
    0), so the targets the host sends once it runs again are refused and the robot stays at
    rest; the host's run fails (exit 6) and says why."""
    log = tmp_path / "sim.csv"
    with SimProcess("--clock", "realtime", "--duration", "0", "--log", str(log)) as sim:
        host = start_host(sim.port, "--duration", "3", "--quiet")
        assert host.stdout is not None and host.stderr is not None
        seen = []
        for line in host.stdout:  # the node watches the host's heartbeat from here on
            seen.append(line)
            if "watches the host's heartbeat" in line:
                break
        time.sleep(0.5)
        host.send_signal(signal.SIGSTOP)
        time.sleep(1.0)
        host.send_signal(signal.SIGCONT)
        out = "".join(seen) + host.stdout.read()
        err = host.stderr.read()
        host.wait(60)
        summary = sim.stop()
    assert host.returncode == 6, out + err
    assert "lost the heartbeat of node 127" in out, out
    assert summary["can"]["heartbeat_events"] == 1
    assert summary["can"]["rejected"]["not_operational"] > 100  # the stream after the stop
    q = logged_q(log)
    assert np.abs(np.diff(q[-100:], axis=0)).max() == 0.0  # at rest to the end
    v, _ = tool_speeds(q)
    assert v.max() <= 1.0 * 1.03, v.max()


# 3. Rejected targets do not lock out valid ones; a new stream is accepted.


def test_rejected_targets_do_not_lock_out_the_valid_ones(tmp_path):
    """130 targets refused as jumps, then valid ones: the first valid one is accepted (the
    counter advanced with the refused ones, which are counted as jumps, not as stale)."""
    with SimProcess("--clock", "sync", "--duration", "0") as sim:
        d = SyncDriver(sim)
        cycle = d.step()
        T = kernel.forward("irb2000", cycle.q, precision="float32")
        for k in range(1, 131):
            cycle = d.step(target_frames(k % 256, T[:3, 3] + [0.3, 0, 0], T[:3, :3]))
        faults = []
        for k in range(131, 141):
            cycle = d.step(target_frames(k % 256, T[:3, 3] + [0.01, 0, 0], T[:3, :3]))
            faults.append(cycle.fault)
        d.close()
        summary = sim.stop()
    assert faults == [0] * 10
    rejected = summary["can"]["rejected"]
    assert rejected["jump"] == 130 and "stale_counter" not in rejected
    assert summary["can"]["targets"] == 10


def test_a_second_host_run_starts_a_new_stream(tmp_path):
    """Two lsvd-host runs, one after the other, against one simulator: the second one's
    counters restart at 0 and are accepted (its NMT start begins a new stream). (The second
    follows the slower Zebra-0 path: the paper's path, started twice in a row from its singular
    pose, leads the tool out of reach.)"""
    with SimProcess("--clock", "realtime", "--duration", "0") as sim:
        runs = []
        for path in ("paper", "zebra"):
            host = start_host(sim.port, "--duration", "0.7", "--quiet", "--path", path)
            out, err = host.communicate(timeout=60)
            runs.append((host.returncode, out, err))
        summary = sim.stop()
    for code, out, err in runs:
        assert code == 0, out + err
        assert "exit 0: the robot followed the stream" in out
    rejected = summary["can"]["rejected"]
    assert "stale_counter" not in rejected and "duplicate_counter" not in rejected
    assert summary["can"]["streams"] >= 2


# 4. Nobody else transmits the node's identifiers; the host checks what it receives.


def test_the_bus_refuses_frames_with_the_nodes_identifiers():
    """A client sends frames with every transmit identifier of node 1 (the six JointCommand
    TPDOs, EMCY 0x6100, the SDO response and the heartbeat) while lsvd-host runs: the server
    refuses and counts them, the host sees none (exit 0)."""
    with SimProcess("--clock", "realtime", "--duration", "0") as sim:
        host = start_host(sim.port, "--duration", "3", "--quiet")
        time.sleep(0.8)
        rogue = RawClient(sim.port)
        fake = "".join(
            f"< send {cob} 8 0 0 0 0 3 0 0 30 >"
            for cob in ("181", "281", "381", "481", "1C1", "2C1", "581")
        ) + ("< send 081 8 0 61 0 0 0 0 0 0 >< send 701 1 4 >")
        for _ in range(20):
            rogue.send(fake)
            time.sleep(0.02)
        out, err = host.communicate(timeout=60)
        rogue.close()
        summary = sim.stop()
    assert host.returncode == 0, out + err
    assert "0 conflicting" in out and "deadline overrun" not in out + err
    assert summary["can"]["id_conflicts"] == 20 * 9


class InjectingProxy:
    """A TCP proxy between lsvd-host and lsvd-sim's socketcand server that, `after` seconds into
    the raw-mode stream, adds `lines` to what the host receives: frames the node never sent."""

    def __init__(self, upstream_port: int, lines: list[str], after: float) -> None:
        self.server = socket.create_server(("127.0.0.1", 0))
        self.port = self.server.getsockname()[1]
        self.upstream = upstream_port
        self.lines = lines
        self.after = after
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _pump(self, down: socket.socket) -> None:
        up = socket.create_connection(("127.0.0.1", self.upstream))
        t0 = time.monotonic()
        injected = False
        for s in (up, down):
            s.settimeout(0.01)
        while not self.stop.is_set():
            for src, dst in ((up, down), (down, up)):
                try:
                    data = src.recv(65536)
                except TimeoutError:
                    continue
                except OSError:
                    return
                if not data:
                    return
                dst.sendall(data)
            if not injected and time.monotonic() - t0 > self.after:
                down.sendall("".join(self.lines).encode())
                injected = True

    def _serve(self) -> None:
        while not self.stop.is_set():
            try:
                conn, _ = self.server.accept()
            except OSError:
                return
            threading.Thread(target=self._pump, args=(conn,), daemon=True).start()

    def close(self) -> None:
        self.stop.set()
        self.server.close()


def test_the_host_reports_frames_that_no_single_node_would_send(tmp_path):
    """Over a link the host cannot trust (a proxy adds frames with the node's identifiers):
    20 fake cycles with q = 3 rad, an EMCY 0x6100 and a heartbeat 'stopped'. The host uses none
    of them: no row with q = 3 in its CSV, no exit 5; it reports the conflicts and exits 7."""
    fake = []
    for k in range(20):
        c = (100 + k) % 256
        values = {"counter": c, "cycle": 40000 + k, "exec_time": 1, "fault": 0, "regions": 0}
        values |= {"reject": 0, "state": 1, "limited": 0} | {f"q{j}": 3.0 for j in range(1, 7)}
        values |= {name: 0.0 for name in ("fx", "fy", "fz", "tx", "ty", "tz")}  # Wrench1..2
        for name in protocol.CYCLE_PARTS:
            msg = DB.get_message_by_name(name)
            data = msg.encode({s.name: values[s.name] for s in msg.signals})
            fake.append(f"< frame {protocol.frame_id(name):03X} 1.0 {data.hex().upper()} >")
    fake.append("< frame 081 1.0 0061000000000000 >")  # EMCY 0x6100
    fake.append("< frame 701 1.0 04 >")
    with SimProcess("--clock", "realtime", "--duration", "0") as sim:
        proxy = InjectingProxy(sim.port, fake, after=1.0)
        host = start_host(
            proxy.port, "--duration", "3", "--quiet", "--log", str(tmp_path / "h.csv")
        )
        out, err = host.communicate(timeout=60)
        proxy.close()
        sim.stop()
    assert host.returncode == 7, out + err
    assert "conflicting frames" in out and "Traceback" not in err
    with open(tmp_path / "h.csv", newline="") as f:
        q1 = [float(r["q1"]) for r in csv.DictReader(f)]
    assert q1 and max(abs(x) for x in q1) < 2.0


# 5. The exit status and the summary say what happened.


def test_a_rogue_nmt_stop_makes_the_host_exit_non_zero():
    with SimProcess("--clock", "realtime", "--duration", "0") as sim:
        host = start_host(sim.port, "--duration", "3", "--quiet")
        time.sleep(1.5)
        with can.Bus(**sim.bus_kwargs()) as rogue:
            rogue.send(can.Message(arbitration_id=0, data=bytes([2, 1]), is_extended_id=False))
        out, err = host.communicate(timeout=60)
        sim.stop()
    assert host.returncode == 6, out + err
    assert "the node was not operational" in out and "targets streamed" in out


def test_a_path_away_from_the_tool_makes_the_host_exit_non_zero(tmp_path):
    """Every target 0.3 m from the tool (within the arm's reach: the host's IK finds them a
    configuration), streamed at once (--no-approach: no move to the path's start first, which
    tests/test_approach.py tests), is refused by the node as a jump: exit 6, with the
    summary."""
    T = kernel.forward("irb2000", kernel.home("irb2000"))
    R = T[:3, :3]
    w = math.sqrt(1.0 + np.trace(R)) / 2.0
    quat = [
        w,
        (R[2, 1] - R[1, 2]) / (4 * w),
        (R[0, 2] - R[2, 0]) / (4 * w),
        (R[1, 0] - R[0, 1]) / (4 * w),
    ]
    far = T[:3, 3] + np.array([0.3, 0.0, -0.1])
    rows = [(0.0, *far, *quat), (2.0, *(far + np.array([0.0, 0.0, 0.01])), *quat)]
    path = tmp_path / "far.csv"
    path.write_text("t,x,y,z,qw,qx,qy,qz\n" + "".join(",".join(map(str, r)) + "\n" for r in rows))
    with SimProcess("--clock", "realtime", "--duration", "0") as sim:
        host = start_host(
            sim.port, "--duration", "1", "--quiet", "--path", str(path), "--no-approach"
        )
        out, err = host.communicate(timeout=60)
        sim.stop()
    assert host.returncode == 6, out + err
    assert "targets rejected by the controller" in out


# 1. No peer can freeze the loop.


def _write_forever(port: int, stop: threading.Event, data: bytes, sent: list[int]) -> None:
    c = RawClient(port)
    c.sock.settimeout(0.2)
    total = 0
    offset = 0
    view = memoryview(data)
    while not stop.is_set():
        try:
            n = c.sock.send(view[offset:])
        except TimeoutError:
            continue
        except OSError:
            break
        total += n
        offset = (offset + n) % len(data)
    sent.append(total)
    c.close()


def test_peers_that_never_stop_writing_cannot_freeze_the_loop():
    """One client writes 1 MiB blocks of garbage without a pause, another valid frames as fast
    as it can (the old loop read each for as long as data came: 5 s without a cycle). The loop
    keeps its 140 Hz, no stall; the flooder is held to its frame rate; lsvd-host, running
    meanwhile, loses no cycle."""
    rng = np.random.default_rng(0)
    garbage = bytes(rng.integers(0, 256, 1 << 20, dtype=np.uint8))
    frames = ("< send 7ab 8 0 1 2 3 4 5 6 7 >" * 4096).encode()
    with SimProcess("--clock", "realtime", "--duration", "0") as sim:
        host = start_host(sim.port, "--duration", "5", "--quiet")
        time.sleep(0.5)
        stop = threading.Event()
        sent: list[int] = []
        writers = [
            threading.Thread(target=_write_forever, args=(sim.port, stop, data, sent))
            for data in (garbage, frames)
        ]
        t0 = time.monotonic()
        for w in writers:
            w.start()
        out, err = host.communicate(timeout=90)
        stop.set()
        for w in writers:
            w.join()
        elapsed = time.monotonic() - t0
        summary = sim.stop()
    assert host.returncode == 0, out + err
    assert "(0 lost, 0 incomplete" in out
    assert summary["stalls"] == 0, summary
    # measured here: 9 periods with the peers, 8 without them; this VM's hypervisor alone takes
    # up to 20 at times (docs/safety.md), so the bound is half the stall bound, not 9
    assert summary["longest_gap_periods"] <= summary["stall_periods_max"] // 2, summary
    can_s = summary["can"]
    assert can_s["throttled_polls"] > 0 and can_s["bad_lines"] > 0
    # the valid flood was held to about 10,000 frames/s (plus the host's own few hundred)
    assert can_s["socketcand_frames_in"] < 10_000 * elapsed * 1.2 + 64 + 5 * 140 * 6
    assert sum(sent) > 1 << 20  # they did write (and were slowed down: the frames above)


def test_a_stalled_loop_is_reported_and_the_run_exits_non_zero():
    """The simulator itself stopped for 1 s (140 periods, more than the default --stall-max of
    70): EMCY 0x6110 with the periods in detail, counted, exit status 5 with the summary."""
    with SimProcess("--clock", "realtime", "--duration", "0") as sim:
        with can.Bus(**sim.bus_kwargs()) as bus:
            time.sleep(0.5)
            os.kill(sim.proc.pid, signal.SIGSTOP)
            time.sleep(1.0)
            os.kill(sim.proc.pid, signal.SIGCONT)
            emcy = []
            end = time.monotonic() + 1.5
            while time.monotonic() < end:
                m = bus.recv(0.1)
                if m is not None and m.arbitration_id == 0x81:
                    emcy.append(DB.decode_message(0x81, m.data, decode_choices=False))
        summary = sim.stop()
    assert sim.returncode == 5 and summary["exit_status"] == 5
    assert summary["stalls"] >= 1 and summary["longest_gap_periods"] >= 120
    stall = [e for e in emcy if e["error_code"] == 0x6110]
    assert stall and stall[0]["detail"] >= 120


def test_the_host_resumes_from_the_robot_after_the_nodes_loop_stalled():
    """The simulator stopped for 0.8 s while lsvd-host streams (heartbeats of 1 s, so that the
    link is not lost): the node reports the stall (EMCY 0x6110), the host moves its path to where
    the robot stands instead of pulling it after the path, names the stall, and exits 6 (the
    robot stood while the stream went on). Before: 174 targets refused as jumps, 354 mm of error
    and no recovery. On the Zebra-0's slow path: on the paper's (0.3 m/s) the outcome depends on
    where the stall falls, since the robot, from rest, starts toward the stream's newest target
    before the host's move of the path reaches the node, and must then reverse (docs/safety.md)."""
    with SimProcess("--clock", "realtime", "--duration", "0", "--heartbeat-ms", "1000") as sim:
        host = start_host(
            sim.port, "--duration", "4", "--quiet", "--heartbeat-ms", "1000", "--path", "zebra"
        )
        time.sleep(1.5)
        os.kill(sim.proc.pid, signal.SIGSTOP)
        time.sleep(0.8)
        os.kill(sim.proc.pid, signal.SIGCONT)
        out, err = host.communicate(timeout=60)
        summary = sim.stop()
    assert host.returncode == 6, out + err
    assert "the node's control loop stalled (EMCY 0x6110)" in err, err
    assert "node 1 (EMCY 0x6110)" in out and "moved to the robot 1 times" in out, out
    assert summary["stalls"] == 1
    # the targets sent during the stall reach the node after it and are refused as jumps (at
    # most 0.8 s of them); after the EMCY the stream follows the robot again
    assert summary["can"]["rejected"].get("jump", 0) <= 0.8 * 140 + 10, summary["can"]
    final = float(re.search(r"final ([\d.]+) mm", out).group(1))
    assert final < 20.0, out


def test_a_tracking_error_above_the_bound_alone_is_exit_6():
    """A run that goes right in every other way, with --max-error 0.1 mm (the paper's path
    tracks within a few mm): exit 6, the bound named, the summary printed."""
    with SimProcess("--clock", "realtime", "--duration", "0") as sim:
        host = start_host(sim.port, "--duration", "1", "--quiet", "--max-error", "0.0001")
        out, err = host.communicate(timeout=60)
        sim.stop()
    assert host.returncode == 6, out + err
    assert "above --max-error 0.1 mm" in out and "(0 lost, 0 incomplete" in out, out
    assert "- targets rejected" not in out and "- cycles missing" not in out, out


def test_an_unreachable_simulator_is_exit_3_with_the_summary():
    """Nothing listens at the address: exit 3, what to do, and the summary all the same."""
    probe = socket.socket()
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()  # a port nothing listens on
    host = start_host(port, "--duration", "1", "--quiet")
    out, err = host.communicate(timeout=60)
    assert host.returncode == 3, out + err
    assert "not reachable" in err and "start it with: build/lsvd-sim" in err, err
    assert "targets streamed" in out and "exit 3" in out, out


# 6. Everything else the probe found.


def test_a_trickling_client_is_closed_and_cannot_lock_out_the_hosts():
    """Eight clients (all the slots) each send a byte every 100 ms after the handshake and never
    finish a command, four of them a begun command, four only blanks: each is closed (the line
    timeout runs once more blanks arrive than separate two commands), and a host then connects."""
    with SimProcess("--clock", "realtime", "--duration", "0", "--max-clients", "8") as sim:
        tricklers = [RawClient(sim.port) for _ in range(8)]
        start = time.monotonic()
        while time.monotonic() - start < 4.5:
            for i, t in enumerate(tricklers):
                try:
                    t.send(" " if i % 2 else ("<" if time.monotonic() - start < 0.1 else "x"))
                except OSError:
                    pass
            time.sleep(0.1)
        host = start_host(sim.port, "--duration", "1", "--quiet")
        out, err = host.communicate(timeout=60)
        summary = sim.stop()
    assert host.returncode == 0, out + err
    assert summary["can"]["line_timeouts"] == 8


def test_a_storm_of_connections_does_not_keep_a_host_out():
    """200 connections at once (the old listen backlog was 16): refused beyond --max-clients,
    and a host connects afterwards."""
    with SimProcess("--clock", "realtime", "--duration", "0") as sim:
        storm = []
        for _ in range(200):
            s = socket.socket()
            s.setblocking(False)
            s.connect_ex(("127.0.0.1", sim.port))
            storm.append(s)
        time.sleep(1.0)
        for s in storm:
            s.close()
        host = start_host(sim.port, "--duration", "1", "--quiet")
        out, err = host.communicate(timeout=60)
        summary = sim.stop()
    assert host.returncode == 0, out + err
    assert summary["can"]["clients_refused"] >= 150, summary["can"]


def test_an_endless_line_does_not_swallow_the_next_command():
    """1 MB without '>' and then an NMT start: the start is carried out (a '<' always begins a
    command)."""
    with SimProcess("--clock", "realtime", "--duration", "0") as sim:
        c = RawClient(sim.port)
        c.send("< send 123 " + "7" * 1_000_000)
        c.send("< send 000 2 1 1 >")
        # a client's bytes are read at 4 KiB a poll: the megabyte takes about a second
        states = [line for line in c.lines(3.0) if line.startswith("< frame 701")]
        c.close()
        summary = sim.stop()
    assert summary["can"]["nmt_commands"] == 1
    assert any(line.split()[4] == "05" for line in states), states


def test_a_log_on_a_full_disk_is_reported_with_the_summary():
    r = run_sim("--log", "/dev/full", "--duration", "2", "--quiet")
    assert r.code == 4
    assert r.summary["exit_status"] == 4 and "No space left" in r.summary["error"]
    assert r.summary["cycles"] == 280


def test_two_quick_sigterms_still_end_with_the_summary():
    with SimProcess("--clock", "realtime", "--duration", "0") as sim:
        time.sleep(0.3)
        sim.proc.send_signal(signal.SIGTERM)
        sim.proc.send_signal(signal.SIGTERM)
        summary = sim.stop()
    assert summary is not None and summary["exit_reason"] == "stopped"
    assert sim.returncode == 0


def test_a_quantised_reading_just_inside_a_limit_is_not_a_fault():
    """q3 at -17.01 degrees (its limit is -17) with 1000 encoder counts: the reading is -16.92,
    inside the tolerance of one count: the robot moves (it was a joint-limit fault every cycle)."""
    r = run_sim(
        "--encoder-counts",
        "1000",
        "--q0-deg",
        "0,120,-17.01,0,30,0",
        "--duration",
        "1",
        "--quiet",
    )
    assert r.code == 0
    assert "3" not in r.summary["faults"]  # no joint-limit fault
    q0 = np.radians([0, 120, -17.01, 0, 30, 0])
    assert np.abs(np.array(r.summary["final_q"]) - q0).max() > 0.01  # it moved


def test_localhost_is_a_host_name_the_server_accepts():
    r = subprocess.run(
        [str(SIM), "--can", "socketcand:localhost:0", "--duration", "0.2", "--quiet"],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert r.returncode == 0, r.stderr
    ready = json.loads(r.stderr.splitlines()[0])
    transport = ready["transports"][0]
    assert ready["ready"] and transport["host"] == "localhost" and transport["port"] > 0


@pytest.mark.parametrize("seconds", [3.0])
def test_the_simulator_runs_in_constant_memory(seconds):
    """--duration 0 --clock fast (it grew by 10 MB/s): the resident size stays flat."""
    proc = subprocess.Popen(
        [str(SIM), "--clock", "fast", "--duration", "0", "--quiet"], stdout=subprocess.DEVNULL
    )
    try:
        time.sleep(0.5)
        first = _rss_kib(proc.pid)
        time.sleep(seconds)
        last = _rss_kib(proc.pid)
    finally:
        proc.terminate()
        proc.wait(timeout=20)
    assert last - first < 512, (first, last)  # KiB, over millions of cycles


def _rss_kib(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise AssertionError("no VmRSS")


def test_both_processes_run_in_bounded_memory():
    """The short form of `make soak`: 20 s of the simulator and lsvd-host in realtime. The host
    kept every cycle in memory (44 MB to 142 MB in ten minutes, 160 KiB/s); now neither its
    resident size nor the simulator's grows after the warm-up, nor do their descriptors."""
    from soak import run_soak

    samples, result = run_soak(20.0, every=1.0)
    assert result["host_exit"] == 0, result
    assert result["host_rss_growth_kib"] < 512, samples.rss_kib["host"]
    assert result["sim_rss_growth_kib"] < 128, samples.rss_kib["sim"]
    # none more at the end than after the warm-up (the last sample may fall in the host's
    # shutdown, when it has closed its logs: fewer)
    assert result["host_fds"][1] <= result["host_fds"][0], result["host_fds"]
    assert result["sim_fds"][1] <= result["sim_fds"][0], result["sim_fds"]
    assert not [p for p in result["problems"] if "descriptors" in p], result["problems"]
