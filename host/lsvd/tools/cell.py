"""``make cell``: a cell of three arms on one socketcand bus, measured, and the SYNC round trip
over socketcand with and without python-can's ``tcp_tune``.

The cell: ``lsvd-bus`` and three simulators joining it as clients (nodes 5, 6, 7, each its own
robot and path, ``--clock realtime``: each its own 140 Hz clock), streamed for ``--seconds`` by
one host of the three nodes (``lsvd.session``, in this process); what each node's host received
(cycles, lost, incomplete, the tracking error), what each simulator ran (cycles, missed periods)
and what the bus carried (frames, their bits with stuff bits, the load of a 1 Mbit/s bus).

The round trip: from a target's first frame sent to its cycle's last frame received, one SYNC
each (``--clock sync``), on a simulator's own socketcand server without and with ``tcp_tune``,
and through ``lsvd-bus`` (the cell's path: host, bus, node) with it: p50, p99 and the largest.

Timings of one machine, not repeatable: written to build/cell/report.json; with ``--docs``
(``make cell DOCS=1``) also to bench/cell.json, with the firmware revision, and docs/can.md's
block "cell" rendered from it (``lsvd.tools.results``)."""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import can
import numpy as np

from .. import kernel
from ..bus import open_bus
from ..host import Host
from ..session import RunOptions, Session, prepare
from ..simulator import BusServer, Simulator
from .revision import describe, firmware_revision

CELL = ((5, "irb2000", "paper"), (6, "irb140", "zebra"), (7, "kr5", "paper"))
BITRATE = 1e6  # bit/s of the bus the load is given for
ROUND_TRIPS = 2000  # each, with tcp_tune
ROUND_TRIPS_UNTUNED = 200  # without it (tens of ms each)


def round_trips(config: dict[str, Any], n: int, robot: str = "irb2000") -> list[float]:
    """``n`` round trips (s) on the bus of ``config`` to node 1 (``--clock sync``): a target
    (its frames) and a SYNC sent, then the wait for the cycle they run; NaN for a cycle that
    did not come within 1 s. The target is the robot's pose: the arm stands."""
    times: list[float] = []
    with can.Bus(**config) as bus, Host(bus, 1, heartbeat_timeout=3.0) as host:
        host.start()
        host.send_sync()
        T = kernel.forward(robot, host.wait_first_command().q)
        for k in range(1, n + 1):
            t0 = time.perf_counter()
            host.send_target(k, T[:3, 3], T[:3, :3], np.zeros(6))
            host.send_sync()
            got: list[Any] = []
            while not got and time.perf_counter() - t0 < 1.0:
                got = host.poll(0.1)
            times.append(time.perf_counter() - t0 if got else math.nan)
    return times


def spread(times: list[float]) -> dict[str, Any]:
    """p50, p99 and the largest of round trips, in ms; how many came back."""
    ok = np.array([t for t in times if t == t]) * 1e3
    return {
        "n": len(times),
        "answered": int(ok.size),
        "p50_ms": float(np.percentile(ok, 50)) if ok.size else math.nan,
        "p99_ms": float(np.percentile(ok, 99)) if ok.size else math.nan,
        "max_ms": float(ok.max()) if ok.size else math.nan,
    }


def measure_round_trips(sim: Path, bus: Path, n: int, untuned: int) -> dict[str, Any]:
    """The round trip on a simulator's server without and with tcp_tune, and through lsvd-bus."""
    sync = ["--clock", "sync", "--duration", "0", "--scenario", "stream", "--heartbeat-ms", "1000"]
    out: dict[str, Any] = {}
    with Simulator(["--can", "socketcand:127.0.0.1:0", *sync], sim=sim) as node:
        config = node.bus_config()
        out["server_without_tcp_tune"] = spread(round_trips({**config, "tcp_tune": False}, untuned))
        out["server_with_tcp_tune"] = spread(round_trips(config, n))
        node.stop()
    with BusServer(exe=bus) as server:
        with Simulator([*server.join_args(), *sync], sim=sim) as node:
            out["lsvd_bus_with_tcp_tune"] = spread(round_trips(server.bus_config(), n))
            node.stop()
        server.stop()
    return out


def cell_run(sim: Path, bus: Path, seconds: float, out: Path) -> dict[str, Any]:
    """The cell in realtime for ``seconds``: the host's, the simulators' and the bus's figures."""
    options = RunOptions(
        node_id=tuple(n for n, _, _ in CELL),
        robot=tuple(r for _, r, _ in CELL),
        path=tuple(p for _, _, p in CELL),
        duration=seconds,
        log=out / "cell.csv",
        quiet=True,
    )
    loaded = prepare(options)
    with BusServer(exe=bus) as server:
        config = server.bus_config()
        arms = [
            Simulator(
                [
                    *server.join_args(),
                    *("--node-id", str(n), "--robot", robot, "--scenario", "stream"),
                    *("--clock", "realtime", "--duration", "0"),
                ],
                sim=sim,
            )
            for n, robot, _ in CELL
        ]
        with Session(options, loaded) as session:
            session.stream(lambda: open_bus(**config))
        status = session.finish()
        sims = [a.stop() or {} for a in arms]
        carried = server.stop() or {}
    nodes = [_node(a, s) for a, s in zip(session.arms, sims, strict=True)]
    load = carried["bits"] / (carried["seconds"] * BITRATE)
    peak = carried["busiest_second_bits"] / BITRATE
    bus_figures = {**carried, "load": load, "load_busiest_second": peak}
    return {"seconds": seconds, "status": status, "nodes": nodes, "bus": bus_figures}


