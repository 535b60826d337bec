"""``lsvd-run``: the main job. Starts the simulator with a socketcand server on a free loopback
port (or on SocketCAN with ``--socketcan IFNAME``), streams the paper's path from ``lsvd-host``
for 8 s in realtime, prints both summaries, writes out/run.csv, out/run.log (python-can log) and
out/run.png, and stops the simulator cleanly. With ``--sync`` (``make run SYNC=1``) the simulator
runs one control cycle per SYNC, which the host sends after each target: the joint commands then
do not depend on how fast or loaded the machine is, and ``make vcan-test`` runs the main job so
inside its emulated machine."""

from __future__ import annotations

import argparse
import io
import math
import sys
import time
from pathlib import Path
from typing import Any

from . import arguments, kernel, paths, runplot
from .errors import HostError, PlotUnavailable
from .host import open_bus
from .robot import Robot
from .session import RunOptions, run
from .simulator import Simulator, SimulatorError

README = Path(__file__).resolve().parents[2] / "README.md"


class _Tee(io.TextIOBase):
    """stdout as it is, and a copy of every line into `lines` (the run's transcript)."""

    def __init__(self, lines: list[str]) -> None:
        self.lines = lines
        self.out = sys.stdout

    def write(self, text: str) -> int:
        self.lines.append(text)
        return self.out.write(text)

    def flush(self) -> None:
        self.out.flush()

    def __enter__(self) -> _Tee:
        sys.stdout = self
        return self

    def __exit__(self, *exc: object) -> None:
        sys.stdout = self.out


def write_transcript(text: str, sync: bool) -> bool:
    """The run's transcript into README.md's block `readme-run`, with the firmware revision it
    ran; False when there is no README (an installed package)."""
    from .tools import docblock, revision  # the --docs tools, not needed for a run

    mode = "SYNC-driven (`make run SYNC=1`)" if sync else "in realtime (`make run`)"
    body = (
        f"A run {mode} at {revision.describe(revision.firmware_revision())}, written by `make "
        f"docs`:\n\n```\n{text.rstrip()}\n```"
    )
    return docblock.replace(README, "readme-run", body)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="lsvd-run", description=__doc__)
    add = parser.add_argument
    add("--sim", type=Path, default=Path("build/lsvd-sim"), help="the simulator (build/lsvd-sim)")
    add("--out", type=Path, default=Path("out"), help="output directory (out)")
    arguments.add_robot_arguments(parser, "irb2000", "the simulator's and the host's")
    add("--path", default="paper", help="paper, zebra or a CSV of poses (paper)")
    add("--duration", type=arguments.positive, default=8.0, help="seconds of streaming (8)")
    add("--sync", action="store_true", help="SYNC-driven cycles instead of 140 Hz")
    add(
        "--clik",
        type=int,
        choices=(1, 2),
        default=1,
        help="the simulator's CLIK order: 1, or 2 for the second-order CLIK of eq. (19) (1)",
    )
    add(
        "--docs",
        action="store_true",
        help="write this run's transcript into README.md's first session (with --sync: the "
        "figures repeat exactly; `make docs` does this)",
    )
    add("--socketcan", metavar="IFNAME", help="use SocketCAN (e.g. vcan0) instead of socketcand")
    arguments.add_heartbeat_argument(
        parser, "the node's heartbeat period; the host declares the link lost after three (100)"
    )
    return parser


def start_args(args: argparse.Namespace) -> list[str]:
    """Where the simulated arm starts: for a path of poses (a CSV, absolute), the configuration
    of its first pose nearest the robot's home (the firmware's closed-form IK), so that the arm
    stands on the path and the host's approach to it (``lsvd.approach``) has nothing to do; the
    robot's home otherwise (the simulator's default)."""
    path = paths.load(args.path)
    if not isinstance(path, paths.CsvPath):
        return []
    q0 = paths.start_configuration(path, args.robot, kernel.home(args.robot))
    prismatic = kernel.geometry(args.robot)["prismatic"]
    deg = [v if prismatic >> i & 1 else math.degrees(v) for i, v in enumerate(q0)]
    return ["--q0-deg", ",".join(f"{v:.9g}" for v in deg)]


