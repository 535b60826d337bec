"""Runs inside the test machine (tests/vcan/run.py boots it), chrooted in this machine's file
system, on a real Linux SocketCAN bus: vcan0 (classic CAN) and vcan1 (CAN FD, MTU 72). Writes
what happened to build/vm/inside.json and the logs beside it; run.py judges. Timing inside an
emulated machine means nothing, and the machine running the emulator may be loaded: everything
here runs in `--clock sync`, one control cycle per SYNC, so that what is recorded (exit codes,
counts, joint commands) is the same however fast the emulator runs. Each step runs once.

    .venv/bin/python tests/vcan/inside.py
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import traceback
from pathlib import Path

from lsvd.simulator import Simulator

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))
from cansim import CELL, cell_args  # noqa: E402  (the tests' cell, after the path to them)

OUT = ROOT / "build" / "vm"
SIM = str(ROOT / "build" / "lsvd-sim")
HOST = [str(ROOT / ".venv" / "bin" / "python"), "-m", "lsvd.cli"]
# The node's heartbeat period, ms, for every simulator and host here: the host declares the link
# lost after three silent periods, and the emulator pauses processes for hundreds of ms at times
HEARTBEAT_MS = "1000"
RESULT: dict = {}


def sh(*cmd: str) -> str:
    return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout


def start_sim(*args: str) -> Simulator:
    return Simulator([*args, "--heartbeat-ms", HEARTBEAT_MS], sim=SIM)


def stop(sim: Simulator) -> dict:
    summary = dict(sim.stop(timeout=120) or {})
    summary["_exit"] = sim.returncode
    return summary


def host(*args: str, timeout: float = 600) -> dict:
    bus = ["-i", "socketcan", "-c", "vcan0"]
    r = subprocess.run(
        [*HOST, "run", *bus, "--quiet", "--heartbeat-ms", HEARTBEAT_MS, *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=ROOT,
    )
    return {"exit": r.returncode, "stdout": r.stdout, "stderr": r.stderr[-2000:]}


def step(name, fn) -> None:
    t0 = time.monotonic()
    try:
        RESULT[name] = fn()
    except Exception:  # recorded for run.py, which fails the run on it
        RESULT[name] = {"error": traceback.format_exc()}
    RESULT[name + "_seconds"] = round(time.monotonic() - t0, 1)
    print(f"inside: {name} done in {RESULT[name + '_seconds']} s", flush=True)


def setup() -> dict:
    sh("ip", "link", "add", "dev", "vcan0", "type", "vcan")
    sh("ip", "link", "set", "vcan0", "mtu", "16")  # classic CAN
    sh("ip", "link", "set", "up", "vcan0")
    sh("ip", "link", "add", "dev", "vcan1", "type", "vcan")
    sh("ip", "link", "set", "vcan1", "mtu", "72")  # CAN FD
    sh("ip", "link", "set", "up", "vcan1")
    return {"links": sh("ip", "-details", "link", "show", "type", "vcan")}


def main_job() -> dict:
    """The main job over SocketCAN, SYNC-driven, with candump logging the bus."""
    dump = open(OUT / "candump.log", "w")
    candump = subprocess.Popen(["candump", "-L", "vcan0"], stdout=dump)
    sim = start_sim(
        "--can",
        "socketcan:vcan0",
        "--clock",
        "sync",
        "--duration",
        "0",
        "--log",
        str(OUT / "sync-sim.csv"),
    )
    h = host("--sync", "--duration", "2", "--log", str(OUT / "sync-host.csv"))
    summary = stop(sim)
    time.sleep(0.5)
    candump.send_signal(signal.SIGINT)
    candump.wait(timeout=30)
    dump.close()
    return {"host": h, "sim": summary}


def bad_frames() -> dict:
    """cansend's bad frames on both buses, the simulator listening on both."""
    sim = start_sim(
        "--can", "socketcan:vcan0", "--can", "socketcan:vcan1", "--clock", "sync", "--duration", "0"
    )
    sent = {}
    for name, bus, frame in (
        ("nmt_start", "vcan0", "000#0101"),
        ("remote", "vcan0", "201#R"),
        ("extended", "vcan0", "12345678#00"),
        ("wrong_length", "vcan0", "201#0102"),
        ("error_frame", "vcan0", "20000004#0000000000000000"),
        ("fd", "vcan1", "201##1.0102030405060708090A"),
        ("fd_sync", "vcan1", "080##0"),
    ):
        r = subprocess.run(["cansend", bus, frame], capture_output=True, text=True)
        sent[name] = {"exit": r.returncode, "stderr": r.stderr.strip()}
        time.sleep(0.2)
    time.sleep(1.0)
    return {"sent": sent, "sim": stop(sim)}


