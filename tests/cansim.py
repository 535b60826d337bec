"""Start build/lsvd-sim with a socketcand server on a free port; raw socketcand clients."""

from __future__ import annotations

import os
import re
import socket
import subprocess
import sys
import time
from pathlib import Path

from lsvd.simulator import Simulator, SimulatorError, bus_args

ROOT = Path(__file__).resolve().parents[1]
SIM = Path(os.environ.get("LSVD_SIM", ROOT / "build" / "lsvd-sim"))  # make sanitize
BUS = Path(os.environ.get("LSVD_BUS", ROOT / "build" / "lsvd-bus"))  # the same


HOST_CLI = [sys.executable, "-m", "lsvd.cli"]
# A cell of three arms, (node id, robot preset, path) each: tests/test_cell.py, and on SocketCAN
# in `make vcan-test` (tests/vcan)
CELL = ((5, "irb2000", "paper"), (6, "irb140", "zebra"), (7, "kr5", "paper"))


def cell_args(arms=CELL) -> list[str]:
    """`lsvd-host run`'s options that drive the nodes of `arms`, each with its robot and path."""
    nodes = [a for n, _, _ in arms for a in ("--node-id", str(n))]
    return nodes + [a for _, robot, path in arms for a in ("--robot", robot, "--path", path)]


def host_args(port: int) -> list[str]:
    """`lsvd-host run` on the socketcand bus at 127.0.0.1:port, as python-can's tools take it."""
    return ["run", *bus_args(socketcand_config(port))]


def socketcand_config(port: int) -> dict:
    return {
        "interface": "socketcand",
        "channel": "vcan0",
        "host": "127.0.0.1",
        "port": port,
        "tcp_tune": True,
    }


def start_host(port: int, *args: str) -> subprocess.Popen:
    """lsvd-host as a background process (text pipes)."""
    return subprocess.Popen(
        [*HOST_CLI, *host_args(port), *args],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


class SimProcess(Simulator):
    """build/lsvd-sim (or $LSVD_SIM) serving socketcand on a free loopback port."""

    def __init__(self, *args: str) -> None:
        try:
            super().__init__(["--can", "socketcand:127.0.0.1:0", *args], sim=SIM)
        except SimulatorError as exc:
            raise RuntimeError(str(exc)) from None

    def host_args(self) -> list[str]:
        return ["run", *self.bus_args()]

    def bus_kwargs(self) -> dict:
        return self.bus_config()


class RawClient:
    """A socketcand client on a plain TCP socket, to see the server's exact bytes."""

    def __init__(self, port: int, handshake: bool = True) -> None:
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=5)
        self.buffer = ""
        if handshake:
            assert self.recv_once() == "< hi >"
            self.sock.sendall(b"< open vcan0 >")
            assert self.recv_once() == "< ok >"
            self.sock.sendall(b"< rawmode >")
            assert self.recv_once() == "< ok >"

    def recv_once(self) -> str:
        return self.sock.recv(1024).decode("ascii")

    def send(self, text: str) -> None:
        self.sock.sendall(text.encode("latin-1"))  # any byte, garbage included

    def lines(self, seconds: float) -> list[str]:
        """Every "< ... >" received within the time."""
        end = time.monotonic() + seconds
        self.sock.settimeout(0.05)
        while time.monotonic() < end:
            try:
                data = self.sock.recv(65536)
            except TimeoutError:
                continue
            if not data:
                break
            self.buffer += data.decode("ascii")
        out = re.findall(r"<[^<>]*>", self.buffer)
        self.buffer = ""
        return out

    def close(self) -> None:
        self.sock.close()
