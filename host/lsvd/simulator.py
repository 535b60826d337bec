"""``lsvd-sim`` as a child process: started, waited for until it is ready, stopped.

The simulator opens its CAN transports, then writes one JSON line on standard error:

    {"ready": true, "node_id": 1, "transports": [{"kind": "socketcand", "host": "127.0.0.1",
     "port": 40123, "channel": "vcan0"}]}

:class:`Simulator` reads that line (never a human-readable one), so a caller knows the port a
``socketcand:HOST:0`` server was given and can open the bus the python-can way::

    with Simulator(["--can", "socketcand:127.0.0.1:0", "--clock", "realtime"]) as sim:
        with can.Bus(**sim.bus_config()) as bus:
            ...
    print(sim.summary["cycles"])

:class:`BusServer` is ``lsvd-bus`` the same way, the bus of a cell that several simulators join
as clients (``--can socketcand-client:HOST:PORT``, :meth:`BusServer.join_args`)::

    with BusServer() as server:
        arms = [Simulator([*server.join_args(), "--node-id", str(n)]) for n in (5, 6, 7)]
        with can.Bus(**server.bus_config()) as bus:
            ...
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from .errors import SimulatorError

DEFAULT_SIM = Path("build/lsvd-sim")
DEFAULT_BUS = Path("build/lsvd-bus")


def bus_args(config: dict[str, Any]) -> list[str]:
    """``can.Bus`` keyword arguments as python-can's command-line tools take them: ``-i``, ``-c``
    and ``--bus-kwargs KEY=VALUE ...`` for the rest (socketcand's host, port and tcp_tune)."""
    rest = [f"{k}={v}" for k, v in config.items() if k not in ("interface", "channel")]
    return [
        "-i",
        str(config["interface"]),
        "-c",
        str(config["channel"]),
        *(["--bus-kwargs", *rest] if rest else []),
    ]


class Simulator:
    """``lsvd-sim ARGS`` in the background (text pipes), ready once constructed.

    ``args``: the simulator's options (at least one ``--can``); ``sim``: its executable;
    ``quiet``: pass ``--quiet`` (only the ready and the JSON summary lines). Raises
    :class:`SimulatorError` with everything the simulator printed if it did not get ready.
    """

    def __init__(
        self,
        args: list[str],
        sim: Path | str = DEFAULT_SIM,
        quiet: bool = True,
        stdin: int | None = None,
    ) -> None:
        self.command = [str(sim), *(["--quiet"] if quiet else []), *args]
        self.proc = subprocess.Popen(
            self.command,
            stdin=stdin,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        self.stderr_lines: list[str] = []
        self.ready: dict[str, Any] = self._wait_ready()
        self.summary: dict[str, Any] | None = None
        self.returncode: int | None = None

    def _lines(self) -> Iterator[str]:
        """Standard error line by line, read a byte at a time from the pipe: nothing after the
        ready line is taken into a buffer, so that stop() gets it all (lines the simulator writes
        just after it, a refused --nvm file's, are not lost)."""
        assert self.proc.stderr is not None
        fd = self.proc.stderr.fileno()
        line = bytearray()
        while chunk := os.read(fd, 1):
            line += chunk
            if chunk == b"\n":
                yield line.decode(errors="replace")
                line.clear()
        if line:
            yield line.decode(errors="replace")

    def _wait_ready(self) -> dict[str, Any]:
        for line in self._lines():
            if line.startswith("{"):
                try:
                    ready = json.loads(line)
                except json.JSONDecodeError:
                    ready = None
                if isinstance(ready, dict) and ready.get("ready") is True:
                    return ready
            self.stderr_lines.append(line)
        self.proc.wait()
        said = "".join(self.stderr_lines).strip() or "nothing"
        raise SimulatorError(
            f"lsvd-sim exited with status {self.proc.returncode} before it was ready: {said}"
        )

    @property
    def transport(self) -> dict[str, Any]:
        """The first transport of the ready line (kind, channel; host and port for socketcand)."""
        return dict(self.ready["transports"][0])

    @property
    def port(self) -> int:
        """The socketcand server's port (the first transport must be socketcand)."""
        return int(self.transport["port"])

    def bus_config(self) -> dict[str, Any]:
        """Keyword arguments of ``can.Bus`` for the first transport: the bus the simulator
        serves, or the one it joined (socketcand with ``tcp_tune``, lsvd.bus), or SocketCAN."""
        t = self.transport
        if t["kind"] in ("socketcand", "socketcand-client"):
            return {
                "interface": "socketcand",
                "channel": t["channel"],
                "host": t["host"],
                "port": int(t["port"]),
                "tcp_tune": True,
            }
        return {"interface": "socketcan", "channel": t["channel"]}

    def bus_args(self) -> list[str]:
        """The same, as python-can's command-line tools (and ``lsvd-host run``) take it."""
        return bus_args(self.bus_config())

    def stop(self, sig: int = signal.SIGTERM, timeout: float = 20.0) -> dict[str, Any] | None:
        """Send ``sig`` (if still running), wait, and return the JSON summary (None if the last
        line of standard output is not one); ``returncode`` is then set."""
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            out, err = self.proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            out, err = self.proc.communicate()
        self.stderr_lines.append(err)
        self.returncode = self.proc.returncode
        lines = out.strip().splitlines()
        self.summary = json.loads(lines[-1]) if lines and lines[-1].startswith("{") else None
        return self.summary

    @property
    def stderr(self) -> str:
        """What the simulator wrote on standard error, apart from the ready line (complete
        after :meth:`stop`)."""
        return "".join(self.stderr_lines)

    def __enter__(self) -> Simulator:
        return self

    def __exit__(self, *exc: object) -> None:
        if self.proc.poll() is None:
            self.stop()


class BusServer(Simulator):
    """``lsvd-bus ARGS`` in the background: a socketcand bus with no node on it (a free loopback
    port unless ``args`` say otherwise), ready once constructed; :meth:`stop` returns its
    summary (the frames it carried and their bits, its counters)."""

    def __init__(
        self, args: list[str] | None = None, exe: Path | str = DEFAULT_BUS, quiet: bool = True
    ) -> None:
        super().__init__(["--port", "0", *(args or [])], sim=exe, quiet=quiet)

    def join_args(self) -> list[str]:
        """lsvd-sim's options that join this bus as a client."""
        t = self.transport
        return ["--can", f"socketcand-client:{t['host']}:{t['port']}:{t['channel']}"]
