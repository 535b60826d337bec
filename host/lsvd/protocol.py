"""The CAN protocol: the project's DBC (``firmware/lsvd.dbc``, generated with the firmware's
tables from the one description ``lsvd.wire``) read with cantools, the CANopen identifiers for a
node id, the protocol's names, and the firmware's own codec through cffi (used by the tests and
as the in-process reference of what the firmware decodes)."""

from __future__ import annotations

import functools
import logging
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from . import kernel, wire


def _protocol_file(name: str, variable: str) -> Path:
    """$variable, else the copy installed with the package (lsvd/data/, put there by setup.py),
    else the firmware's own in this checkout."""
    env = os.environ.get(variable)
    if env:
        return Path(env)
    installed = Path(__file__).resolve().parent / "data" / name
    if installed.exists():
        return installed
    return Path(__file__).resolve().parents[2] / "firmware" / name


def dbc_path() -> Path:
    """The DBC: $LSVD_DBC, else the package's copy, else firmware/lsvd.dbc of this checkout."""
    return _protocol_file("lsvd.dbc", "LSVD_DBC")


def eds_path() -> Path:
    """The EDS (CiA 306) of the node: $LSVD_EDS, else the package's, else firmware/lsvd.eds."""
    return _protocol_file("lsvd.eds", "LSVD_EDS")


def _identifiers(node: int) -> dict[str, int]:
    """Each message's identifier for a node id (the description's: base + node id, PDO5 to PDO8 on
    PDO1's to PDO4's identifiers of node id ^ 0x40)."""
    out = {m.name: m.base + (node if m.per_node else 0) for m in wire.OTHER_MESSAGES}
    out |= {m.name: m.base + (node if m.per_node else 0) for m in wire.LINK_MESSAGES}
    if node == 0x7F:  # the host's heartbeat moves out of node 127's way (lsvd-host --host-id)
        out["Host_heartbeat"] = 0x77E
    return out | {p.message: p.cob_id(node) for p in wire.PDOS}


@functools.cache
def database(node: int = 1) -> Any:
    """The DBC for a node id 1..127: the node's identifiers are those of node 1 moved to the
    node's (the predefined connection set's base + node id)."""
    import cantools

    if not 1 <= int(node) <= 127:
        raise ValueError(f"a CANopen node id is 1..127, got {node}")
    path = dbc_path()
    if not path.exists():
        raise FileNotFoundError(f"the CAN database {path} is missing (set LSVD_DBC to its path)")
    # SYNC and SYNC_counter share 0x080: cantools warns that the identifier looks up the last
    # (the empty SYNC), which is what the DBC's order intends
    log = logging.getLogger("cantools.database.can.database")
    level = log.level
    log.setLevel(logging.ERROR)
    try:
        db = cantools.database.load_file(str(path))
        ids = _identifiers(int(node))
        for msg in db.messages:
            msg.frame_id = ids.get(msg.name, msg.frame_id)
        db.refresh()
    finally:
        log.setLevel(level)
    return db


def frame_id(name: str, node: int = 1) -> int:
    """The identifier of a message for a node id."""
    return int(database(node).get_message_by_name(name).frame_id)


# In the order of lsvd_msg_kind (firmware/include/lsvd/protocol.h; tests/test_codec.py checks the
# firmware's classification of each against it).
MESSAGES = (
    *(m.name for m in wire.OTHER_MESSAGES),
    *(p.message for p in wire.PDOS),
)
KIND = {name: i for i, name in enumerate(MESSAGES)}
TARGET_PARTS = tuple(p.message for p in wire.RPDOS)
CYCLE_PARTS = tuple(p.message for p in wire.TPDOS)

