"""``lsvd.session``: one run of ``lsvd-host run`` as a library call, :func:`run`.

    status = run(RunOptions(path="zebra", duration=4.0), lambda: open_bus(**config))

The path and the robot are checked before the bus is opened; then the node's settings are read
by SDO (``lsvd.settings_check``) and printed, the path is streamed (``lsvd.stream``), the
settings are read again, and the run is judged (``lsvd.judge``) and summarised
(``lsvd.summary``), whatever happened. Memory is bounded, however long the run: rows go to the
CSV as they arrive (``lsvd.record``), statistics are running ones, and the plot keeps at most
``runplot.PLOT_POINTS`` rows."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from contextlib import ExitStack
from dataclasses import dataclass, fields
from pathlib import Path

import can

from . import kernel, paths, runplot
from .counters import Counters
from .errors import HostError, UsageError
from .host import Host
from .judge import Judge
from .outcome import Outcome
from .record import Record
from .robot import Robot
from .settings_check import SettingsCheck
from .stream import RATE_HZ, Progress, Streamer
from .summary import Summary


@dataclass
class RunOptions:
    """What ``lsvd-host run`` does, apart from the bus: the defaults are the command's."""

    robot: str | Robot = "irb2000"  # preset (or a Robot), for the tracking error
    path: str = "paper"  # paper, zebra, or a CSV of poses
    duration: float = 8.0  # s
    sync: bool = False  # a SYNC per cycle (the simulator runs with --clock sync)
    node_id: int = 1
    log: Path | None = None  # CSV of the received cycles
    can_log: Path | None = None  # python-can log of every frame
    plot: Path | None = None  # PNG of the joint commands and tracking error
    heartbeat_ms: float = 100.0  # the node's heartbeat period; lost after three
    max_error: float = 0.05  # m; 0: no bound
    resume_max: float = 0.05  # m
    quiet: bool = False  # no progress line
    read_settings: bool = True  # the node's settings by SDO, before NMT start and after the run
    host_id: int | None = None  # the host's own node id (its heartbeat); None: 127, 126 for 127

    @property
    def own_id(self) -> int:
        """The host's node id: ``host_id``, by default 127 (126 when the node is 127); 0: the
        host sends no heartbeat."""
        if self.host_id is not None:
            return self.host_id
        return 126 if self.node_id == 127 else 127

    @classmethod
    def from_namespace(cls, args: argparse.Namespace) -> RunOptions:
        return cls(**{f.name: getattr(args, f.name) for f in fields(cls)})


class Session:
    """One run: the files it writes (the CSV of the cycles, the CAN log) held open from
    ``with`` to its end, the record of the cycles and the outcome of the run."""

    def __init__(self, options: RunOptions, path: paths.TargetPath) -> None:
        self.options = options
        self.path = path
        self.cycles = round(options.duration * RATE_HZ)
        self.out = Outcome()
        self.counters: Counters | None = None  # the host's, once the bus is open
        self.progress = Progress(options.quiet)
        self.logger: can.Listener | None = None  # the CAN log's writer
        plot = runplot.Decimated(enabled=bool(options.plot))
        self.record = Record(options.robot, time.monotonic(), plot=plot)
        self._files = ExitStack()

    def __enter__(self) -> Session:
        o = self.options
        with ExitStack() as files:
            if o.can_log:
                self.logger = can.Logger(str(o.can_log))
                files.callback(self.logger.stop)
            if o.log:
                o.log.parent.mkdir(parents=True, exist_ok=True)
                self.record.csv_file = files.enter_context(open(o.log, "w", newline=""))
            self._files = files.pop_all()
        return self

    def __exit__(self, *exc: object) -> None:
        self._files.close()

    def stream(self, open_bus: Callable[[], can.BusABC]) -> None:
        """Open the bus and run on it; an error ends the run with its exit status, kept in the
        outcome (the summary names it)."""
        o = self.options
        try:
            bus = open_bus()
            with (
                bus,
                Host(
                    bus,
                    o.node_id,
                    heartbeat_timeout=3 * o.heartbeat_ms / 1e3,
                    on_message=self.logger,
                    rate_hz=RATE_HZ,
                    host_id=o.own_id,
                ) as host,
            ):
                self.counters = host.counters
                self._run_on(host)
        except HostError as exc:
            self.out.failed(exc.exit_code, str(exc))
            print(f"\nlsvd-host: {exc}", file=sys.stderr)
        except OSError as exc:
            self.out.failed(1, f"cannot write {o.log}: {exc.strerror or exc}")
            print(f"\nlsvd-host: {self.out.error}", file=sys.stderr)

    def _run_on(self, host: Host) -> None:
        """The node's settings, the stream, the settings again; the cycles received while they
        were read are recorded against the last target."""
        o = self.options
        check = SettingsCheck(host, self.out) if o.read_settings else None
        if check is not None:
            before = check.before()
            print(before.block(host.node, "read by SDO before NMT start"), flush=True)
            self._watched(host)
        streamer = Streamer(
            host,
            self.path,
            o.robot,
            self.record,
            self.out,
            sync=o.sync,
            resume_max=o.resume_max,
            progress=self.progress,
        )
        target = streamer.run(self.cycles)
        if check is not None:
            check.after()
            for c in host.poll(0.0):
                self.record.add(c, target)

    @staticmethod
    def _watched(host: Host) -> None:
        """Before NMT start: the node's consumer heartbeat set to watch the host's, said."""
        sub = host.watch_me()
        if sub is not None and host.producer is not None:
            print(
                f"lsvd-host: node {host.node} watches the host's heartbeat "
                f"(0x{0x700 + host.producer.node_id:03X}, lost after "
                f"{1e3 * host.heartbeat_timeout:.0f} ms; 0x1016:{sub})",
                flush=True,
            )

    def finish(self) -> int:
        """After the run: the plot, the judge, the summary; returns the exit status."""
        self.progress.end()
        if self.options.plot and self.record.plot.n:
            runplot.draw(self.options.plot, self.record.plot.rows)
        Judge(self.options.max_error, self.options.sync)(self.out, self.counters, self.record)
        Summary(self.out, self.counters or Counters(), self.record, self.cycles).print()
        return self.out.status


def run(options: RunOptions, open_bus: Callable[[], can.BusABC]) -> int:
    """Stream ``options.path`` to the controller on the bus ``open_bus()`` returns (opened once,
    after the path and the robot were checked, and closed at the end), record its answers and
    print the summary. Returns the exit status (``outcome.EXIT_CODES``); raises
    ``paths.PathError`` or ``UsageError`` for a bad path or robot, and ``PlotUnavailable`` for a
    plot without matplotlib, before the bus is opened."""
    path = paths.load(options.path)  # PathError before touching the bus
    if options.own_id == options.node_id:
        raise UsageError(f"--host-id {options.own_id} is the node's id: choose another")
    try:
        kernel.c_robot(options.robot)  # an unknown robot fails here, with the list of presets
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    paths.check_wire(path, options.duration)  # every target fits the wire, before the first
    if isinstance(path, paths.CsvPath):
        paths.check_reachable(path, options.robot)  # every pose: a configuration in the limits
    if options.plot:
        runplot.require()
    with Session(options, path) as session:
        session.stream(open_bus)
    return session.finish()
