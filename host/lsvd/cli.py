"""``lsvd-host``: stream Cartesian targets to the lsvd controller over CAN and record what it
does. The bus options are python-can's own (``can.cli.add_bus_arguments``): ``-i/--interface``,
``-c/--channel``, ``--bus-kwargs KEY=VALUE ...`` and the rest, or python-can's config file and
CAN_* environment variables. :func:`run` is the same job as a library call.

The host never bursts: a target is due every 1/140 s, and when the host falls behind by more than
``STALL_PERIODS`` periods (it was stopped, or starved of CPU) it does not send the overdue targets.
The path's time is the time of the targets sent, so the stream resumes where it stopped, which
is where the robot held (the controller holds once targets stop); if the robot is farther than
``--resume-max`` from the next target, a paper or Zebra-0 path is moved to start from where the
robot is, and an absolute path (a CSV) stops with exit status 6. After the node's own stall
(EMCY 0x6110) the robot stood while the path went on: a paper or Zebra-0 path is moved to it
whatever the gap.

With ``--sync`` the node runs one cycle per SYNC, on the newest target it has, so nothing is ever
overdue: the host sends every target with its SYNC, and a host that falls behind slows the stream
without skipping any. Each cycle is recorded against the target it ran on, the one sent before
the oldest SYNC not yet answered (the node answers them in the order sent), however late the
answer comes: the joint commands, the tracking error and the exit status then depend neither on
how fast the host or the node runs nor on the load of their machine.

The host reads the node's settings by SDO (``lsvd.settings``) before it starts the node, prints
them, and reads them again after the run: any master on the bus may change them meanwhile (NMT
pre-operational, an SDO write, NMT start), and a run during which they changed did not run with
the limits it reports, so it fails with exit status 6. ``--no-settings`` skips both reads, for a
node without an SDO server.

Memory is bounded, however long the run: rows go to the CSV as they arrive, statistics are
running ones, and the plot keeps at most ``PLOT_POINTS`` rows (every other one is dropped when
full)."""

from __future__ import annotations

import argparse
import csv
import logging
import math
import sys
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import IO

import can
import can.cli
import numpy as np
import numpy.typing as npt

from . import kernel, paths, protocol, settings
from .host import (
    Counters,
    Cycle,
    HostError,
    SimulatorUnreachable,
    UsageError,
    open_bus_from_namespace,
)
from .host import Host as CanHost
from .sdo import SdoError, SdoTimeoutError

RATE_HZ = 140.0
STALL_PERIODS = 5  # behind by more than this: a stall, the overdue targets are not sent
UNANSWERED_MAX = 256  # sync mode: SYNCs awaiting their cycle that are remembered (1.8 s at 140 Hz)
PLOT_POINTS = 20_000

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
ERR_TARGET_TIMEOUT = 4  # the controller's code: no target for too many cycles
EXIT_NOT_FOLLOWED = 6
EXIT_CONFLICT = 7


@dataclass
class RunOptions:
    """What ``lsvd-host run`` does, apart from the bus: the defaults are the command's."""

    robot: str = "irb2000"  # preset, for the tracking error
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

    @classmethod
    def from_namespace(cls, args: argparse.Namespace) -> RunOptions:
        return cls(**{f.name: getattr(args, f.name) for f in fields(cls)})


def _number(low: float, inclusive: bool) -> Callable[[str], float]:
    """An argparse type: a finite number above `low` (or equal to it, when `inclusive`)."""
    words = f"a finite number {'>=' if inclusive else '>'} {low:g}"

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not (math.isfinite(value) and (value >= low if inclusive else value > low)):
            raise argparse.ArgumentTypeError(f"must be {words}, got {text!r}")
        return value

    return parse


positive = _number(0.0, inclusive=False)
_non_negative = _number(0.0, inclusive=True)


