"""``lsvd.session``: one run of ``lsvd-host run`` as a library call, :func:`run`.

    status = run(RunOptions(path="zebra", duration=4.0), lambda: open_bus(**config))
    status = run(RunOptions(node_id=(5, 6, 7), robot=("irb2000", "irb140", "kr5"),
                            sync=True), lambda: open_bus(**config))   # a cell on one bus

The paths and the robots are checked before the bus is opened; then each node's settings are
read by SDO (``lsvd.settings_check``) and printed, the paths are streamed (``lsvd.stream``), the
settings are read again, and each node's run is judged (``lsvd.judge``) and summarised
(``lsvd.summary``), whatever happened. Several nodes share the one bus (``lsvd.shared``): each
has its own host, path, robot, record and outcome; one clock and, in sync mode, one SYNC drive
them all. The exit status is that of the error that ended the run (a node's, or the bus's),
else the highest of the nodes' (0 only when every node followed its stream). Memory is bounded,
however long the run: rows go to the CSV as they arrive (``lsvd.record``), statistics are
running ones, and the plot keeps at most ``runplot.PLOT_POINTS`` rows."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Sequence
from contextlib import ExitStack
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import can

from . import kernel, paths, runplot
from .counters import Counters
from .errors import HostError, UsageError
from .force import TARE, ForceOptions
from .host import Host
from .judge import Judge
from .outcome import Outcome
from .record import Record
from .robot import Robot
from .sdo import SdoAbortedError
from .settings_check import SettingsCheck
from .shared import SharedBus
from .stream import RATE_HZ, Progress, Streamer, Streams
from .summary import Summary
from .waypoints import JERK_TIME, SETTLE, Limits, WaypointPath

CLIK_ORDER = (0x2100, 19)  # the controller's CLIK order (U8, 1 or 2), firmware/lsvd.eds
DURATION = 8.0  # s: a run's default length, without waypoints
PER_NODE = (
    "node_id",
    "robot",
    "path",
    "waypoints",
)  # RunOptions' fields that may hold one value per node


@dataclass
class RunOptions:
    """What ``lsvd-host run`` does, apart from the bus: the defaults are the command's.

    ``node_id``, ``robot`` and ``path`` take one value, or a sequence of them for several nodes on
    the bus (a cell): ``node_id`` one per node, ``robot`` and ``path`` one for all or one per
    node. With several nodes ``log`` and ``plot`` name one file per node (``run.csv``:
    ``run-node5.csv``, ...)."""

    robot: str | Robot | Sequence[str | Robot] = "irb2000"  # for the tracking error
    path: str | Sequence[str] = "paper"  # paper, zebra, or a CSV of poses
    # waypoints files (docs/waypoints.md) instead of ``path``, one for all nodes or one per node
    waypoints: str | Sequence[str] | None = None
    # s; None: 8 s, or with waypoints the longest trajectory's duration and SETTLE
    duration: float | None = None
    jerk_time: float = JERK_TIME  # s: the waypoints' jerk limits, accel over this
    sync: bool = False  # a SYNC per cycle (the simulators run with --clock sync)
    node_id: int | Sequence[int] = 1
    log: Path | None = None  # CSV of the received cycles
    can_log: Path | None = None  # python-can log of every frame
    plot: Path | None = None  # PNG of the joint commands and tracking error
    heartbeat_ms: float = 100.0  # the node's heartbeat period; lost after three
    max_error: float = 0.05  # m; 0: no bound
    resume_max: float = 0.05  # m
    quiet: bool = False  # no progress line
    read_settings: bool = True  # the node's settings by SDO, before NMT start and after the run
    host_id: int | None = None  # the host's own node id (its heartbeat); None: 127, 126 for 127
    approach: bool = True  # an absolute path after the move to its start (lsvd.approach)
    clik: int | None = None  # the CLIK order written to each node before NMT start; None: its own
    # N: press the tool with this force (lsvd.force), its law written to each node before NMT
    # start; None: the node's own law (off by default)
    force: float | None = None
    force_frame: str = "world"  # the push along the world's -z, or the tool's z (lsvd.force)
    approach_speed: float = 0.01  # m/s: toward the surface before contact, with ``force``
    force_max: float | None = None  # N: the guard's limit with ``force``; None: 3 x ``force``

    def press(self) -> ForceOptions | None:
        """The push of ``force``, or None."""
        if self.force is None:
            return None
        return ForceOptions(
            self.force, self.force_frame, self.approach_speed, force_max=self.force_max
        )

    @property
    def own_id(self) -> int:
        """The host's node id: ``host_id``, by default 127 (126 when the node is 127); 0: the
        host sends no heartbeat."""
        if self.host_id is not None:
            return self.host_id
        ids = [self.node_id] if isinstance(self.node_id, int) else list(self.node_id)
        return 126 if 127 in ids else 127

    @classmethod
    def from_namespace(cls, args: argparse.Namespace) -> RunOptions:
        """The options of parsed arguments; a per-node option given once is that value, given
        several times the sequence, not given the default."""
        given = {f.name: getattr(args, f.name) for f in fields(cls)}
        for name in PER_NODE:
            value = given[name]
            if value is None:
                del given[name]
            elif isinstance(value, list):
                given[name] = value[0] if len(value) == 1 else tuple(value)
        return cls(**given)

    def arms(self) -> list[Arm]:
        """The nodes of the run, each with its robot, path and files; UsageError when a node id
        repeats or a per-node option is given neither once nor once per node."""
        nodes = _values(self.node_id, int)
        if len(set(nodes)) != len(nodes):
            raise UsageError(f"each node id once: got {', '.join(map(str, nodes))}")
        robots = _per_node(_values(self.robot, (str, Robot)), len(nodes), "--robot")
        if self.waypoints is not None and self.path != RunOptions.path:
            raise UsageError("--path or --waypoints, not both")
        given = self.path if self.waypoints is None else self.waypoints
        option = "--path" if self.waypoints is None else "--waypoints"
        routes = _per_node(_values(given, str), len(nodes), option)
        several = len(nodes) > 1
        return [
            Arm(
                n,
                robot,
                route,
                _file(self.log, n, several),
                _file(self.plot, n, several),
                waypoints=self.waypoints is not None,
            )
            for n, robot, route in zip(nodes, robots, routes, strict=True)
        ]


@dataclass(frozen=True)
class Arm:
    """One node of a run: its id, its robot (for the tracking error), its path and its files."""

    node_id: int
    robot: str | Robot
    path: str
    log: Path | None = None
    plot: Path | None = None
    waypoints: bool = False  # ``path`` is a waypoints file (lsvd.waypoints)

    @property
    def robot_name(self) -> str:
        return self.robot.name if isinstance(self.robot, Robot) else self.robot


def _values(value: Any, single: type | tuple[type, ...]) -> list[Any]:
    """One value, or a sequence of them, as a list."""
    return [value] if isinstance(value, single) else list(value)


def _per_node(values: list[Any], n: int, option: str) -> list[Any]:
    """One value for all ``n`` nodes, or one per node."""
    if len(values) == 1:
        return values * n
    if len(values) != n:
        nodes = f"{n} node" + ("s" if n > 1 else "")
        raise UsageError(f"{option} given {len(values)} times for {nodes}: once, or once each")
    return values


def _file(path: Path | None, node: int, several: bool) -> Path | None:
    """A file of the run: itself for one node, one per node (the node id before the suffix)."""
    if path is None or not several:
        return path
    return path.with_name(f"{path.stem}-node{node}{path.suffix}")


class ArmRun:
    """One node's part of a run: its path, the record of its cycles, its outcome, its host once
    the bus is open."""

    def __init__(self, arm: Arm, path: paths.TargetPath) -> None:
        self.arm = arm
        self.path = path
        self.out = Outcome()
        self.counters: Counters | None = None  # its host's, once the bus is open
        self.host: Host | None = None
        plot = runplot.Decimated(enabled=bool(arm.plot))
        self.record = Record(arm.robot, time.monotonic(), plot=plot)


class Session:
    """One run: the files it writes (the CSVs of the cycles, the CAN log) held open from
    ``with`` to its end, and each node's record and outcome."""

    def __init__(self, options: RunOptions, arms: list[tuple[Arm, paths.TargetPath]]) -> None:
        self.options = options
        self.arms = [ArmRun(arm, path) for arm, path in arms]
        self.cycles = round(run_duration(options, [p for _, p in arms]) * RATE_HZ)
        self.progress = Progress(options.quiet)
        self.logger: can.Listener | None = None  # the CAN log's writer
        self.ended_by: int | None = None  # the exit status of the error that ended the run
        self._files = ExitStack()

    def __enter__(self) -> Session:
        o = self.options
        with ExitStack() as files:
            if o.can_log:
                self.logger = can.Logger(str(o.can_log))
                files.callback(self.logger.stop)
            for a in self.arms:
                if a.arm.log:
                    a.arm.log.parent.mkdir(parents=True, exist_ok=True)
                    a.record.csv_file = files.enter_context(open(a.arm.log, "w", newline=""))
            self._files = files.pop_all()
        return self

    def __exit__(self, *exc: object) -> None:
        self._files.close()

    def stream(self, open_bus: Callable[[], can.BusABC]) -> None:
        """Open the bus, a host per node on it, and run; an error ends the run with its exit
        status, kept in the outcome of its node (of every node when it is the bus's)."""
        o = self.options
        several = len(self.arms) > 1
        try:
            bus = open_bus()
            with bus, ExitStack() as hosts:
                shared = SharedBus(bus, on_message=self.logger)
                for a in self.arms:
                    view = hosts.enter_context(shared.view(a.arm.node_id if several else None))
                    timeout = 3 * o.heartbeat_ms / 1e3
                    # the host's heartbeat from each view (each beats while it waits, so that
                    # an SDO transfer with one node does not let the others lose it)
                    a.host = hosts.enter_context(
                        Host(
                            view,
                            a.arm.node_id,
                            heartbeat_timeout=timeout,
                            rate_hz=RATE_HZ,
                            host_id=o.own_id,
                        )
                    )
                    a.counters = a.host.counters
                self._run_on()
        except HostError as exc:
            self._failed(exc.exit_code, str(exc), exc.node)
            print(f"\nlsvd-host: {exc}", file=sys.stderr)
        except OSError as exc:
            self._failed(1, f"cannot write {exc.filename or o.log}: {exc.strerror or exc}", None)
            print(f"\nlsvd-host: {self.arms[0].out.error}", file=sys.stderr)

    def _failed(self, status: int, error: str, node: int | None) -> None:
        """The run ended with an error: that node's (every node's when None, or alone)."""
        self.ended_by = status
        for a in self.arms:
            if node is None or len(self.arms) == 1 or a.arm.node_id == node:
                a.out.failed(status, error)
            else:
                a.out.problems.append(f"the run ended early, on node {node}'s error: {error}")

    def _run_on(self) -> None:
        """The nodes' settings, the streams, the settings again; the cycles received while they
        were read are recorded against the last target."""
        o = self.options
        hosts = [a.host for a in self.arms if a.host is not None]
        checks = [SettingsCheck(h, a.out) for h, a in zip(hosts, self.arms, strict=True)]
        if o.clik is not None:
            for h in hosts:
                with h.errors_named():
                    h.sdo.download(CLIK_ORDER[0], CLIK_ORDER[1], bytes([o.clik]))
                    print(f"lsvd-host: node {h.node} runs the CLIK of order {o.clik} (0x2100:19)")
        press = o.press()
        if press is not None:
            for h, a in zip(hosts, self.arms, strict=True):
                with h.errors_named():
                    self._pressing(h, press)
                a.record.press(press)
        if o.read_settings:
            for h, check in zip(hosts, checks, strict=True):
                with h.errors_named():
                    print(check.before().block(h.node, "read by SDO before NMT start"), flush=True)
                    self._watched(h, o.own_id)
        streamers = [
            Streamer(
                h,
                a.path,
                a.arm.robot,
                a.record,
                a.out,
                sync=o.sync,
                resume_max=o.resume_max,
                approach=o.approach,
            )
            for h, a in zip(hosts, self.arms, strict=True)
        ]
        targets = Streams(streamers, self.progress).run(self.cycles)
        for h, a, check, target in zip(hosts, self.arms, checks, targets, strict=True):
            with h.errors_named():
                if o.read_settings:
                    check.after()
                for c in h.poll(0.0):
                    a.record.add(c, target)

    @staticmethod
    def _pressing(host: Host, press: ForceOptions) -> None:
        """Before NMT start: the tare (refused by a node that has taken no reading yet, as one
        driven by SYNC before its first cycle: its bias stays), then the hybrid law of
        ``press`` by SDO, said."""
        try:
            host.sdo.download(TARE[0], TARE[1], TARE[2].to_bytes(4, "little"))
            tare = "tared (0x2401)"
        except SdoAbortedError as exc:
            tare = f"not tared (0x2401: {exc.code:#010x})"
        for index, sub, data, _ in press.writes():
            host.sdo.download(index, sub, data)
        what = ", ".join(w for *_, w in press.writes())
        print(f"lsvd-host: node {host.node} {tare}; presses: {what} (0x2402)")

    @staticmethod
    def _watched(host: Host, own_id: int) -> None:
        """Before NMT start: the node's consumer heartbeat set to watch the host's, said."""
        sub = host.watch_me(own_id)
        if sub is not None:
            print(
                f"lsvd-host: node {host.node} watches the host's heartbeat "
                f"(0x{0x700 + own_id:03X}, lost after "
                f"{1e3 * host.heartbeat_timeout:.0f} ms; 0x1016:{sub})",
                flush=True,
            )

    def finish(self) -> int:
        """After the run: the plots, the judge, the summaries; returns the exit status: that of
        the error that ended the run, else the highest of the nodes'."""
        self.progress.end()
        several = len(self.arms) > 1
        for a in self.arms:
            if a.arm.plot and a.record.plot.n:
                runplot.draw(a.arm.plot, a.record.plot.rows)
            Judge(self.options.max_error, self.options.sync)(a.out, a.counters, a.record)
            title = f"node {a.arm.node_id} ({a.arm.robot_name}, {a.arm.path})" if several else ""
            Summary(a.out, a.counters or Counters(), a.record, self.cycles, title).print()
        status = self.ended_by or max(a.out.status for a in self.arms)
        if several:
            each = ", ".join(f"node {a.arm.node_id} {a.out.status}" for a in self.arms)
            print(f"lsvd-host: {len(self.arms)} nodes on one bus, exit {status} ({each})")
        return status


