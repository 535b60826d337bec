"""``lsvd-host``: stream Cartesian targets to the lsvd controller over CAN and record what it
does. The bus options are python-can's own (``can.cli.add_bus_arguments``): ``-i/--interface``,
``-c/--channel``, ``--bus-kwargs KEY=VALUE ...`` and the rest, or python-can's config file and
CAN_* environment variables.

This module parses the arguments and maps errors to exit statuses (``EXIT_CODES``); the work is
in the library: ``lsvd.session.run`` is ``lsvd-host run`` as a library call, over
``lsvd.host.Host`` on the bus ``lsvd.bus`` opens. The stream, which never bursts and resumes
after a stall from where the robot is, or with ``--sync`` sends a SYNC per target and records
each cycle against the target it ran on: ``lsvd.stream``. The node's settings, read by SDO
before NMT start and after the run (a change fails the run, exit 6; ``--no-settings`` skips
both): ``lsvd.settings_check``. Whether the robot followed the stream: ``lsvd.judge``. The
summary, printed whatever happens: ``lsvd.summary``. The CSV, in bounded memory however long
the run: ``lsvd.record``; the plot: ``lsvd.runplot``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import arguments, protocol
from .bus import open_bus_from_namespace
from .errors import HostError
from .outcome import EXIT_CODES
from .session import RunOptions, run


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="lsvd-host",
        description="Host of the lsvd controller over CAN (python-can): streams Cartesian targets "
        "at 140 Hz, receives joint commands, status, EMCY and heartbeat.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    _add_run(sub)
    _add_dbc(sub)
    _add_eds(sub)
    return parser


def _add_run(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    exit_text = "; ".join(f"{code} {text}" for code, text in EXIT_CODES.items())
    run_parser = sub.add_parser(
        "run",
        help="stream a path and record the controller's answers",
        description="Stream a path to the controller and record its answers. The summary is "
        f"printed whatever happens. Exit status: {exit_text}.",
    )
    arguments.add_bus_arguments(run_parser, several=True)
    arguments.add_run_arguments(run_parser)
    arguments.add_verbose_argument(run_parser)


def _add_dbc(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    dbc = sub.add_parser(
        "dbc",
        help="write the DBC for a node id (to decode its logs with cantools)",
        description="Write the CAN database for a node id: the node's identifiers are those of "
        "firmware/lsvd.dbc (node 1) moved to the node's, e.g. `lsvd-host dbc --node-id 5 -o "
        "node5.dbc; cantools decode node5.dbc < candump.log`.",
    )
    arguments.add_node_id_argument(dbc)
    dbc.add_argument("-o", "--output", type=Path, help="file to write (standard output)")


def _add_eds(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    eds = sub.add_parser(
        "eds",
        help="write the node's EDS (CiA 306), generated from the firmware's object dictionary",
        description="Write the EDS of the node, generated from the firmware's object dictionary "
        "(what firmware/lsvd.eds holds). Load it with canopen: "
        "network.add_node(canopen.RemoteNode(node_id, 'lsvd.eds')).",
    )
    eds.add_argument("-o", "--output", type=Path, help="file to write (standard output)")


def _write(path: Path | None, text: str) -> int:
    if path is None:
        sys.stdout.write(text)
    else:
        path.write_text(text)
    return 0


def _command(args: argparse.Namespace) -> int:
    if args.command == "dbc":
        return _write(args.output, protocol.database(args.node_id).as_dbc_string())
    if args.command == "eds":
        from . import eds

        return _write(args.output, eds.generate())
    return run(RunOptions.from_namespace(args), lambda: open_bus_from_namespace(args))


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    arguments.quiet_python_can(getattr(args, "verbose", False))
    try:
        return _command(args)
    except (HostError, ValueError) as exc:  # PathError and UsageError: 2
        print(f"lsvd-host: {exc}", file=sys.stderr)
        return getattr(exc, "exit_code", 1)
    except OSError as exc:
        print(f"lsvd-host: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("\nlsvd-host: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
