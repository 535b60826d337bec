"""``lsvd.heartbeat``: the node's heartbeat, watched: its state, its liveness, and heartbeats
that cannot be the node's; and the host's own heartbeat, which the node watches.

One node sends one heartbeat a period, and one at once after an NMT command. A heartbeat less
than half a period after the previous one that says another state, with no NMT command to
explain it, is another transmitter's (a conflict, not used). The explanation is a command to this
node (or to all), ours or another master's, sent before it and not yet answered, asking for the
state it says, however late the answer comes; or the node's own EMCY 0x8130 of a heartbeat event
(fault 0: it lost a master's heartbeat), sent before it, after which the node leaves operational
by its error behaviour (0x1029: pre-operational or stopped) with a heartbeat at once.

The host is a CANopen node too, with a node id of its own (``lsvd-host run --host-id``, 127 by
default): :class:`HeartbeatProducer` sends its heartbeat (0x700 + its id, state operational)
from the host's own reading loop, so that it stops when that loop stops, and :func:`consumer_entry`
is the entry of the node's consumer heartbeat (0x1016) that watches it: three of its periods, as
the host gives the node's."""

from __future__ import annotations

import time
from collections.abc import Callable

import can

from . import protocol
from .counters import Counters
from .errors import HeartbeatLost


class HeartbeatMonitor:
    """Node ``node``'s heartbeat; lost after ``timeout`` s (three periods) without one.

    ``state`` is the last state it said (None before the first), ``last`` when that heartbeat
    arrived (time.monotonic()). Conflicts and stops are counted in ``counters``."""

    def __init__(self, node: int, timeout: float, counters: Counters) -> None:
        self.node = node
        self.timeout = timeout
        self.counters = counters
        self.state: int | None = None
        self.last: float | None = None
        self.stamp: float | None = None  # bus time of the last heartbeat
        self.nmt_stamp = -1e300  # bus time of the last NMT command, ours or another master's
        self.nmt_answer: int | None = None  # the state a pending NMT command asks the node for
        self.event_stamp: float | None = None  # bus time of the node's heartbeat event (EMCY)
        self._operational_seen = False
        self._stopped_heartbeats = 0

    def commanded(self, command: int, stamp: float) -> None:
        """An NMT command to the node, ours or another master's, carried at bus time ``stamp``:
        the node answers it with a heartbeat at once."""
        self.nmt_stamp = stamp
        self.nmt_answer = protocol.NMT_ANSWER.get(command)

    def heartbeat_event(self, stamp: float) -> None:
        """The node's EMCY 0x8130 of a heartbeat event, carried at bus time ``stamp``: it may
        leave operational at once, for pre-operational or stopped (0x1029)."""
        self.event_stamp = stamp

    def receive(self, state: int, now: float, stamp: float) -> None:
        """A heartbeat saying ``state``. `now`: when it arrived (liveness); `stamp`: when the bus
        carried it (the order of events, even when this process was stopped and reads a
        backlog)."""
        period = self.timeout / 3
        # the node's answer to an NMT command not yet answered, the state it asked for: however
        # late it comes (a node slowed by its machine answers late), never before the command
        answer = state == self.nmt_answer and stamp >= self.nmt_stamp
        left = (
            self.event_stamp is not None
            and stamp >= self.event_stamp
            and state in (protocol.NMT_STATE_PREOPERATIONAL, protocol.NMT_STATE_STOPPED)
        )
        if (
            self.stamp is not None
            and stamp - self.stamp < period / 2
            and state != self.state
            and not answer
            and not left
        ):
            # one node sends one heartbeat a period (and one at once after an NMT command); an
            # early one that says the same is jitter (a node delayed and catching up), one that
            # says another state with no command to explain it is another transmitter
            self.counters.add_conflict(
                f"heartbeat {state} {1e3 * (stamp - self.stamp):.1f} ms after the "
                f"previous one, with no NMT command: another transmitter of "
                f"0x{0x700 + self.node:03X}?"
            )
            return
        if answer:
            self.nmt_answer = None
        if left:
            self.event_stamp = None
        self.stamp = stamp
        self._count_stops(state)
        self.state = state
        self.last = now

    def _count_stops(self, state: int) -> None:
        """A node that was operational and says otherwise: a real stop lasts, so it is counted
        from the second heartbeat that says so."""
        if state == protocol.NMT_STATE_OPERATIONAL:
            self._operational_seen = True
            self._stopped_heartbeats = 0
        elif self._operational_seen:
            self._stopped_heartbeats += 1
            if self._stopped_heartbeats >= 2:
                self.counters.not_operational += 1

    def check(
        self,
        backlog: bool,
        read_stamp: float,
        cycle_at: float,
        cycle_read: float | None,
        link_error: Exception | None = None,
    ) -> None:
        """Raise :class:`HeartbeatLost` when the node has been silent for longer than the
        timeout. ``backlog``: frames are still waiting to be read, so silence is judged by the
        bus's timestamps (``read_stamp``, that of the last frame read); ``cycle_at`` and
        ``cycle_read``: the bus time and the reading time of the node's last complete cycle,
        which tell a missing heartbeat from a dead link; ``link_error``: what the link last
        reported, named in the error."""
        if self.last is None:
            return
        if backlog and self.stamp is not None:
            # frames are still waiting (this process fell behind, or was stopped): what counts is
            # whether the node went silent on the bus, by the bus's own timestamps
            silent = read_stamp - self.stamp
            since_cycle = read_stamp - cycle_at
        else:
            silent = time.monotonic() - self.last
            since_cycle = time.monotonic() - cycle_read if cycle_read is not None else float("inf")
        if silent > self.timeout:
            link = f"; the link reports: {link_error}" if link_error else ""
            # the node's cycles still arrive: the link and the node live, its heartbeat alone
            # is missing (0x1017 changed, or its heartbeats dropped on the way)
            what = " while its cycles still arrive" if since_cycle < self.timeout else ""
            raise HeartbeatLost(
                f"heartbeat lost{what}: none from node {self.node} for {silent * 1e3:.0f} ms "
                f"(3 periods = {self.timeout * 1e3:.0f} ms){link}"
            )


