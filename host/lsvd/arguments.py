"""``lsvd.arguments``: the parser helpers the commands share (``lsvd-host``, ``lsvd-run``), as
python-can's ``can.cli`` is for its tools: argument types that say what they expect, the bus
options (python-can's own), the options of a run with :class:`RunOptions`' defaults, and the
quieting of python-can's log."""

from __future__ import annotations

import argparse
import logging
import math
from collections.abc import Callable
from pathlib import Path

import can.cli

from .robot import Robot
from .session import RunOptions
from .waypoints import HEADROOM, SETTLE


def _number(low: float, inclusive: bool) -> Callable[[str], float]:
    """An argparse type: a finite number above `low` (or equal to it, when `inclusive`)."""
    words = f"a finite number {'>=' if inclusive else '>'} {low:g}"

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not (math.isfinite(value) and (value >= low if inclusive else value > low)):
            raise argparse.ArgumentTypeError(f"must be {words}, got {text!r}")
        return value

    return parse


positive = _number(0.0, inclusive=False)
non_negative = _number(0.0, inclusive=True)


def node_id(text: str) -> int:
    """An argparse type: a CANopen node id, 1..127."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if not 1 <= value <= 127:
        raise argparse.ArgumentTypeError(f"a CANopen node id is 1..127, got {value}")
    return value


def host_id(text: str) -> int:
    """An argparse type: the host's own node id, 0..127 (0: no heartbeat of its own)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if not 0 <= value <= 127:
        raise argparse.ArgumentTypeError(f"the host's node id is 0..127 (0: none), got {value}")
    return value


def add_bus_arguments(parser: argparse.ArgumentParser, several: bool = False) -> None:
    """python-can's bus options (``-i``, ``-c``, ``--bus-kwargs``, ...) and the node id (with
    ``several``, the node ids: ``add_node_id_argument``)."""
    can.cli.add_bus_arguments(parser, group_title="bus (python-can's options)")
    add_node_id_argument(parser, several)


def add_node_id_argument(parser: argparse.ArgumentParser, several: bool = False) -> None:
    """``--node-id N``; with ``several`` it may be given again, for every node of a cell (a list,
    None when not given: RunOptions.from_namespace takes the default)."""
    if not several:
        parser.add_argument("--node-id", type=node_id, default=1, help="CANopen node id (1)")
        return
    parser.add_argument(
        "--node-id",
        type=node_id,
        action="append",
        help="CANopen node id (1); given again, for each node of a cell on one bus: every "
        "node streamed at once, one SYNC for all with --sync, a summary per node; the exit "
        "status is that of the error that ended the run, else the highest of the nodes'",
    )


def add_heartbeat_argument(parser: argparse.ArgumentParser, text: str) -> None:
    """``--heartbeat-ms``, the node's heartbeat period (RunOptions' default)."""
    parser.add_argument("--heartbeat-ms", type=positive, default=RunOptions.heartbeat_ms, help=text)