def run(options: RunOptions, open_bus: Callable[[], can.BusABC]) -> int:
    """Stream each node's path to its controller on the bus ``open_bus()`` returns (opened once,
    after the paths and the robots were checked, and closed at the end), record their answers
    and print the summaries. Returns the exit status (``outcome.EXIT_CODES``; with several
    nodes that of the error that ended the run, else the highest of theirs); raises
    ``paths.PathError`` or ``UsageError`` for a bad path, robot or node list, and
    ``PlotUnavailable`` for a plot without matplotlib, before the bus is opened."""
    ids = [options.node_id] if isinstance(options.node_id, int) else list(options.node_id)
    if options.own_id in ids:
        raise UsageError(f"--host-id {options.own_id} is a node's id: choose another")
    with Session(options, prepare(options)) as session:
        session.stream(open_bus)
    return session.finish()


def run_duration(options: RunOptions, loaded: Sequence[paths.TargetPath]) -> float:
    """How long the run streams, s: ``options.duration``, or when None the longest waypoints
    trajectory's duration and ``SETTLE``, 8 s without one."""
    if options.duration is not None:
        return options.duration
    own = [p.duration + SETTLE for p in loaded if isinstance(p, WaypointPath)]
    return max(own, default=DURATION)


def prepare(options: RunOptions) -> list[tuple[Arm, paths.TargetPath]]:
    """The nodes of the run, each with its path loaded and checked against its robot, and the
    plot's needs: what :func:`run` checks before it opens the bus, for a :class:`Session`."""
    loaded = [(arm, _checked_path(arm, options)) for arm in options.arms()]
    if options.plot:
        runplot.require()
    return loaded


def _checked_path(arm: Arm, options: RunOptions) -> paths.TargetPath:
    """The node's path, loaded and checked against its robot before the bus is touched."""
    try:
        kernel.c_robot(arm.robot)  # an unknown robot fails here, with the list of presets
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    path: paths.TargetPath
    if arm.waypoints:  # PathError before touching the bus; every pose checked by IK
        limits = Limits.of(arm.robot, jerk_time=options.jerk_time)
        path = WaypointPath.load(arm.path, arm.robot, limits)
    else:
        path = paths.load(arm.path)  # PathError before touching the bus
    paths.check_wire(path, run_duration(options, [path]))  # every target fits the wire
    if isinstance(path, paths.CsvPath):
        paths.check_reachable(path, arm.robot)  # every pose: a configuration in the limits
    return path
