"""``lsvd-robot``: robot files from robot descriptions, and what they hold.

    lsvd-robot import ARM.urdf|ARM.xacro [--base-link B] [--tip-link T] [--tool x,y,z,r,p,y]
                      [--mount floor|wall|ceiling|x,y,z,r,p,y] [--tolerance M] -o arm.json
    lsvd-robot download arm.json [--node N] [--pre-operational] [python-can's bus options]
    lsvd-robot show arm.json

``import`` reads the description (lsvd.urdf), fits the family (lsvd.family), lets the firmware
check the result, and writes the robot file atomically; a refusal is one line on stderr, exit 2,
and no file. Exit codes: 0 written, 1 an unexpected error, 2 a description, file or argument
that cannot be used.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from . import family, importer
from .errors import HostError
from .importer import MOUNTS
from .robotfile import RobotDescription, load, save

ArrayF = npt.NDArray[np.float64]


def _pose_argument(text: str) -> tuple[float, ...]:
    words = text.split(",")
    try:
        values = tuple(float(w) for w in words)
    except ValueError:
        values = ()
    if len(values) != 6 or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(
            f"needs x,y,z,roll,pitch,yaw: six finite numbers (m, rad), got {text!r}"
        )
    return values


def _mount_argument(text: str) -> tuple[float, ...]:
    return MOUNTS[text] if text in MOUNTS else _pose_argument(text)


def _home_argument(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(w) for w in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 6 or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"needs six finite joint values, got {text!r}")
    return values


def _package_argument(text: str) -> tuple[str, str]:
    name, sep, path = text.partition("=")
    if not sep or not name or not path:
        raise argparse.ArgumentTypeError(f"needs NAME=DIR, got {text!r}")
    return name, path


def _tolerance_argument(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"must be a length > 0 (m), got {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="lsvd-robot",
        description="Robot files (docs/robot-file.md) from URDF or xacro, and what they hold.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    imp = sub.add_parser(
        "import",
        help="a robot file from a URDF or xacro description",
        description="Read the six-joint chain between two links, fit the firmware's family "
        "(the industrial 6R arm or the SCARA, each with a spherical wrist), check it in the "
        "firmware and write the robot file. Refusals name the first failed condition; exit 2.",
    )
    imp.add_argument("description", type=Path, help="ARM.urdf, ARM.xacro or ARM.urdf.xacro")
    imp.add_argument("-o", "--output", type=Path, required=True, help="the robot file to write")
    imp.add_argument("--base-link", help="the link the arm is mounted by (default: the root)")
    imp.add_argument("--tip-link", help="the flange link (default: tool0, or the single leaf)")
    imp.add_argument(
        "--tool",
        type=_pose_argument,
        default=None,
        metavar="x,y,z,r,p,y",
        help="the TCP in the flange frame, m and rad (default: the flange)",
    )
    imp.add_argument(
        "--mount",
        type=_mount_argument,
        default=MOUNTS["floor"],
        metavar="floor|wall|ceiling|x,y,z,r,p,y",
        help="the base frame in the world (default: floor, the identity)",
    )
    imp.add_argument(
        "--tolerance",
        type=_tolerance_argument,
        default=family.TOLERANCE,
        metavar="M",
        help=f"the largest change the fit may make, m (default "
        f"{family.TOLERANCE:g}: half the repeatability of the family's most "
        "repeatable arms)",
    )
    imp.add_argument(
        "--package",
        type=_package_argument,
        action="append",
        default=[],
        metavar="NAME=DIR",
        help="where $(find NAME) of a xacro file points",
    )
    imp.add_argument("--name", help="the robot's name (default: the URDF's)")
    imp.add_argument(
        "--home",
        type=_home_argument,
        metavar="q1,...,q6",
        help="where a simulated arm starts, rad or m (default: the best-conditioned "
        "of 2000 configurations in the middle half of the joint ranges)",
    )
    down = sub.add_parser(
        "download",
        add_help=False,
        help="write a robot file's robot to a node over SDO (download --help: its options)",
    )
    down.add_argument("rest", nargs=argparse.REMAINDER)
    show = sub.add_parser(
        "show",
        help="what a robot file holds",
        description="Print a robot file's structure, joints and mount.",
    )
    show.add_argument("file", type=Path)
    return parser


def describe(args: argparse.Namespace) -> tuple[RobotDescription, family.Fit]:
    """The description ``import`` writes, and the fit it came from."""
    return importer.describe(
        args.description,
        base_link=args.base_link,
        tip_link=args.tip_link,
        tool=args.tool,
        mount=args.mount,
        tolerance=args.tolerance,
        packages=dict(args.package),
        name=args.name,
        home=args.home,
    )


def _import(args: argparse.Namespace) -> int:
    desc, fitted = describe(args)
    save(desc, args.output)
    print(
        f"{args.output}: {desc.name}, {'6R arm' if desc.structure == 'pks' else 'SCARA'} "
        f"({fitted.chain.base_link} to {fitted.chain.tip_link}); the fit moves the flange by at "
        f"most {fitted.position_deviation:.3g} m and {fitted.angle_deviation:.3g} rad over "
        f"{family.SAMPLES} configurations (tolerance {args.tolerance:g} m)"
    )
    words = ", ".join(
        f"{k.replace('_', ' ')} {v * 1e3:.1f} mm" for k, v in family.parameters(fitted).items()
    )
    print(f"  {words}")
    return 0


def _show(args: argparse.Namespace) -> int:
    d = load(args.file)
    print(f"{d.name}: {d.structure}")
    for j in d.joints:
        kind = "prismatic" if j.prismatic else "revolute"
        print(
            f"  {j.name:>12} {kind:9} axis {np.round(j.axis, 6)} point {np.round(j.point, 6)} "
            f"[{j.lower:.4g}, {j.upper:.4g}] v {j.velocity:.4g}"
        )
    print(f"  mount\n{np.round(np.array(d.mount), 6)}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["download"]:  # its own parser: python-can's bus options (lsvd.geometry)
        from . import geometry

        return geometry.download_main(argv[1:])
    args = build_parser().parse_args(argv)
    try:
        return _import(args) if args.command == "import" else _show(args)
    except HostError as e:
        print(f"lsvd-robot: {e}", file=sys.stderr)
        return e.exit_code


if __name__ == "__main__":
    sys.exit(main())