# The protocol's names, from its one description (lsvd.wire), which also writes them into the
# DBC's value tables and the firmware's constants (tests/test_protocol_names.py checks those and
# the docs against them).
NMT_COMMANDS = {v: k for k, v in wire.NMT_COMMANDS.items()}
NMT_START = NMT_COMMANDS["start"]
NMT_STOP = NMT_COMMANDS["stop"]
NMT_PREOPERATIONAL = NMT_COMMANDS["pre_operational"]
NMT_RESET_NODE = NMT_COMMANDS["reset_node"]
NMT_RESET_COMMUNICATION = NMT_COMMANDS["reset_communication"]
HEARTBEAT_STATES = dict(wire.HEARTBEAT_STATES)
_HB = {v: k for k, v in HEARTBEAT_STATES.items()}
NMT_STATE_BOOTUP = _HB["boot_up"]
NMT_STATE_STOPPED = _HB["stopped"]
NMT_STATE_OPERATIONAL = _HB["operational"]
NMT_STATE_PREOPERATIONAL = _HB["pre_operational"]
# the state a node's heartbeat reports in answer to each NMT command (CiA 301; after a reset, the
# boot-up message)
NMT_ANSWER = {
    NMT_START: NMT_STATE_OPERATIONAL,
    NMT_STOP: NMT_STATE_STOPPED,
    NMT_PREOPERATIONAL: NMT_STATE_PREOPERATIONAL,
    NMT_RESET_NODE: NMT_STATE_BOOTUP,
    NMT_RESET_COMMUNICATION: NMT_STATE_BOOTUP,
}
EMCY_CODES = {k: v[0] for k, v in wire.EMCY_CODES.items()}
_EMCY = {v: k for k, v in EMCY_CODES.items()}
EMCY_DEADLINE = _EMCY["deadline_overrun"]
EMCY_INVALID_TARGET = _EMCY["invalid_target"]
EMCY_LOOP_STALLED = _EMCY["loop_stalled"]
EMCY_FORCE_LIMIT = _EMCY["force_limit"]
EMCY_FORCE_SENSOR = _EMCY["force_sensor"]
EMCY_TIMEOUT = _EMCY["timeout"]  # fault 4: the target stream's; fault 0: a heartbeat lost
STATUS_STATES = dict(wire.STATUS_STATES)
_ST = {v: k for k, v in STATUS_STATES.items()}
STATE_WAITING = _ST["waiting"]
STATE_TRACKING = _ST["tracking"]
STATE_HOLDING = _ST["holding"]
STATE_STOPPED = _ST["stopped"]
STATE_ABORTED = _ST["aborted"]
FAULTS = dict(enumerate(wire.FAULTS))
REJECT_REASONS = tuple(name for name, _ in wire.REJECT_REASONS)
# reasons that mean a target of the stream was refused
TARGET_REJECTS = frozenset(
    REJECT_REASONS.index(name)
    for name in (
        "stale_counter",
        "duplicate_counter",
        "incomplete_target",
        "invalid_quaternion",
        "invalid_target",
        "unreachable",
        "jump",
        "feedforward",
        "turn",
    )
)


class FirmwareCodec:
    """lsvd_codec_pack/unpack and the target assembler of the firmware (cffi)."""

    def __init__(self, precision: str = "float64") -> None:
        self._mod = kernel._module(precision)

    def pack(self, name: str, values: Sequence[float], node: int = 1) -> tuple[int, bytes]:
        ffi, lib = self._mod.ffi, self._mod.lib
        n = lib.lsvdpy_codec_signal_count(KIND[name])
        vals = np.zeros(max(n, 1))
        vals[:n] = values
        ident = ffi.new("uint32_t *")
        length = ffi.new("uint8_t *")
        data = ffi.new("uint8_t[8]")
        rc = lib.lsvdpy_codec_pack(
            KIND[name], node, ffi.from_buffer("double[]", vals), ident, length, data
        )
        if rc != 0:
            raise ValueError(f"the firmware codec refused {name} {list(values)}: code {rc}")
        return int(ident[0]), bytes(ffi.buffer(data, length[0]))

    def unpack(self, name: str, ident: int, data: bytes) -> npt.NDArray[np.float64] | int:
        """The signal values, or the negative error code."""
        ffi, lib = self._mod.ffi, self._mod.lib
        n = lib.lsvdpy_codec_signal_count(KIND[name])
        out = np.zeros(max(n, 1))
        buf = ffi.new("uint8_t[8]", bytes(data[:8]).ljust(8, b"\0"))
        rc = lib.lsvdpy_codec_unpack(
            KIND[name], ident, len(data), buf, ffi.from_buffer("double[]", out)
        )
        return int(rc) if rc != 0 else out[:n]

    def classify(self, ident: int, node: int = 1) -> str | None:
        k = self._mod.lib.lsvdpy_codec_classify(node, ident, 8)
        return MESSAGES[k] if k >= 0 else None

    def assembler(self) -> FirmwareAssembler:
        return FirmwareAssembler(self._mod)


