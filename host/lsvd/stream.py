"""``lsvd.stream``: a path streamed to the node, a target every 1/140 s, each cycle the node
answers recorded against the target it ran on.

The host never bursts: when it falls behind by more than ``STALL_PERIODS`` periods (it was
stopped, or starved of CPU) it does not send the overdue targets. The path's time is the time of
the targets sent, so the stream resumes where it stopped, which is where the robot held (the
controller holds once targets stop); if the robot is farther than ``resume_max`` from the next
target, a relative path (the paper's, the Zebra-0's) is moved to start from where the robot is,
and an absolute path (a CSV) stops the stream, a problem of the run (exit status 6). After the
node's own stall (EMCY 0x6110) the robot stood while the path went on: a relative path is moved
to it whatever the gap.

In sync mode the node runs one cycle per SYNC, on the newest target it has, so nothing is ever
overdue: every target goes with its SYNC, and a host that falls behind slows the stream without
skipping any. Each cycle is recorded against the target it ran on, the one sent before the
oldest SYNC not yet answered (the node answers them in the order sent), however late the answer
comes: the joint commands, the tracking error and the exit status then depend neither on how fast
the host or the node runs nor on the load of their machine.

Several nodes on one bus (a cell of arms, :class:`Streams`) are streamed on one clock: each
period a target of each node, then in sync mode one SYNC, which runs one cycle of every node, so
that each node's cycles are those it would run alone on its own bus with the same targets.

An absolute path (a CSV of poses) starts where it starts, not where the arm stands: before it the
stream brings the arm to its start pose (``lsvd.approach``: a joint-space move to the IK solution
nearest where the arm is, within the joint and tool limits), and the path's own clock starts
after it. The approach's cycles are counted apart from the path's (``Outcome.approach_*``; the
CSV, the plot and the path's tracking error begin with the path). In a cell the paths start
together, on the one clock: each node approaches its own start, and one that arrives early (or
needs no approach) holds its pose until the longest approach ends. ``approach=False``
(``--no-approach``) streams the path at once, as it starts."""

from __future__ import annotations

import sys
import time
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

import numpy as np
import numpy.typing as npt

from . import kernel, paths, protocol
from .approach import Approach, Limits, plan
from .cycles import Cycle
from .errors import UsageError
from .host import Host
from .outcome import EXIT_NOT_FOLLOWED, Outcome
from .record import Record
from .robot import Robot

T = TypeVar("T")
RATE_HZ = kernel.defaults().rate_hz  # the node's sample rate, from the firmware
STALL_PERIODS = 5  # behind by more than this: a stall, the overdue targets are not sent
UNANSWERED_MAX = 256  # sync mode: SYNCs awaiting their cycle that are remembered (1.8 s at 140 Hz)
ERR_TARGET_TIMEOUT = 4  # the controller's code: no target for too many cycles
PROGRESS_EVERY = 1.0  # s between progress lines
TAIL_QUIET = 0.2  # s of a quiet bus that ends the stream's tail
TAIL_MAX = 2.0  # s: the longest tail (in sync mode, at least the heartbeat's timeout)


class Progress:
    """The progress line on standard error, at most once a second; none when ``quiet``. On a
    terminal it is one line rewritten in place, which :meth:`end` closes."""

    def __init__(self, quiet: bool) -> None:
        self.quiet = quiet
        self.last = time.monotonic()

    def update(self, k: int, cycles: int, received: int, err: float) -> None:
        if self.quiet or time.monotonic() - self.last <= PROGRESS_EVERY:
            return
        self.last = time.monotonic()
        tty = sys.stderr.isatty()
        print(
            f"{chr(13) if tty else ''}lsvd-host: {k + 1}/{cycles} cycles, "
            f"{received} received, pos_err {err * 1e3:.2f} mm   ",
            end="" if tty else "\n",
            file=sys.stderr,
            flush=True,
        )

    def end(self) -> None:
        if not self.quiet and sys.stderr.isatty():
            print(file=sys.stderr)


