"""``lsvd.geometry``: download a robot's geometry to a running node over SDO (``lsvd-robot
download``), the node's objects 0x2300-0x230C (docs/canopen.md#downloading-a-robot).

    geometry = from_description(robotfile.load("arm.json"))   # or from_firmware()
    with open_bus("socketcand", "vcan0", host="127.0.0.1", port=29536) as bus:
        sdo = SdoClient(bus, node_id=1)
        ensure_pre_operational(bus, 1, put=True)
        done = download(sdo, geometry)       # writes, commits ("load"), reads back

The node holds what is written in a staged set and takes it only at the commit, which checks
the whole set as one robot; a refusal (:class:`lsvd.errors.RobotRefused`, exit status 2) names
the abort code and the firmware's reason (0x2300:3, ``lsvd.kernel.error_text``), and the node
keeps the robot it had. No answer: :class:`lsvd.errors.SimulatorUnreachable` (exit status 3).
"""

from __future__ import annotations

import argparse
import functools
import struct
import sys
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import can
import can.cli
import numpy as np
import numpy.typing as npt

from . import arguments, protocol, robotfile
from .errors import HostError, RobotRefused, SimulatorUnreachable
from .robotfile import RobotDescription
from .sdo import SdoAbortedError, SdoClient, SdoError, SdoTimeoutError, abort_text, object_name

ArrayF = npt.NDArray[np.float64]

CONTROL = 0x2300  # sub 1 the commit, 2 the state, 3 the last refusal's code, 4 the commits
COMMIT, STATE, REFUSAL, LOADS = 1, 2, 3, 4
LOAD = 0x64616F6C  # "load", CiA 301's signature
STATE_NAMES = {0: "in use", 1: "changed since the last commit", 2: "refused"}
ABORT_STATE = 0x08000022
# the REAL32 objects, in the node's order: (index, attribute of RobotGeometry)
REAL_OBJECTS = (
    (0x2302, "axes"),
    (0x2303, "points"),
    (0x2304, "tool_rotation"),
    (0x2305, "tool_position"),
    (0x2306, "mount_rotation"),
    (0x2307, "mount_position"),
    (0x2308, "lower"),
    (0x2309, "upper"),
    (0x230A, "velocity"),
    (0x230B, "acceleration"),
    (0x230C, "jerk"),
)


def _identity() -> ArrayF:
    return np.eye(3)


def _six_zeros() -> ArrayF:
    return np.zeros(6)


def _three_zeros() -> ArrayF:
    return np.zeros(3)


@dataclass
class RobotGeometry:
    """A robot in the robot file's terms (docs: the robot file, version 1): everything in the
    robot's base frame at q = 0, lengths in m, angles in rad.

    ``structure`` 0 PKS, 1 SCARA; ``prismatic`` bit i for a prismatic joint i+1; ``axes`` and
    ``points`` (6, 3): each joint's axis direction and a point on it; ``tool_rotation`` (3, 3,
    rows) and ``tool_position`` (3): the TCP at q = 0 (flange x tool); ``mount_rotation`` and
    ``mount_position``: world <- base; ``lower``, ``upper``, ``velocity``, ``acceleration``,
    ``jerk`` (6): the joints' limits, an acceleration or jerk of 0 meaning the firmware's
    default."""

    name: str
    structure: int
    prismatic: int
    axes: ArrayF
    points: ArrayF
    tool_rotation: ArrayF
    tool_position: ArrayF
    lower: ArrayF
    upper: ArrayF
    velocity: ArrayF
    acceleration: ArrayF = field(default_factory=_six_zeros)
    jerk: ArrayF = field(default_factory=_six_zeros)
    mount_rotation: ArrayF = field(default_factory=_identity)
    mount_position: ArrayF = field(default_factory=_three_zeros)


def from_firmware(robot: Any, precision: str = "float32") -> RobotGeometry:
    """The geometry of a robot the firmware builds (a preset's name or an ``lsvd.Robot``), from
    the model it holds (``lsvd.kernel.model``, the ``lsvd_robot`` of ``lsvd.kernel.c_robot``),
    with its limits; its frame 0 as the base, and the mount that places frame 0 in the world."""
    from . import kernel

    m = kernel.model(robot, precision)
    return RobotGeometry(
        name=robot if isinstance(robot, str) else "robot",
        structure=m["structure"],
        prismatic=m["prismatic"],
        axes=m["axis"],
        points=m["point"],
        tool_rotation=m["tool_rotation"],
        tool_position=m["tool_position"],
        lower=m["q_min"],
        upper=m["q_max"],
        velocity=m["qdot_max"],
        acceleration=m["qddot_max"],
        jerk=m["qdddot_max"],
        mount_rotation=m["mount_rotation"],
        mount_position=m["mount_position"],
    )


