"""``lsvd.judge``: did the robot follow the stream? The run's problems and its exit status.

Each check of :class:`Judge` looks at one thing the run must have (no target rejected, the node
operational, no cycle missing, no stall of the node, no force stop, the tracking error within its
bound, no other master writing the settings, no conflicting frames) and names what went wrong. A
run that already ended with an error keeps that error's status; otherwise conflicting frames
give exit 7 and any other problem exit 6."""

from __future__ import annotations

from collections.abc import Callable

from . import protocol
from .counters import Counters
from .outcome import EXIT_CONFLICT, EXIT_NOT_FOLLOWED, Outcome
from .record import Record


class Judge:
    """The judge of a run: ``max_error`` (m) bounds the tracking error (0: no bound); ``sync``:
    the node ran one cycle per SYNC, so every target streamed must have its cycle."""

    def __init__(self, max_error: float, sync: bool) -> None:
        self.max_error = max_error
        self.sync = sync

    def __call__(self, out: Outcome, c: Counters | None, record: Record) -> None:
        """Add the run's problems to ``out`` and set its status; nothing when the bus was never
        opened (``c`` None)."""
        if c is None:
            return
        checks: tuple[Callable[[Outcome, Counters, Record], str | None], ...] = (
            self._rejected,
            self._not_operational,
            self._missing,
            self._node_stalls,
            self._force_stops,
            self._tracking,
            self._settings_writes,
            self._conflicts,
        )
        for check in checks:
            problem = check(out, c, record)
            if problem is not None:
                out.problems.append(problem)
        if out.status == 0 and c.conflicts:
            out.status = EXIT_CONFLICT
        elif out.status == 0 and out.problems:
            out.status = EXIT_NOT_FOLLOWED

    def _rejected(self, out: Outcome, c: Counters, record: Record) -> str | None:
        rejected = {r: n for r, n in c.rejects.items() if r in protocol.TARGET_REJECTS}
        invalid = c.emcy_by_code.get(protocol.EMCY_INVALID_TARGET, 0)
        if not (rejected or invalid):
            return None
        names = ", ".join(f"{protocol.REJECT_REASONS[r]} {n}" for r, n in sorted(rejected.items()))
        return f"targets rejected by the controller ({names or f'{invalid} EMCY 0x8210'})"

    def _not_operational(self, out: Outcome, c: Counters, record: Record) -> str | None:
        if not c.not_operational:
            return None
        why = ""
        if c.lost_producers:
            ids = ", ".join(str(i) for i in sorted(set(c.lost_producers)))
            why = (
                f"; it lost the heartbeat of node {ids} (EMCY 0x8130, fault 0): a master that "
                "stopped for longer than the node's consumer heartbeat time (0x1016)"
            )
        return (
            f"the node was not operational ({c.not_operational} heartbeats or cycles said so){why}"
        )

    def _missing(self, out: Outcome, c: Counters, record: Record) -> str | None:
        # sync mode: one cycle per SYNC, each must come back; realtime: the node's cycle counter
        # tells the gaps (the two clocks are not locked, so the counts differ by a few)
        streamed = out.streamed + out.approach_streamed
        received = record.count + out.approach_cycles
        missing = streamed - received if self.sync and out.status == 0 else 0
        if not (c.lost_cycles or c.incomplete or missing > 0):
            return None
        return (
            f"cycles missing ({c.lost_cycles} lost, {c.incomplete} incomplete, "
            f"{max(missing, 0)} fewer received than streamed)"
        )

    def _node_stalls(self, out: Outcome, c: Counters, record: Record) -> str | None:
        if not out.node_stalls:
            return None
        return (
            f"the node's control loop stalled {out.node_stalls} times (EMCY 0x6110): the robot "
            f"stood while the stream went on"
        )

    def _force_stops(self, out: Outcome, c: Counters, record: Record) -> str | None:
        limit = c.emcy_by_code.get(protocol.EMCY_FORCE_LIMIT, 0)
        sensor = c.emcy_by_code.get(protocol.EMCY_FORCE_SENSOR, 0)
        if not (limit or sensor):
            return None
        what = []
        if limit:
            what.append(
                f"the force guard tripped {limit} times (EMCY 0xFF0C: the force, torque "
                "or force rate above its limit, 0x2400)"
            )
        if sensor:
            what.append(
                f"the force sensor failed {sensor} times (EMCY 0x5000: not finite, "
                "saturated, frozen or a jump)"
            )
        return (
            "; ".join(what) + ": the arm stopped and stays stopped until the node is started "
            "again (NMT start)"
        )

    def _tracking(self, out: Outcome, c: Counters, record: Record) -> str | None:
        worst = max(record.err_max, out.approach_err_max)
        if not (self.max_error > 0 and worst > self.max_error):
            return None
        where = " during the approach" if out.approach_err_max > record.err_max else ""
        return (
            f"tracking error {worst * 1e3:.1f} mm{where} above --max-error "
            f"{self.max_error * 1e3:.1f} mm"
        )

    def _settings_writes(self, out: Outcome, c: Counters, record: Record) -> str | None:
        if not c.settings_writes:
            return None
        return (
            f"the node acknowledged {c.settings_writes} SDO writes to its settings from another "
            f"master ({', '.join(c.settings_write_texts)})"
        )

    def _conflicts(self, out: Outcome, c: Counters, record: Record) -> str | None:
        if not c.conflicts:
            return None
        return f"{c.conflicts} conflicting frames (not used): " + "; ".join(c.conflict_texts[:3])