class Streamer:
    """Streams ``path`` through ``host`` for robot ``robot``, recording each cycle received in
    ``record`` and how the stream went in ``out``. ``sync``: a SYNC after each target;
    ``resume_max`` (m): the farthest the robot may be from the next target after a stall for
    the stream to resume as it was; ``approach``: an absolute path is preceded by the move to
    its start (``lsvd.approach``)."""

    def __init__(
        self,
        host: Host,
        path: paths.TargetPath,
        robot: str | Robot,
        record: Record,
        out: Outcome,
        *,
        sync: bool = False,
        resume_max: float = 0.05,
        progress: Progress | None = None,
        rate_hz: float = RATE_HZ,
        approach: bool = True,
    ) -> None:
        self.host = host
        self.path = path
        self.robot = robot
        self.record = record
        self.out = out
        self.sync = sync
        self.resume_max = resume_max
        self.progress = progress if progress is not None else Progress(quiet=True)
        self.dt = 1.0 / rate_hz
        self.p0 = np.zeros(3)
        self.R0 = np.eye(3)
        self.target = paths.Target(self.p0, self.R0, np.zeros(6))
        self.k = 0  # the number of the last target sent
        self.approaching = False  # the newest target sent is the approach's (or its hold)
        self.approach = approach
        self.move: Approach | None = None  # the move to the start, once planned
        self.move_start = 0  # the period at which it starts (later when it starts again)
        self.start: tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]] | None = None
        self.limits: Limits | None = None  # those the approach keeps
        self.lead = 0  # the periods before the path's t = 0: the cell's longest approach
        self.latest: Cycle | None = None  # the newest cycle received: where the robot is
        self.node_stalls = 0  # the node's EMCY 0x6110 seen so far
        # sync mode: the target in force at each SYNC not yet answered (and whether it is the
        # approach's), oldest first
        self.unanswered: deque[tuple[paths.Target, bool]] = deque(maxlen=UNANSWERED_MAX)

    def run(self, cycles: int) -> paths.Target:
        """NMT start, then ``cycles`` targets, then the cycles still on their way; returns the
        last target sent (the stream stops early when an absolute path cannot resume)."""
        return Streams([self], self.progress).run(cycles)[0]

    def begin(self) -> None:
        """After NMT start (and in sync mode the first SYNC): the robot's pose, from which a
        relative path starts, and for an absolute one the approach to its start. Raises
        PathError when the start has no joint configuration within the limits."""
        self.latest = self.host.wait_first_command()
        T0 = kernel.forward(self.robot, self.latest.q)
        self.p0, self.R0 = T0[:3, 3].copy(), T0[:3, :3]
        self.target = paths.Target(self.p0, self.R0, np.zeros(6))
        self.node_stalls = self.host.counters.emcy_by_code.get(protocol.EMCY_LOOP_STALLED, 0)
        self.start = paths.start_pose(self.path) if self.approach else None
        if self.start is not None:
            self.limits = Limits.of(self.robot, self.out.settings_before)
            self.move = plan(self.robot, self.latest.q, self.start, self.limits, self.dt)
        if self.move is not None:
            m = self.move
            self.out.approach_seconds, self.out.approach_distance = m.duration, m.distance
            self.out.approach_turn = m.turn
            print(
                f"lsvd-host: approach of node {self.host.node}: {m.duration:.2f} s joint move "
                f"to the path's start, {m.distance * 1e3:.0f} mm and "
                f"{np.degrees(m.turn):.0f} degrees away",
                file=sys.stderr,
                flush=True,
            )

    @property
    def approach_end(self) -> int:
        """The period at which this stream's approach ends (0: none)."""
        return self.move_start + self.move.cycles(self.dt) if self.move is not None else 0

    def planned(self, k: int) -> tuple[paths.Target, bool]:
        """The target of period ``k`` of the stream, and whether it is the approach's: before
        ``lead`` the approach (held at its end, or the pose the arm stood at when it has none),
        then the path at t = (k - lead) / rate."""
        if k < self.lead:
            if self.move is None:
                return paths.Target(self.p0, self.R0, np.zeros(6)), True
            return self.move.target((k + 1 - self.move_start) * self.dt), True
        return self.path.target((k - self.lead) * self.dt, self.p0, self.R0), False

    def _approach_again(self, k: int) -> None:
        """A stall in the approach left the robot too far from it: the approach starts again at
        period ``k``, from where the robot is (the cell's paths then start when it ends)."""
        assert self.latest is not None and self.start is not None and self.move is not None
        again = plan(self.robot, self.latest.q, self.start, self.limits, self.dt)
        if again is None:  # at the start already: the old move's end holds it there
            self.move_start = k - self.move.cycles(self.dt)
        else:
            self.move, self.move_start = again, k
        self.out.approach_restarts += 1
        print(
            f"lsvd-host: the approach of node {self.host.node} starts again from where the robot "
            f"is ({self.move.duration:.2f} s)",
            file=sys.stderr,
        )

    def host_stalled(self, k: int, behind: float, overdue: int) -> bool:
        """The host fell ``behind`` s (``overdue`` targets) before target ``k``: what the node
        said meanwhile is read, and the stream resumes from where the robot is. False: the
        stream stops."""
        self.out.stalls += 1
        self.out.overdue_skipped += overdue
        self._record(self.host.drain(1.0))  # what the node said meanwhile, up to now
        why = f"stalled for {behind:.2f} s; {overdue} overdue targets not sent"
        return self._resume(k, why, robot_stood=False)

    def after_node_stall(self, k: int) -> bool:
        """The node's loop stalled (EMCY 0x6110) since the last target: the robot stood while
        the path went on. False: the stream stops."""
        stalled = self.host.counters.emcy_by_code.get(protocol.EMCY_LOOP_STALLED, 0)
        if stalled <= self.node_stalls:
            return True
        self.out.node_stalls += stalled - self.node_stalls
        self.node_stalls = stalled
        return self._resume(k, "the node's control loop stalled (EMCY 0x6110)", robot_stood=True)

    def _resume(self, k: int, why: str, robot_stood: bool) -> bool:
        """After a stall (the host's or the node's): continue from where the robot is, the path
        moved to it, or stop the stream (False) when an absolute path is too far away. After the
        node's stall (robot_stood) the robot stood while the path went on: a relative path is
        moved to it whatever the gap, since the robot starts from rest and the path does not.
        In the approach to an absolute path's start, the approach starts again from the robot
        when the gap is more than ``resume_max``."""
        nxt = self.planned(k)[0]
        gap = float(np.linalg.norm(self._tool_position() - nxt.position))
        print(
            f"\nlsvd-host: {why}; the robot is {gap * 1e3:.1f} mm from the next target",
            file=sys.stderr,
        )
        if gap > self.resume_max and k < self.lead and self.move is not None:
            self._approach_again(k)
        elif gap > self.resume_max or (robot_stood and not self.path.absolute):
            if self.path.absolute:
                self.out.problems.append(
                    f"after a stall the robot was {gap * 1e3:.1f} mm from the absolute "
                    f"path (more than --resume-max): the stream stopped"
                )
                self.out.status = EXIT_NOT_FOLLOWED
                return False
            self.p0 = self.p0 + self._tool_position() - nxt.position
            self.out.rebased += 1
        return True

    def _tool_position(self) -> npt.NDArray[np.float64]:
        """Where the robot's tool is, by the newest joint command received."""
        assert self.latest is not None, "the stream has begun"
        return kernel.forward(self.robot, self.latest.q)[:3, 3]

    def send(self, k: int) -> None:
        """Target ``k`` of the stream (in sync mode its SYNC follows: :meth:`synced`); the
        path's first restarts the record's clock (the CSV's t = 0)."""
        self.k = k
        self.target, self.approaching = self.planned(k)
        if k == self.lead:
            self.record.start = time.monotonic()
        self.host.send_target(k, self.target.position, self.target.rotation, self.target.velocity)
        if self.approaching:
            self.out.approach_streamed += 1
        else:
            self.out.streamed += 1

    def retarget(self, goals: Sequence[Any]) -> None:
        """New goals for a path that takes them (``lsvd.waypoints.WaypointPath.retarget``:
        ``goals`` a list of ``Waypoint``), from the time of the last target sent: the targets
        after it follow the new goals, continuing the motion. Safe from another thread than
        the stream's. Raises PathError for goals refused (the path is then unchanged), and
        UsageError for a path without goals."""
        retarget = getattr(self.path, "retarget", None)
        if retarget is None:
            raise UsageError("only a waypoints path takes new goals")
        retarget(max(self.k - self.lead, 0) * self.dt, goals)

    def synced(self) -> None:
        """A SYNC went out after the target: the next cycle not yet received runs on it."""
        self.unanswered.append((self.target, self.approaching))

    def receive(self, expected: bool) -> None:
        """The cycles that have arrived, recorded; in sync mode, when one is ``expected``, a
        wait of half a period for it, and a SYNC still unanswered then is late."""
        got = self.host.poll(self.dt * 0.5 if self.sync and expected else 0.0)
        if self.sync and expected and not got:
            self.out.late += 1
        self._record(got)

    def _record(self, got: list[Cycle]) -> None:
        """The cycles received, each against the target it ran on."""
        for c in got:
            target, approaching = self._ran_on()
            if approaching:
                self._approach_cycle(c, target)
            else:
                self.record.add(c, target)
        if got:
            self.latest = got[-1]

    def _approach_cycle(self, c: Cycle, target: paths.Target) -> None:
        """A cycle of the approach: counted, and its tracking error, apart from the path's."""
        err = self.record.error(c.q, target)
        self.out.approach_cycles += 1
        self.out.approach_err_max = max(self.out.approach_err_max, err)

    def _ran_on(self) -> tuple[paths.Target, bool]:
        """The target the next cycle received ran on, and whether it is the approach's: in sync
        mode that of the oldest SYNC not yet answered, else (or when every SYNC of ours is
        answered: another master's SYNC ran it) the newest."""
        return self.unanswered.popleft() if self.unanswered else (self.target, self.approaching)

    def tail(self) -> None:
        """The cycles still on their way: until the node holds for want of targets (the stream
        has reached it), or the bus has been quiet for TAIL_QUIET; TAIL_MAX at most. In sync
        mode, until every SYNC is answered, for up to the heartbeat's three periods (the node's
        liveness) if longer."""
        host = self.host
        end = time.monotonic() + max(TAIL_MAX, host.heartbeat_timeout if self.sync else 0.0)
        while time.monotonic() < end:
            got = host.poll(TAIL_QUIET)
            self._record(got)
            if self.unanswered and host.heartbeat_state in (None, protocol.NMT_STATE_OPERATIONAL):
                continue
            if not got or any(c.fault == ERR_TARGET_TIMEOUT for c in got):
                break


