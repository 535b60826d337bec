"""The host's parts on their own, without a simulator: the error hierarchy, the cycle assembly,
the heartbeat and overrun watches, the link, the judge, the summary, the plot's points and the
plot without matplotlib."""

from __future__ import annotations

import sys
import time

import can
import numpy as np
import pytest
from lsvd import cli, paths, protocol, runplot, session, wire
from lsvd.counters import Counters
from lsvd.cycles import CycleAssembler
from lsvd.emcy import Emcy, OverrunWatch
from lsvd.errors import (
    DeadlineOverrun,
    HeartbeatLost,
    HostError,
    PathError,
    PlotUnavailable,
    SimulatorError,
    UsageError,
)
from lsvd.heartbeat import HeartbeatMonitor
from lsvd.judge import Judge
from lsvd.link import Link
from lsvd.outcome import EXIT_CODES, Outcome
from lsvd.record import Record
from lsvd.sdo import SdoTimeoutError
from lsvd.summary import Summary

STATUS = {"exec_time": 1.0, "fault": 0, "regions": 0, "state": 1, "limited": 0, "reject": 0}
Q = {f"q{k}": k / 10 for k in range(1, 7)}
WRENCH = {name: 0.5 for name in ("fx", "fy", "fz", "tx", "ty", "tz")}


def _part(name: str, counter: int, cycle: int, **status: int) -> dict:
    """The signals of cycle part `name` (one of the TPDOs of lsvd.wire)."""
    values = {"counter": counter, **Q, **STATUS, **WRENCH, "cycle": cycle, **status}
    pdo = next(p for p in wire.TPDOS if p.message == name)
    return {o.signal: values[o.signal] for o in pdo.entries}


def test_every_expected_error_is_a_host_error_with_its_exit_status():
    assert issubclass(PathError, UsageError) and issubclass(PathError, ValueError)
    assert PathError("x").exit_code == UsageError.exit_code == 2
    assert paths.PathError is PathError
    assert issubclass(SdoTimeoutError, HostError) and SdoTimeoutError(0x2100, 3, 1.0).exit_code == 1
    assert issubclass(SimulatorError, RuntimeError) and issubclass(SimulatorError, HostError)
    assert (HeartbeatLost.exit_code, DeadlineOverrun.exit_code) == (4, 5)
    assert "pip install 'lsvd[tools]'" in str(PlotUnavailable())


def _cycle(asm: CycleAssembler, counter: int, cycle: int, at: float, **status: int) -> list:
    done = [
        asm.add(p.message, _part(p.message, counter, cycle, **status), at, at) for p in wire.TPDOS
    ]
    return [c for c in done if c is not None]


def test_the_parts_of_a_counter_make_one_cycle_and_gaps_are_lost_cycles():
    counters = Counters()
    asm = CycleAssembler(counters)
    (first,) = _cycle(asm, 3, 100, 10.0)
    assert first.q.tolist() == [0.1, 0.2, 0.3, 0.4, 0.5, 0.6] and first.cycle == 100
    _cycle(asm, 5, 102, 10.0 + 2 / 140)  # cycle 101 never came
    assert (counters.cycles, counters.lost_cycles, counters.conflicts) == (2, 1, 0)


def test_a_part_twice_or_a_cycle_number_that_does_not_advance_is_a_conflict():
    counters = Counters()
    asm = CycleAssembler(counters)
    asm.add("JointCommand1", _part("JointCommand1", 1, 0), 1.0, 1.0)
    asm.add("JointCommand1", {**_part("JointCommand1", 1, 0), "q1": 9.0}, 1.0, 1.0)
    assert counters.conflict_texts == ["JointCommand1 twice for counter 1 with different values"]
    _cycle(asm, 2, 50, 2.0)
    assert _cycle(asm, 3, 50, 2.01) == []  # the same number again: not the node's counter
    assert _cycle(asm, 4, 5000, 2.02) == []  # far more than 10 ms allow
    assert counters.conflicts == 3 and counters.cycles == 1