def _node_id(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if not 1 <= value <= 127:
        raise argparse.ArgumentTypeError(f"a CANopen node id is 1..127, got {value}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="lsvd-host",
        description="Host of the lsvd controller over CAN (python-can): streams Cartesian targets "
        "at 140 Hz, receives joint commands, status, EMCY and heartbeat.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    exit_text = "; ".join(f"{code} {text}" for code, text in EXIT_CODES.items())
    run = sub.add_parser(
        "run",
        help="stream a path and record the controller's answers",
        description="Stream a path to the controller and record its answers. The summary is "
        f"printed whatever happens. Exit status: {exit_text}.",
    )
    can.cli.add_bus_arguments(run, group_title="bus (python-can's options)")
    run.add_argument(
        "--node-id", type=_node_id, default=RunOptions.node_id, help="CANopen node id (1)"
    )
    run.add_argument(
        "--robot", default=RunOptions.robot, help="robot preset, for the tracking error"
    )
    run.add_argument(
        "--path",
        default=RunOptions.path,
        help="paper, zebra, or a CSV of poses (t,x,y,z,qw,qx,qy,qz[,vx..wz])",
    )
    run.add_argument("--duration", type=positive, default=RunOptions.duration, help="seconds (8)")
    run.add_argument(
        "--sync",
        action="store_true",
        help="send a SYNC per cycle (the simulator runs with --clock sync)",
    )
    run.add_argument("--log", type=Path, help="CSV of the received cycles")
    run.add_argument(
        "--can-log", type=Path, help="python-can log of every frame (.log: candump -L, replayable)"
    )
    run.add_argument("--plot", type=Path, help="PNG of the joint commands and tracking error")
    run.add_argument(
        "--heartbeat-ms",
        type=positive,
        default=RunOptions.heartbeat_ms,
        help="the node's heartbeat period; lost after three (100)",
    )
    run.add_argument(
        "--max-error",
        type=_non_negative,
        default=RunOptions.max_error,
        metavar="M",
        help="tracking error |p_d - p(q_cmd)| above which the run did not follow the stream "
        "(exit 6); 0: no bound (0.05 m, the controller's jump bound)",
    )
    run.add_argument(
        "--resume-max",
        type=positive,
        default=RunOptions.resume_max,
        metavar="M",
        help="after a stall, the farthest the robot may be from the next target for the stream "
        "to resume as it was (0.05 m, the controller's jump bound)",
    )
    run.add_argument("--quiet", action="store_true", help="no progress line")
    run.add_argument(
        "--no-settings",
        dest="read_settings",
        action="store_false",
        help="do not read the node's settings by SDO (0x2100, 0x2101, 0x2102, 0x2103, "
        "0x2200:13) before NMT start and after the run, for a node without an SDO server; the run "
        "then cannot tell whether another master changed them (by default a change fails the "
        "run, exit 6)",
    )
    dbc = sub.add_parser(
        "dbc",
        help="write the DBC for a node id (to decode its logs with cantools)",
        description="Write the CAN database for a node id: the node's identifiers are those of "
        "firmware/lsvd.dbc (node 1) moved to the node's, e.g. `lsvd-host dbc --node-id 5 -o "
        "node5.dbc; cantools decode node5.dbc < candump.log`.",
    )
    dbc.add_argument("--node-id", type=_node_id, default=1, help="CANopen node id (1)")
    dbc.add_argument("-o", "--output", type=Path, help="file to write (standard output)")
    eds = sub.add_parser(
        "eds",
        help="write the node's EDS (CiA 306), generated from the firmware's object dictionary",
        description="Write the EDS of the node, generated from the firmware's object dictionary "
        "(what firmware/lsvd.eds holds). Load it with canopen: "
        "network.add_node(canopen.RemoteNode(node_id, 'lsvd.eds')).",
    )
    eds.add_argument("-o", "--output", type=Path, help="file to write (standard output)")
    run.add_argument(
        "-v",
        "--verbose",
        action="store_true",
        help="show python-can's own log messages (they include tracebacks)",
    )
    return parser


class Decimated:
    """At most `cap` points (t, q1..q6, pos_err) for the plot, evenly spread over the run: when
    full, every other point is dropped and from then on only every second (fourth, ...) one is
    kept. 64 bytes a point; nothing is kept when there is no plot to draw."""

    def __init__(self, cap: int = PLOT_POINTS, enabled: bool = True) -> None:
        self.enabled = enabled
        self.stride = 1
        self.seen = 0
        self.n = 0
        self.points = np.empty((cap if enabled else 0, 8))

    def add(self, t: float, q: npt.NDArray[np.float64], err: float) -> None:
        if not self.enabled:
            return
        if self.seen % self.stride == 0:
            self.points[self.n, 0] = t
            self.points[self.n, 1:7] = q
            self.points[self.n, 7] = err
            self.n += 1
            if self.n == len(self.points):
                half = self.points[::2].copy()
                self.n = len(half)
                self.points[: self.n] = half
                self.stride *= 2
        self.seen += 1

    @property
    def rows(self) -> npt.NDArray[np.float64]:
        return self.points[: self.n]


@dataclass
class Record:
    """The received cycles: streamed to the CSV, summarised in bounded memory."""

    robot: str
    start: float
    csv_file: IO[str] | None = None
    writer: csv.DictWriter[str] | None = None
    count: int = 0
    err_max: float = 0.0
    err_final: float = float("nan")
    exec_hist: npt.NDArray[np.int64] = field(default_factory=lambda: np.zeros(65537, np.int64))
    plot: Decimated = field(default_factory=Decimated)

    def add(self, c: Cycle, target: paths.Target) -> None:
        T = kernel.forward(self.robot, c.q)
        err = float(np.linalg.norm(T[:3, 3] - target.position))
        row = {"t": c.received - self.start, "cycle": c.cycle, "counter": c.counter}
        row.update({f"q{j + 1}": float(c.q[j]) for j in range(6)})
        row.update(
            {
                "exec_us": c.exec_us,
                "fault": c.fault,
                "regions": c.regions,
                "state": c.state,
                "limited": c.limited,
                "reject": c.reject,
                "pos_err": err,
            }
        )
        self.count += 1
        self.err_max = max(self.err_max, err)
        self.err_final = err
        self.exec_hist[min(round(c.exec_us * 8), 65536)] += 1  # the wire's 0.125 us
        self.plot.add(row["t"], c.q, err)
        if self.csv_file is not None:
            if self.writer is None:
                self.writer = csv.DictWriter(self.csv_file, fieldnames=list(row))
                self.writer.writeheader()
            self.writer.writerow(row)

    def exec_percentile(self, p: float) -> float:
        if self.count == 0:
            return float("nan")
        rank = max(1, math.ceil(p * self.count))
        return float(np.searchsorted(np.cumsum(self.exec_hist), rank)) / 8

    def exec_max(self) -> float:
        nz = np.nonzero(self.exec_hist)[0]
        return float(nz[-1]) / 8 if len(nz) else float("nan")


@dataclass
class Outcome:
    """How the run went, for the summary and the exit status."""

    streamed: int = 0
    late: int = 0
    stalls: int = 0
    overdue_skipped: int = 0
    rebased: int = 0
    node_stalls: int = 0
    status: int = 0
    error: str = ""
    problems: list[str] = field(default_factory=list)
    settings_before: settings.NodeSettings | None = None  # read before NMT start
    settings_after: settings.NodeSettings | None = None  # read after the run
    settings_changed: list[str] = field(default_factory=list)  # "gain 20 -> 30", ...


def _tool_position(robot: str, q: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    return kernel.forward(robot, q)[:3, 3]


def run(options: RunOptions, open_bus: Callable[[], can.BusABC]) -> int:
    """Stream ``options.path`` to the controller on the bus ``open_bus()`` returns (opened once,
    after the path and the robot were checked, and closed at the end), record its answers and
    print the summary. Returns the exit status (``EXIT_CODES``); raises ``paths.PathError`` or
    ``UsageError`` for a bad path or robot, before the bus is opened."""
    args = options
    path = paths.load(args.path)  # PathError before touching the bus
    try:
        kernel.c_robot(args.robot)  # an unknown robot fails here, with the list of presets
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    dt = 1.0 / RATE_HZ
    cycles = round(args.duration * RATE_HZ)
    paths.check_wire(path, args.duration)  # every target fits the wire, before the first
    logger = can.Logger(str(args.can_log)) if args.can_log else None
    csv_file = None
    if args.log:
        args.log.parent.mkdir(parents=True, exist_ok=True)
        csv_file = open(args.log, "w", newline="")  # closed in the finally below
    record = Record(args.robot, time.monotonic(), csv_file, plot=Decimated(enabled=bool(args.plot)))
    out = Outcome()
    counters: Counters | None = None
    try:
        bus = open_bus()
        with (
            bus,
            CanHost(
                bus,
                args.node_id,
                heartbeat_timeout=3 * args.heartbeat_ms / 1e3,
                on_message=logger,
                rate_hz=RATE_HZ,
            ) as host,
        ):
            counters = host.counters
            _stream(args, host, path, record, out, cycles, dt)
    except HostError as exc:
        out.status = exc.exit_code
        out.error = str(exc)
        print(f"\nlsvd-host: {exc}", file=sys.stderr)
    except OSError as exc:
        out.status = 1
        out.error = f"cannot write {args.log}: {exc.strerror or exc}"
        print(f"\nlsvd-host: {out.error}", file=sys.stderr)
    finally:
        if logger is not None:
            logger.stop()
        if csv_file is not None:
            csv_file.close()
    if not args.quiet and sys.stderr.isatty():
        print(file=sys.stderr)
    if args.plot and record.plot.n:
        _plot(args.plot, record.plot.rows)
    _judge(args, out, counters, record, cycles)
    _summary(out, counters or Counters(), record, cycles)
    return out.status


def _stream(
    args: RunOptions,
    host: CanHost,
    path: paths.LinePath | paths.CsvPath,
    record: Record,
    out: Outcome,
    cycles: int,
    dt: float,
) -> None:
    """The node's settings, the stream, the settings again; the cycles received while they were
    read are recorded against the last target."""
    if args.read_settings:
        out.settings_before = _settings_at_start(host)
        print(out.settings_before.block(host.node, "read by SDO before NMT start"), flush=True)
    target = _follow(args, host, path, record, out, cycles, dt)
    if out.settings_before is not None:
        _settings_at_end(host, out.settings_before, out)
        for c in host.poll(0.0):
            record.add(c, target)


def _settings_at_start(host: CanHost) -> settings.NodeSettings:
    """The node's settings before NMT start. A stopped node answers no SDO (CiA 301): when the
    reading gets no answer and the heartbeat says stopped, the node is sent to pre-operational
    (the host starts it next in any case) and read again."""
    try:
        return _read_settings(host)
    except SimulatorUnreachable:
        if host.heartbeat_state != protocol.NMT_STATE_STOPPED:
            raise
    host.nmt(protocol.NMT_PREOPERATIONAL)
    host.poll(0.2)  # its answer, the pre-operational heartbeat
    return _read_settings(host)


def _read_settings(host: CanHost) -> settings.NodeSettings:
    """settings.read; no answer is SimulatorUnreachable (exit 3), a refusal HostError (exit 1),
    each with what to do."""
    try:
        return settings.read(host.sdo)
    except SdoTimeoutError as exc:
        raise SimulatorUnreachable(
            f"node {host.node} does not answer SDO ({exc}): is the simulator running with --can, "
            "and is the node id right? A node without an SDO server needs --no-settings"
        ) from None
    except SdoError as exc:
        raise HostError(
            f"node {host.node}'s settings cannot be read ({exc}); a node without these objects "
            "needs --no-settings"
        ) from None


def _settings_at_end(host: CanHost, before: settings.NodeSettings, out: Outcome) -> None:
    """The settings after the run, compared with those before: any difference (the counter of
    changes included) is a problem of the run, and so is a reading that failed."""
    try:
        out.settings_after = settings.read(host.sdo)
    except SdoError as exc:
        out.problems.append(
            f"the node's settings could not be read after the run ({exc}): whether they "
            "changed is unknown"
        )
        return
    out.settings_changed = settings.changes(before, out.settings_after)
    if out.settings_changed:
        out.problems.append(
            "the node's settings changed during the run: " + ", ".join(out.settings_changed)
        )


def _follow(
    args: RunOptions,
    host: CanHost,
    path: paths.LinePath | paths.CsvPath,
    record: Record,
    out: Outcome,
    cycles: int,
    dt: float,
) -> paths.Target:
    """NMT start and the stream; returns the last target sent."""
    host.start()
    if args.sync:
        host.send_sync()  # one cycle, so that the controller reports where it is
    first = host.wait_first_command()
    T0 = kernel.forward(args.robot, first.q)
    p0, R0 = T0[:3, 3].copy(), T0[:3, :3]
    latest = first
    record.start = slot = time.monotonic()
    last_progress = record.start
    target = paths.Target(p0, R0, np.zeros(6))
    # sync mode: the target in force at each SYNC not yet answered, oldest first
    unanswered: deque[paths.Target] = deque(maxlen=UNANSWERED_MAX)

    def ran_on(c: Cycle) -> paths.Target:
        """The target cycle `c` ran on: in sync mode that of the oldest SYNC not yet answered,
        else (or when every SYNC of ours is answered: another master's SYNC ran it) the newest."""
        return unanswered.popleft() if unanswered else target

    node_stalls = host.counters.emcy_by_code.get(protocol.EMCY_LOOP_STALLED, 0)

    def resume(k: int, why: str, robot_stood: bool) -> bool:
        """After a stall (the host's or the node's): continue from where the robot is, the path
        moved to it, or stop the stream (False) when an absolute path is too far away. After the
        node's stall (robot_stood) the robot stood while the path went on: a relative path is
        moved to it whatever the gap, since the robot starts from rest and the path does not."""
        nonlocal p0
        nxt = path.target(k * dt, p0, R0)
        gap = float(np.linalg.norm(_tool_position(args.robot, latest.q) - nxt.position))
        print(
            f"\nlsvd-host: {why}; the robot is {gap * 1e3:.1f} mm from the next target",
            file=sys.stderr,
        )
        if gap > args.resume_max or (robot_stood and not isinstance(path, paths.CsvPath)):
            if isinstance(path, paths.CsvPath):
                out.problems.append(
                    f"after a stall the robot was {gap * 1e3:.1f} mm from the absolute "
                    f"path (more than --resume-max): the stream stopped"
                )
                out.status = EXIT_NOT_FOLLOWED
                return False
            p0 = p0 + _tool_position(args.robot, latest.q) - nxt.position
            out.rebased += 1
        return True

    for k in range(cycles):
        slot += dt
        behind = time.monotonic() - slot
        if behind > 0:
            if args.sync:
                # the node waits for the SYNC: nothing is overdue; go on at 140 Hz from now
                slot = time.monotonic()
            elif behind > STALL_PERIODS * dt:
                # stalled: the overdue targets are not sent; resume from where the robot is
                out.stalls += 1
                out.overdue_skipped += int(behind / dt)
                got = host.drain(1.0)  # what the node said meanwhile, up to now
                slot = time.monotonic()
                for c in got:
                    record.add(c, ran_on(c))
                latest = got[-1] if got else latest
                why = f"stalled for {behind:.2f} s; {int(behind / dt)} overdue targets not sent"
                if not resume(k, why, robot_stood=False):
                    return target
        else:
            time.sleep(-behind)
        stalled = host.counters.emcy_by_code.get(protocol.EMCY_LOOP_STALLED, 0)
        if stalled > node_stalls:
            # the node's loop stalled (EMCY 0x6110): the robot stood while the path went on
            out.node_stalls += stalled - node_stalls
            node_stalls = stalled
            if not resume(k, "the node's control loop stalled (EMCY 0x6110)", robot_stood=True):
                return target
        target = path.target(k * dt, p0, R0)
        host.send_target(k, target.position, target.rotation, target.velocity)
        out.streamed += 1
        if args.sync:
            host.send_sync()
            unanswered.append(target)
        got = host.poll(dt * 0.5 if args.sync else 0.0)
        if args.sync and not got:
            out.late += 1
        for c in got:
            record.add(c, ran_on(c))
        latest = got[-1] if got else latest
        if not args.quiet and time.monotonic() - last_progress > 1.0:
            last_progress = time.monotonic()
            tty = sys.stderr.isatty()
            print(
                f"{chr(13) if tty else ''}lsvd-host: {k + 1}/{cycles} cycles, "
                f"{host.counters.cycles} received, pos_err {record.err_final * 1e3:.2f} mm   ",
                end="" if tty else "\n",
                file=sys.stderr,
                flush=True,
            )
    # the cycles still on their way: until the node holds for want of targets (the stream has
    # reached it), or the bus has been quiet for 0.2 s; 2 s at most. In sync mode, until every
    # SYNC is answered, for up to the heartbeat's three periods (the node's liveness) if longer.
    end = time.monotonic() + max(2.0, host.heartbeat_timeout if args.sync else 0.0)
    while time.monotonic() < end:
        got = host.poll(0.2)
        for c in got:
            record.add(c, ran_on(c))
        if unanswered and host.heartbeat_state in (None, protocol.NMT_STATE_OPERATIONAL):
            continue
        if not got or any(c.fault == ERR_TARGET_TIMEOUT for c in got):
            break
    return target


def _judge(args: RunOptions, out: Outcome, c: Counters | None, record: Record, cycles: int) -> None:
    """The exit status: did the robot follow the stream?"""
    if c is None:
        return
    rejected = {r: n for r, n in c.rejects.items() if r in protocol.TARGET_REJECTS}
    invalid = c.emcy_by_code.get(protocol.EMCY_INVALID_TARGET, 0)
    if rejected or invalid:
        names = ", ".join(f"{protocol.REJECT_REASONS[r]} {n}" for r, n in sorted(rejected.items()))
        out.problems.append(
            f"targets rejected by the controller ({names or f'{invalid} EMCY 0x8210'})"
        )
    if c.not_operational:
        out.problems.append(
            f"the node was not operational ({c.not_operational} heartbeats or cycles said so)"
        )
    # sync mode: one cycle per SYNC, each must come back; realtime: the node's cycle counter
    # tells the gaps (the two clocks are not locked, so the counts differ by a few)
    missing = out.streamed - record.count if args.sync and out.status == 0 else 0
    if c.lost_cycles or c.incomplete or missing > 0:
        out.problems.append(
            f"cycles missing ({c.lost_cycles} lost, {c.incomplete} incomplete, "
            f"{max(missing, 0)} fewer received than streamed)"
        )
    if out.node_stalls:
        out.problems.append(
            f"the node's control loop stalled {out.node_stalls} times (EMCY 0x6110): the robot "
            f"stood while the stream went on"
        )
    if args.max_error > 0 and record.err_max > args.max_error:
        out.problems.append(
            f"tracking error {record.err_max * 1e3:.1f} mm above --max-error "
            f"{args.max_error * 1e3:.1f} mm"
        )
    if c.settings_writes:
        out.problems.append(
            f"the node acknowledged {c.settings_writes} SDO writes to its settings from another "
            f"master ({', '.join(c.settings_write_texts)})"
        )
    if c.conflicts:
        out.problems.append(
            f"{c.conflicts} conflicting frames (not used): " + "; ".join(c.conflict_texts[:3])
        )
    if out.status == 0 and c.conflicts:
        out.status = EXIT_CONFLICT
    elif out.status == 0 and out.problems:
        out.status = EXIT_NOT_FOLLOWED


def _plot(path: Path, rows: npt.NDArray[np.float64]) -> None:
    """rows: (t, q1..q6, pos_err) per point."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = rows[:, 0]
    fig, (a, b) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for j in range(6):
        a.plot(t, rows[:, 1 + j], label=f"q{j + 1}")
    a.set_ylabel("joint command (rad)")
    a.legend(ncol=6, fontsize=8)
    a.set_title("lsvd-host: joint commands received over CAN")
    b.plot(t, 1e3 * rows[:, 7], "k")
    b.set_ylabel("|p_d - p(q_cmd)| (mm)")
    b.set_xlabel("t (s)")
    for ax in (a, b):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _summary(out: Outcome, c: Counters, record: Record, cycles: int) -> None:
    print(
        f"lsvd-host: {out.streamed} of {cycles} targets streamed, {c.cycles} cycles received "
        f"({c.lost_cycles} lost, {c.incomplete} incomplete, {out.late} late)"
    )
    print(
        f"  frames sent {c.frames_sent}, received {c.frames_received} "
        f"({c.sdo_frames} SDO, {c.unknown_frames} not for us, {c.conflicts} conflicting)"
    )
    if out.stalls or out.node_stalls:
        print(
            f"  stalls: host {out.stalls} ({out.overdue_skipped} overdue targets not sent), "
            f"node {out.node_stalls} (EMCY 0x6110); the path moved to the robot "
            f"{out.rebased} times"
        )
    print(
        f"  tracking error |p_d - p(q_cmd)|: max {record.err_max * 1e3:.2f} mm, "
        f"final {record.err_final * 1e3:.2f} mm"
    )
    print(
        f"  next_path_point: p50 {record.exec_percentile(0.5):.2f} us, max "
        f"{record.exec_max():.2f} us of the 1500 us deadline"
    )
    if c.emcy_by_code:
        print(
            "  EMCY: "
            + ", ".join(
                f"{protocol.EMCY_CODES.get(code, f'0x{code:04X}')} x{n}"
                for code, n in sorted(c.emcy_by_code.items())
            )
            + " (first: "
            + ", ".join(f"{e.text} at cycle {e.cycle}" for e in c.emcy[:4])
            + ")"
        )
    else:
        print("  EMCY: none")
    print(f"  settings: {_settings_summary(out)}")
    verdict = EXIT_CODES.get(out.status, "error")
    print(f"  exit {out.status}: {verdict}" + (f" ({out.error})" if out.error else ""))
    for problem in out.problems:
        print(f"  - {problem}")


def _settings_summary(out: Outcome) -> str:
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


def quiet_python_can(verbose: bool = False) -> None:
    """python-can logs its receive errors (with tracebacks) and the socketcand interface's
    partial reads; the host reports what matters its own way, so only ``verbose`` shows them."""
    logging.getLogger("can").setLevel(logging.DEBUG if verbose else logging.CRITICAL)


def _write(path: Path | None, text: str) -> int:
    if path is None:
        sys.stdout.write(text)
    else:
        path.write_text(text)
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    quiet_python_can(getattr(args, "verbose", False))
    try:
        if args.command == "dbc":
            return _write(args.output, protocol.database(args.node_id).as_dbc_string())
        if args.command == "eds":
            from . import eds

            return _write(args.output, eds.generate())
        return run(RunOptions.from_namespace(args), lambda: open_bus_from_namespace(args))
    except paths.PathError as exc:
        print(f"lsvd-host: {exc}", file=sys.stderr)
        return 2
    except (HostError, ValueError) as exc:
        print(f"lsvd-host: {exc}", file=sys.stderr)
        return getattr(exc, "exit_code", 1)
    except OSError as exc:
        print(f"lsvd-host: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("\nlsvd-host: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
