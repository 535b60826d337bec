"""The sizes of the firmware's state (docs/api.md, block "sizes", written by ``make docs``): each
type's sizeof in the host's float and double builds of the firmware, the cffi modules, which
compile it as the Python package does. Usage: python -m lsvd.tools.sizes [--docs]."""

from __future__ import annotations

import argparse
import sys

from . import docblock

API = docblock.DOCS / "api.md"
TYPES = {
    "lsvd_robot": "a robot model, its structured kinematics' constants included (robot.h)",
    "lsvd_controller": "a controller, its robot's constants included (controller.h)",
    "lsvd_node": "a CANopen node, without its controller (node.h)",
    "lsvd_pose": "one sample's pose and factors (pose.h)",
    "lsvd_frames": "the generic kinematics' frames (kinematics.h)",
    "lsvd_factors": "the factors of the inverse (kinematics.h)",
    "lsvd_target_assembler": "a streamed target's assembly (codec.h)",
}


def sizes() -> dict[str, dict[str, int]]:
    """type -> {"float": bytes, "double": bytes, "pointer": bytes of a pointer}."""
    from .. import _kernel_f32, _kernel_f64  # type: ignore[attr-defined]

    return {
        name: {
            "float": int(_kernel_f32.ffi.sizeof(name)),
            "double": int(_kernel_f64.ffi.sizeof(name)),
            "pointer": int(_kernel_f32.ffi.sizeof("void *")),
        }
        for name in TYPES
    }


def markdown(table: dict[str, dict[str, int]]) -> str:
    pointer = {row["pointer"] for row in table.values()}.pop()
    rows = [
        "| type | what | float build (bytes) | double build (bytes) |",
        "|---|---|---|---|",
    ]
    rows += [
        f"| `{name}` | {TYPES[name]} | {row['float']} | {row['double']} |"
        for name, row in table.items()
    ]
    return (
        "\n".join(rows)
        + f"\n\nIn the host's builds ({8 * pointer}-bit pointers); a 32-bit target's alignment "
        "may differ.\n"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m lsvd.tools.sizes", description=__doc__)
    parser.add_argument("--docs", action="store_true", help="write docs/api.md's block")
    args = parser.parse_args(argv)
    text = markdown(sizes())
    print(text, end="")
    if args.docs and not docblock.replace(API, "sizes", text):
        print(f"lsvd.tools.sizes: no block sizes in {API}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
