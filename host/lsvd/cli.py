"""``lsvd-host``: stream Cartesian targets to the lsvd controller over CAN and record what it
does. Bus configuration follows python-can's tools: ``-i/--interface``, ``-c/--channel``,
``--bus-kwargs KEY=VALUE ...``, or python-can's config file and CAN_* environment variables."""

from __future__ import annotations

import argparse
import csv
import logging
import math
import sys
import time
from pathlib import Path
from typing import Any

import can
import numpy as np

from . import kernel, paths
from .host import Cycle, HostError, open_bus
from .host import Host as CanHost

RATE_HZ = 140.0


def _bus_kwargs(items: list[str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise argparse.ArgumentTypeError(f"--bus-kwargs takes KEY=VALUE, got {item!r}")
        key, value = item.split("=", 1)
        if value.isdigit():
            out[key] = int(value)
        elif value.lower() in ("true", "false"):
            out[key] = value.lower() == "true"
        else:
            out[key] = value
    return out


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="lsvd-host",
        description="Host of the lsvd controller over CAN (python-can): streams Cartesian targets "
        "at 140 Hz, receives joint commands, status, EMCY and heartbeat.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser(
        "run",
        help="stream a path and record the controller's answers",
        description="Stream a path to the controller and record its answers. "
        "Exit status: 0 ok, 1 error, 2 bad arguments, 3 simulator not "
        "reachable, 4 heartbeat lost, 5 deadline overrun (EMCY 0x6100).",
    )
    run.add_argument("-i", "--interface", help="python-can interface (socketcand, socketcan, ...)")
    run.add_argument("-c", "--channel", help="python-can channel (the bus name, e.g. vcan0)")
    run.add_argument(
        "--bus-kwargs",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="more can.Bus arguments, e.g. host=127.0.0.1 port=29536",
    )
    run.add_argument("--node-id", type=int, default=1, help="CANopen node id (1)")
    run.add_argument("--robot", default="irb2000", help="robot preset, for the tracking error")
    run.add_argument(
        "--path",
        default="paper",
        help="paper, zebra, or a CSV of poses (t,x,y,z,qw,qx,qy,qz[,vx..wz])",
    )
    run.add_argument("--duration", type=float, default=8.0, help="seconds (8)")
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
        type=float,
        default=100.0,
        help="the node's heartbeat period; lost after three (100)",
    )
    run.add_argument("--quiet", action="store_true", help="no progress line")
    run.add_argument(
        "-v",
        "--verbose",
        action="store_true",
        help="show python-can's own log messages (they include tracebacks)",
    )
    return parser


def run(args: argparse.Namespace) -> int:
    path = paths.load(args.path)  # PathError before touching the bus
    if not (args.duration > 0 and math.isfinite(args.duration)):
        raise HostError("--duration must be a finite number > 0")
    kernel.c_robot(args.robot)  # an unknown robot fails here, with the list of presets
    logger = can.Logger(str(args.can_log)) if args.can_log else None
    rows: list[dict[str, float]] = []
    cycles = round(args.duration * RATE_HZ)
    dt = 1.0 / RATE_HZ
    late = 0
    status = 0
    bus = open_bus(args.interface, args.channel, **_bus_kwargs(args.bus_kwargs))
    try:
        with (
            bus,
            CanHost(
                bus, args.node_id, heartbeat_timeout=3 * args.heartbeat_ms / 1e3, on_message=logger
            ) as host,
        ):
            host.start()
            if args.sync:
                host.send_sync()  # one cycle, so that the controller reports where it is
            first = host.wait_first_command()
            T0 = kernel.forward(args.robot, first.q)
            p0, R0 = T0[:3, 3], T0[:3, :3]
            start = time.monotonic()
            last_progress = start
            sent_target = paths.Target(p0, R0, np.zeros(6))
            for k in range(cycles):
                wake = start + k * dt
                pause = wake - time.monotonic()
                if pause > 0:
                    time.sleep(pause)
                sent_target = path.target(k * dt, p0, R0)
                host.send_target(
                    k, sent_target.position, sent_target.rotation, sent_target.velocity
                )
                if args.sync:
                    host.send_sync()
                got = host.poll(dt * 0.5 if args.sync else 0.0)
                if args.sync and not got:
                    late += 1
                rows.extend(_row(c, start, sent_target, args.robot) for c in got)
                if not args.quiet and time.monotonic() - last_progress > 1.0:
                    last_progress = time.monotonic()
                    err = rows[-1]["pos_err"] if rows else float("nan")
                    tty = sys.stderr.isatty()
                    print(
                        f"{chr(13) if tty else ''}lsvd-host: {k + 1}/{cycles} cycles, "
                        f"{host.counters.cycles} received, pos_err {err * 1e3:.2f} mm   ",
                        end="" if tty else "\n",
                        file=sys.stderr,
                        flush=True,
                    )
            rows.extend(_row(c, start, sent_target, args.robot) for c in host.poll(0.2))
            counters = host.counters
    except HostError as exc:
        print(f"\nlsvd-host: {exc}", file=sys.stderr)
        status = exc.exit_code
        counters = None
    finally:
        if logger is not None:
            logger.stop()
    if not args.quiet and sys.stderr.isatty():
        print(file=sys.stderr)
    if args.log and rows:
        _write_csv(args.log, rows)
    if args.plot and rows:
        _plot(args.plot, rows)
    if counters is not None:
        _summary(counters, rows, cycles, late)
    return status


