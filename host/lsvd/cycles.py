"""``lsvd.cycles``: the node's control cycles, assembled from their frames.

Each cycle comes as JointCommand1..6 and Wrench1..2 (the joint command with the status and the
measured wrench, lsvd.wire's TPDOs) with
one 8-bit counter. :class:`CycleAssembler`
puts them together and checks what one well-behaved node sends: each part once per counter (a
second copy is another transmitter's, a conflict), and a cycle number (the status's 16-bit one)
that advances no faster than time allows (a conflict otherwise); gaps in it are lost cycles, and
parts of a cycle that never completed are counted as incomplete once they are too old."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from . import kernel, wire
from .counters import Counters

PARTS = tuple(p.message for p in wire.TPDOS)
WRENCH_SIGNALS = tuple(o.signal for o in wire.WRENCH_OBJECTS)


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
    # the compensated wrench [f; tau] (N, N m, sensor frame) of the cycle: Wrench1..2
    wrench: npt.NDArray[np.float64] | None = None

    @classmethod
    def from_parts(cls, counter: int, part: Mapping[str, Mapping[str, Any]], now: float) -> Cycle:
        """The cycle of its parts' decoded signals, received at ``now``."""
        st = {k: v for name in PARTS for k, v in part[name].items()}
        return cls(
            counter,
            int(st["cycle"]),
            np.array([st[f"q{k}"] for k in range(1, 7)]),
            float(st["exec_time"]),
            int(st["fault"]),
            int(st["regions"]),
            int(st["state"]),
            int(st["limited"]),
            now,
            int(st.get("reject", 0)),
            np.array([st.get(k, 0.0) for k in WRENCH_SIGNALS], dtype=float),
        )


class CycleAssembler:
    """The parts of the cycles of one node into complete :class:`Cycle` objects, counted in
    ``counters`` (cycles, lost, incomplete, rejects, conflicts). ``rate_hz``: the node's rate,
    which bounds how fast its cycle number may advance."""

    def __init__(self, counters: Counters, rate_hz: float | None = None) -> None:
        self.counters = counters
        self.rate_hz = kernel.defaults().rate_hz if rate_hz is None else rate_hz
        self._partial: dict[int, dict[str, Mapping[str, Any]]] = {}
        # when each partial cycle's first part was read, and its bus time
        self._partial_at: dict[int, tuple[float, float]] = {}
        self.last_cycle: int | None = None
        self.last_cycle_at = 0.0  # bus timestamp of the last complete cycle
        self.last_cycle_read: float | None = None  # time.monotonic() of the last complete cycle

    def clear(self) -> None:
        """Forget the parts of the cycles not completed."""
        self._partial.clear()
        self._partial_at.clear()

    def add(self, name: str, sig: Mapping[str, Any], now: float, stamp: float) -> Cycle | None:
        """Part ``name`` (one of PARTS) with its decoded signals, read at ``now`` (monotonic)
        and carried by the bus at ``stamp``: the cycle it completes, or None."""
        counter = int(sig["counter"])
        self._drop_stale(now, stamp)
        part = self._partial.setdefault(counter, {})
        self._partial_at.setdefault(counter, (now, stamp))
        if name in part:
            # one node sends each part once per counter: a second copy is another transmitter
            self.counters.add_conflict(
                f"{name} twice for counter {counter}"
                + ("" if part[name] == sig else " with different values")
            )
            self._forget(counter)
            return None
        part[name] = sig
        if len(part) < len(PARTS):
            return None
        self._forget(counter)
        cycle = Cycle.from_parts(counter, part, now)
        if not self._advances(cycle.cycle, stamp):
            return None
        self.last_cycle = cycle.cycle
        self.last_cycle_at = stamp
        self.last_cycle_read = now
        self.counters.cycles += 1
        if cycle.reject:
            self.counters.rejects[cycle.reject] = self.counters.rejects.get(cycle.reject, 0) + 1
        return cycle

    def _forget(self, counter: int) -> None:
        self._partial.pop(counter, None)
        self._partial_at.pop(counter, None)

    def _drop_stale(self, now: float, stamp: float) -> None:
        """Parts of a cycle that never completed: more than half the counter's wrap (1.8 s at
        140 Hz) older than this part by the bus's clock. A backlog read after this process was
        stopped is read all at once, and a stall between two parts of one cycle delays their
        reading only: the bus's clock tells a cycle's parts from those of the cycle 256 later
        with the same counter, the time of reading where the interface stamps nothing (0)."""
        wrap_half = 128.0 / self.rate_hz

        def stale(first: tuple[float, float]) -> bool:
            read, sent = first
            if sent != 0.0 and stamp != 0.0:
                return abs(stamp - sent) > wrap_half
            return now - read > wrap_half

        for old in [c for c, first in self._partial_at.items() if stale(first)]:
            self._forget(old)
            self.counters.incomplete += 1

    def _advances(self, cyc: int, stamp: float) -> bool:
        """Whether cycle number ``cyc``, carried at ``stamp``, is the node's next: its gap from
        the last one is counted as lost cycles; one that does not advance, or advances faster
        than the rate allows, is a conflict."""
        if self.last_cycle is None:
            return True
        gap = (cyc - self.last_cycle) % 65536
        # the node's cycles advance with time: at most a few more than the rate allows
        most = 3 + 2 * (stamp - self.last_cycle_at) * self.rate_hz
        if gap == 0 or gap > most:
            self.counters.add_conflict(
                f"cycle {cyc} after cycle {self.last_cycle} "
                f"{1e3 * (stamp - self.last_cycle_at):.0f} ms earlier: not the node's counter"
            )
            return False
        self.counters.lost_cycles += gap - 1
        return True