def robot_file(text: str) -> Robot:
    """An argparse type: the robot of a robot file (docs/robot-file.md)."""
    try:
        return Robot.load(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def add_robot_arguments(
    parser: argparse.ArgumentParser, default: str, text: str, several: bool = False
) -> None:
    """``--robot NAME`` (a preset) or ``--robot-file FILE`` (a robot file), both into ``robot``;
    with ``several`` each may be given again, once per node in the order of the node ids (a
    list, None when not given)."""
    if several:
        each = "; once for all nodes, or once per node in the order of --node-id"
        parser.add_argument(
            "--robot", action="append", help=f"robot preset, {text} ({default}){each}"
        )
        parser.add_argument(
            "--robot-file",
            dest="robot",
            action="append",
            type=robot_file,
            metavar="FILE",
            help=f"a robot file (lsvd-robot import) instead of a preset{each}",
        )
        return
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--robot", default=default, help=f"robot preset, {text} ({default})")
    which.add_argument(
        "--robot-file",
        dest="robot",
        type=robot_file,
        metavar="FILE",
        help="a robot file (lsvd-robot import) instead of a preset",
    )


def add_run_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of a run (:class:`RunOptions`, apart from the node id), with its defaults."""
    add = parser.add_argument
    add_robot_arguments(parser, str(RunOptions.robot), "for the tracking error", several=True)
    route = parser.add_mutually_exclusive_group()
    route.add_argument(
        "--path",
        action="append",
        help="paper, zebra, or a CSV of poses (t,x,y,z,qw,qx,qy,qz[,vx..wz]) (paper); once for "
        "all nodes (paper and zebra start from each robot's pose), or once per node",
    )
    route.add_argument(
        "--waypoints",
        action="append",
        metavar="FILE",
        help="a waypoints file instead of --path (.csv: x,y,z,qw,qx,qy,qz[,speed][,blend]; "
        ".json: docs/waypoints.md): poses in the world frame, each with an optional speed cap "
        "of the segment that ends at it (m/s) and blend radius (m), timed by Ruckig within "
        f"{HEADROOM * 100:.0f}%% of the controller's tool speed and acceleration limits; every "
        "pose is checked (a refusal: exit 2, before any motion); the arm must stand at the first; "
        "once for all nodes, or once per node",
    )
    add(
        "--jerk-time",
        type=positive,
        default=RunOptions.jerk_time,
        metavar="S",
        help="--waypoints' jerk limits: the tool's acceleration limits over S seconds "
        f"({RunOptions.jerk_time:g})",
    )
    add(
        "--duration",
        type=positive,
        default=RunOptions.duration,
        help="seconds (8; with --waypoints the trajectory's own duration and "
        f"{SETTLE:g} s to settle)",
    )
    add(
        "--sync",
        action="store_true",
        help="send a SYNC per cycle (the simulator runs with --clock sync)",
    )
    add("--log", type=Path, help="CSV of the received cycles (several nodes: FILE-nodeN.csv)")
    add("--can-log", type=Path, help="python-can log of every frame (.log: candump -L, replayable)")
    add("--plot", type=Path, help="PNG of the joint commands and tracking error (per node)")
    add_heartbeat_argument(
        parser,
        "the node's heartbeat period, lost after three; the host sends its own at this period, "
        "and the node loses it after three (100)",
    )
    add(
        "--host-id",
        type=host_id,
        default=RunOptions.host_id,
        metavar="N",
        help="the host's own node id: its heartbeat 0x700+N, which the node's consumer heartbeat "
        "(0x1016, set before NMT start) watches, stopping the motion and leaving operational "
        "when it stops (127, or 126 for node 127; 0: no heartbeat, 0x1016 left as it is)",
    )
    add_bounds_arguments(parser)
    add_motion_arguments(parser)
    add("--quiet", action="store_true", help="no progress line")
    add(
        "--no-settings",
        dest="read_settings",
        action="store_false",
        help="do not read the node's settings by SDO (0x2100, 0x2101, 0x2102, 0x2103, "
        "0x2200:13) before NMT start and after the run, for a node without an SDO server; the run "
        "then cannot tell whether another master changed them (by default a change fails the "
        "run, exit 6)",
    )


def add_motion_arguments(parser: argparse.ArgumentParser) -> None:
    """How the node moves the arm for the run: ``--no-approach``, ``--clik``."""
    parser.add_argument(
        "--no-approach",
        dest="approach",
        action="store_false",
        help="stream a CSV path at once from its first pose; by default the host first brings "
        "the arm from where it stands to that pose (a joint-space move to the IK solution "
        "nearest it, within the joint and tool limits, said on standard error), and the path "
        "starts after it; the controller refuses a start farther than its jump bound (exit 6)",
    )
    parser.add_argument(
        "--clik",
        type=int,
        choices=(1, 2),
        help="the controller's CLIK order, written to each node by SDO before NMT start "
        "(0x2100:19): 1 first-order, 2 the second-order CLIK of eq. (19) with its gains "
        "(0x2100:20, :21); not given, the node keeps its own",
    )
    parser.add_argument(
        "--force",
        type=positive,
        metavar="N",
        help="press the tool with N newtons: before NMT start the host tares the sensor "
        "(0x2401) and writes the hybrid force/position law by SDO (0x2402: the axis, the "
        "setpoint, the approach speed, an admittance stable up to 1e5 N/m); the path gives the "
        "other axes; the summary reports the measured force (Wrench1..2)",
    )
    parser.add_argument(
        "--force-frame",
        choices=("world", "tool"),
        default=RunOptions.force_frame,
        help="--force along the world's -z (down, onto a table: the default) or the tool's z "
        "(its approach axis, whatever its orientation)",
    )
    parser.add_argument(
        "--approach-speed",
        type=positive,
        default=RunOptions.approach_speed,
        metavar="M/S",
        help="with --force, the speed toward the surface until contact (%(default)s m/s)",
    )
    parser.add_argument(
        "--force-max",
        type=positive,
        metavar="N",
        help="with --force, the force guard's limit (0x2400:6): a push above it stops the arm "
        "until the node is started again (default: three times --force)",
    )


def add_bounds_arguments(parser: argparse.ArgumentParser) -> None:
    """The bounds the judge and the stream hold the robot to: ``--max-error``, ``--resume-max``."""
    parser.add_argument(
        "--max-error",
        type=non_negative,
        default=RunOptions.max_error,
        metavar="M",
        help="tracking error |p_d + v_d dt - p(q_cmd)| above which the run did not follow the "
        "stream (exit 6); 0: no bound (0.05 m, the controller's jump bound)",
    )
    parser.add_argument(
        "--resume-max",
        type=positive,
        default=RunOptions.resume_max,
        metavar="M",
        help="after a stall, the farthest the robot may be from the next target for the stream "
        "to resume as it was (0.05 m, the controller's jump bound)",
    )


def add_verbose_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "-v",
        "--verbose",
        action="store_true",
        help="show python-can's own log messages (they include tracebacks)",
    )


def quiet_python_can(verbose: bool = False) -> None:
    """python-can logs its receive errors (with tracebacks) and the socketcand interface's
    partial reads; the host reports what matters its own way, so only ``verbose`` shows them."""
    logging.getLogger("can").setLevel(logging.DEBUG if verbose else logging.CRITICAL)
