"""``lsvd.host``: the python-can host that streams Cartesian targets to the controller and
receives its joint commands, status, EMCY and heartbeat (firmware/lsvd.dbc, CANopen node 1).

    with open_bus("socketcand", "vcan0", host="127.0.0.1", port=29536) as bus:
        with Host(bus) as host:
            host.start()                          # NMT start
            q0 = host.wait_first_command().q      # where the robot is
            host.send_target(k, p, R, xdot)       # Target1..5 with counter k
            host.send_sync()                      # sync mode: one control cycle
            for cycle in host.poll(0.01): ...     # complete cycles (JointCommand1..6, Wrench1..2)
            host.sdo.upload_real32(0x2100, 3)     # SDO, answered through the same receive loop

``Host`` is a facade over parts with one job each: ``Host.link`` (``lsvd.link``: frames on and off
the bus, counted and logged), ``Host.receiver`` (``lsvd.receiver``: the reading of the bus, each
frame handed to its part), ``Host.cycles`` (``lsvd.cycles``: the cycle assembly),
``Host.heartbeat`` (``lsvd.heartbeat``: the node's state and liveness), ``Host.overrun``
(``lsvd.emcy``: a deadline overrun confirmed or not) and ``Host.sdo`` (``lsvd.sdo``), all counting
into one ``Host.counters`` (``lsvd.counters``). The bus is opened by ``lsvd.bus``.

With ``host_id`` the host is a CANopen node of its own: it sends its heartbeat (0x700 +
``host_id``, state operational, a period of a third of ``heartbeat_timeout``) from its reading
of the bus, and :meth:`Host.watch_me` writes the node's consumer heartbeat (0x1016) to watch it
for three periods: a host that dies, or whose loop stops, is a heartbeat event for the node, which
stops the motion and leaves operational (docs/safety.md, a master that dies).

Exceptions (``lsvd.errors``, rooted at ``HostError``): ``SimulatorUnreachable`` (nothing answers
at the bus address), ``HeartbeatLost`` (no heartbeat for three periods), ``DeadlineOverrun``
(EMCY 0x6100 confirmed by the node's Status: the controller aborted).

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

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import can
import numpy.typing as npt

from . import kernel, protocol
from .bus import open_bus, open_bus_from_namespace, probe
from .counters import CONFLICTS_KEPT, EMCY_KEPT, Counters
from .cycles import Cycle, CycleAssembler
from .emcy import Emcy, OverrunWatch
from .errors import (
    DeadlineOverrun,
    HeartbeatLost,
    HostError,
    SimulatorUnreachable,
    UsageError,
)
from .heartbeat import HeartbeatMonitor, HeartbeatProducer, consumer_entry
from .link import Link
from .receiver import Receiver
from .sdo import OBJECT_DOES_NOT_EXIST, SdoAbortedError, SdoClient

__all__ = [
    "CONFLICTS_KEPT",
    "EMCY_KEPT",
    "Counters",
    "Cycle",
    "DeadlineOverrun",
    "Emcy",
    "HeartbeatLost",
    "Host",
    "HostError",
    "SimulatorUnreachable",
    "UsageError",
    "open_bus",
    "open_bus_from_namespace",
    "probe",
]


class Host:
    """The CANopen master side of the link to node ``node``, on a python-can bus (which the
    caller opens and shuts down). ``heartbeat_timeout``: the silence after which the node is
    lost (three of its heartbeat periods); ``on_message``: called with every frame sent or
    received (a ``can.Logger``); ``rate_hz``: the node's cycle rate; ``host_id``: the host's own
    node id, whose heartbeat it sends every third of ``heartbeat_timeout`` (0: none)."""

    def __init__(
        self,
        bus: can.BusABC,
        node: int = 1,
        heartbeat_timeout: float = 0.3,
        on_message: Callable[[can.Message], None] | None = None,
        rate_hz: float | None = None,
        host_id: int = 0,
    ) -> None:
        if host_id == node:
            raise UsageError(f"the host's node id {host_id} is the node's: choose another")
        self.bus = bus
        self.node = node
        self.rate_hz = kernel.defaults().rate_hz if rate_hz is None else rate_hz
        self.heartbeat_timeout = heartbeat_timeout
        self.counters = Counters()
        self.link = Link(bus, node, self.counters, on_message)
        self.db = self.link.db
        self.heartbeat = HeartbeatMonitor(node, heartbeat_timeout, self.counters)
        self.overrun = OverrunWatch(node, self.counters)
        self.cycles = CycleAssembler(self.counters, self.rate_hz)
        self._held: list[Cycle] = []  # cycles completed while an SDO transfer waited
        # the node's SDO server, through this loop: requests by the link, answers by poll; an
        # answer may take as long as the silence the heartbeat check allows, 1 s at least
        self.sdo = SdoClient(
            bus,
            node,
            timeout=max(1.0, heartbeat_timeout),
            send=self.link.send,
            receive=self._sdo_receive,
        )
        self.receiver = Receiver(
            self.link, self.sdo, self.heartbeat, self.overrun, self.cycles, self.counters
        )
        self.producer = (
            HeartbeatProducer(host_id, heartbeat_timeout / 3, self.link.send) if host_id else None
        )

    def __enter__(self) -> Host:
        return self

    @contextmanager
    def errors_named(self) -> Iterator[None]:
        """A HostError raised inside is marked as this node's (``HostError.node``), so that a
        run of several nodes on one bus knows whose it is."""
        try:
            yield
        except HostError as exc:
            if exc.node is None:
                exc.node = self.node
            raise

    def __exit__(self, *exc: object) -> None:
        self.cycles.clear()

    @property
    def on_message(self) -> Callable[[can.Message], None] | None:
        return self.link.on_message

    @property
    def heartbeat_state(self) -> int | None:
        """The state the node's last heartbeat said (None before the first)."""
        return self.heartbeat.state

    @property
    def last_heartbeat(self) -> float | None:
        """When the node's last heartbeat arrived (time.monotonic())."""
        return self.heartbeat.last

    @property
    def link_error(self) -> Exception | None:
        """The bus's last failure, sending or receiving (the heartbeat decides what it means)."""
        return self.link.error

    # sending
    def nmt(self, command: int) -> None:
        # the bus's clock: SocketCAN's and socketcand's are wall time
        self.heartbeat.commanded(command, time.time())
        self.link.send_message("NMT", {"command": command, "node": self.node})

    def start(self) -> None:
        self.nmt(protocol.NMT_START)

    def watch_me(self, host_id: int | None = None) -> int | None:
        """Make the node watch this host's heartbeat: an entry of its consumer heartbeat (0x1016)
        for the host's id and three of its periods, the one that names the host already, else
        the first unused, else the first. Returns the sub-index written, or None without a host
        id or on a node without 0x1016 (abort 0x06020000). Raises SdoError otherwise. ``host_id``:
        the id whose heartbeat to watch (another Host of this run may produce it); by default
        this host's own."""
        watched = (
            host_id if host_id is not None else (self.producer.node_id if self.producer else 0)
        )
        if not watched:
            return None
        entry = consumer_entry(watched, 1e3 * self.heartbeat_timeout)
        try:
            count = self.sdo.upload_u8(0x1016, 0)
            entries = [self.sdo.upload_u32(0x1016, k) for k in range(1, count + 1)]
        except SdoAbortedError as exc:
            if exc.code != OBJECT_DOES_NOT_EXIST:
                raise
            return None
        ours = [k for k, e in enumerate(entries, 1) if e >> 16 & 0xFF == watched]
        unused = [k for k, e in enumerate(entries, 1) if e >> 16 & 0xFF == 0 or e & 0xFFFF == 0]
        sub = (ours or unused or [1])[0]
        self.sdo.download(0x1016, sub, entry.to_bytes(4, "little"))
        return sub

    def send_sync(self) -> None:
        self.link.send_message("SYNC")

    def send_target(
        self,
        counter: int,
        position: npt.ArrayLike,
        rotation: npt.ArrayLike,
        velocity: npt.ArrayLike,
    ) -> None:
        for name, signals in protocol.target_messages(counter, position, rotation, velocity):
            self.link.send_message(name, signals)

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
        """poll() without the held cycles: what arrives within `timeout` (the host's heartbeat
        sent whenever it is due meanwhile), then the checks."""
        end = time.monotonic() + timeout
        while True:
            wait = max(0.0, end - time.monotonic())
            if self.producer is not None:
                self.producer.beat()
                wait = min(wait, self.producer.due_in())
            done = self.receiver.read(wait)
            if done or self.sdo.has_response or time.monotonic() >= end:
                break
        if self.producer is not None:
            self.producer.beat()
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
            if not self.receiver.backlog or time.monotonic() > end:
                return done

    def check_heartbeat(self) -> None:
        """A pending deadline overrun the Status did not settle, then the node's liveness:
        raises DeadlineOverrun or HeartbeatLost."""
        self.overrun.check(self.heartbeat.state)
        self.heartbeat.check(
            self.receiver.backlog,
            self.receiver.read_stamp,
            self.cycles.last_cycle_at,
            self.cycles.last_cycle_read,
            self.link.error,
        )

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
