"""``lsvd.settings``: the controller settings of a node, read by SDO (``lsvd.sdo``), printed and
compared. Any master on the bus may change them (NMT pre-operational, an SDO write, NMT start), so
a host that reports on a run reads them before it starts the node and again after the run.

    settings = read(SdoClient(bus, 1))
    print(settings.block(1, "before NMT start"))
    ... the run ...
    changed = changes(settings, read(sdo))     # ["gain 20 -> 30", ...]; empty: unchanged

What is read: 0x2100:1..21 (the controller's settings), 0x2101:1..6 (the joint speed limits),
0x2102:1..6 (the joint acceleration limits), 0x2103:1..6 (the joint jerk limits) and 0x2200:13
(the number of settings changes the node accepted). 0x2100:16..21, 0x2102, 0x2103 and 0x2200:13
are newer entries: a node without them answers "object does not exist" (0x06020000) or
"sub-index does not exist" (0x06090011) and they are reported as absent. The
names and units are those of the object dictionary (``lsvd.eds.entries``, the firmware's own
table), with the host's own for objects the table does not have yet.
"""

from __future__ import annotations

import functools
import re
import struct
from dataclasses import dataclass
from typing import Any

from .sdo import (
    OBJECT_DOES_NOT_EXIST,
    SUBINDEX_DOES_NOT_EXIST,
    SdoAbortedError,
    SdoClient,
    SdoError,
)

WIDTH = 100  # columns of the printed block


@dataclass(frozen=True)
class Setting:
    """One value: ``kind`` "method" (UNSIGNED8, shown by name), "u8", "u32" or "real32";
    ``label`` the short name printed; ``fallback`` the object dictionary's name of an entry the
    host's table lacks (an object being added to the firmware)."""

    index: int
    sub: int
    kind: str
    label: str
    fallback: str = ""

    @property
    def key(self) -> str:
        return f"0x{self.index:04X}:{self.sub}"


@dataclass(frozen=True)
class Group:
    """The values of one object; ``absent``: the abort codes that mean the node lacks them
    (nodes from before the object), ``joints``: one value per joint, printed as a row."""

    index: int
    fallback: str
    settings: tuple[Setting, ...]
    absent: frozenset[int] = frozenset()
    joints: bool = False


def _joints(index: int, what: str, unit: str) -> tuple[Setting, ...]:
    return tuple(
        Setting(index, j, "real32", f"joint {j} {what}", f"Joint {j} ({unit})") for j in range(1, 7)
    )


GROUPS: tuple[Group, ...] = (
    Group(
        0x2100,
        "Controller settings",
        (
            Setting(0x2100, 1, "method", "method"),
            Setting(0x2100, 2, "real32", "eps"),
            Setting(0x2100, 3, "real32", "gain"),
            Setting(0x2100, 4, "u32", "target timeout"),
            Setting(0x2100, 5, "real32", "jump"),
            Setting(0x2100, 6, "real32", "turn"),
            Setting(0x2100, 7, "real32", "step"),
            Setting(0x2100, 8, "real32", "tool speed"),
            Setting(0x2100, 9, "real32", "tool angular speed"),
            Setting(0x2100, 10, "real32", "tool accel"),
            Setting(0x2100, 11, "real32", "tool angular accel"),
            Setting(0x2100, 12, "real32", "wdls lambda"),
            Setting(0x2100, 13, "real32", "servo lower"),
            Setting(0x2100, 14, "real32", "servo hard stop"),
            Setting(0x2100, 15, "real32", "servo leaving"),
            Setting(0x2100, 16, "real32", "wdls eps"),
            Setting(0x2100, 17, "real32", "svf eps"),
            Setting(0x2100, 18, "real32", "svf lambda max"),
            Setting(0x2100, 19, "u8", "clik order"),
            Setting(0x2100, 20, "real32", "kp"),
            Setting(0x2100, 21, "real32", "kd"),
        ),
        absent=frozenset({SUBINDEX_DOES_NOT_EXIST}),  # 16..21: nodes from before them
    ),
    Group(0x2101, "Joint speed limits", _joints(0x2101, "speed", "rad/s"), joints=True),
    Group(
        0x2102,
        "Joint acceleration limits",
        _joints(0x2102, "accel", "rad/s2"),
        absent=frozenset({OBJECT_DOES_NOT_EXIST}),
        joints=True,
    ),
    Group(
        0x2103,
        "Joint jerk limits",
        _joints(0x2103, "jerk", "rad/s3"),
        absent=frozenset({OBJECT_DOES_NOT_EXIST}),
        joints=True,
    ),
    Group(
        0x2200,
        "Diagnostics",
        (Setting(0x2200, 13, "u32", "settings changes", "Settings changes"),),
        absent=frozenset({SUBINDEX_DOES_NOT_EXIST}),
    ),
)
SETTINGS: tuple[Setting, ...] = tuple(s for g in GROUPS for s in g.settings)
COUNTER = SETTINGS[-1]  # 0x2200:13, advanced by the node on every settings change it accepts
# the objects an SDO write to changes the controller's settings
WRITABLE_OBJECTS = frozenset({0x2100, 0x2101, 0x2102, 0x2103, 0x2400, 0x2402})


@functools.cache
def _table() -> tuple[dict[int, str], dict[tuple[int, int], str]]:
    """The object dictionary's names (the firmware's table, through cffi): by index, and by
    (index, sub). Empty when the table cannot be read: the host's own names are used."""
    try:
        from . import eds

        entries = eds.entries()
    except (ImportError, OSError, RuntimeError):
        return {}, {}
    return {e.index: e.object for e in entries}, {(e.index, e.sub): e.name for e in entries}


