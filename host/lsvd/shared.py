"""``lsvd.shared``: one python-can bus read by the hosts of several nodes, a cell of arms on one
bus, as canopen's ``Network`` shares one bus between its ``RemoteNode`` objects.

    with open_bus(...) as bus:
        shared = SharedBus(bus, on_message=logger)
        with shared.view(5) as bus5, shared.view(6) as bus6:
            host5, host6 = Host(bus5, 5), Host(bus6, 6)

Each host reads its own :meth:`SharedBus.view`, a ``can.BusABC`` whose filters (python-can's
``can_filters``) let through the frames of its node: NMT (0x000) and the identifiers whose low
seven bits are the node id, CiA 301's predefined connection set (EMCY, the PDOs, SDO, heartbeat).
Another node's frames then reach its own host only: to this one they are neither frames "not for
us" nor conflicts. A view's ``recv`` takes its queue first, else reads the bus itself and hands
each frame read to the queue of every view whose filters take it, so whichever host reads, no
frame for another is lost. ``send`` puts the frame on the bus; the views are one master, so a
frame one view sends is not given to the others (a bus does not return a client's own frames).
``on_message`` (a ``can.Logger``) sees every frame read and every frame sent, once.

Bounds: each queue holds ``QUEUE_MAX`` frames, the oldest dropped and counted beyond (a host that
does not read its node for seconds has lost it anyway); a read with no time left takes at most
``READS_MAX`` frames for other views before it returns, so a flood of another node's frames
cannot hold a host in its read."""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable

import can

from . import wire

QUEUE_MAX = 4096  # frames waiting for one view
READS_MAX = 256  # frames a read with timeout 0 takes for the other views at most
NODE_MASK = 0x07F  # the node id's bits of a predefined connection set identifier
NMT_ID = 0x000


def node_filters(node: int) -> list[can.typechecking.CanFilter]:
    """python-can's ``can_filters`` of node ``node``'s frames: its predefined connection set
    (the identifiers that end in its id), the PDOs beyond it (PDO5 to PDO8 on identifiers of
    another node id, lsvd.wire) and NMT."""
    beyond: list[can.typechecking.CanFilter] = [
        {"can_id": p.cob_id(node), "can_mask": 0x7FF, "extended": False}
        for p in wire.PDOS
        if p.cob_id(node) & NODE_MASK != node
    ]
    return [
        {"can_id": node, "can_mask": NODE_MASK, "extended": False},
        *beyond,
        {"can_id": NMT_ID, "can_mask": 0x7FF, "extended": False},
    ]


class SharedBus:
    """``bus`` (opened and shut down by the caller) shared by several readers, its views;
    ``on_message`` is called with every frame read from it or sent through a view."""

    def __init__(
        self, bus: can.BusABC, on_message: Callable[[can.Message], None] | None = None
    ) -> None:
        self.bus = bus
        self.on_message = on_message
        self.views: list[BusView] = []
        self.unrouted = 0  # frames read that no view takes (another node's, a foreign SYNC)

    def view(self, node: int | None = None) -> BusView:
        """A reader of the frames of node ``node`` (``node_filters``); None: of every frame."""
        view = BusView(self, None if node is None else node_filters(node))
        self.views.append(view)
        return view

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        self.bus.send(msg, timeout)
        if self.on_message is not None:
            self.on_message(msg)

    def take(self, view: BusView, timeout: float | None) -> can.Message | None:
        """The next frame of ``view``: from its queue, else read from the bus within
        ``timeout`` s (None: until one comes), the frames for the other views queued for them."""
        if view.queue:
            return view.queue.popleft()
        end = None if timeout is None else time.monotonic() + timeout
        reads = 0
        while True:
            remaining = None if end is None else max(0.0, end - time.monotonic())
            msg = self.bus.recv(remaining)
            if msg is None:
                return None
            self._route(msg)
            if view.queue:
                return view.queue.popleft()
            reads += 1
            if remaining == 0.0 and reads >= READS_MAX:
                return None  # the time is up, and the frames waiting are the others'

    def _route(self, msg: can.Message) -> None:
        """A frame read from the bus: logged, and queued for every view that takes it."""
        if self.on_message is not None:
            self.on_message(msg)
        taken = False
        for v in self.views:
            if not v.is_shutdown and v.takes(msg):
                if len(v.queue) == QUEUE_MAX:
                    v.dropped += 1
                v.queue.append(msg)
                taken = True
        self.unrouted += 0 if taken else 1


class BusView(can.BusABC):
    """One reader's side of a :class:`SharedBus`: a python-can bus with its own filters and
    queue. Shutting it down leaves the shared bus open."""

    def __init__(
        self, shared: SharedBus, can_filters: list[can.typechecking.CanFilter] | None
    ) -> None:
        self.shared = shared
        self.queue: deque[can.Message] = deque(maxlen=QUEUE_MAX)
        self.dropped = 0  # frames the full queue lost (the oldest)
        self.channel_info = f"{shared.bus.channel_info}, filtered {can_filters}"
        super().__init__(channel=getattr(shared.bus, "channel", None), can_filters=can_filters)

    @property
    def is_shutdown(self) -> bool:
        return self._is_shutdown

    def takes(self, msg: can.Message) -> bool:
        """Whether this view's filters let ``msg`` through."""
        return self._matches_filters(msg)

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        return self.shared.take(self, timeout), True

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        self.shared.send(msg, timeout)