def test_parts_of_a_cycle_older_than_half_the_counters_wrap_are_incomplete():
    counters = Counters()
    asm = CycleAssembler(counters)
    asm.add("JointCommand1", _part("JointCommand1", 9, 6), 1.0, 1.0)
    _cycle(asm, 10, 7, 1.0 + 129 / 140)
    assert counters.incomplete == 1 and counters.cycles == 1


def test_an_early_heartbeat_of_another_state_is_an_answer_only_to_an_nmt_command():
    counters = Counters()
    hb = HeartbeatMonitor(1, 0.3, counters)
    hb.receive(protocol.NMT_STATE_OPERATIONAL, time.monotonic(), 100.0)
    hb.receive(protocol.NMT_STATE_STOPPED, time.monotonic(), 100.01)  # nothing asked for it
    assert counters.conflicts == 1 and hb.state == protocol.NMT_STATE_OPERATIONAL
    hb.commanded(protocol.NMT_PREOPERATIONAL, 100.02)
    hb.receive(protocol.NMT_ANSWER[protocol.NMT_PREOPERATIONAL], time.monotonic(), 100.03)
    assert counters.conflicts == 1 and hb.state == protocol.NMT_ANSWER[protocol.NMT_PREOPERATIONAL]


def test_an_early_heartbeat_after_the_nodes_heartbeat_event_is_its_own():
    """The node's EMCY 0x8130 of a heartbeat event (fault 0) announces that it leaves operational
    at once (0x1029: pre-operational or stopped); a heartbeat before that EMCY, or saying
    operational, is still another transmitter's."""
    counters = Counters()
    hb = HeartbeatMonitor(1, 0.3, counters)
    hb.receive(protocol.NMT_STATE_OPERATIONAL, time.monotonic(), 100.0)
    hb.heartbeat_event(100.02)
    hb.receive(protocol.NMT_STATE_PREOPERATIONAL, time.monotonic(), 100.01)  # before the EMCY
    assert counters.conflicts == 1
    hb.receive(protocol.NMT_STATE_PREOPERATIONAL, time.monotonic(), 100.021)
    assert counters.conflicts == 1 and hb.state == protocol.NMT_STATE_PREOPERATIONAL
    hb.heartbeat_event(100.03)
    hb.receive(protocol.NMT_STATE_OPERATIONAL, time.monotonic(), 100.031)  # not what it says
    assert counters.conflicts == 2


def test_silence_longer_than_the_timeout_is_a_lost_heartbeat_named_with_the_link_error():
    hb = HeartbeatMonitor(1, 0.3, Counters())
    hb.check(False, 0.0, 0.0, None)  # no heartbeat yet: nothing to lose
    hb.receive(protocol.NMT_STATE_OPERATIONAL, time.monotonic() - 0.5, 100.0)
    with pytest.raises(HeartbeatLost, match=r"none from node 1 for 5\d\d ms.*link reports: gone"):
        hb.check(False, 0.0, 0.0, None, OSError("gone"))
    # a backlog is judged by the bus's clock: 0.1 s after the heartbeat, the node lives
    hb.check(True, 100.1, 100.1, None)
    with pytest.raises(HeartbeatLost, match="while its cycles still arrive"):
        hb.check(True, 100.4, 100.35, None)


def test_an_overrun_ends_the_run_only_when_the_node_confirms_it():
    counters = Counters()
    watch = OverrunWatch(1, counters)
    watch.emcy(Emcy(protocol.EMCY_DEADLINE, 0, 0, 40, 1700, time.monotonic()))
    watch.cycle(39, protocol.STATE_ABORTED)  # an earlier cycle: not yet
    watch.cycle(41, 1)  # the node runs on: another transmitter's EMCY
    assert counters.conflicts == 1 and watch.pending is None
    watch.emcy(Emcy(protocol.EMCY_DEADLINE, 0, 0, 50, 1700, time.monotonic()))
    with pytest.raises(DeadlineOverrun, match="cycle 50: the call took 1700 us"):
        watch.cycle(50, protocol.STATE_ABORTED)
    watch.emcy(Emcy(protocol.EMCY_DEADLINE, 0, 0, 60, 1700, time.monotonic() - 1.0))
    with pytest.raises(DeadlineOverrun):
        watch.check(protocol.NMT_STATE_STOPPED)  # no Status came; the heartbeat says stopped