def from_description(d: RobotDescription) -> RobotGeometry:
    """The geometry of a robot file's contents (``lsvd.robotfile``): the TCP is flange x tool,
    an acceleration or jerk limit the file leaves out is 0 (the firmware's default)."""
    tcp = d.tcp()
    mount = np.array(d.mount)
    return RobotGeometry(
        name=d.name,
        structure=("pks", "scara").index(d.structure),
        prismatic=sum(1 << i for i, j in enumerate(d.joints) if j.prismatic),
        axes=np.array([j.axis for j in d.joints]),
        points=np.array([j.point for j in d.joints]),
        tool_rotation=tcp[:3, :3],
        tool_position=tcp[:3, 3],
        lower=np.array([j.lower for j in d.joints]),
        upper=np.array([j.upper for j in d.joints]),
        velocity=np.array([j.velocity for j in d.joints]),
        acceleration=np.array([j.acceleration or 0.0 for j in d.joints]),
        jerk=np.array([j.jerk or 0.0 for j in d.joints]),
        mount_rotation=mount[:3, :3],
        mount_position=mount[:3, 3],
    )


def entries(geometry: RobotGeometry) -> Iterator[tuple[int, int, bytes]]:
    """Every staged entry of the node with its value's bytes (index, sub, little-endian), in
    the node's order: 0x2301 (structure, prismatic mask), then the REAL32 objects 0x2302-0x230C
    (matrices by rows)."""
    yield 0x2301, 1, bytes([geometry.structure])
    yield 0x2301, 2, bytes([geometry.prismatic])
    for index, attribute in REAL_OBJECTS:
        values = np.asarray(getattr(geometry, attribute), dtype=np.float64).ravel()
        for sub, value in enumerate(values, start=1):
            yield index, sub, struct.pack("<f", value)


@functools.cache
def _names() -> dict[tuple[int, int], str]:
    """The object dictionary's names of the entries (the firmware's table); empty without it."""
    try:
        from . import eds

        return {(e.index, e.sub): f"{e.object}: {e.name}" for e in eds.entries()}
    except (ImportError, OSError, RuntimeError):
        return {}


def entry_name(index: int, sub: int) -> str:
    """``0x2302:05 (Joint axes (base frame): Joint 2 axis y)``."""
    name = _names().get((index, sub))
    return f"{object_name(index, sub)} ({name})" if name else object_name(index, sub)


def reason_text(code: int) -> str:
    """The firmware's words for the error code of a refusal (``lsvd.kernel.error_text``)."""
    try:
        from . import kernel

        return kernel.error_text(code)
    except (ImportError, OSError, ValueError):
        return "no text for it (the package's binding is not built)"


def refusal(node: int, abort: SdoAbortedError, code: int | None) -> RobotRefused:
    """The error of a refused commit: the abort code's name and the firmware's reason."""
    words = f"0x{abort.code:08X} ({abort_text(abort.code)})"
    if abort.code == ABORT_STATE:
        why = "the node is operational, or the arm did not come to rest"
    elif code:
        why = f"{reason_text(code)} (firmware code {code})"
    else:
        why = "no reason recorded"
    return RobotRefused(f"node {node} refused the robot: {words}: {why}; it keeps its robot")


@dataclass
class Downloaded:
    """What a download did: the entries written, those that read back otherwise (none when the
    node holds what was sent), the node's count of robots committed."""

    written: int
    differing: list[str]
    loads: int


def _commit(sdo: SdoClient, rest_wait: float) -> None:
    """Write "load" to 0x2300:1, again while the node answers 0x08000022 (an arm still stopping
    after NMT pre-operational) for at most rest_wait s."""
    deadline = time.monotonic() + rest_wait
    while True:
        try:
            sdo.download(CONTROL, COMMIT, struct.pack("<I", LOAD))
            return
        except SdoAbortedError as exc:
            if exc.code != ABORT_STATE or time.monotonic() >= deadline:
                raise
            time.sleep(0.05)


def download(sdo: SdoClient, geometry: RobotGeometry, rest_wait: float = 2.0) -> Downloaded:
    """Write every staged entry of ``geometry`` to the node of ``sdo``, commit the set, read it
    back. The node must be pre-operational (:func:`ensure_pre_operational`). Raises
    :class:`RobotRefused` when the node aborts a write or the commit (the robot in use is then
    the one it had), :class:`SimulatorUnreachable` when it does not answer, SdoError for a
    malformed answer."""
    node = sdo.node_id
    sent = list(entries(geometry))
    try:
        for index, sub, data in sent:
            try:
                sdo.download(index, sub, data)
            except SdoAbortedError as exc:
                raise RobotRefused(
                    f"node {node} refused {entry_name(index, sub)}: 0x{exc.code:08X} "
                    f"({abort_text(exc.code)})"
                ) from None
        try:
            _commit(sdo, rest_wait)
        except SdoAbortedError as exc:
            raise refusal(node, exc, sdo.upload_i32(CONTROL, REFUSAL)) from None
        differing = [entry_name(i, s) for i, s, data in sent if sdo.upload(i, s) != data]
        return Downloaded(len(sent), differing, sdo.upload_u32(CONTROL, LOADS))
    except SdoTimeoutError as exc:
        raise SimulatorUnreachable(f"node {node} does not answer: {exc}") from None


