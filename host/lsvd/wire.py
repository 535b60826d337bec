"""``lsvd.wire``: the one description of the CAN protocol, from which ``make protocol``
(``lsvd.tools.protocol``) writes the DBC (``firmware/lsvd.dbc``), the C tables
(``firmware/include/lsvd/protocol.h``, ``firmware/src/protocol_tables.h``) and, through the
firmware's object dictionary that includes them, the EDS (``firmware/lsvd.eds``); a test checks
that the committed files are what it writes.

It holds the names of the codes (NMT, states, faults, reject reasons, EMCY codes), the
process-data objects with their CiA 301 types, scales and units (0x2001 joint command, 0x2002
status, 0x2003 target, 0x2004 the measured wrench), the default PDO mappings (each object mapped
whole: a byte-aligned PDO that any CANopen master encodes and decodes) and the other messages of
the link (NMT, SYNC with and without its counter, EMCY, heartbeat, SDO), and the communication
objects of the parameters a user keeps and of a master's liveness: store and restore (0x1010,
0x1011), the consumer heartbeat (0x1016) and the error behaviour (0x1029), with their ranges and
which of them 0x1010 stores."""

from __future__ import annotations

from dataclasses import dataclass

# CiA 301 data types of the process-data objects: code, bits, signed
TYPES = {
    "UNSIGNED8": (0x0005, 8, False),
    "UNSIGNED16": (0x0006, 16, False),
    "INTEGER16": (0x0003, 16, True),
    "INTEGER32": (0x0004, 32, True),
    "UNSIGNED32": (0x0007, 32, False),
}

NMT_COMMANDS = {
    1: "start",
    2: "stop",
    128: "pre_operational",
    129: "reset_node",
    130: "reset_communication",
}
HEARTBEAT_STATES = {0: "boot_up", 4: "stopped", 5: "operational", 127: "pre_operational"}
STATUS_STATES = {0: "waiting", 1: "tracking", 2: "holding", 3: "stopped", 4: "aborted"}
FAULTS = (
    "ok",
    "not_configured",
    "invalid_input",
    "joint_limit",
    "target_timeout",
    "solver",
    "numeric",
    "invalid_target",
    "target_unreachable",
    "target_jump",
    "target_feedforward",
    "target_turn",
    "force_limit",
    "force_sensor",
)
# Status.reject: (name, what it means), by number
REJECT_REASONS = (
    ("none", ""),
    ("wrong_length", "one of our identifiers with a wrong length"),
    ("not_operational", "a target while not operational"),
    ("stale_counter", "a target counter behind the stream's"),
    ("duplicate_counter", "the stream's last counter again"),
    ("incomplete_target", "parts of a target superseded before completion"),
    ("invalid_quaternion", "x^2 + y^2 + z^2 > 1"),
    ("invalid_target", "non-finite target values"),
    ("unreachable", "target outside the robot's reach"),
    ("jump", "target farther than the jump bound from the tool"),
    ("nmt_other_node", "NMT for another node (ignored)"),
    ("unknown_identifier", "an identifier not of this protocol and node"),
    ("not_classic", "extended, remote or error frame"),
    ("identifier_conflict", "one of the node's own transmit identifiers"),
    ("feedforward", "feed-forward above the tool speed limits"),
    ("turn", "turned too far from the tool's orientation"),
)
EMCY_CODES = {
    0x0000: ("error_reset", "the fault cleared"),
    0x5000: (
        "force_sensor",
        "the force sensor's reading failed: not finite, saturated, frozen or a jump (fault 13)",
    ),
    0x5530: (
        "stored_parameters_refused",
        "a stored parameter set refused, the defaults in force (detail: why)",
    ),
    0x6100: ("deadline_overrun", ""),
    0x6110: ("loop_stalled", "the control loop missed more periods than allowed"),
    0x8130: (
        "timeout",
        "CiA 301's heartbeat error: the target stream's timeout (fault 4), or a consumer "
        "heartbeat lost (fault 0, detail: the producer's node id)",
    ),
    0x8150: ("identifier_collision", "another transmitter uses one of our identifiers"),
    0x8210: ("invalid_target", "detail: the reject reason"),
    0x8240: ("sync_length", "a SYNC of a length other than 0 or 1 (detail: its length)"),
    0xFF02: ("invalid_input", ""),
    0xFF03: ("joint_limit", ""),
    0xFF05: ("solver_refused", ""),
    0xFF06: ("numeric_fault", ""),
    0xFF0C: ("force_limit", "the end-effector force, torque or force rate above its limit"),
}


