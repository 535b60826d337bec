"""What one arm's cycle costs on the bus (docs/can.md, block "busload", written by
``make protocol``), computed from the default PDO mappings of ``lsvd.wire``: the frames of one
control cycle (a SYNC, the target's RPDOs, the joint command's TPDOs), their bits and the bus
load at the controller's rate on a classic CAN bus of 1 Mbit/s.

The bits of a classic data frame with an 11-bit identifier and n data bytes: 44 + 8n of frame
(start of frame, identifier, control, data, CRC, delimiters, acknowledgement, end of frame) and
3 of interframe space; bit stuffing adds at most one bit for every four after the first of the
34 + 8n stuffed bits, floor((34 + 8n - 1) / 4): the worst case, which the table counts, with the
frame without stuffing (47 + 8n, the usual estimate) beside it.

Usage: python -m lsvd.tools.busload [--docs]"""

from __future__ import annotations

import argparse
import sys

from .. import wire
from . import docblock

CAN = docblock.DOCS / "can.md"
BITRATE = 1_000_000


def frame_bits(n: int, stuffing: bool = True) -> int:
    """Bits on the wire of a classic frame with n data bytes, interframe space included."""
    bits = 47 + 8 * n
    return bits + ((34 + 8 * n - 1) // 4 if stuffing else 0)


def cycle_frames() -> list[tuple[str, int]]:
    """(name, data bytes) of one cycle's frames: the SYNC, Target1..5, JointCommand1..6."""
    return [("SYNC", 0), *((p.message, p.length) for p in wire.PDOS)]


SHORT = {"UNSIGNED8": "U8", "UNSIGNED16": "U16", "INTEGER16": "I16", "INTEGER32": "I32"}


def _scale(x: float) -> str:
    if x == 1.0:
        return ""
    e = x.hex().split("p")[1]
    return f" 2^{int(e)}" if x.hex().startswith("0x1.0000000000000p") else f" {x:g}"


def _objects(name: str) -> str:
    """The objects of a PDO's default mapping: 0xINDEX:SUB signal (type, scale unit)."""
    pdo = next((p for p in wire.PDOS if p.message == name), None)
    if pdo is None:
        return ""
    return ", ".join(
        f"{o.signal} {o.index:04X}:{o.sub} ({SHORT[o.type]}{_scale(o.scale)}"
        f"{' ' + o.unit if o.unit else ''})"
        for o in pdo.entries
    )


def markdown(rate_hz: float | None = None) -> str:
    """The block: the frames of a cycle, their bits, the load at rate_hz (the controller's own
    by default)."""
    if rate_hz is None:
        from .. import kernel

        rate_hz = float(kernel.defaults().rate_hz)
    frames = cycle_frames()
    rows = [
        "| frame | id (node 1) | objects, in order (type, scale, unit) | bytes | bits, stuffing "
        "worst case | bits, no stuffing |",
        "|---|---|---|---|---|---|",
    ]
    ids = {p.message: p.cob_id(1) for p in wire.PDOS} | {"SYNC": 0x80}
    for name, n in frames:
        rows.append(
            f"| {name} | 0x{ids[name]:03X} | {_objects(name)} | {n} | {frame_bits(n)} | "
            f"{frame_bits(n, False)} |"
        )
    worst = sum(frame_bits(n) for _, n in frames)
    plain = sum(frame_bits(n, False) for _, n in frames)
    rows.append(f"| **one cycle** | | | {sum(n for _, n in frames)} | {worst} | {plain} |")
    load = worst * rate_hz / BITRATE
    rows.append("")
    rows.append(
        f"{len(frames)} frames per cycle ({len(wire.RPDOS)} RPDOs, {len(wire.TPDOS)} TPDOs and "
        f"the SYNC); at {rate_hz:.0f} Hz on a 1 Mbit/s bus: {100 * load:.1f} % of the bus per "
        f"arm with worst-case stuffing ({100 * plain * rate_hz / BITRATE:.1f} % without), "
        f"{worst * rate_hz / 1000:.0f} kbit/s; the heartbeat (a 1-byte frame every 100 ms) adds "
        f"{100 * frame_bits(1) * 10 / BITRATE:.2f} %."
    )
    return "\n".join(rows) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m lsvd.tools.busload", description=__doc__)
    parser.add_argument("--docs", action="store_true", help="write docs/can.md's block")
    args = parser.parse_args(argv)
    text = markdown()
    print(text, end="")
    if args.docs and not docblock.replace(CAN, "busload", text):
        print(f"{CAN}: no busload block", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