class _DeadBus(can.BusABC):
    def __init__(self) -> None:
        super().__init__(channel="dead")

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        raise can.CanOperationError("link down")

    def _recv_internal(self, timeout: float | None) -> tuple[None, bool]:
        raise can.CanOperationError("link down")


def test_the_link_keeps_a_failure_of_the_bus_instead_of_raising_it():
    counters = Counters()
    seen: list[can.Message] = []
    with _DeadBus() as bus:
        link = Link(bus, 1, counters, seen.append)
        link.send_message("SYNC")
        assert link.recv(0.01) is None
    assert isinstance(link.error, can.CanError) and counters.frames_sent == 0 and not seen


def _record(errors: list[float]) -> Record:
    record = Record("irb2000", 0.0, plot=runplot.Decimated(enabled=False))
    record.count, record.err_max = len(errors), max(errors, default=0.0)
    return record


def test_the_judge_keeps_an_error_and_otherwise_tells_conflicts_from_other_problems():
    judge = Judge(max_error=0.05, sync=True)
    out = Outcome(streamed=10)
    judge(out, Counters(), _record([0.01] * 10))
    assert (out.status, out.problems) == (0, [])
    out = Outcome(streamed=10)
    judge(out, Counters(), _record([0.01] * 8 + [0.06]))
    assert out.status == 6
    assert out.problems == [
        "cycles missing (0 lost, 0 incomplete, 1 fewer received than streamed)",
        "tracking error 60.0 mm above --max-error 50.0 mm",
    ]
    c = Counters(not_operational=2)
    c.add_conflict("Status twice for counter 3")
    out = Outcome(streamed=10)
    judge(out, c, _record([0.01] * 10))
    assert out.status == 7 and len(out.problems) == 2
    out = Outcome(streamed=10)
    out.failed(4, "heartbeat lost")
    judge(out, c, _record([0.01]))
    assert out.status == 4 and not any("fewer received" in p for p in out.problems)
    out = Outcome()
    judge(out, None, _record([]))  # the bus never opened
    assert (out.status, out.problems) == (0, [])


def test_the_summary_names_the_exit_status_the_error_and_each_problem():
    c = Counters(cycles=3, frames_sent=12)
    c.add_emcy(Emcy(protocol.EMCY_INVALID_TARGET, 0, 0, 7, 0, 0.0))
    out = Outcome(streamed=3, status=3, error="not reachable", problems=["one", "two"])
    lines = Summary(out, c, _record([0.002]), 4).lines()
    assert lines[0] == (
        "lsvd-host: 3 of 4 targets streamed, 3 cycles received (0 lost, 0 incomplete, 0 late)"
    )
    assert lines[4].startswith("  EMCY: ") and "at cycle 7" in lines[4]
    assert lines[5] == "  settings: not read"
    assert lines[6] == f"  exit 3: {EXIT_CODES[3]} (not reachable)"
    assert lines[7:] == ["  - one", "  - two"]


def test_the_plots_points_stay_within_their_cap_evenly_spread():
    points = runplot.Decimated(cap=8)
    for k in range(100):
        points.add(float(k), np.zeros(6), 0.0)
    t = points.rows[:, 0]
    assert len(t) <= 8 and t[0] == 0.0 and t[-1] >= 90
    assert np.all(np.diff(t) == np.diff(t)[0])


def test_a_plot_without_matplotlib_is_refused_before_the_bus_is_opened(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib: ImportError
    monkeypatch.setattr(runplot, "available", lambda: False)
    with pytest.raises(PlotUnavailable):
        runplot.draw(tmp_path / "p.png", np.zeros((2, 8)))

    def never() -> can.BusABC:
        raise AssertionError("the bus was opened")

    with pytest.raises(PlotUnavailable):
        session.run(session.RunOptions(plot=tmp_path / "p.png"), never)
    monkeypatch.setattr(cli, "open_bus_from_namespace", lambda args: never())
    assert cli.main(["run", "--plot", str(tmp_path / "p.png")]) == 1
    assert not (tmp_path / "p.png").exists()