@dataclass(frozen=True)
class Obj:
    """A process-data object (one subindex), mapped whole into a PDO.

    ``signal``: its name in the DBC; ``name``: in the object dictionary and the EDS (with the
    unit of the raw integer); ``scale``: physical = raw * scale; ``unit``: of the physical
    value; ``rx``: written by RPDOs (the target) or sent by TPDOs."""

    index: int
    sub: int
    signal: str
    name: str
    type: str
    scale: float = 1.0
    unit: str = ""
    rx: bool = False

    @property
    def bits(self) -> int:
        return TYPES[self.type][1]

    @property
    def signed(self) -> bool:
        return TYPES[self.type][2]

    @property
    def raw_range(self) -> tuple[int, int]:
        b = self.bits
        return (-(1 << (b - 1)), (1 << (b - 1)) - 1) if self.signed else (0, (1 << b) - 1)

    @property
    def mapping(self) -> int:
        """The mapping entry (CiA 301): index << 16 | sub << 8 | bits."""
        return self.index << 16 | self.sub << 8 | self.bits


JOINT = 2.0**-24  # rad (m for a prismatic joint): an INTEGER32 holds +-128
POSITION = 2.0**-24  # m: +-128 m, below the float build's own rounding beyond 1 m
QUATERNION = 2.0**-15  # the unit quaternion's vector part, INTEGER16
VELOCITY = 2.0**-13  # m/s: +-4 m/s in an INTEGER16
OMEGA = 2.0**-10  # rad/s: +-32 rad/s in an INTEGER16
FORCE = 2.0**-6  # N: +-512 N in an INTEGER16, a six-axis sensor's range and finer than its noise
TORQUE = 2.0**-10  # N m: +-32 N m in an INTEGER16

JOINT_OBJECTS = tuple(
    Obj(0x2001, k, f"q{k}", f"q{k} (2^-24 rad)", "INTEGER32", JOINT, "rad") for k in range(1, 7)
)
STATUS_OBJECTS = (
    Obj(0x2002, 1, "counter", "Counter (cycle mod 256)", "UNSIGNED8"),
    Obj(0x2002, 2, "cycle", "Cycle (mod 65536)", "UNSIGNED16"),
    Obj(0x2002, 3, "exec_time", "Execution time (0.125 us)", "UNSIGNED16", 0.125, "us"),
    Obj(0x2002, 4, "fault", "Fault", "UNSIGNED8"),
    Obj(0x2002, 5, "regions", "Regions", "UNSIGNED8"),
    Obj(0x2002, 6, "reject", "Reject", "UNSIGNED8"),
    Obj(0x2002, 7, "state", "State", "UNSIGNED8"),
    Obj(0x2002, 8, "limited", "Limited", "UNSIGNED8"),
)
TARGET_OBJECTS = (
    Obj(0x2003, 1, "counter", "Counter", "UNSIGNED8", rx=True),
    *(
        Obj(0x2003, 2 + k, a, f"{a} (2^-24 m)", "INTEGER32", POSITION, "m", True)
        for k, a in enumerate("xyz")
    ),
    *(
        Obj(0x2003, 5 + k, f"q{a}", f"q{a} (2^-15)", "INTEGER16", QUATERNION, "", True)
        for k, a in enumerate("xyz")
    ),
    *(
        Obj(0x2003, 8 + k, f"v{a}", f"v{a} (2^-13 m/s)", "INTEGER16", VELOCITY, "m/s", True)
        for k, a in enumerate("xyz")
    ),
    *(
        Obj(0x2003, 11 + k, f"w{a}", f"w{a} (2^-10 rad/s)", "INTEGER16", OMEGA, "rad/s", True)
        for k, a in enumerate("xyz")
    ),
)
# the compensated wrench of the cycle (controller.h's status.force: force.h's reading, filtered
# when the force filter is on), sensor frame, saturating at the type's range
WRENCH_OBJECTS = (
    *(
        Obj(0x2004, 1 + k, f"f{a}", f"f{a} (2^-6 N)", "INTEGER16", FORCE, "N")
        for k, a in enumerate("xyz")
    ),
    *(
        Obj(0x2004, 4 + k, f"t{a}", f"t{a} (2^-10 N m)", "INTEGER16", TORQUE, "N m")
        for k, a in enumerate("xyz")
    ),
)
OBJECTS = (*JOINT_OBJECTS, *STATUS_OBJECTS, *TARGET_OBJECTS, *WRENCH_OBJECTS)
OBJECT_NAMES = {0x2001: "Joint command", 0x2002: "Status", 0x2003: "Target", 0x2004: "Wrench"}


