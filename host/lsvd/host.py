"""``lsvd.host``: the python-can host that streams Cartesian targets to the controller and
receives its joint commands, status, EMCY and heartbeat (firmware/lsvd.dbc, CANopen node 1).

    with open_bus("socketcand", "vcan0", host="127.0.0.1", port=29536) as bus:
        with Host(bus) as host:
            host.start()                          # NMT start
            q0 = host.wait_first_command().q      # where the robot is
            host.send_target(k, p, R, xdot)       # Target1..4 with counter k
            host.send_sync()                      # sync mode: one control cycle
            for cycle in host.poll(0.01): ...     # complete cycles (JointCommand1..3 + Status)
            host.sdo.upload_real32(0x2100, 3)     # SDO, answered through the same receive loop

Exceptions: ``SimulatorUnreachable`` (nothing answers at the bus address), ``HeartbeatLost`` (no
heartbeat for three periods), ``DeadlineOverrun`` (EMCY 0x6100 confirmed by the node's Status:
the controller aborted).

The host does not believe everything on the bus. On a CAN bus two transmitters of one identifier
are an error, so frames that cannot come from one well-behaved node are counted as conflicts
(``Counters.conflicts``) and not used: a part of a cycle that arrives twice for one counter, a
cycle whose number does not advance, a heartbeat between two regular ones with no NMT command
to explain it, an EMCY 0x6100 that the node's own Status does not confirm.

SDO (``lsvd.sdo``) shares the bus and this receive loop: ``Host.sdo`` sends its requests through the
host (counted and logged as its other frames) and waits for its answers in the host's own reading of
the bus (that of :meth:`Host.poll`), which hands it the frames of 0x580 + node id. The node's SDO
answers and other masters' requests to the node are SDO traffic, counted as such
(``Counters.sdo_frames``), never as frames not for the host or as conflicts; cycles completed while
a transfer waits are kept for the next ``poll``. The node answers every master's SDO on 0x580 + node
id, so the host also sees when the node acknowledges another master's write to its settings
(``Counters.settings_writes``).
"""

from __future__ import annotations

import argparse
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import can
import can.cli
import numpy as np
import numpy.typing as npt

from . import protocol
from .sdo import SdoClient
from .settings import WRITABLE_OBJECTS


class HostError(Exception):
    """Base of the host's expected errors; ``exit_code`` is what lsvd-host exits with."""

    exit_code = 1


class UsageError(HostError):
    exit_code = 2


class SimulatorUnreachable(HostError):
    exit_code = 3


class HeartbeatLost(HostError):
    exit_code = 4


class DeadlineOverrun(HostError):
    exit_code = 5


EMCY_KEPT = 32  # EMCY frames kept in full; beyond, only counted by code
CONFLICTS_KEPT = 16


@dataclass
class Cycle:
    """One control cycle as received: the joint command and the status of one counter."""

    counter: int
    cycle: int
    q: npt.NDArray[np.float64]
    exec_us: float
    fault: int
    regions: int
    state: int
    limited: int
    received: float  # host time.monotonic()
    reject: int = 0  # the controller's last rejected frame, by reason (protocol.REJECT_REASONS)


@dataclass
class Emcy:
    code: int
    register: int
    fault: int
    cycle: int
    detail: int
    received: float

    @property
    def text(self) -> str:
        return protocol.EMCY_CODES.get(self.code, f"0x{self.code:04X}")


@dataclass
class Counters:
    """What the host saw, in bounded memory (the first EMCY_KEPT EMCY frames and
    CONFLICTS_KEPT conflict descriptions are kept; the rest are counted)."""

    frames_sent: int = 0
    frames_received: int = 0
    cycles: int = 0
    lost_cycles: int = 0  # gaps in the controller's cycle counter
    incomplete: int = 0  # a cycle whose frames did not all arrive
    unknown_frames: int = 0
    emcy: list[Emcy] = field(default_factory=list)
    emcy_by_code: dict[int, int] = field(default_factory=dict)
    conflicts: int = 0
    conflict_texts: list[str] = field(default_factory=list)
    not_operational: int = 0  # heartbeats or Status frames saying the node is not operational
    rejects: dict[int, int] = field(default_factory=dict)  # Status.reject reasons seen
    sdo_frames: int = 0  # the node's SDO answers (to any master) and other masters' requests
    sdo_requests_other: int = 0  # SDO requests to the node from another master
    settings_writes: int = 0  # SDO writes to the settings the node acknowledged (another master)
    settings_write_texts: list[str] = field(default_factory=list)  # the first CONFLICTS_KEPT

    def add_emcy(self, emcy: Emcy) -> None:
        self.emcy_by_code[emcy.code] = self.emcy_by_code.get(emcy.code, 0) + 1
        if len(self.emcy) < EMCY_KEPT:
            self.emcy.append(emcy)

    def add_conflict(self, text: str) -> None:
        self.conflicts += 1
        if len(self.conflict_texts) < CONFLICTS_KEPT:
            self.conflict_texts.append(text)


