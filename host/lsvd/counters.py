"""``lsvd.counters``: what the host saw on the bus, in bounded memory, for the summary and the
judge of a run. Every part of the host (the link, the receive loop, the cycle assembly, the
heartbeat and overrun watches) counts into one :class:`Counters`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from .protocol import EMCY_TIMEOUT

if TYPE_CHECKING:
    from .emcy import Emcy

EMCY_KEPT = 32  # EMCY frames kept in full; beyond, only counted by code
CONFLICTS_KEPT = 16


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
    lost_producers: list[int] = field(default_factory=list)  # EMCY 0x8130 of a heartbeat lost

    def add_emcy(self, emcy: Emcy) -> None:
        self.emcy_by_code[emcy.code] = self.emcy_by_code.get(emcy.code, 0) + 1
        if emcy.code == EMCY_TIMEOUT and emcy.fault == 0 and len(self.lost_producers) < EMCY_KEPT:
            self.lost_producers.append(emcy.detail)  # the node lost that producer's heartbeat
        if len(self.emcy) < EMCY_KEPT:
            self.emcy.append(emcy)

    def add_conflict(self, text: str) -> None:
        self.conflicts += 1
        if len(self.conflict_texts) < CONFLICTS_KEPT:
            self.conflict_texts.append(text)

    def add_settings_write(self, text: str) -> None:
        self.settings_writes += 1
        if len(self.settings_write_texts) < CONFLICTS_KEPT:
            self.settings_write_texts.append(text)
