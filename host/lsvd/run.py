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
import sys
import time
from pathlib import Path

from . import cli, paths
from .host import HostError, open_bus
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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="lsvd-run", description=__doc__)
    parser.add_argument(
        "--sim", type=Path, default=Path("build/lsvd-sim"), help="the simulator (build/lsvd-sim)"
    )
    parser.add_argument("--out", type=Path, default=Path("out"), help="output directory (out)")
    parser.add_argument("--robot", default="irb2000", help="robot preset (irb2000)")
    parser.add_argument("--path", default="paper", help="paper, zebra or a CSV of poses (paper)")
    parser.add_argument(
        "--duration", type=cli.positive, default=8.0, help="seconds of streaming (8)"
    )
    parser.add_argument("--sync", action="store_true", help="SYNC-driven cycles instead of 140 Hz")
    parser.add_argument(
        "--docs",
        action="store_true",
        help="write this run's transcript into README.md's first session (with --sync: the "
        "figures repeat exactly; `make docs` does this)",
    )
    parser.add_argument(
        "--socketcan", metavar="IFNAME", help="use SocketCAN (e.g. vcan0) instead of socketcand"
    )
    parser.add_argument(
        "--heartbeat-ms",
        type=cli.positive,
        default=cli.RunOptions.heartbeat_ms,
        help="the node's heartbeat period; the host declares the link lost after three (100)",
    )
    args = parser.parse_args(argv)
    transcript: list[str] = []
    cli.quiet_python_can()
    if not args.sim.exists():
        parser.error(f"{args.sim} not found: run `make build` first")
    args.out.mkdir(parents=True, exist_ok=True)
    can = f"socketcan:{args.socketcan}" if args.socketcan else "socketcand:127.0.0.1:0"
    sim_args = [
        "--robot",
        args.robot,
        "--can",
        can,
        "--scenario",
        "stream",
        "--clock",
        "sync" if args.sync else "realtime",
        "--duration",
        "0",
        "--heartbeat-ms",
        f"{args.heartbeat_ms:.0f}",
        "--log",
        str(args.out / "run-sim.csv"),
    ]
    print("lsvd-run: lsvd-sim " + " ".join(sim_args), file=sys.stderr)
    try:
        sim = Simulator(sim_args, sim=args.sim)
    except SimulatorError as exc:
        print(f"lsvd-run: {exc}", file=sys.stderr)
        return 1
    try:
        options = cli.RunOptions(
            robot=args.robot,
            path=args.path,
            duration=args.duration,
            sync=args.sync,
            log=args.out / "run.csv",
            can_log=args.out / "run.log",
            plot=args.out / "run.png",
            heartbeat_ms=args.heartbeat_ms,
        )
        config = sim.bus_config()
        print(f"lsvd-run: lsvd-host run {' '.join(sim.bus_args())}", file=sys.stderr)
        with _Tee(transcript):
            status = cli.run(options, lambda: open_bus(**config))
    except (paths.PathError, HostError, ValueError) as exc:
        print(f"lsvd-run: {exc}", file=sys.stderr)
        status = getattr(exc, "exit_code", 2)
    finally:
        s = sim.stop(timeout=10)
    if s is not None:
        line = (
            f"lsvd-sim: {s['cycles']} cycles, exit {s['exit_reason']}, next_path_point p50 "
            f"{s['exec_us_p50']:.2f} us, p99 {s['exec_us_p99']:.2f} us, max "
            f"{s['exec_us_max']:.2f} us; period mean {s['period_us_mean']:.1f} us; "
            f"CAN: {s['can']['targets']} targets, {s['can']['rx_frames']} frames in, "
            f"{s['can']['tx_frames']} out"
        )
        print(line)
        transcript.append(line + "\n")
    if args.docs and status == 0:
        write_transcript("".join(transcript), args.sync)
    if sim.stderr.strip():
        print(sim.stderr.strip(), file=sys.stderr)
    print(
        f"lsvd-run: wrote {args.out}/run.csv, {args.out}/run.log, {args.out}/run.png "
        f"({time.strftime('%H:%M:%S')})"
    )
    return status if sim.returncode == 0 else (status or 1)


if __name__ == "__main__":
    sys.exit(main())
