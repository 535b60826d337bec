"""The node's EDS (CiA 306), generated from the firmware's object dictionary (firmware/src/od.c,
with the PDOs' entries generated from ``lsvd.wire``, read through cffi): the shipped
``firmware/lsvd.eds`` is this text, and a test checks that it still is (and that eds-validate
finds no error in it). DefaultValue is the value of a node just started with the irb2000's
defaults; the COB-IDs are written ``$NODEID+0x...`` so that a master loads the file for any node id.

    canopen.RemoteNode(5, str(lsvd.protocol.eds_path()))
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from . import kernel, wire

OD_READ, OD_WRITE, OD_PDO, OD_PREOP, OD_NODE_ID, OD_CONST = 0x01, 0x02, 0x04, 0x08, 0x10, 0x20
OD_RXPDO = 0x40
UNSIGNED32, REAL32, VISIBLE_STRING = 0x0007, 0x0008, 0x0009
ALL = 0xFFFFFFFF  # the `high` of an entry without a range
SIGNED = {0x0002, 0x0003, 0x0004}


@dataclass(frozen=True)
class Entry:
    """One (index, subindex) of the firmware's object dictionary (lsvd_od_entry, od.h).

    ``object_type``: 0x7 VAR, 0x8 ARRAY or 0x9 RECORD, of the object the entry belongs to.
    ``data_type``: the CiA 301 data type (e.g. ``REAL32``, ``VISIBLE_STRING``). ``flags``: the
    ``OD_*`` bits. ``low``, ``high``: the accepted range of an integer write. ``object``,
    ``name``: the object's and the entry's names. ``default``: the little-endian bytes of its
    value on a node just started (node id 1, the irb2000's defaults); empty when the firmware
    cannot read it.
    """

    index: int
    sub: int
    object_type: int
    data_type: int
    flags: int
    low: int
    high: int
    object: str
    name: str
    default: bytes


def entries() -> list[Entry]:
    """The firmware's dictionary, in its order (index, then subindex), read from the float32
    build. Raises RuntimeError when an entry cannot be read, ImportError when unbuilt."""
    mod: Any = kernel._module("float32")
    ffi, lib = mod.ffi, mod.lib
    out = []
    buf = ffi.new("uint8_t[64]")
    for i in range(lib.lsvdpy_od_count()):
        fields = [
            ffi.new(t)
            for t in (
                "uint16_t *",
                "uint8_t *",
                "uint8_t *",
                "uint16_t *",
                "uint8_t *",
                "int32_t *",
                "uint32_t *",
                "char **",
                "char **",
            )
        ]
        if lib.lsvdpy_od_entry(i, *fields) != 0:
            raise RuntimeError(f"object dictionary entry {i} is missing")
        n = lib.lsvdpy_od_default(i, buf, 64)
        default = bytes(ffi.buffer(buf, n)) if n >= 0 else b""
        index, sub, otype, dtype, flags, low, high, obj, name = (f[0] for f in fields)
        out.append(
            Entry(
                int(index),
                int(sub),
                int(otype),
                int(dtype),
                int(flags),
                int(low),
                int(high),
                ffi.string(obj).decode(),
                ffi.string(name).decode(),
                default,
            )
        )
    return out


def _access(e: Entry) -> str:
    """CiA 306's access type: an RPDO-mapped object is rww (written by its RPDO)."""
    if e.flags & OD_RXPDO:
        return "rww"
    if e.flags & OD_CONST:
        return "const"
    if e.flags & OD_WRITE:
        return "rw"
    return "ro"


def _default(e: Entry) -> str:
    if e.data_type == VISIBLE_STRING:
        return e.default.decode("ascii")
    if e.data_type == REAL32:
        import struct

        return repr(struct.unpack("<f", e.default)[0])
    value = int.from_bytes(e.default, "little", signed=e.data_type in SIGNED)
    if e.flags & OD_NODE_ID:
        return f"$NODEID+0x{value - 1:X}"  # written for node 1
    if e.data_type == UNSIGNED32:
        return f"0x{value:08X}"  # as CiA 306 writes a mapping entry: all eight digits
    return f"0x{value:X}" if value >= 0 and e.data_type not in SIGNED else str(value)


def real_range(e: Entry) -> tuple[float, float] | None:
    """A REAL32 setting's range as the firmware checks it (lsvd_node_setting_range, from the
    table of lsvd_controller_config_check; the decimals its source writes, from the float64
    build): (low, high), low 0 for a limit that 0 switches off; None for another entry. An open
    range (low < x) gives its low, which the node itself refuses."""
    mod: Any = kernel._module("float64")
    out = mod.ffi.new("double[2]")
    flags = mod.ffi.new("int[2]")
    if mod.lib.lsvdpy_setting_range(e.index, e.sub, out, out + 1, flags, flags + 1) != 0:
        return None
    return (0.0 if flags[1] else float(out[0]), float(out[1]))


def _variable(lines: list[str], section: str, e: Entry, name: str) -> None:
    lines.append(f"[{section}]")
    lines.append(f"ParameterName={name}")
    lines.append("ObjectType=0x7")
    lines.append(f"DataType=0x{e.data_type:04X}")
    lines.append(f"AccessType={_access(e)}")
    lines.append(f"DefaultValue={_default(e)}")
    # an integer's range, when the table gives one (0 .. 0xFFFFFFFF: none)
    if (
        e.flags & OD_WRITE
        and e.data_type not in (REAL32, VISIBLE_STRING)
        and e.high not in (0, ALL)
    ):
        lines.append(f"LowLimit={e.low}")
        lines.append(f"HighLimit={e.high}")
    real = real_range(e) if e.flags & OD_WRITE and e.data_type == REAL32 else None
    if real is not None:
        lines.append(f"LowLimit={real[0]:.9g}")
        lines.append(f"HighLimit={real[1]:.9g}")
    lines.append(f"PDOMapping={1 if e.flags & OD_PDO else 0}")
    lines.append("")


def generate() -> str:
    """The EDS text (CiA 306, ``\n`` line ends, ending with a newline): the file info, device
    info from the identity object 0x1018 and the name 0x1008, then the mandatory, optional and
    manufacturer objects with their subindices. Raises RuntimeError as ``entries`` does (and
    KeyError or StopIteration if the dictionary lacked 0x1018 or 0x1008)."""
    es = entries()
    by_index: dict[int, list[Entry]] = {}
    for e in es:
        by_index.setdefault(e.index, []).append(e)
    mandatory = [i for i in (0x1000, 0x1001, 0x1018) if i in by_index]
    optional = [i for i in by_index if i < 0x2000 and i not in mandatory]
    manufacturer = [i for i in by_index if i >= 0x2000]
    ident = {e.sub: int.from_bytes(e.default, "little") for e in by_index[0x1018]}
    name = next(e for e in es if e.index == 0x1008).default.decode("ascii")
    lines = _head(name, ident)
    for title, group in (
        ("MandatoryObjects", mandatory),
        ("OptionalObjects", optional),
        ("ManufacturerObjects", manufacturer),
    ):
        lines.append(f"[{title}]")
        lines.append(f"SupportedObjects={len(group)}")
        lines.extend(f"{k + 1}=0x{index:04X}" for k, index in enumerate(group))
        lines.append("")
    for index in [*mandatory, *optional, *manufacturer]:
        subs = by_index[index]
        first = subs[0]
        if first.object_type == 0x7:
            _variable(lines, f"{index:04X}", first, first.object)
            continue
        lines.append(f"[{index:04X}]")
        lines.append(f"ParameterName={first.object}")
        lines.append(f"ObjectType=0x{first.object_type:X}")
        lines.append(f"SubNumber={len(subs)}")
        lines.append("")
        for e in subs:
            _variable(lines, f"{index:04X}sub{e.sub:X}", e, e.name)
    return "\n".join(lines)


def _head(name: str, ident: dict[int, int]) -> list[str]:
    """The sections before the objects: the file and device info (``name`` the device's name,
    0x1008; ``ident`` the identity object's values by subindex), the dummy usage, the comments."""
    return [
        "[FileInfo]",
        "FileName=lsvd.eds",
        "FileVersion=2",
        "FileRevision=0",
        "EDSVersion=4.0",
        f"Description={name}: the local SVD inverse Cartesian controller (generated from "
        "firmware/src/od.c and host/lsvd/wire.py by lsvd.eds)",
        f"CreationTime={wire.EDS_TIME}",
        f"CreationDate={wire.EDS_DATE}",
        "CreatedBy=lsvd",
        f"ModificationTime={wire.EDS_TIME}",
        f"ModificationDate={wire.EDS_DATE}",
        "ModifiedBy=lsvd",
        "",
        "[DeviceInfo]",
        "VendorName=lsvd",
        f"VendorNumber=0x{ident[1]:08X}",
        f"ProductName={name}",
        f"ProductNumber=0x{ident[2]:08X}",
        f"RevisionNumber=0x{ident[3]:08X}",
        "OrderCode=lsvd",
        "BaudRate_10=0",
        "BaudRate_20=0",
        "BaudRate_50=0",
        "BaudRate_125=1",
        "BaudRate_250=1",
        "BaudRate_500=1",
        "BaudRate_800=0",
        "BaudRate_1000=1",
        "SimpleBootUpMaster=0",
        "SimpleBootUpSlave=1",
        "Granularity=8",
        "DynamicChannelsSupported=0",
        "GroupMessaging=0",
        f"NrOfRXPDO={len(wire.RPDOS)}",
        f"NrOfTXPDO={len(wire.TPDOS)}",
        "LSS_Supported=0",
        "",
        "[DummyUsage]",
        *(f"Dummy{t:04X}=0" for t in range(1, 8)),
        "",
        "[Comments]",
        "Lines=10",
        "Line1=Settings (0x2100, 0x2101) are written when the node is not operational.",
        "Line2=PDO-mapped objects hold the frames' raw integers: the units are in their names.",
        "Line3=TPDOs go out each control cycle (transmission type 0xFE).",
        "Line4=The robot (0x2301-0x230C) is staged when not operational and taken by writing",
        "Line5='load' (0x64616F6C) to 0x2300:1; 0x2300:3 holds the firmware's code of a refusal.",
        "Line6=PDO mappings: CiA 301's procedure in pre-operational; an RPDO maps 0x2003 (with",
        "Line7=its counter 0x2003:1), a TPDO 0x2001, 0x2002, 0x2004. PDO5-8 use PDO1-4's",
        "Line8=identifiers of node id ^ 0x40. 0x2003 is written only by its RPDOs.",
        "Line9='save' to 0x1010:1 stores 0x1014, 0x1016, 0x1017, 0x1019, 0x1029, 0x2100-3",
        "Line10=and a committed robot, not the PDO mappings; 'load' to 0x1011:1: the defaults.",
        "",
    ]