def obj(index: int, sub: int) -> Obj:
    return next(o for o in OBJECTS if (o.index, o.sub) == (index, sub))


@dataclass(frozen=True)
class Pdo:
    """A PDO with its default mapping: ``number`` 1.., ``rx`` an RPDO; ``base`` and ``xor``:
    its COB-ID is base + (node id ^ xor) (PDO1-4: the predefined connection set's; PDO5 to
    PDO8: PDO1's to PDO4's of node id ^ 0x40, the other half of the id range)."""

    number: int
    rx: bool
    message: str
    base: int
    xor: int
    objects: tuple[tuple[int, int], ...]
    comment: str

    def cob_id(self, node: int) -> int:
        return self.base + (node ^ self.xor)

    @property
    def entries(self) -> tuple[Obj, ...]:
        return tuple(obj(i, s) for i, s in self.objects)

    @property
    def length(self) -> int:
        return sum(o.bits for o in self.entries) // 8


def _t(*subs: int) -> tuple[tuple[int, int], ...]:
    return tuple((0x2003, s) for s in (1, *subs))


def _j(k: int, *status: int) -> tuple[tuple[int, int], ...]:
    return ((0x2002, 1), (0x2001, k), *((0x2002, s) for s in status))


def _w(*subs: int) -> tuple[tuple[int, int], ...]:
    return ((0x2002, 1), *((0x2004, s) for s in subs))


RPDOS = (
    Pdo(1, True, "Target1", 0x200, 0, _t(2, 5), "Cartesian target, part 1: x, qx."),
    Pdo(2, True, "Target2", 0x300, 0, _t(3, 6), "Cartesian target, part 2: y, qy."),
    Pdo(3, True, "Target3", 0x400, 0, _t(4, 7), "Cartesian target, part 3: z, qz."),
    Pdo(4, True, "Target4", 0x500, 0, _t(8, 9, 10), "Cartesian target, part 4: v (m/s)."),
    Pdo(5, True, "Target5", 0x200, 0x40, _t(11, 12, 13), "Cartesian target, part 5: w (rad/s)."),
)
TPDOS = (
    Pdo(1, False, "JointCommand1", 0x180, 0, _j(1, 2), "Joint 1's command and the cycle."),
    Pdo(2, False, "JointCommand2", 0x280, 0, _j(2, 3), "Joint 2's command, the execution time."),
    Pdo(3, False, "JointCommand3", 0x380, 0, _j(3, 4, 7), "Joint 3's command, fault and state."),
    Pdo(4, False, "JointCommand4", 0x480, 0, _j(4, 5, 8), "Joint 4's command, regions, limited."),
    Pdo(5, False, "JointCommand5", 0x180, 0x40, _j(5, 6), "Joint 5's command, the last reject."),
    Pdo(6, False, "JointCommand6", 0x280, 0x40, _j(6), "Joint 6's command."),
    Pdo(7, False, "Wrench1", 0x380, 0x40, _w(1, 2, 3), "The measured force f (N), sensor frame."),
    Pdo(8, False, "Wrench2", 0x480, 0x40, _w(4, 5, 6), "The measured torque (N m), sensor frame."),
)
PDOS = (*RPDOS, *TPDOS)
MAX_ENTRIES = 8  # mapping entries of a PDO (8 bytes of UNSIGNED8)


