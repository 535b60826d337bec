"""``lsvd.bus``: the python-can bus of the host, opened by python-can's conventions with checks
that make a wrong address a clear error within seconds.

    with open_bus("socketcand", "vcan0", host="127.0.0.1", port=29536) as bus: ...
    with open_bus_from_namespace(args) as bus: ...   # the options of can.cli.add_bus_arguments

A socketcand bus is opened with ``tcp_tune=True`` unless the configuration says otherwise:
without it python-can's socket keeps Nagle's algorithm, so the frames of a cycle sent back to back
(the target's parts, then the SYNC) wait for the acknowledgement of the first, which the server
delays by up to 40 ms: a SYNC-to-TPDO round trip of over 40 ms instead of well under one
(docs/can.md, "Latency"). A socketcand address is probed first (python-can itself retries for
10 s), its handshake is bounded to 5 s, and whatever python-can or the interface raises becomes
:class:`SimulatorUnreachable` (exit status 3), or :class:`UsageError` (2) for a configuration
python-can refuses or a bad port.
"""

from __future__ import annotations

import argparse
import socket
from collections.abc import Callable
from typing import Any

import can
import can.cli

from .errors import SimulatorUnreachable, UsageError


def probe(host: str, port: int, timeout: float = 3.0) -> None:
    """Fail fast when nothing listens at host:port (python-can itself retries for 10 s)."""
    try:
        with socket.create_connection((host, int(port)), timeout=timeout):
            pass
    except OSError as exc:
        raise SimulatorUnreachable(
            f"the simulator is not reachable at {host}:{port} ({exc.strerror or exc}); start it "
            f"with: build/lsvd-sim --can socketcand:{host}:{port} --clock realtime --duration 0"
        ) from exc


def open_bus(interface: str | None = None, channel: str | None = None, **kwargs: Any) -> can.BusABC:
    """``can.Bus(interface=..., channel=..., **kwargs)`` by python-can's conventions (with neither,
    the CAN_INTERFACE / CAN_CHANNEL / CAN_CONFIG variables and ~/.canrc decide); a socketcand
    address is probed first so that an absent simulator is reported within seconds. Raises
    :class:`SimulatorUnreachable` (exit status 3) when the bus cannot be opened."""
    given = {"interface": interface, "channel": channel, **kwargs}
    config = {k: v for k, v in given.items() if v is not None}
    if "port" in config:
        config["port"] = _port(config["port"])
    return _opened(config, lambda extra: can.Bus(**config, **extra))


def open_bus_from_namespace(args: argparse.Namespace) -> can.BusABC:
    """The bus of the options ``can.cli.add_bus_arguments`` added to a parser, opened by
    ``can.cli.create_bus_from_namespace`` (python-can's own tools do the same), with the checks
    of :func:`open_bus`."""
    config = {k: getattr(args, k) for k in ("interface", "channel", "bitrate", "fd") if k in args}
    kwargs = getattr(args, "bus_kwargs", None)
    if isinstance(kwargs, dict) and "port" in kwargs:
        kwargs["port"] = _port(kwargs["port"])  # python-can passes it on as given
    config.update(kwargs or {})

    def create(extra: dict[str, Any]) -> can.BusABC:
        try:
            return can.cli.create_bus_from_namespace(args, **extra)
        except argparse.ArgumentError as exc:  # python-can wraps what the interface raised
            raise exc.__cause__ or exc from None

    return _opened(config, create)


def _port(value: Any) -> int:
    """A TCP port 1..65535 from the bus configuration; :class:`UsageError` (exit 2) otherwise."""
    try:
        port = int(str(value), 10)
    except ValueError:
        raise UsageError(f"the socketcand port must be a whole number, got {value!r}") from None
    if not 1 <= port <= 65535:
        raise UsageError(f"the socketcand port must be 1..65535, got {port}")
    return port


def _opened(given: dict[str, Any], create: Callable[[dict[str, Any]], can.BusABC]) -> can.BusABC:
    """create(extra): the bus, with `extra` keyword arguments added to what was given."""
    try:
        config = can.util.load_config(config=given)
    except ValueError as exc:  # python-can's own checks of the configuration
        raise UsageError(f"bad bus configuration: {exc}") from None
    extra: dict[str, Any] = {}
    if config.get("interface") == "socketcand":
        if "tcp_tune" not in given:  # on by default (module docstring)
            tune = config.get("tcp_tune", True)
            # a config file or the environment gives a string, which python-can takes as given
            extra["tcp_tune"] = config["tcp_tune"] = bool(
                can.util.cast_from_string(tune) if isinstance(tune, str) else tune
            )
        port = _port(config.get("port", 29536))
        if "port" in config and "port" not in given:
            extra["port"] = port  # from a config file or the environment, as a string
        probe(str(config.get("host", "127.0.0.1")), port)
        if not config.get("channel"):
            extra["channel"] = config["channel"] = "vcan0"  # socketcand's usual bus name
    # python-can's socketcand handshake waits on recv() without a timeout: bound it
    previous = socket.getdefaulttimeout()
    socket.setdefaulttimeout(5.0)
    try:
        return create(extra)
    except TimeoutError as exc:
        raise SimulatorUnreachable(
            f"the CAN bus {config} accepted the connection but did not complete the socketcand "
            "handshake within 5 s: is it a socketcand server?"
        ) from exc
    except (can.CanError, OSError, ValueError, TypeError) as exc:
        raise SimulatorUnreachable(f"cannot open the CAN bus {config}: {exc}") from exc
    finally:
        socket.setdefaulttimeout(previous)
