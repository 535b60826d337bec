"""``lsvd.record``: the cycles a run received, each against the target it ran on: a row of the
CSV as it arrives (with the measured wrench, N and N m, sensor frame), running statistics (the
tracking error, the controller's execution time, the push of a --force run),
and the points of the plot, all in bounded memory however long the run."""

from __future__ import annotations

import csv
import math
from typing import IO, Any

import numpy as np

from . import kernel, paths
from .cycles import WRENCH_SIGNALS, Cycle
from .force import ForceOptions, ForceStats
from .robot import Robot
from .runplot import Decimated

EXEC_BINS = 65537  # the wire's execution time, in its 0.125 us steps, up to 8192 us
DT = 1.0 / kernel.defaults().rate_hz  # the node's period, s


def command_error(
    robot: str | Robot,
    q_cmd: object,
    target: paths.Target,
    dt: float = DT,
    press: ForceOptions | None = None,
) -> float:
    """The tracking error of a cycle's command, m: |p_d + v_d dt - p(q_cmd)|. The joint command
    q_cmd of the cycle that ran on ``target`` is reached one period ``dt`` (s) later, when the
    target has moved on by its feed-forward velocity v_d: the command is measured against that,
    not against p_d, which would count the path's own progress over the period as error. With
    ``press``, the error across the push: along its direction the force, not the path, sets
    the position (force.h), so that component is left out."""
    T = kernel.forward(robot, q_cmd)
    ahead = target.position + np.asarray(target.velocity[:3]) * dt
    e = T[:3, 3] - ahead
    if press is not None:
        d = press.direction(T)
        e = e - (e @ d) * d
    return float(np.linalg.norm(e))


class Record:
    """The received cycles of robot ``robot``: written to ``csv_file`` (if any) as they arrive,
    summarised in bounded memory. ``start``: the time (time.monotonic()) of the CSV's t = 0;
    ``dt``: the node's period (s), after which a command is reached."""

    def __init__(
        self,
        robot: str | Robot,
        start: float,
        csv_file: IO[str] | None = None,
        plot: Decimated | None = None,
        dt: float = DT,
    ) -> None:
        self.robot = robot
        self.dt = dt
        self.start = start
        self.csv_file = csv_file
        self.writer: csv.DictWriter[str] | None = None
        self.count = 0
        self.err_max = 0.0
        self.err_final = float("nan")
        self.exec_hist = np.zeros(EXEC_BINS, np.int64)
        self.plot = plot if plot is not None else Decimated()
        self.force: ForceStats | None = None  # the push of a --force run (press)

    def press(self, options: ForceOptions) -> None:
        """The run presses: each cycle's push along the setpoint is counted (ForceStats)."""
        self.force = ForceStats(options)

    def error(self, q_cmd: object, target: paths.Target) -> float:
        """The tracking error of a command (``command_error``), across the push of a press."""
        press = self.force.options if self.force is not None else None
        return command_error(self.robot, q_cmd, target, self.dt, press)

    def add(self, c: Cycle, target: paths.Target) -> None:
        """Cycle ``c``, which ran on ``target``: its tracking error (``command_error``)."""
        err = self.error(c.q, target)
        row = self._row(c, err)
        self.count += 1
        self.err_max = max(self.err_max, err)
        self.err_final = err
        self.exec_hist[min(round(c.exec_us * 8), EXEC_BINS - 1)] += 1  # the wire's 0.125 us
        self.plot.add(row["t"], c.q, err)
        if self.force is not None and c.wrench is not None:
            self.force.add(self.force.options.push(self.robot, c.q, c.wrench))
        if self.csv_file is not None:
            if self.writer is None:
                self.writer = csv.DictWriter(self.csv_file, fieldnames=list(row))
                self.writer.writeheader()
            self.writer.writerow(row)

    def _row(self, c: Cycle, err: float) -> dict[str, Any]:
        """The CSV row of cycle ``c``, with its tracking error ``err``."""
        row: dict[str, Any] = {"t": c.received - self.start, "cycle": c.cycle, "counter": c.counter}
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
        wrench = c.wrench if c.wrench is not None else np.zeros(6)
        row.update({name: float(v) for name, v in zip(WRENCH_SIGNALS, wrench, strict=True)})
        return row

    def exec_percentile(self, p: float) -> float:
        if self.count == 0:
            return float("nan")
        rank = max(1, math.ceil(p * self.count))
        return float(np.searchsorted(np.cumsum(self.exec_hist), rank)) / 8

    def exec_max(self) -> float:
        nz = np.nonzero(self.exec_hist)[0]
        return float(nz[-1]) / 8 if len(nz) else float("nan")
