"""``lsvd.outcome``: how a run of ``lsvd-host run`` went, and what its exit status means.

The stream (``lsvd.stream``), the settings check (``lsvd.settings_check``) and the judge
(``lsvd.judge``) write into one :class:`Outcome`, in that order, so its problems read in the
order they arose; the summary (``lsvd.summary``) prints it."""

from __future__ import annotations

from dataclasses import dataclass, field

from . import settings

EXIT_CODES = {
    0: "the robot followed the stream",
    1: "an error (a file could not be written, ...)",
    2: "bad arguments or path file",
    3: "the simulator is not reachable",
    4: "heartbeat lost (the link or the simulator died)",
    5: "deadline overrun (EMCY 0x6100 confirmed: the controller aborted)",
    6: "the robot did not follow the stream: targets rejected, the node not operational, "
    "cycles missing, the tracking error above --max-error, no resume after a stall, or the "
    "node's settings changed during the run",
    7: "conflicting frames on the bus: another transmitter of the node's identifiers",
}
EXIT_NOT_FOLLOWED = 6
EXIT_CONFLICT = 7


@dataclass
class Outcome:
    """How the run went, for the summary and the exit status."""

    streamed: int = 0
    late: int = 0
    stalls: int = 0
    overdue_skipped: int = 0
    rebased: int = 0
    node_stalls: int = 0
    # the move to an absolute path's start before it (lsvd.approach), counted apart from the path
    approach_streamed: int = 0  # its targets (in a cell, the hold until every node's ends too)
    approach_cycles: int = 0  # the cycles received that ran on them
    approach_err_max: float = 0.0  # m: their largest tracking error |p_d + v_d dt - p(q_cmd)|
    approach_seconds: float = 0.0  # s: the move's duration (0: no move)
    approach_distance: float = 0.0  # m: how far the tool stood from the path's start
    approach_turn: float = 0.0  # rad: how far it was turned from it
    approach_restarts: int = 0  # the times it started again, from the robot, after a stall
    status: int = 0
    error: str = ""
    problems: list[str] = field(default_factory=list)
    settings_before: settings.NodeSettings | None = None  # read before NMT start
    settings_after: settings.NodeSettings | None = None  # read after the run
    settings_changed: list[str] = field(default_factory=list)  # "gain 20 -> 30", ...

    def failed(self, status: int, error: str) -> None:
        """The run ended with an error: ``status`` is its exit status (``HostError.exit_code``)."""
        self.status = status
        self.error = error