def two_nodes() -> dict:
    """Nodes 1 and 2 on vcan0, each driven by its own host, one host after the other: every
    SYNC runs a cycle of both nodes, so node 2 sees node 1's run (and holds, with no target of
    its own) and the other way round. One SYNC producer at a time, as CiA 301 has it: two hosts
    sending SYNCs at once would make each node run the other's cycles too, and what each host
    received would depend on how the emulator scheduled the two."""
    sims = [
        start_sim(
            "--can", "socketcan:vcan0", "--node-id", str(n), "--clock", "sync", "--duration", "0"
        )
        for n in (1, 2)
    ]
    results = []
    for n, path in ((1, "paper"), (2, "zebra")):
        h = subprocess.Popen(
            [
                *HOST,
                "run",
                "-i",
                "socketcan",
                "-c",
                "vcan0",
                "--quiet",
                "--heartbeat-ms",
                HEARTBEAT_MS,
                "--sync",
                "--node-id",
                str(n),
                "--duration",
                "1",
                "--path",
                path,
                "--log",
                str(OUT / f"node{n}-host.csv"),
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            cwd=ROOT,
        )
        out, err = h.communicate(timeout=900)
        results.append({"exit": h.returncode, "stdout": out, "stderr": err[-2000:]})
    return {"hosts": results, "sims": [stop(s) for s in sims]}


def cell() -> dict:
    """The cell of docs/can.md on SocketCAN: three arms on vcan0 (nodes 5, 6, 7, three robots),
    canopen's scanner on the bus, then one host driving the three nodes, one SYNC for all; run.py
    compares each node's joint commands with the same arm alone over socketcand."""
    import canopen

    sims = [
        start_sim(
            *("--can", "socketcan:vcan0", "--node-id", str(n), "--robot", robot),
            *("--scenario", "stream", "--clock", "sync", "--duration", "0"),
        )
        for n, robot, _ in CELL
    ]
    network = canopen.Network()
    network.connect(interface="socketcan", channel="vcan0")
    try:
        network.scanner.search()
        end = time.monotonic() + 30
        while time.monotonic() < end and not {5, 6, 7} <= set(network.scanner.nodes):
            time.sleep(0.1)
        found = sorted(network.scanner.nodes)
    finally:
        network.disconnect()
    h = host(*cell_args(), "--sync", "--duration", "1", "--log", str(OUT / "cell.csv"))
    return {"scanner": found, "host": h, "sims": [stop(s) for s in sims]}


def make_run() -> dict:
    """The README's main job, `make run`, on SocketCAN and SYNC-driven: `make run SOCKETCAN=vcan0
    SYNC=1` (lsvd-run --sync), the paper's path for 8 s of path time, 1120 cycles. The host sends
    a SYNC per target and the node runs one cycle per SYNC, so its joint commands depend on the
    frames alone, not on how fast the emulator runs or how loaded its machine is; run.py compares
    them with the same run over socketcand on its own machine. The host records each cycle
    against the target it ran on, however late its answer comes (lsvd.stream), so its tracking error
    and exit status are exact too; what it still measures in wall time is the node's liveness,
    three silent heartbeat periods (HEARTBEAT_MS). The realtime main job is tested on the host
    machine (`make run`, tests/)."""
    made = ROOT / "out" / "run.csv"  # what `make run` writes; a stale one must not be compared
    made.unlink(missing_ok=True)
    (OUT / "make-run.csv").unlink(missing_ok=True)
    r = subprocess.run(
        ["make", "run", "SOCKETCAN=vcan0", "SYNC=1", f"HEARTBEAT_MS={HEARTBEAT_MS}"],
        capture_output=True,
        text=True,
        timeout=1200,
        cwd=ROOT,
    )
    if made.exists():
        shutil.copy(made, OUT / "make-run.csv")
    return {"exit": r.returncode, "stdout": r.stdout[-4000:], "stderr": r.stderr[-4000:]}


def main() -> int:
    OUT.mkdir(parents=True, exist_ok=True)
    os.environ["PYTHONWARNINGS"] = "ignore"
    step("setup", setup)
    step("main_job", main_job)
    step("bad_frames", bad_frames)
    step("two_nodes", two_nodes)
    step("cell", cell)
    step("make_run", make_run)
    (OUT / "inside.json").write_text(json.dumps(RESULT, indent=1))
    print("inside: wrote build/vm/inside.json", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