@dataclass(frozen=True)
class Signal:
    """A signal of a message that is not a PDO: bits, scale, its range."""

    name: str
    start: int
    bits: int
    signed: bool = False
    scale: float = 1.0
    unit: str = ""
    maximum: int | None = None


@dataclass(frozen=True)
class Message:
    """A message of the DBC: ``base`` + the node id when ``per_node``; ``sender`` Host or
    Controller; ``codec``: one of the firmware codec's kinds (lsvd_msg_kind)."""

    name: str
    base: int
    per_node: bool
    length: int
    sender: str
    signals: tuple[Signal, ...]
    comment: str
    codec: bool = True


OTHER_MESSAGES = (
    Message(
        "NMT",
        0x000,
        False,
        2,
        "Host",
        (Signal("command", 0, 8), Signal("node", 8, 8, maximum=127)),
        "NMT command: 1 start (operational), 2 stop, 128 pre-operational, 129 reset node, "
        "130 reset communication; node 0 addresses all nodes.",
    ),
    Message(
        "SYNC",
        0x080,
        False,
        0,
        "Host",
        (),
        "SYNC: in sync mode each SYNC runs exactly one control cycle. CiA 301 lets it carry "
        "one byte, the counter (0x1019): SYNC_counter; the node takes both.",
    ),
    Message(
        "EMCY",
        0x080,
        True,
        8,
        "Controller",
        (
            Signal("error_code", 0, 16),
            Signal("error_register", 16, 8),
            Signal("fault", 24, 8),
            Signal("cycle", 32, 16),
            Signal("detail", 48, 16),
        ),
        "Emergency. error_code: 0x0000 error reset, 0x5530 stored parameters refused (the "
        "defaults in force; detail: why), 0x6100 deadline overrun, 0x6110 control loop stalled "
        "(detail: periods missed), 0x8130 timeout (fault 4: of the target stream; fault 0: a "
        "consumer heartbeat lost, detail: the producer's node id), 0x8150 identifier collision "
        "(another transmitter uses the node's identifiers), 0x8210 invalid target (detail: the "
        "reject reason), 0x8240 a SYNC of another length than 0 or 1 (detail: its length), "
        "0xFF02 invalid input, 0xFF03 joint limit, 0xFF05 solver refused, 0xFF06 numeric "
        "fault. fault: the controller's return code. COB-ID 0x1014.",
    ),
    Message(
        "Heartbeat",
        0x700,
        True,
        1,
        "Controller",
        (Signal("state", 0, 8),),
        "Heartbeat with the NMT state, every 100 ms by default.",
    ),
)
SDO_SIGNALS = (
    Signal("command", 0, 8),
    Signal("index", 8, 16),
    Signal("subindex", 24, 8),
    Signal("data", 32, 32),
)
LINK_MESSAGES = (
    Message(
        "SYNC_counter",
        0x080,
        False,
        1,
        "Host",
        (Signal("counter", 0, 8, maximum=240),),
        "SYNC with the CiA 301 counter (1 .. the overflow value 0x1019): the same identifier "
        "as SYNC, one byte; the node runs one cycle for it as for the empty SYNC.",
        codec=False,
    ),
    Message(
        "Host_heartbeat",
        0x77F,
        False,
        1,
        "Host",
        (Signal("state", 0, 8),),
        "The master's heartbeat (lsvd-host run: its own node id, 127 by default, 126 for a node "
        "127, --host-id; state 5, operational), which the node's consumer heartbeat (0x1016) "
        "watches: lost, the node stops the motion and leaves operational (EMCY 0x8130).",
        codec=False,
    ),
    Message(
        "SDO_request",
        0x600,
        True,
        8,
        "Host",
        SDO_SIGNALS,
        "SDO request (client to server, CiA 301). command: the command specifier byte; index, "
        "subindex and data as an expedited transfer carries them (a segment's 7 data bytes "
        "follow the command byte).",
        codec=False,
    ),
    Message(
        "SDO_response",
        0x580,
        True,
        8,
        "Controller",
        SDO_SIGNALS,
        "SDO response (server to client): as the request; an abort (command 0x80) carries the "
        "abort code in data.",
        codec=False,
    ),
)


