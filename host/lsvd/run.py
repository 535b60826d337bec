"""``lsvd-run``: the main job. Starts the simulator with a socketcand server on a free loopback
port (or on SocketCAN with ``--socketcan IFNAME``), streams the paper's path from ``lsvd-host``
for 8 s in realtime, prints both summaries, writes out/run.csv, out/run.log (python-can log) and
out/run.png, and stops the simulator cleanly."""

from __future__ import annotations

import argparse
import json
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

from . import cli


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="lsvd-run", description=__doc__)
    parser.add_argument("--sim", type=Path, default=Path("build/lsvd-sim"))
    parser.add_argument("--out", type=Path, default=Path("out"))
    parser.add_argument("--robot", default="irb2000")
    parser.add_argument("--path", default="paper")
    parser.add_argument("--duration", type=float, default=8.0)
    parser.add_argument("--sync", action="store_true", help="SYNC-driven cycles instead of 140 Hz")
    parser.add_argument(
        "--socketcan", metavar="IFNAME", help="use SocketCAN (e.g. vcan0) instead of socketcand"
    )
    args = parser.parse_args(argv)
    if not args.sim.exists():
        parser.error(f"{args.sim} not found: run `make build` first")
    args.out.mkdir(parents=True, exist_ok=True)
    can = f"socketcan:{args.socketcan}" if args.socketcan else "socketcand:127.0.0.1:0"
    sim_cmd = [
        str(args.sim),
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
        "--quiet",
        "--log",
        str(args.out / "run-sim.csv"),
    ]
    print("lsvd-run: " + " ".join(sim_cmd), file=sys.stderr)
    sim = subprocess.Popen(sim_cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert sim.stderr is not None
        line = sim.stderr.readline()
        if args.socketcan:
            bus = ["-i", "socketcan", "-c", args.socketcan]
            if "SocketCAN on" not in line:
                print(f"lsvd-run: the simulator did not start: {line.strip()}", file=sys.stderr)
                return 1
        else:
            m = re.search(r"on 127\.0\.0\.1:(\d+)", line)
            if not m:
                print(f"lsvd-run: the simulator did not start: {line.strip()}", file=sys.stderr)
                return 1
            bus = [
                "-i",
                "socketcand",
                "-c",
                "vcan0",
                "--bus-kwargs",
                "host=127.0.0.1",
                f"port={m.group(1)}",
            ]
        host_args = [
            "run",
            *bus,
            "--robot",
            args.robot,
            "--path",
            args.path,
            "--duration",
            str(args.duration),
            "--log",
            str(args.out / "run.csv"),
            "--can-log",
            str(args.out / "run.log"),
            "--plot",
            str(args.out / "run.png"),
        ]
        if args.sync:
            host_args.append("--sync")
        print("lsvd-run: lsvd-host " + " ".join(host_args), file=sys.stderr)
        status = cli.main(host_args)
    finally:
        if sim.poll() is None:
            sim.send_signal(signal.SIGTERM)
        try:
            out, err = sim.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            sim.kill()
            out, err = sim.communicate()
    summary = out.strip().splitlines()[-1] if out.strip() else ""
    if summary.startswith("{"):
        s = json.loads(summary)
        print(
            f"lsvd-sim: {s['cycles']} cycles, exit {s['exit_reason']}, next_path_point p50 "
            f"{s['exec_us_p50']:.2f} us, p99 {s['exec_us_p99']:.2f} us, max "
            f"{s['exec_us_max']:.2f} us; period mean {s['period_us_mean']:.1f} us; "
            f"CAN: {s['can']['targets']} targets, {s['can']['rx_frames']} frames in, "
            f"{s['can']['tx_frames']} out"
        )
    if err.strip():
        print(err.strip(), file=sys.stderr)
    print(
        f"lsvd-run: wrote {args.out}/run.csv, {args.out}/run.log, {args.out}/run.png "
        f"({time.strftime('%H:%M:%S')})"
    )
    return status if sim.returncode in (0, None) else (status or 1)


if __name__ == "__main__":
    sys.exit(main())
