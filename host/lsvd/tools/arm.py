"""The imported arms of the benchmarks: the KUKA KR 16-2 of rtb-data's URDF (a dev dependency),
floor- and ceiling-mounted, whose robot files the Makefile writes with ``lsvd-robot import`` into
build/arm/ (``make arms``), turned into what the programs that cannot read JSON take:
``lsvd_robot_from_joints``' inputs, the file's joint limits and its ``home``, written as the C
header the emulated Cortex-M4F compiles in
(firmware/tools/m4/main.c, ``make m4-test``) or as the plain text ``lsvd-flops --arm`` reads
(``make flops``). Both carry the same values, each as the exact hexadecimal of the double the
host passes to the firmware (``lsvd.Robot.of_description``), so that a float build rounds each
once, as the host's float build does (firmware/tools/arm.h builds the robot from them).

Usage:
  python -m lsvd.tools.arm urdf                 the path of the KR 16-2's URDF in rtb-data
  python -m lsvd.tools.arm header -o OUT.h FILE...   the header of these robot files
  python -m lsvd.tools.arm data -o OUT.txt FILE      lsvd-flops' text of one robot file
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import re
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..robot import STRUCTURES, Robot
from ..robotfile import RobotDescription, load

URDF = "xacro/kuka_description/kuka_kr16/urdf/kr16_2.urdf"
"""The KR 16-2's URDF, relative to the rtbdata package."""

FILES = ("kr16_2", "kr16_2-ceiling")
"""The imported arms' labels, the stems of the robot files the Makefile writes into build/arm/
(ARM_FILES): floor-mounted, and ceiling-mounted (``--mount ceiling``)."""

CLOSEST = "kr5"
CLOSEST_WHY = (
    "the KUKA-like preset, of the KR 16-2's structure: a 6R arm with a shoulder offset along the "
    "arm (0.18 m; the KR 16-2's 0.26 m) and an elbow offset (0.12 m; 0.035 m), no lateral offset "
    "(the irb140 has no elbow offset, the puma560 a lateral one)"
)
"""The preset the imported arms are compared with, and why."""


# lsvd-flops' text: these keys in this order, each with this many values (lsvd_arm, arm.h)
DATA_KEYS = (
    ("axis", 18),
    ("point", 18),
    ("tool_rotation", 9),
    ("tool_position", 3),
    ("mount_rotation", 9),
    ("mount_position", 3),
    ("lower", 6),
    ("upper", 6),
    ("velocity", 6),
    ("acceleration", 6),
    ("jerk", 6),
    ("home", 6),
)
DATA_FORMAT = "lsvd-arm 1"

ACCEL_TIME = np.float32(0.1)
JERK_TIME = np.float32(0.01)
"""LSVD_JOINT_ACCEL_TIME and LSVD_JOINT_JERK_TIME (robot.h) in the float build."""


def files(root: Path) -> list[Path]:
    """The imported arms' robot files under a checkout (``make arms`` writes them)."""
    return [root / "build" / "arm" / f"{name}.json" for name in FILES]


def urdf_path() -> Path:
    """The KR 16-2's URDF in the installed rtb-data (ImportError without the dev extra)."""
    import rtbdata

    return Path(rtbdata.__file__).parent / URDF


def label(path: str | Path) -> str:
    """An arm's label: its robot file's stem."""
    return Path(path).stem


def values(path: str | Path) -> tuple[RobotDescription, dict[str, tuple[float, ...]]]:
    """A robot file's description and the arrays of its arm, by DATA_KEYS: the inputs of
    ``lsvd_robot_from_joints`` as the host passes them (``Robot.of_description``'s: the TCP is
    the flange times the tool), then the file's limits, 0 for an acceleration or jerk it leaves
    to the firmware's default, and its home (rad, m; without one, the simulator's: 0, or the
    middle of a range without 0, sim/robotfile.c)."""
    d = load(path)
    p = Robot.of_description(d).params  # structure, mask, then the six arrays (Robot)
    out: dict[str, tuple[float, ...]] = {}
    start = 2
    for key, n in DATA_KEYS[:6]:
        out[key] = tuple(p[start : start + n])
        start += n
    joints = d.joints
    out["lower"] = tuple(j.lower for j in joints)
    out["upper"] = tuple(j.upper for j in joints)
    out["velocity"] = tuple(j.velocity for j in joints)
    out["acceleration"] = tuple(j.acceleration or 0.0 for j in joints)
    out["jerk"] = tuple(j.jerk or 0.0 for j in joints)
    home = d.home or tuple(
        0.0 if j.lower <= 0.0 <= j.upper else 0.5 * (j.lower + j.upper) for j in joints
    )
    out["home"] = tuple(float(v) for v in home)
    return d, out