def probe(host: str, port: int, timeout: float = 3.0) -> None:
    """Fail fast when nothing listens at host:port (python-can itself retries for 10 s)."""
    try:
        with socket.create_connection((host, int(port)), timeout=timeout):
            pass
    except OSError as exc:
        raise SimulatorUnreachable(
            f"the simulator is not reachable at {host}:{port} ({exc.strerror or exc}); start it "
            f"with: build/lsvd-sim --can socketcand:{host}:{port} --clock realtime --duration 0"
        ) from exc


def open_bus(interface: str | None = None, channel: str | None = None, **kwargs: Any) -> can.BusABC:
    """``can.Bus(interface=..., channel=..., **kwargs)`` by python-can's conventions (with neither,
    the CAN_INTERFACE / CAN_CHANNEL / CAN_CONFIG variables and ~/.canrc decide); a socketcand
    address is probed first so that an absent simulator is reported within seconds. Raises
    :class:`SimulatorUnreachable` (exit status 3) when the bus cannot be opened."""
    given = {"interface": interface, "channel": channel, **kwargs}
    config = {k: v for k, v in given.items() if v is not None}
    if "port" in config:
        config["port"] = _port(config["port"])
    return _opened(config, lambda extra: can.Bus(**config, **extra))


def open_bus_from_namespace(args: argparse.Namespace) -> can.BusABC:
    """The bus of the options ``can.cli.add_bus_arguments`` added to a parser, opened by
    ``can.cli.create_bus_from_namespace`` (python-can's own tools do the same), with the checks
    of :func:`open_bus`."""
    config = {k: getattr(args, k) for k in ("interface", "channel", "bitrate", "fd") if k in args}
    kwargs = getattr(args, "bus_kwargs", None)
    if isinstance(kwargs, dict) and "port" in kwargs:
        kwargs["port"] = _port(kwargs["port"])  # python-can passes it on as given
    config.update(kwargs or {})

    def create(extra: dict[str, Any]) -> can.BusABC:
        try:
            return can.cli.create_bus_from_namespace(args, **extra)
        except argparse.ArgumentError as exc:  # python-can wraps what the interface raised
            raise exc.__cause__ or exc from None

    return _opened(config, create)


def _port(value: Any) -> int:
    """A TCP port 1..65535 from the bus configuration; :class:`UsageError` (exit 2) otherwise."""
    try:
        port = int(str(value), 10)
    except ValueError:
        raise UsageError(f"the socketcand port must be a whole number, got {value!r}") from None
    if not 1 <= port <= 65535:
        raise UsageError(f"the socketcand port must be 1..65535, got {port}")
    return port


def _opened(given: dict[str, Any], create: Callable[[dict[str, Any]], can.BusABC]) -> can.BusABC:
    """create(extra): the bus, with `extra` keyword arguments added to what was given."""
    try:
        config = can.util.load_config(config=given)
    except ValueError as exc:  # python-can's own checks of the configuration
        raise UsageError(f"bad bus configuration: {exc}") from None
    extra: dict[str, Any] = {}
    if config.get("interface") == "socketcand":
        port = _port(config.get("port", 29536))
        if "port" in config and "port" not in given:
            extra["port"] = port  # from a config file or the environment, as a string
        probe(str(config.get("host", "127.0.0.1")), port)
        if not config.get("channel"):
            extra["channel"] = config["channel"] = "vcan0"  # socketcand's usual bus name
    # python-can's socketcand handshake waits on recv() without a timeout: bound it
    previous = socket.getdefaulttimeout()
    socket.setdefaulttimeout(5.0)
    try:
        return create(extra)
    except TimeoutError as exc:
        raise SimulatorUnreachable(
            f"the CAN bus {config} accepted the connection but did not complete the socketcand "
            "handshake within 5 s: is it a socketcand server?"
        ) from exc
    except (can.CanError, OSError, ValueError, TypeError) as exc:
        raise SimulatorUnreachable(f"cannot open the CAN bus {config}: {exc}") from exc
    finally:
        socket.setdefaulttimeout(previous)