class Streams:
    """Several streamers, each of its own node on one bus (a cell of arms), on one clock: a
    target of each every 1/140 s, and in sync mode one SYNC after them, which runs a cycle of
    every node; then each node's cycles are read. One streamer is ``lsvd-host run`` with one node.
    A streamer whose stream stops (an absolute path that cannot resume) sends no more targets;
    the others go on. An error of one node's host (HostError) ends the stream of all, marked as
    that node's (``Host.errors_named``). Every path starts at one period, ``lead``: when the last
    node's approach to its start ends; a node whose approach ended earlier, or that has none,
    holds its pose until then."""

    def __init__(self, streamers: Sequence[Streamer], progress: Progress | None = None) -> None:
        self.streamers = list(streamers)
        first = self.streamers[0]
        self.sync = first.sync
        self.dt = first.dt
        self.progress = progress if progress is not None else first.progress
        self.slot = 0.0  # when the next targets are due (time.monotonic())
        self.active = [True] * len(self.streamers)  # the streams not stopped
        self.lead = 0  # the period of every path's t = 0: when the last approach ends

    def run(self, cycles: int) -> list[paths.Target]:
        """NMT start of every node, the approaches to the absolute paths' starts (the longest
        sets when every path starts), then ``cycles`` targets of each path, then the cycles
        still on their way; returns each stream's last target."""
        self._begin()
        self._lead()
        k = 0
        while k < self.lead + cycles:  # the lead grows when an approach starts again
            if not self._period(k):
                break
            if k >= self.lead:
                self._progress(k - self.lead, cycles)
            k += 1
        self._for_active(Streamer.tail)  # a stream that stopped has no tail
        return [s.target for s in self.streamers]

    def _period(self, k: int) -> bool:
        """Period ``k``: when it is due, the targets, the SYNC, the cycles received. False:
        every stream stopped."""
        if not self._keep_pace(k):
            return False
        self._for_active(lambda s: s.after_node_stall(k), stop_on_false=True)
        if not any(self.active):
            return False
        self._lead()  # an approach that started again after a stall
        self._for_active(lambda s: s.send(k))
        if self.sync:
            self.streamers[0].host.send_sync()  # one SYNC: a cycle of every node
            self._for_active(Streamer.synced)
        for i, s in enumerate(self.streamers):
            with s.host.errors_named():
                s.receive(expected=self.active[i])
        return True

    def _lead(self) -> None:
        """The period at which every path starts: when the last approach ends (later when one
        starts again after a stall)."""
        self.lead = max(self.lead, *(s.approach_end for s in self.streamers))
        for s in self.streamers:
            s.lead = self.lead

    def _begin(self) -> None:
        """NMT start of every node, in sync mode one SYNC (so that each controller reports where
        it is), and each node's first cycle; the clock starts then."""
        self._each(lambda s: s.host.start())
        if self.sync:
            self.streamers[0].host.send_sync()
        self._each(Streamer.begin)
        start = time.monotonic()
        for s in self.streamers:
            s.record.start = start
        self.slot = self.progress.last = start

    def _keep_pace(self, k: int) -> bool:
        """Wait until the targets ``k`` are due. In sync mode a host behind goes on at 140 Hz
        from now (the nodes wait for the SYNC); in realtime one behind by more than
        STALL_PERIODS skips the overdue targets, each stream resuming from where its robot is.
        False: every stream stopped."""
        self.slot += self.dt
        behind = time.monotonic() - self.slot
        if behind <= 0:
            time.sleep(-behind)
            return True
        if self.sync:  # the nodes wait for the SYNC: nothing is overdue
            self.slot = time.monotonic()
            return True
        if behind <= STALL_PERIODS * self.dt:
            return True
        overdue = int(behind / self.dt)
        self._for_active(lambda s: s.host_stalled(k, behind, overdue), stop_on_false=True)
        self.slot = time.monotonic()
        return any(self.active)

    def _progress(self, k: int, cycles: int) -> None:
        received = sum(s.host.counters.cycles for s in self.streamers)
        errors = [s.record.err_final for s in self.streamers if s.record.count]
        self.progress.update(k, cycles, received, max(errors, default=float("nan")))

    def _each(self, fn: Callable[[Streamer], T]) -> list[T]:
        """``fn`` of every streamer in turn, its host's errors marked as its node's."""
        done = []
        for s in self.streamers:
            with s.host.errors_named():
                done.append(fn(s))
        return done

    def _for_active(self, fn: Callable[[Streamer], object], stop_on_false: bool = False) -> None:
        """``fn`` of every streamer whose stream goes on; with ``stop_on_false`` a False from it
        stops that stream."""
        for i, s in enumerate(self.streamers):
            if self.active[i]:
                with s.host.errors_named():
                    if fn(s) is False and stop_on_false:
                        self.active[i] = False