def reference_robot(path: str | Path) -> Robot:
    """The robot that firmware/tools/arm.h builds of a robot file, on the host: the file's robot
    with the acceleration and jerk limits it leaves out set as the simulator's reader sets them
    (sim/robotfile.c): the speed limit over LSVD_JOINT_ACCEL_TIME, that over
    LSVD_JOINT_JERK_TIME, computed in float as the float build computes them."""
    v = values(path)[1]
    qdot = np.array(v["velocity"], dtype=np.float32)
    given = np.array(v["acceleration"], dtype=np.float32)
    accel = np.where(given > 0, given, qdot / ACCEL_TIME)
    given = np.array(v["jerk"], dtype=np.float32)
    jerk = np.where(given > 0, given, accel / JERK_TIME)
    robot = Robot.load(path)
    return dataclasses.replace(
        robot,
        qddot_max=tuple(float(x) for x in accel),  # type: ignore[arg-type]
        qdddot_max=tuple(float(x) for x in jerk),  # type: ignore[arg-type]
    )


def _c_array(xs: Sequence[float]) -> str:
    return "{" + ", ".join(f"LSVD_R({float(x).hex()})" for x in xs) + "}"


def header(paths: Sequence[str | Path]) -> str:
    """The C header of these robot files: LSVD_ARMS, LSVD_ARM_COUNT (firmware/tools/arm.h) and
    LSVD_ARM_CLOSEST, the preset they are compared with (CLOSEST)."""
    entries = []
    for path in paths:
        d, v = values(path)
        fields = [
            f'"{label(path)}"',
            json.dumps(d.name),
            "LSVD_PKS" if d.structure == STRUCTURES[0] else "LSVD_SCARA",
            f"{sum(1 << i for i, j in enumerate(d.joints) if j.prismatic)}u",
            *(_c_array(v[key]) for key, _ in DATA_KEYS),
        ]
        entries.append("    {" + ",\n     ".join(fields) + "}")
    sources = "\n".join(f" *   {p}" for p in paths)
    return (
        "/* Generated by `python -m lsvd.tools.arm header` (host/lsvd/tools/arm.py) from the\n"
        f" * robot files\n{sources}\n * do not edit: `make arms` writes it again. */\n"
        "#ifndef LSVD_ARMS_H\n#define LSVD_ARMS_H\n\n"
        '#include "arm.h"\n\n'
        "static const lsvd_arm LSVD_ARMS[] = {\n" + ",\n".join(entries) + "};\n"
        f"#define LSVD_ARM_COUNT {len(entries)}\n"
        f"#define LSVD_ARM_CLOSEST {json.dumps(CLOSEST)} /* the preset they are compared with */\n"
        "\n#endif /* LSVD_ARMS_H */\n"
    )


def data(path: str | Path) -> str:
    """lsvd-flops' text of one robot file: DATA_FORMAT, label, name, structure (0 PKS, 1
    SCARA), prismatic mask, then a line per DATA_KEYS: the key and its values in hexadecimal."""
    d, v = values(path)
    mask = sum(1 << i for i, j in enumerate(d.joints) if j.prismatic)
    lines = [
        DATA_FORMAT,
        f"label {label(path)}",
        f"name {re.sub(r'[^A-Za-z0-9_.-]', '_', d.name)}",
        f"structure {STRUCTURES.index(d.structure)}",
        f"prismatic {mask}",
    ]
    lines += [f"{key} " + " ".join(float(x).hex() for x in v[key]) for key, _ in DATA_KEYS]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m lsvd.tools.arm", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("urdf", help="the KR 16-2's URDF in rtb-data")
    for name in ("header", "data"):
        cmd = sub.add_parser(name)
        cmd.add_argument("-o", "--output", type=Path, required=True)
        cmd.add_argument("files", type=Path, nargs="+" if name == "header" else 1)
    args = parser.parse_args(argv)
    if args.command == "urdf":
        print(urdf_path())
        return 0
    text = header(args.files) if args.command == "header" else data(args.files[0])
    args.output.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.output.with_name(f".{args.output.name}.tmp")
    tmp.write_text(text)
    tmp.replace(args.output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