class Host:
    """The CANopen master side of the link, on a python-can bus."""

    def __init__(
        self,
        bus: can.BusABC,
        node: int = 1,
        heartbeat_timeout: float = 0.3,
        on_message: Callable[[can.Message], None] | None = None,
        rate_hz: float = 140.0,
    ) -> None:
        self.bus = bus
        self.rate_hz = rate_hz
        self.node = node
        self.db = protocol.database(node)
        self.heartbeat_timeout = heartbeat_timeout
        self.on_message = on_message
        self.counters = Counters()
        self.heartbeat_state: int | None = None
        self.last_heartbeat: float | None = None
        self._ids = {protocol.frame_id(name, node): name for name in protocol.MESSAGES}
        self._partial: dict[int, dict[str, Any]] = {}
        # when each partial cycle's first part was read, and its bus time
        self._partial_at: dict[int, tuple[float, float]] = {}
        self._last_cycle: int | None = None
        self._last_cycle_at = 0.0
        self._last_cycle_read: float | None = None  # time.monotonic() of the last complete cycle
        self._heartbeat_stamp: float | None = None
        self._heartbeat_state: int | None = None
        self._read_stamp = 0.0  # bus timestamp of the last frame read
        self._backlog = False  # the last poll stopped with frames possibly still waiting
        self._nmt_stamp = -1e300  # bus time of the last NMT command, ours or another master's
        self._nmt_answer: int | None = None  # the state a pending NMT command asks the node for
        self._operational_seen = False
        self._stopped_heartbeats = 0
        self._overrun: Emcy | None = None  # an EMCY 0x6100 waiting for the node's Status
        self.link_error: Exception | None = None
        self._held: list[Cycle] = []  # cycles completed while an SDO transfer waited
        # the node's SDO server, through this loop: requests by _send_frame, answers by poll;
        # an answer may take as long as the silence the heartbeat check allows, 1 s at least
        self.sdo = SdoClient(
            bus,
            node,
            timeout=max(1.0, heartbeat_timeout),
            send=self._send_frame,
            receive=self._sdo_receive,
        )

    def __enter__(self) -> Host:
        return self

    def __exit__(self, *exc: object) -> None:
        self._partial.clear()
        self._partial_at.clear()

    # sending
    def _send(self, name: str, signals: dict[str, float] | None = None) -> None:
        msg = self.db.get_message_by_name(name)
        data = msg.encode(signals or {}, scaling=True, strict=True) if msg.signals else b""
        frame = can.Message(
            arbitration_id=protocol.frame_id(name, self.node),
            data=data,
            is_extended_id=False,
            timestamp=time.time(),
            is_rx=False,
        )
        self._send_frame(frame)

    def _send_frame(self, frame: can.Message) -> None:
        """Put a frame on the bus, counted and logged; a failure is kept in ``link_error``."""
        try:
            self.bus.send(frame)
        except (can.CanError, OSError) as exc:
            # a dead link is detected by the missing heartbeat (docs/can.md), not by this exception
            self.link_error = exc
            return
        self.counters.frames_sent += 1
        if self.on_message is not None:
            self.on_message(frame)

    def nmt(self, command: int) -> None:
        self._nmt_stamp = time.time()  # the bus's clock: SocketCAN's and socketcand's are wall time
        self._nmt_answer = protocol.NMT_ANSWER.get(command)
        self._send("NMT", {"command": command, "node": self.node})

    def start(self) -> None:
        self.nmt(protocol.NMT_START)

    def send_sync(self) -> None:
        self._send("SYNC")

    def send_target(
        self,
        counter: int,
        position: npt.ArrayLike,
        rotation: npt.ArrayLike,
        velocity: npt.ArrayLike,
    ) -> None:
        for name, signals in protocol.target_messages(counter, position, rotation, velocity):
            self._send(name, signals)

    # receiving
    def poll(self, timeout: float = 0.0) -> list[Cycle]:
        """Read what has arrived (waiting up to ``timeout`` for the first cycle, or for the
        answer an SDO transfer waits for); return the cycles completed, those completed during
        SDO transfers first (then without waiting). Raises DeadlineOverrun on EMCY 0x6100,
        HeartbeatLost on silence."""
        done, self._held = self._held, []
        done.extend(self._read(0.0 if done else timeout))
        return done

    def _read(self, timeout: float) -> list[Cycle]:
        """poll() without the held cycles: what arrives within `timeout`."""
        done: list[Cycle] = []
        start = time.monotonic()
        deadline = start + timeout
        drain_until = deadline + 0.005  # a peer that never stops sending cannot hold us here
        self._backlog = False
        while True:
            now = time.monotonic()
            if now > drain_until:
                self._backlog = True  # more may be waiting: judge liveness in bus time
                break
            remaining = max(0.0, deadline - now)
            try:
                msg = self.bus.recv(remaining if not done and not self.sdo.has_response else 0.0)
            except (can.CanError, OSError) as exc:
                self.link_error = exc
                time.sleep(remaining)  # nothing to read from a dead link; the heartbeat decides
                msg = None
            if msg is None:
                break
            self._read_stamp = msg.timestamp
            cycle = self._handle(msg)
            if cycle is not None:
                done.append(cycle)
        self.check_heartbeat()
        return done

    def _sdo_receive(self, timeout: float) -> None:
        """The SDO client's wait for its answer: this loop reads the bus for up to `timeout`
        and hands it the SDO frames; the cycles completed meanwhile wait for the next poll."""
        self._held.extend(self._read(timeout))

    def drain(self, seconds: float) -> list[Cycle]:
        """poll() until nothing more is waiting (a backlog read after this process was stopped),
        for at most `seconds`."""
        done: list[Cycle] = []
        end = time.monotonic() + seconds
        while True:
            done.extend(self.poll(0.0))
            if not self._backlog or time.monotonic() > end:
                return done

    def check_heartbeat(self) -> None:
        if self._overrun is not None and time.monotonic() - self._overrun.received > 0.5:
            # no Status of that cycle: the node's heartbeat decides
            self._settle_overrun(
                self.heartbeat_state == protocol.NMT_STATE_STOPPED,
                f"its heartbeat says {self.heartbeat_state}",
            )
        if self.last_heartbeat is None:
            return
        if self._backlog and self._heartbeat_stamp is not None:
            # frames are still waiting (this process fell behind, or was stopped): what counts is
            # whether the node went silent on the bus, by the bus's own timestamps
            silent = self._read_stamp - self._heartbeat_stamp
            since_cycle = self._read_stamp - self._last_cycle_at
        else:
            silent = time.monotonic() - self.last_heartbeat
            read = self._last_cycle_read
            since_cycle = time.monotonic() - read if read is not None else float("inf")
        if silent > self.heartbeat_timeout:
            link = f"; the link reports: {self.link_error}" if self.link_error else ""
            # the node's cycles still arrive: the link and the node live, its heartbeat alone
            # is missing (0x1017 changed, or its heartbeats dropped on the way)
            what = " while its cycles still arrive" if since_cycle < self.heartbeat_timeout else ""
            raise HeartbeatLost(
                f"heartbeat lost{what}: none from node {self.node} for {silent * 1e3:.0f} ms "
                f"(3 periods = {self.heartbeat_timeout * 1e3:.0f} ms){link}"
            )

    def _settle_overrun(self, confirmed: bool, node_says: str) -> None:
        """The pending EMCY 0x6100: raised when the node confirms it, else a conflict."""
        emcy, self._overrun = self._overrun, None
        assert emcy is not None
        if confirmed:
            raise DeadlineOverrun(
                f"EMCY 0x6100 deadline overrun at controller cycle {emcy.cycle}: the call took "
                f"{emcy.detail} us; the controller aborted and the robot is stopped"
            )
        self.counters.add_conflict(
            f"EMCY 0x6100 for cycle {emcy.cycle}, but {node_says}: another transmitter of "
            f"0x{0x80 + self.node:03X}?"
        )

    def _handle(self, msg: can.Message) -> Cycle | None:
        now = time.monotonic()
        if self.on_message is not None:
            self.on_message(msg)
        if msg.is_error_frame or msg.is_extended_id:
            return None
        self.counters.frames_received += 1
        if msg.arbitration_id in (self.sdo.response_id, self.sdo.request_id):
            self._sdo_frame(msg)
            return None
        name = self._ids.get(msg.arbitration_id)
        if name == "NMT":  # another master's command: the node answers with a heartbeat
            self._other_nmt(msg)
        if name not in (
            "JointCommand1",
            "JointCommand2",
            "JointCommand3",
            "Status",
            "EMCY",
            "Heartbeat",
        ):
            self.counters.unknown_frames += 1
            return None
        try:
            sig = self.db.decode_message(msg.arbitration_id, msg.data, decode_choices=False)
        except Exception:  # malformed: counted, never fatal
            self.counters.unknown_frames += 1
            return None
        if name == "Heartbeat":
            return self._heartbeat(int(sig["state"]), now, msg.timestamp)
        if name == "EMCY":
            emcy = Emcy(
                int(sig["error_code"]),
                int(sig["error_register"]),
                int(sig["fault"]),
                int(sig["cycle"]),
                int(sig["detail"]),
                now,
            )
            self.counters.add_emcy(emcy)
            if emcy.code == protocol.EMCY_DEADLINE:
                self._overrun = emcy  # confirmed by the Status of that cycle, or the heartbeat
            return None
        return self._cycle_part(name, sig, now, msg.timestamp)

    def _sdo_frame(self, msg: can.Message) -> None:
        """The node's SDO service: its answers go to the SDO client (which takes those that fit
        its transfer); a request on 0x600 + node id is another master's (a bus does not return a
        client's own frames to it). An initiate download answer (0x60) for a settings object is
        the node acknowledging another master's write to its settings: this host never writes."""
        self.counters.sdo_frames += 1
        if msg.arbitration_id == self.sdo.request_id:
            self.counters.sdo_requests_other += 1
            return
        self.sdo.feed(msg)
        data = bytes(msg.data)
        if (
            len(data) == 8
            and data[0] == 0x60
            and int.from_bytes(data[1:3], "little") in WRITABLE_OBJECTS
        ):
            c = self.counters
            c.settings_writes += 1
            if len(c.settings_write_texts) < CONFLICTS_KEPT:
                c.settings_write_texts.append(f"0x{data[2]:02X}{data[1]:02X}:{data[3]}")

    def _other_nmt(self, msg: can.Message) -> None:
        """Another master's NMT command: to this node (or to all), the node will answer it."""
        try:
            sig = self.db.decode_message(msg.arbitration_id, msg.data, decode_choices=False)
        except Exception:  # malformed: counted by the handler, never fatal
            return
        if int(sig["node"]) in (0, self.node):
            self._nmt_stamp = msg.timestamp
            self._nmt_answer = protocol.NMT_ANSWER.get(int(sig["command"]))

    def _heartbeat(self, state: int, now: float, stamp: float) -> None:
        """`now`: when it arrived (liveness); `stamp`: when the bus carried it (the order of
        events, even when this process was stopped and reads a backlog)."""
        period = self.heartbeat_timeout / 3
        # the node's answer to an NMT command not yet answered, the state it asked for: however
        # late it comes (a node slowed by its machine answers late), never before the command
        answer = state == self._nmt_answer and stamp >= self._nmt_stamp
        if (
            self._heartbeat_stamp is not None
            and stamp - self._heartbeat_stamp < period / 2
            and state != self._heartbeat_state
            and not answer
        ):
            # one node sends one heartbeat a period (and one at once after an NMT command); an
            # early one that says the same is jitter (a node delayed and catching up), one that
            # says another state with no command to explain it is another transmitter
            self.counters.add_conflict(
                f"heartbeat {state} {1e3 * (stamp - self._heartbeat_stamp):.1f} ms after the "
                f"previous one, with no NMT command: another transmitter of "
                f"0x{0x700 + self.node:03X}?"
            )
            return
        if answer:
            self._nmt_answer = None
        self._heartbeat_stamp = stamp
        self._heartbeat_state = state
        if state == protocol.NMT_STATE_OPERATIONAL:
            self._operational_seen = True
            self._stopped_heartbeats = 0
        elif self._operational_seen:
            # a real stop lasts: counted from the second heartbeat that says so
            self._stopped_heartbeats += 1
            if self._stopped_heartbeats >= 2:
                self.counters.not_operational += 1
        self.heartbeat_state = state
        self.last_heartbeat = now

    def _cycle_part(self, name: str, sig: dict[str, Any], now: float, stamp: float) -> Cycle | None:
        counter = int(sig["counter"])
        # Parts of a cycle that never completed: more than half the counter's wrap (1.8 s at
        # 140 Hz) older than this part by the bus's clock. A backlog read after this process was
        # stopped is read all at once, and a stall between two parts of one cycle delays their
        # reading only: the bus's clock tells a cycle's parts from those of the cycle 256 later
        # with the same counter, the time of reading where the interface stamps nothing (0).
        wrap_half = 128.0 / self.rate_hz

        def stale(first: tuple[float, float]) -> bool:
            read, sent = first
            if sent != 0.0 and stamp != 0.0:
                return abs(stamp - sent) > wrap_half
            return now - read > wrap_half

        for old in [c for c, first in self._partial_at.items() if stale(first)]:
            self._partial.pop(old, None)
            self._partial_at.pop(old, None)
            self.counters.incomplete += 1
        part = self._partial.setdefault(counter, {})
        self._partial_at.setdefault(counter, (now, stamp))
        if name in part:
            # one node sends each part once per counter: a second copy is another transmitter
            self.counters.add_conflict(
                f"{name} twice for counter {counter}"
                + ("" if part[name] == sig else " with different values")
            )
            self._partial.pop(counter, None)
            self._partial_at.pop(counter, None)
            return None
        part[name] = sig
        if len(part) < 4:
            return None
        del self._partial[counter]
        self._partial_at.pop(counter, None)
        st = part["Status"]
        cyc = int(st["cycle"])
        if self._last_cycle is not None:
            gap = (cyc - self._last_cycle) % 65536
            # the node's cycles advance with time: at most a few more than the rate allows
            most = 3 + 2 * (stamp - self._last_cycle_at) * self.rate_hz
            if gap == 0 or gap > most:
                self.counters.add_conflict(
                    f"cycle {cyc} after cycle {self._last_cycle} "
                    f"{1e3 * (stamp - self._last_cycle_at):.0f} ms earlier: not the node's counter"
                )
                return None
            self.counters.lost_cycles += gap - 1
        self._last_cycle = cyc
        self._last_cycle_at = stamp
        self._last_cycle_read = now
        q = np.array(
            [
                part["JointCommand1"]["q1"],
                part["JointCommand1"]["q2"],
                part["JointCommand2"]["q3"],
                part["JointCommand2"]["q4"],
                part["JointCommand3"]["q5"],
                part["JointCommand3"]["q6"],
            ]
        )
        self.counters.cycles += 1
        cycle = Cycle(
            counter,
            cyc,
            q,
            float(st["exec_time"]),
            int(st["fault"]),
            int(st["regions"]),
            int(st["state"]),
            int(st["limited"]),
            now,
            int(st.get("reject", 0)),
        )
        if cycle.reject:
            self.counters.rejects[cycle.reject] = self.counters.rejects.get(cycle.reject, 0) + 1
        if self._overrun is not None and (cyc - self._overrun.cycle) % 65536 < 32768:
            self._settle_overrun(
                cycle.state == protocol.STATE_ABORTED,
                f"the node reports cycle {cyc} "
                f"{protocol.STATUS_STATES.get(cycle.state, cycle.state)}",
            )
        return cycle

    def wait_first_command(self, timeout: float = 3.0) -> Cycle:
        """The first complete cycle (the robot's position), or SimulatorUnreachable."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            cycles = self.poll(0.05)
            if cycles:
                return cycles[-1]
        raise SimulatorUnreachable(
            f"no joint command from node {self.node} within {timeout:g} s: is the simulator "
            "running with --can, and is the node id right?"
        )