def _node(arm: Any, sim: dict[str, Any]) -> dict[str, Any]:
    """One node's figures: its host's and its simulator's."""
    c = arm.counters
    return {
        "node_id": arm.arm.node_id,
        "robot": arm.arm.robot_name,
        "path": arm.arm.path,
        "status": arm.out.status,
        "targets": arm.out.streamed,
        "cycles": c.cycles if c else 0,
        "lost": c.lost_cycles if c else 0,
        "incomplete": c.incomplete if c else 0,
        "conflicts": c.conflicts if c else 0,
        "err_max_mm": arm.record.err_max * 1e3,
        "sim_cycles": sim.get("cycles"),
        "sim_missed_periods": sim.get("missed_periods"),
        "sim_period_err_us_p99": sim.get("period_err_us_p99"),
        "sim_exec_us_p99": sim.get("exec_us_p99"),
    }


def markdown(r: dict[str, Any]) -> str:
    """docs/can.md's block "cell": the cell's figures and the round trips."""
    cell, bus = r["cell"], r["cell"]["bus"]
    rows = [
        f"Measured by `make cell` on {r['date']} at {describe(r.get('revision'))}: three "
        f"arms on `lsvd-bus`, each simulator on its own 140 Hz clock (`--clock realtime`), one "
        f"`lsvd-host run` of the three nodes for {cell['seconds']:g} s (exit {cell['status']}):",
        "",
        "| node | robot, path | targets | cycles received | lost | incomplete | tracking error "
        "max | simulator: cycles, missed periods |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for n in cell["nodes"]:
        rows.append(
            f"| {n['node_id']} | {n['robot']}, {n['path']} | {n['targets']} | {n['cycles']} | "
            f"{n['lost']} | {n['incomplete']} | {n['err_max_mm']:.2f} mm | {n['sim_cycles']}, "
            f"{n['sim_missed_periods']} |"
        )
    rows += [
        "",
        f"The bus carried {bus['frames']} frames in {bus['seconds']:.1f} s (the SDO readings "
        f"before and after the run included), {bus['bits']} bits with their stuff bits: a load "
        f"of a 1 Mbit/s bus of {100 * bus['load']:.1f}% on average and "
        f"{100 * bus['load_busiest_second']:.1f}% in its busiest second "
        f"({100 * bus['load_busiest_second'] / 3:.1f}% an arm); "
        f"{bus['client_tx_dropped']} frames dropped for a slow client.",
        "",
        "SYNC round trip (a target's frames and a SYNC sent, until the cycle's last frame is "
        "received), `--clock sync`:",
        "",
        "| path | python-can | round trips | p50 | p99 | largest |",
        "|---|---|---|---|---|---|",
    ]
    for key, where, tune in (
        ("server_without_tcp_tune", "the simulator's own server", "without `tcp_tune`"),
        ("server_with_tcp_tune", "the simulator's own server", "`tcp_tune=True`"),
        ("lsvd_bus_with_tcp_tune", "through `lsvd-bus`", "`tcp_tune=True`"),
    ):
        t = r["round_trip"][key]
        rows.append(
            f"| {where} | {tune} | {t['answered']} of {t['n']} | {t['p50_ms']:.2f} ms | "
            f"{t['p99_ms']:.2f} ms | {t['max_ms']:.2f} ms |"
        )
    return "\n".join(rows) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="lsvd-cell", description=__doc__)
    add = parser.add_argument
    add("--sim", type=Path, default=Path("build/lsvd-sim"), help="the simulator")
    add("--bus", type=Path, default=Path("build/lsvd-bus"), help="the bus server")
    add("--seconds", type=float, default=60.0, help="the cell's run (60)")
    add("--round-trips", type=int, default=ROUND_TRIPS, help="with tcp_tune, each (2000)")
    add("--out", type=Path, default=Path("build/cell"), help="report.json and the CSVs")
    add("--docs", action="store_true", help="bench/cell.json and docs/can.md's block")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    untuned = min(args.round_trips, ROUND_TRIPS_UNTUNED)
    report = {
        "date": time.strftime("%Y-%m-%d"),
        "revision": firmware_revision(),
        "round_trip": measure_round_trips(args.sim, args.bus, args.round_trips, untuned),
        "cell": cell_run(args.sim, args.bus, args.seconds, args.out),
    }
    (args.out / "report.json").write_text(json.dumps(report, indent=1) + "\n")
    print(markdown(report))
    if args.docs:
        from .results import record

        missing = record("cell", report)
        if missing:
            print(f"lsvd-cell: no block {', '.join(missing)}", file=sys.stderr)
            return 1
    return 0 if report["cell"]["status"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
