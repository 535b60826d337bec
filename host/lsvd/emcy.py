"""``lsvd.emcy``: the node's EMCY frames, and the watch over its deadline overrun.

An EMCY 0x6100 (deadline overrun) ends a run only when the node itself confirms it: the Status
of that cycle says *aborted*, or, when no Status of that cycle comes within 0.5 s, the heartbeat
says *stopped*. Another transmitter of the node's EMCY identifier could send one that the node
never raised; that one is counted as a conflict and the run goes on."""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from . import protocol
from .errors import DeadlineOverrun

if TYPE_CHECKING:
    from .counters import Counters

OVERRUN_WAIT = 0.5  # s: how long a Status of the overrun's cycle is waited for


@dataclass
class Emcy:
    """One EMCY frame as received (``received``: host time.monotonic())."""

    code: int
    register: int
    fault: int
    cycle: int
    detail: int
    received: float

    @classmethod
    def from_signals(cls, sig: Mapping[str, Any], received: float) -> Emcy:
        """The EMCY of the DBC's decoded signals."""
        return cls(
            int(sig["error_code"]),
            int(sig["error_register"]),
            int(sig["fault"]),
            int(sig["cycle"]),
            int(sig["detail"]),
            received,
        )

    @property
    def text(self) -> str:
        return protocol.EMCY_CODES.get(self.code, f"0x{self.code:04X}")


class OverrunWatch:
    """The pending EMCY 0x6100 of node ``node``: raised as :class:`DeadlineOverrun` once the node
    confirms it, counted as a conflict in ``counters`` once it contradicts it."""

    def __init__(self, node: int, counters: Counters) -> None:
        self.node = node
        self.counters = counters
        self.pending: Emcy | None = None

    def emcy(self, emcy: Emcy) -> None:
        """An EMCY received: a deadline overrun waits for the node's Status or heartbeat."""
        if emcy.code == protocol.EMCY_DEADLINE:
            self.pending = emcy

    def cycle(self, cycle: int, state: int) -> None:
        """A Status of controller cycle ``cycle`` in ``state``: that of the overrun's cycle, or a
        later one, settles it."""
        if self.pending is not None and (cycle - self.pending.cycle) % 65536 < 32768:
            self._settle(
                state == protocol.STATE_ABORTED,
                f"the node reports cycle {cycle} {protocol.STATUS_STATES.get(state, state)}",
            )

    def check(self, heartbeat_state: int | None) -> None:
        """No Status of the overrun's cycle within OVERRUN_WAIT: the node's heartbeat decides."""
        if self.pending is not None and time.monotonic() - self.pending.received > OVERRUN_WAIT:
            self._settle(
                heartbeat_state == protocol.NMT_STATE_STOPPED,
                f"its heartbeat says {heartbeat_state}",
            )

    def _settle(self, confirmed: bool, node_says: str) -> None:
        """The pending EMCY 0x6100: raised when the node confirms it, else a conflict."""
        emcy, self.pending = self.pending, None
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