@dataclass(frozen=True)
class Entry:
    """An entry of the object dictionary this description holds (firmware/src/od.c's table
    expands it): ``kind`` the object's (VAR, ARRAY, RECORD), ``type`` a CiA 301 type of
    ``TYPES``, ``access`` const, ro, rw or preop (rw when not operational), ``field`` which value
    it is (firmware/src/od_fields.h), ``low`` .. ``high`` the range a write must be in (the
    EDS's LowLimit and HighLimit), ``store``: 0x1010 stores it (``STORED`` in the table)."""

    index: int
    sub: int
    kind: str
    type: str
    access: str
    field: str
    low: int
    high: int
    object: str
    name: str
    store: bool = False


SAVE = 0x65766173  # "save", written to 0x1010:1 (CiA 301)
LOAD = 0x64616F6C  # "load", written to 0x1011:1 (and the robot download's commit, 0x2300:1)
CONSUMER_HEARTBEATS = 4  # entries of 0x1016: the producers the node watches at once
ERROR_BEHAVIOURS = {0: "pre_operational", 1: "no_change", 2: "stopped"}  # 0x1029:1
ANY32 = 0xFFFFFFFF  # the high of an entry without a range


def _count(index: int, n: int, name: str) -> Entry:
    """Sub 0 of an array: the highest sub-index, ``n``."""
    return Entry(
        index,
        0,
        "ARRAY",
        "UNSIGNED8",
        "const",
        "F_ARRAY_COUNT",
        0,
        n,
        name,
        "Highest sub-index supported",
    )


def _u32(
    index: int,
    sub: int,
    access: str,
    field: str,
    high: int,
    obj: str,
    name: str,
    store: bool = False,
) -> Entry:
    """An UNSIGNED32 entry of an array, written in 0 .. ``high``."""
    return Entry(index, sub, "ARRAY", "UNSIGNED32", access, field, 0, high, obj, name, store)


STORE_OBJECTS = (
    _count(0x1010, 1, "Store parameters"),
    _u32(
        0x1010,
        1,
        "preop",
        "F_STORE_SAVE",
        ANY32,
        "Store parameters",
        "Save all parameters (write 0x65766173, save; reads 1: on command)",
    ),
    _count(0x1011, 1, "Restore default parameters"),
    _u32(
        0x1011,
        1,
        "preop",
        "F_STORE_LOAD",
        ANY32,
        "Restore default parameters",
        "Restore all default parameters (write 0x64616F6C, load; at the next reset)",
    ),
)
# bits 16-23 the producer's node id (1..127), bits 0-15 its time in ms; 0: not used
CONSUMER_OBJECTS = (
    _count(0x1016, CONSUMER_HEARTBEATS, "Consumer heartbeat time"),
    *(
        _u32(
            0x1016,
            k,
            "rw",
            "F_HB_CONSUMER",
            0x007FFFFF,
            "Consumer heartbeat time",
            f"Consumer heartbeat time {k} (node id << 16 | ms)",
            store=True,
        )
        for k in range(1, CONSUMER_HEARTBEATS + 1)
    ),
)
ERROR_BEHAVIOUR_OBJECTS = (
    _count(0x1029, 1, "Error behavior"),
    Entry(
        0x1029,
        1,
        "ARRAY",
        "UNSIGNED8",
        "rw",
        "F_ERROR_BEHAVIOUR",
        0,
        2,
        "Error behavior",
        "Communication error (0 pre-operational, 1 no change, 2 stopped)",
        True,
    ),
)
ENTRIES = (*STORE_OBJECTS, *CONSUMER_OBJECTS, *ERROR_BEHAVIOUR_OBJECTS)

# the EDS's file info: the protocol's revision, changed with it
EDS_DATE = "05-21-2026"
EDS_TIME = "12:00PM"
