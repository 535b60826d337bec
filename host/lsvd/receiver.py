"""``lsvd.receiver``: the host's reading of the bus, each frame handed to the part that takes it.

The node's cycle parts go to the cycle assembly (``lsvd.cycles``), its heartbeat to the heartbeat
watch (``lsvd.heartbeat``), its EMCY to the counters and the overrun watch (``lsvd.emcy``), its
SDO answers to the SDO client (``lsvd.sdo``). Another master's NMT command to the node is noted
(the node answers it with a heartbeat), its SDO requests counted, and the node's acknowledgement
of its write to a settings object counted as a settings write. Error frames, extended frames
and frames of other identifiers or that do not decode are counted, never fatal."""

from __future__ import annotations

import time

import can

from . import protocol
from .counters import Counters
from .cycles import PARTS, Cycle, CycleAssembler
from .emcy import Emcy, OverrunWatch
from .heartbeat import HeartbeatMonitor
from .link import Link
from .sdo import SdoClient
from .settings import WRITABLE_OBJECTS

HANDLED = (*PARTS, "EMCY", "Heartbeat")  # the node's messages the host uses
DRAIN_MORE = 0.005  # s past the deadline a read goes on while frames keep coming


class Receiver:
    """The frames of node ``link.node`` read from ``link``, dispatched."""

    def __init__(
        self,
        link: Link,
        sdo: SdoClient,
        heartbeat: HeartbeatMonitor,
        overrun: OverrunWatch,
        cycles: CycleAssembler,
        counters: Counters,
    ) -> None:
        self.link = link
        self.sdo = sdo
        self.heartbeat = heartbeat
        self.overrun = overrun
        self.cycles = cycles
        self.counters = counters
        self.read_stamp = 0.0  # bus timestamp of the last frame read
        self.backlog = False  # the last read stopped with frames possibly still waiting
        self._ids = {protocol.frame_id(name, link.node): name for name in protocol.MESSAGES}

    def read(self, timeout: float) -> list[Cycle]:
        """What arrives within ``timeout`` s (waiting that long for the first cycle, or for the
        answer an SDO transfer waits for): the cycles completed."""
        done: list[Cycle] = []
        deadline = time.monotonic() + timeout
        drain_until = deadline + DRAIN_MORE  # a peer that never stops sending cannot hold us here
        self.backlog = False
        while True:
            now = time.monotonic()
            if now > drain_until:
                self.backlog = True  # more may be waiting: judge liveness in bus time
                break
            remaining = max(0.0, deadline - now)
            wait = remaining if not done and not self.sdo.has_response else 0.0
            msg = self.link.recv(wait, pause=remaining)
            if msg is None:
                break
            self.read_stamp = msg.timestamp
            cycle = self.handle(msg)
            if cycle is not None:
                done.append(cycle)
        return done

    def handle(self, msg: can.Message) -> Cycle | None:
        """One frame read: the cycle it completes, or None."""
        now = time.monotonic()
        if msg.is_error_frame or msg.is_extended_id:
            return None
        self.counters.frames_received += 1
        if msg.arbitration_id in (self.sdo.response_id, self.sdo.request_id):
            self._sdo_frame(msg)
            return None
        name = self._ids.get(msg.arbitration_id)
        if name == "NMT":  # another master's command: the node answers with a heartbeat
            self._other_nmt(msg)
        if name not in HANDLED:
            self.counters.unknown_frames += 1
            return None
        try:
            sig = self.link.db.decode_message(msg.arbitration_id, msg.data, decode_choices=False)
        except Exception:  # malformed: counted, never fatal
            self.counters.unknown_frames += 1
            return None
        if name == "Heartbeat":
            self.heartbeat.receive(int(sig["state"]), now, msg.timestamp)
            return None
        if name == "EMCY":
            emcy = Emcy.from_signals(sig, now)
            self.counters.add_emcy(emcy)
            self.overrun.emcy(emcy)  # confirmed by the Status of that cycle, or the heartbeat
            if emcy.code == protocol.EMCY_TIMEOUT and emcy.fault == 0:
                self.heartbeat.heartbeat_event(msg.timestamp)  # its state changes next
            return None
        cycle = self.cycles.add(name, sig, now, msg.timestamp)
        if cycle is not None:
            self.overrun.cycle(cycle.cycle, cycle.state)
        return cycle

    def _sdo_frame(self, msg: can.Message) -> None:
        """The node's SDO service: its answers go to the SDO client (which takes those that fit
        its transfer); a request on 0x600 + node id is another master's (a bus does not return a
        client's own frames to it). An initiate download answer (0x60) for a settings object is
        the node acknowledging another master's write to its settings, unless it is this
        host's own (its SDO client waits on that object's download: lsvd-host --clik, --force,
        before NMT start)."""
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
            and self.sdo.downloading != (int.from_bytes(data[1:3], "little"), data[3])
        ):
            self.counters.add_settings_write(f"0x{data[2]:02X}{data[1]:02X}:{data[3]}")

    def _other_nmt(self, msg: can.Message) -> None:
        """Another master's NMT command: to this node (or to all), the node will answer it."""
        try:
            sig = self.link.db.decode_message(msg.arbitration_id, msg.data, decode_choices=False)
        except Exception:  # malformed: counted by the handler, never fatal
            return
        if int(sig["node"]) in (0, self.link.node):
            self.heartbeat.commanded(int(sig["command"]), msg.timestamp)
