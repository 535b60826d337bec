"""``lsvd.summary``: the summary ``lsvd-host run`` prints at the end of every run, whatever
happened: what was streamed and received, the stalls, the tracking error, the controller's
execution time, the EMCY, the settings, the exit status and the problems of the run."""

from __future__ import annotations

import math
from typing import IO

from . import protocol, settings
from .counters import Counters
from .outcome import EXIT_CODES, Outcome
from .record import Record


class Summary:
    """The summary of a run of ``cycles`` targets: its outcome, the host's counters, the record
    of the cycles received; ``title`` names the node where several share the run."""

    def __init__(
        self, out: Outcome, counters: Counters, record: Record, cycles: int, title: str = ""
    ) -> None:
        self.out = out
        self.counters = counters
        self.record = record
        self.cycles = cycles
        self.title = title  # the node's, where several share the run

    def print(self, file: IO[str] | None = None) -> None:
        """The lines on ``file`` (standard output as it is at the call)."""
        for line in self.lines():
            print(line, file=file)

    def lines(self) -> list[str]:
        out, c, record = self.out, self.counters, self.record
        lines = [
            f"lsvd-host: {self.title + ': ' if self.title else ''}{out.streamed} of "
            f"{self.cycles} targets streamed, {c.cycles} cycles "
            f"received ({c.lost_cycles} lost, {c.incomplete} incomplete, {out.late} late)",
            f"  frames sent {c.frames_sent}, received {c.frames_received} "
            f"({c.sdo_frames} SDO, {c.unknown_frames} not for us, {c.conflicts} conflicting)",
        ]
        if out.stalls or out.node_stalls:
            lines.append(
                f"  stalls: host {out.stalls} ({out.overdue_skipped} overdue targets not sent), "
                f"node {out.node_stalls} (EMCY 0x6110); the path moved to the robot "
                f"{out.rebased} times"
            )
        if out.approach_streamed:
            lines.append(self.approach_text())
        across = " across the push" if record.force is not None else ""
        lines += [
            f"  tracking error |p_d + v_d dt - p(q_cmd)|{across}: max "
            f"{record.err_max * 1e3:.2f} mm, final {record.err_final * 1e3:.2f} mm",
            f"  next_path_point: p50 {record.exec_percentile(0.5):.2f} us, max "
            f"{record.exec_max():.2f} us of the 1500 us deadline",
            *([record.force.text()] if record.force is not None else []),
            f"  EMCY: {self.emcy_text()}",
            f"  settings: {self.settings_text()}",
            f"  exit {out.status}: {EXIT_CODES.get(out.status, 'error')}"
            + (f" ({out.error})" if out.error else ""),
        ]
        lines += [f"  - {problem}" for problem in out.problems]
        return lines

    def approach_text(self) -> str:
        """The approach before the path: its move, its targets and cycles, its tracking error
        (apart from the path's figures)."""
        out = self.out
        move = (
            f"{out.approach_seconds:.2f} s joint move to the path's start, "
            f"{out.approach_distance * 1e3:.1f} mm and {math.degrees(out.approach_turn):.1f} "
            "degrees away"
            if out.approach_seconds
            else "no move of its own, held where it stood until the cell's approaches ended"
        )
        again = f", started again {out.approach_restarts} times" if out.approach_restarts else ""
        return (
            f"  approach: {move}; {out.approach_streamed} targets, {out.approach_cycles} cycles "
            f"(not in the path's figures), tracking error max {out.approach_err_max * 1e3:.2f} mm"
            + again
        )

    def emcy_text(self) -> str:
        """The EMCY received, by code, and the first four."""
        c = self.counters
        if not c.emcy_by_code:
            return "none"
        by_code = ", ".join(
            f"{protocol.EMCY_CODES.get(code, f'0x{code:04X}')} x{n}"
            for code, n in sorted(c.emcy_by_code.items())
        )
        first = ", ".join(f"{e.text} at cycle {e.cycle}" for e in c.emcy[:4])
        return f"{by_code} (first: {first})"

    def settings_text(self) -> str:
        """Whether the node's settings were read, and whether they changed."""
        out = self.out
        before, after = out.settings_before, out.settings_after
        if before is None:
            return "not read"
        if after is None:
            return f"{before.count} read before NMT start, not after the run"
        counter = after.value(settings.COUNTER)
        changes = "no counter of changes" if counter is None else f"counter of changes {counter}"
        if out.settings_changed:
            return f"changed during the run ({len(out.settings_changed)} values; {changes})"
        return f"{after.count} read before NMT start and after the run, unchanged ({changes})"