def _row(c: Cycle, start: float, target: paths.Target, robot: str) -> dict[str, float]:
    T = kernel.forward(robot, c.q)
    row = {"t": c.received - start, "cycle": c.cycle, "counter": c.counter}
    row.update({f"q{j + 1}": float(c.q[j]) for j in range(6)})
    row.update(
        {
            "exec_us": c.exec_us,
            "fault": c.fault,
            "regions": c.regions,
            "state": c.state,
            "limited": c.limited,
            "pos_err": float(np.linalg.norm(T[:3, 3] - target.position)),
        }
    )
    return row


def _write_csv(path: Path, rows: list[dict[str, float]]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def _plot(path: Path, rows: list[dict[str, float]]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.array([r["t"] for r in rows])
    fig, (a, b) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for j in range(6):
        a.plot(t, [r[f"q{j + 1}"] for r in rows], label=f"q{j + 1}")
    a.set_ylabel("joint command (rad)")
    a.legend(ncol=6, fontsize=8)
    a.set_title("lsvd-host: joint commands received over CAN")
    b.plot(t, 1e3 * np.array([r["pos_err"] for r in rows]), "k")
    b.set_ylabel("|p_d - p(q_cmd)| (mm)")
    b.set_xlabel("t (s)")
    for ax in (a, b):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _summary(c: Any, rows: list[dict[str, float]], cycles: int, late: int) -> None:
    exec_us = np.array([r["exec_us"] for r in rows]) if rows else np.zeros(1)
    err = np.array([r["pos_err"] for r in rows]) if rows else np.zeros(1)
    print(
        f"lsvd-host: {cycles} targets streamed, {c.cycles} cycles received "
        f"({c.lost_cycles} lost, {c.incomplete} incomplete, {late} late)"
    )
    print(
        f"  frames sent {c.frames_sent}, received {c.frames_received} "
        f"({c.unknown_frames} not for us)"
    )
    print(
        f"  tracking error |p_d - p(q_cmd)|: max {err.max() * 1e3:.2f} mm, "
        f"final {err[-1] * 1e3:.2f} mm"
    )
    print(
        f"  next_path_point: p50 {np.median(exec_us):.2f} us, max {exec_us.max():.2f} us "
        f"of the 1500 us deadline"
    )
    if c.emcy:
        print(
            "  EMCY: "
            + ", ".join(f"{e.text} (cycle {e.cycle})" for e in c.emcy[:8])
            + (" ..." if len(c.emcy) > 8 else "")
        )
    else:
        print("  EMCY: none")


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    # python-can logs its receive errors with tracebacks; the host reports them its own way
    logging.getLogger("can").setLevel(logging.DEBUG if args.verbose else logging.CRITICAL)
    try:
        return run(args)
    except (HostError, paths.PathError, ValueError) as exc:
        print(f"lsvd-host: {exc}", file=sys.stderr)
        return getattr(exc, "exit_code", 1)
    except KeyboardInterrupt:
        print("\nlsvd-host: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
