"""``lsvd.link``: the host's frames on and off a python-can bus.

:class:`Link` sends the node's messages by their DBC names (or ready frames, the SDO client's),
counts what it sends, hands every frame sent or received to ``on_message`` (a ``can.Logger``),
and keeps a failure of the bus in ``error`` instead of raising it: a dead link is told by the
node's missing heartbeat (docs/can.md), which names that failure."""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping

import can

from . import protocol
from .counters import Counters


class Link:
    """Node ``node``'s side of ``bus``: its messages encoded with ``protocol.database(node)``."""

    def __init__(
        self,
        bus: can.BusABC,
        node: int,
        counters: Counters,
        on_message: Callable[[can.Message], None] | None = None,
    ) -> None:
        self.bus = bus
        self.node = node
        self.db = protocol.database(node)
        self.counters = counters
        self.on_message = on_message
        self.error: Exception | None = None  # the bus's last failure, sending or receiving

    def send_message(self, name: str, signals: Mapping[str, float] | None = None) -> None:
        """The DBC message ``name`` with ``signals`` (scaled, checked against their ranges)."""
        msg = self.db.get_message_by_name(name)
        data = msg.encode(dict(signals or {}), scaling=True, strict=True) if msg.signals else b""
        self.send(
            can.Message(
                arbitration_id=protocol.frame_id(name, self.node),
                data=data,
                is_extended_id=False,
                timestamp=time.time(),
                is_rx=False,
            )
        )

    def send(self, frame: can.Message) -> None:
        """Put a frame on the bus, counted and logged; a failure is kept in ``error``."""
        try:
            self.bus.send(frame)
        except (can.CanError, OSError) as exc:
            self.error = exc
            return
        self.counters.frames_sent += 1
        if self.on_message is not None:
            self.on_message(frame)

    def recv(self, timeout: float, pause: float | None = None) -> can.Message | None:
        """The next frame within ``timeout`` s, logged; None when none comes, or when the bus
        fails (kept in ``error``; the call then sleeps ``pause`` s, ``timeout`` by default, as
        nothing can be read from a dead link)."""
        try:
            msg = self.bus.recv(timeout)
        except (can.CanError, OSError) as exc:
            self.error = exc
            time.sleep(timeout if pause is None else pause)
            return None
        if msg is not None and self.on_message is not None:
            self.on_message(msg)
        return msg