def simulator_args(args: argparse.Namespace) -> list[str]:
    """lsvd-sim's options for the run: a socketcand server on a free loopback port, or
    SocketCAN; the stream scenario, until stopped; the start of a path of poses."""
    can = f"socketcan:{args.socketcan}" if args.socketcan else "socketcand:127.0.0.1:0"
    clock = "sync" if args.sync else "realtime"
    robot = (
        ("--robot-file", args.robot.file)
        if isinstance(args.robot, Robot)
        else ("--robot", args.robot)
    )
    return [
        *robot,
        *("--can", can, "--scenario", "stream", "--clock", clock),
        *("--duration", "0", "--heartbeat-ms", f"{args.heartbeat_ms:.0f}"),
        *("--clik", str(args.clik)),
        *("--log", str(args.out / "run-sim.csv")),
        *start_args(args),
    ]


def simulator_line(s: dict[str, Any]) -> str:
    """The simulator's summary (its JSON line) in one line."""
    return (
        f"lsvd-sim: {s['cycles']} cycles, exit {s['exit_reason']}, next_path_point p50 "
        f"{s['exec_us_p50']:.2f} us, p99 {s['exec_us_p99']:.2f} us, max "
        f"{s['exec_us_max']:.2f} us; period mean {s['period_us_mean']:.1f} us; "
        f"CAN: {s['can']['targets']} targets, {s['can']['rx_frames']} frames in, "
        f"{s['can']['tx_frames']} out"
    )


def _host(sim: Simulator, options: RunOptions, lines: list[str]) -> int:
    """lsvd-host's run against the simulator, its standard output copied into `lines`; the exit
    status."""
    try:
        config = sim.bus_config()
        print(f"lsvd-run: lsvd-host run {' '.join(sim.bus_args())}", file=sys.stderr)
        with _Tee(lines):
            return run(options, lambda: open_bus(**config))
    except (HostError, ValueError) as exc:  # PathError and UsageError: 2
        print(f"lsvd-run: {exc}", file=sys.stderr)
        return getattr(exc, "exit_code", 2)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    transcript: list[str] = []
    arguments.quiet_python_can()
    if not args.sim.exists():
        parser.error(f"{args.sim} not found: run `make build` first")
    args.out.mkdir(parents=True, exist_ok=True)
    try:
        sim_args = simulator_args(args)
    except ValueError as exc:  # a path that cannot be used, or the robot refused
        print(f"lsvd-run: {exc}", file=sys.stderr)
        return 2
    print("lsvd-run: lsvd-sim " + " ".join(sim_args), file=sys.stderr)
    try:
        sim = Simulator(sim_args, sim=args.sim)
    except SimulatorError as exc:
        print(f"lsvd-run: {exc}", file=sys.stderr)
        return 1
    csv, log, png = (args.out / name for name in ("run.csv", "run.log", "run.png"))
    plot = png if runplot.available() else None  # the main job runs without the tools extra
    if plot is None:
        print(f"lsvd-run: no {png}: {PlotUnavailable()}", file=sys.stderr)
    options = RunOptions(
        robot=args.robot,
        path=args.path,
        duration=args.duration,
        sync=args.sync,
        log=csv,
        can_log=log,
        plot=plot,
        heartbeat_ms=args.heartbeat_ms,
    )
    try:
        status = _host(sim, options, transcript)
    finally:
        summary = sim.stop(timeout=10)
    if summary is not None:
        line = simulator_line(summary)
        print(line)
        transcript.append(line + "\n")
    if args.docs and status == 0:
        write_transcript("".join(transcript), args.sync)
    if sim.stderr.strip():
        print(sim.stderr.strip(), file=sys.stderr)
    written = ", ".join(str(p) for p in (csv, log, plot) if p is not None)
    print(f"lsvd-run: wrote {written} ({time.strftime('%H:%M:%S')})")
    return status if sim.returncode == 0 else (status or 1)


if __name__ == "__main__":
    sys.exit(main())