def name(setting: Setting) -> str:
    """The object dictionary's name of the entry ("Feedback gain K", "Joint 1 (rad/s)")."""
    found = _table()[1].get((setting.index, setting.sub))
    return found or setting.fallback or setting.key


def title(group: Group) -> str:
    """The object's name ("Controller settings"); for an object read for one entry, the entry's."""
    if len(group.settings) == 1:
        return name(group.settings[0])
    return _table()[0].get(group.index) or group.fallback


def unit(setting: Setting) -> str:
    """The unit in the entry's name ("(m/s)" at its end), "" for none; a method has none (its
    name lists the methods in parentheses)."""
    if setting.kind == "method":
        return ""
    found = re.search(r"\(([^()]*)\)\s*$", name(setting))
    return found.group(1) if found else ""


def decode(setting: Setting, data: bytes) -> int | float:
    """The value of the bytes an upload gave; SdoError when their length does not fit."""
    size = 4 if setting.kind in ("u32", "real32") else 1
    if len(data) != size:
        raise SdoError(
            setting.index, setting.sub, f"{len(data)} bytes where the host expects {size}"
        )
    if setting.kind == "real32":
        return float(struct.unpack("<f", data)[0])
    return int.from_bytes(data, "little")


def text(setting: Setting, value: int | float, with_unit: bool = True) -> str:
    """A value as printed: REAL32 to 6 significant digits (of the about 7 it holds, the last is
    the rounding of a decimal), a method by name, the unit."""
    if setting.kind == "method":
        from .kernel import METHODS

        names = {number: key for key, number in METHODS.items()}
        return names.get(int(value), str(value))
    shown = f"{value:.6g}" if isinstance(value, float) else str(value)
    u = unit(setting) if with_unit else ""
    return f"{shown} {u}" if u else shown


@dataclass
class NodeSettings:
    """What the node answered for each setting: the raw bytes, None when it lacks the entry."""

    raw: dict[Setting, bytes | None]

    def value(self, setting: Setting) -> int | float | None:
        data = self.raw.get(setting)
        return None if data is None else decode(setting, data)

    @property
    def count(self) -> int:
        """The settings the node has (its absent entries left out)."""
        return sum(1 for data in self.raw.values() if data is not None)

    def block(self, node: int, when: str) -> str:
        """The compact readable block: one line (wrapped at WIDTH) per object."""
        lines = [f"lsvd-host: node {node}'s settings ({when}):"]
        for group in GROUPS:
            present = [(s, v) for s in group.settings if (v := self.value(s)) is not None]
            head = f"  {title(group)} ({_where(group)})"
            if not present:
                lines.append(f"{head}: not on this node")
            elif group.joints:
                units = [unit(s) for s, _ in present]
                common = max(units, key=units.count)  # the first of the most frequent
                others = [f"; joint {s.sub}: {unit(s)}" for s, _ in present if unit(s) != common]
                values = " ".join(text(s, v, with_unit=False) for s, v in present)
                lines.append(
                    f"  {title(group)} ({_where(group)}, {common}{''.join(others)}): {values}"
                )
            elif len(group.settings) == 1:  # the line names it already
                lines.append(f"{head}: {text(*present[0])}")
            else:
                items = [f"{s.label} {text(s, v)}" for s, v in present]
                lines.extend(_wrap(f"{head}: ", items))
        return "\n".join(lines)

    def as_dict(self) -> dict[str, Any]:
        """{"0x2100:3": {"label", "name", "value"}} for every setting the node has (JSON)."""
        return {
            s.key: {"label": s.label, "name": name(s), "value": self.value(s)}
            for s in SETTINGS
            if self.raw.get(s) is not None
        }


def _where(group: Group) -> str:
    if len(group.settings) == 1:
        return group.settings[0].key
    return f"0x{group.index:04X}"


def _wrap(first: str, items: list[str]) -> list[str]:
    """Items joined by ", ", each kept whole, in lines of at most WIDTH columns."""
    lines: list[str] = []
    line, empty = first, True
    for k, item in enumerate(items):
        piece = item + ("," if k < len(items) - 1 else "")
        if not empty and len(line) + len(piece) > WIDTH:
            lines.append(line.rstrip())
            line = "    "
        line += piece + " "
        empty = False
    lines.append(line.rstrip())
    return lines


def read(sdo: SdoClient) -> NodeSettings:
    """Every setting, by SDO upload; an absent object (its group's tolerated abort) is skipped
    after its first entry. Raises SdoError (SdoAbortedError, SdoTimeoutError) otherwise."""
    raw: dict[Setting, bytes | None] = {}
    for group in GROUPS:
        lacking = False
        for s in group.settings:
            if lacking:
                raw[s] = None
                continue
            try:
                data = sdo.upload(s.index, s.sub)
            except SdoAbortedError as exc:
                if exc.code not in group.absent:
                    raise
                raw[s] = None
                lacking = exc.code == OBJECT_DOES_NOT_EXIST  # the others would abort the same
                continue
            decode(s, data)  # its length fits, or SdoError now rather than when printed
            raw[s] = data
    return NodeSettings(raw)


def changes(before: NodeSettings, after: NodeSettings) -> list[str]:
    """Every setting whose bytes differ ("gain 20 -> 30", "tool speed 1 -> 0.8 m/s"), the counter
    of changes among them; an entry there once and absent the other time counts too."""
    out = []
    for s in SETTINGS:
        old, new = before.raw.get(s), after.raw.get(s)
        if old == new:
            continue
        was = "absent" if old is None else text(s, decode(s, old), with_unit=False)
        now = "absent" if new is None else text(s, decode(s, new))
        out.append(f"{s.label} {was} -> {now}")
    return out
