"""Start build/lsvd-sim with a socketcand server on a free port; raw socketcand clients."""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SIM = Path(os.environ.get("LSVD_SIM", ROOT / "build" / "lsvd-sim"))  # make sanitize


HOST_CLI = [sys.executable, "-m", "lsvd.cli"]


def host_args(port: int) -> list[str]:
    """`lsvd-host run` on the socketcand bus at 127.0.0.1:port, as python-can's tools take it."""
    return [
        "run",
        "-i",
        "socketcand",
        "-c",
        "vcan0",
        "--bus-kwargs",
        "host=127.0.0.1",
        f"port={port}",
    ]


def start_host(port: int, *args: str) -> subprocess.Popen:
    """lsvd-host as a background process (text pipes)."""
    return subprocess.Popen(
        [*HOST_CLI, *host_args(port), *args],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


class SimProcess:
    def __init__(self, *args: str) -> None:
        self.proc = subprocess.Popen(
            [str(SIM), "--can", "socketcand:127.0.0.1:0", "--quiet", *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        line = self.proc.stderr.readline()
        m = re.search(r"on 127\.0\.0\.1:(\d+)", line)
        if not m:
            self.proc.kill()
            raise RuntimeError(f"lsvd-sim did not start: {line}{self.proc.stderr.read()}")
        self.port = int(m.group(1))
        self.summary: dict | None = None
        self.returncode: int | None = None

    def host_args(self) -> list[str]:
        return host_args(self.port)

    def bus_kwargs(self) -> dict:
        return {
            "interface": "socketcand",
            "channel": "vcan0",
            "host": "127.0.0.1",
            "port": self.port,
        }

    def stop(self, sig: int = signal.SIGTERM) -> dict | None:
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        out, _ = self.proc.communicate(timeout=20)
        self.returncode = self.proc.returncode
        lines = out.strip().splitlines()
        self.summary = json.loads(lines[-1]) if lines and lines[-1].startswith("{") else None
        return self.summary

    def __enter__(self) -> SimProcess:
        return self

    def __exit__(self, *exc: object) -> None:
        if self.proc.poll() is None:
            self.stop()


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