def _heartbeat(bus: can.BusABC, node: int, wait: float, want: int | None = None) -> int | None:
    """The state of the node's next heartbeat (of the state `want`, if given) within wait s."""
    deadline = time.monotonic() + wait
    while (left := deadline - time.monotonic()) > 0:
        msg = bus.recv(left)
        if msg is None:
            break
        if msg.arbitration_id == 0x700 + node and len(msg.data) == 1 and not msg.is_extended_id:
            if want is None or msg.data[0] == want:
                return int(msg.data[0])
    return None


def ensure_pre_operational(bus: can.BusABC, node: int, put: bool, wait: float = 1.0) -> None:
    """The node is pre-operational by its heartbeat (within ``wait`` s), or is put there by NMT
    when ``put``. Raises :class:`RobotRefused` for a node in another state, not ``put``; a node
    that sends no heartbeat is left to the writes (0x08000022 while operational)."""
    states = {k: str(v).replace("_", "-") for k, v in protocol.HEARTBEAT_STATES.items()}
    pre_operational = protocol.NMT_STATE_PREOPERATIONAL
    state = _heartbeat(bus, node, wait)
    if state == pre_operational:
        return
    if not put:
        if state is None:
            return
        raise RobotRefused(
            f"node {node} is {states.get(state, hex(state))}, not pre-operational: the robot is "
            "written in pre-operational only (--pre-operational puts it there by NMT)"
        )
    command = bytes([protocol.NMT_PREOPERATIONAL, node])
    bus.send(can.Message(arbitration_id=0x000, data=command, is_extended_id=False))
    if state is not None and _heartbeat(bus, node, wait, pre_operational) is None:
        raise SimulatorUnreachable(f"node {node} did not answer NMT pre-operational")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="lsvd-robot download",
        description="Download a robot file's geometry to a running lsvd node over SDO: written "
        "in pre-operational to the node's staged set (0x2301-0x230C), committed ('load' to "
        "0x2300:1), read back. Exit status: 0 the node runs the robot; 1 an error; 2 bad "
        "arguments, a bad robot file, or the node refused the robot (it keeps its own); 3 the "
        "node is not reachable.",
    )
    parser.add_argument("robot_file", type=Path, help="the robot file (lsvd robot JSON)")
    can.cli.add_bus_arguments(parser, group_title="bus (python-can's options)")
    parser.add_argument(
        "--node", "--node-id", dest="node_id", type=arguments.node_id, default=1,
        help="CANopen node id (1)",
    )  # fmt: skip
    parser.add_argument(
        "--pre-operational",
        action="store_true",
        help="put the node in pre-operational by NMT first (it stays there)",
    )
    parser.add_argument("--timeout", type=arguments.positive, default=1.0, help="SDO answer, s")
    arguments.add_verbose_argument(parser)
    return parser


def _run(args: argparse.Namespace) -> int:
    from .bus import open_bus_from_namespace

    geometry = from_description(robotfile.load(args.robot_file))
    with open_bus_from_namespace(args) as bus:
        ensure_pre_operational(bus, args.node_id, args.pre_operational)
        done = download(SdoClient(bus, args.node_id, args.timeout), geometry)
    if done.differing:
        raise HostError(f"node {args.node_id} reads back otherwise: {', '.join(done.differing)}")
    print(
        f"lsvd-robot: node {args.node_id} runs {geometry.name}: {done.written} entries written, "
        f"committed, read back equal (robots committed since power-on: {done.loads})"
    )
    return 0


def download_main(argv: Sequence[str] | None = None) -> int:
    """``lsvd-robot download ARM.json --node N [bus options] [--pre-operational]``: the exit
    status (0 the node runs the robot, 2 refused or bad input, 3 unreachable, 1 other)."""
    args = build_parser().parse_args(argv)
    arguments.quiet_python_can(args.verbose)
    try:
        return _run(args)
    except (HostError, SdoError) as exc:
        print(f"lsvd-robot: {exc}", file=sys.stderr)
        return exc.exit_code
    except OSError as exc:
        print(f"lsvd-robot: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(download_main())