def consumer_entry(producer: int, time_ms: float) -> int:
    """A consumer heartbeat entry (0x1016, CiA 301): bits 16-23 the producer's node id, bits 0-15
    its time in ms (rounded up, 1..65535)."""
    if not 1 <= producer <= 127:
        raise ValueError(f"a CANopen node id is 1..127, got {producer}")
    ms = min(65535, max(1, int(-(-time_ms // 1))))
    return producer << 16 | ms


class HeartbeatProducer:
    """The host's heartbeat: node id ``node_id``'s (0x700 + it), state operational, one every
    ``period`` s through ``send``, the first at once. :meth:`beat` sends it when it is due; the
    host calls it from its reading of the bus, so a host whose loop stops (killed, hung) falls
    silent and the node's consumer heartbeat sees it. A host late by more than a period sends
    one, not the missed ones."""

    def __init__(self, node_id: int, period: float, send: Callable[[can.Message], None]) -> None:
        consumer_entry(node_id, 1.0)  # the id's range
        self.node_id = node_id
        self.period = period
        self.send = send
        self.next = time.monotonic()
        self.sent = 0

    def due_in(self) -> float:
        """Seconds until the next heartbeat is due (0 when it is)."""
        return max(0.0, self.next - time.monotonic())

    def beat(self) -> None:
        now = time.monotonic()
        if now < self.next:
            return
        self.send(
            can.Message(
                arbitration_id=0x700 + self.node_id,
                data=[protocol.NMT_STATE_OPERATIONAL],
                is_extended_id=False,
                timestamp=time.time(),
                is_rx=False,
            )
        )
        self.sent += 1
        # on the period's grid, or a period from now once late by more than one
        self.next = self.next + self.period if self.next + self.period > now else now + self.period