class FirmwareAssembler:
    """lsvd_target_assembler: joins Target1..5 of one counter."""

    def __init__(self, mod: Any) -> None:
        self._mod = mod
        self._a = mod.ffi.new("lsvd_target_assembler *")
        mod.lib.lsvdpy_assembler_init(self._a)

    def feed(self, name: str, values: Sequence[float]) -> tuple[int, dict[str, Any] | None]:
        ffi = self._mod.ffi
        vals = np.zeros(8)
        given = np.asarray(values, dtype=np.float64)[:8]
        vals[: len(given)] = given
        out = np.zeros(18)
        rc = int(
            self._mod.lib.lsvdpy_assembler_feed(
                self._a,
                KIND[name],
                ffi.from_buffer("double[]", vals),
                ffi.from_buffer("double[]", out),
            )
        )
        if rc != 1:
            return rc, None
        return rc, {"position": out[:3], "rotation": out[3:12].reshape(3, 3), "velocity": out[12:]}


def quaternion_from_rotation(R: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """(w, x, y, z) with w >= 0 of a rotation matrix (Shepperd's method)."""
    m = np.asarray(R, dtype=np.float64)
    tr = np.trace(m)
    if tr > 0:
        s = 2.0 * np.sqrt(1.0 + tr)
        q = np.array(
            [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
        )
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k])
        q = np.zeros(4)
        q[0] = (m[k, j] - m[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (m[j, i] + m[i, j]) / s
        q[1 + k] = (m[k, i] + m[i, k]) / s
    q /= np.linalg.norm(q)
    return q if q[0] >= 0 else -q


def carrier(signal: str) -> str:
    """The Target message that carries a target signal by default."""
    return next(p.message for p in wire.RPDOS if signal in [o.signal for o in p.entries])


@functools.cache
def signal_range(message: str, signal: str) -> tuple[float, float]:
    """The (minimum, maximum) the DBC gives a signal: what the wire can carry."""
    sig = database().get_message_by_name(message).get_signal_by_name(signal)
    return float(sig.minimum), float(sig.maximum)


def wire_quaternion(R: npt.ArrayLike) -> tuple[float, float, float]:
    """(x, y, z) of R's quaternion as the wire carries it: w = sqrt(1 - x^2 - y^2 - z^2) >= 0 is
    implied and each of x, y, z fits [-1, 1 - 2^-15]. Near a half turn (w close to 0: the tool
    pointing down, say) +1 does not fit; of the two encodings, (x, y, z) clipped and
    (-x, -y, -z) clipped, the one whose rotation is closer to R is sent: at w = 0 exactly the
    second is the same rotation, and elsewhere the difference stays below 0.7 degree (the
    resolution of an implied w near 0)."""
    q = quaternion_from_rotation(R)
    low, high = signal_range(carrier("qx"), "qx")
    best: tuple[float, npt.NDArray[np.float64]] | None = None
    for xyz in (q[1:], -q[1:]):
        c = np.clip(xyz, low, high)
        w = np.sqrt(max(0.0, 1.0 - float(c @ c)))
        sent = np.concatenate([[w], c])
        closeness = abs(float(sent @ q)) / float(np.linalg.norm(sent))
        if best is None or closeness > best[0] + 1e-15:
            best = (closeness, c)
    assert best is not None
    return float(best[1][0]), float(best[1][1]), float(best[1][2])


def target_messages(
    counter: int, position: npt.ArrayLike, rotation: npt.ArrayLike, velocity: npt.ArrayLike
) -> list[tuple[str, dict[str, float]]]:
    """The Target messages (name, signals) of one target, in the default mapping."""
    p = np.asarray(position, dtype=np.float64)
    v = np.asarray(velocity, dtype=np.float64)
    qx, qy, qz = wire_quaternion(rotation)
    values = {
        "counter": counter & 0xFF,
        "x": p[0],
        "y": p[1],
        "z": p[2],
        "qx": qx,
        "qy": qy,
        "qz": qz,
        "vx": v[0],
        "vy": v[1],
        "vz": v[2],
        "wx": v[3],
        "wy": v[4],
        "wz": v[5],
    }
    return [(m.message, {o.signal: values[o.signal] for o in m.entries}) for m in wire.RPDOS]
