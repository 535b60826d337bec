"""One source for the protocol's names: the DBC's value tables. Every other place that names a
reject reason, an EMCY code, a state, a fault or an NMT command is checked against them: the
firmware's constants and names, the object dictionary, the simulator's summary and the docs."""

from __future__ import annotations

import re

from lsvd import controller, eds, kernel, protocol


def _defines(root, header, prefix):
    text = (root / "firmware" / "include" / "lsvd" / header).read_text()
    found = re.findall(rf"#define {prefix}(\w+)\s+\(?(-?0x[0-9A-Fa-f]+|-?\d+)u?\)?", text)
    return {name: int(value, 0) for name, value in found}


def test_the_firmwares_reject_names_are_the_dbcs():
    mod = kernel._module("float32")
    lib, ffi = mod.lib, mod.ffi
    names = tuple(
        ffi.string(lib.lsvdpy_node_reject_name(i)).decode()
        for i in range(lib.lsvdpy_reject_count())
    )
    assert names == protocol.REJECT_REASONS


def test_the_dbcs_value_tables_are_the_descriptions():
    db = protocol.database()

    def choices(signal: str, message: str | None = None) -> dict[int, str]:
        owner = message or next(
            m.name
            for m in db.messages
            if signal in [s.name for s in m.signals]
            and m.signals
            and any(s.name == signal and s.choices for s in m.signals)
        )
        sig = db.get_message_by_name(owner).get_signal_by_name(signal)
        return {int(k): str(v) for k, v in sig.choices.items()}

    assert choices("reject") == dict(enumerate(protocol.REJECT_REASONS))
    assert choices("state", "Heartbeat") == protocol.HEARTBEAT_STATES
    assert choices("fault", "JointCommand3") == protocol.FAULTS
    assert choices("error_code") == protocol.EMCY_CODES
    assert {v: k for k, v in choices("command", "NMT").items()} == protocol.NMT_COMMANDS


def test_the_object_dictionarys_reject_counters_are_the_dbcs_reasons():
    subs = [e for e in eds.entries() if e.index == 0x2201 and e.sub > 0]
    assert [e.name for e in subs] == list(protocol.REJECT_REASONS[1:])


def _named(table: dict[int, str] | tuple[str, ...]) -> dict[str, int]:
    items = table.items() if isinstance(table, dict) else enumerate(table)
    return {name.upper(): value for value, name in items}


def test_the_firmwares_constants_are_the_descriptions_values(root):
    """Name for name and value for value: LSVD_<KIND>_<the name in capitals> is the
    description's value, and no constant of a kind is missing from it."""
    rejects = _defines(root, "protocol.h", "LSVD_REJECT_")
    assert rejects.pop("COUNT") == len(protocol.REJECT_REASONS)
    assert rejects == _named(protocol.REJECT_REASONS)
    assert _defines(root, "protocol.h", "LSVD_EMCY_") == _named(protocol.EMCY_CODES)
    assert _defines(root, "protocol.h", "LSVD_STATE_") == _named(protocol.STATUS_STATES)
    assert _defines(root, "protocol.h", "LSVD_NMT_STATE_") == _named(protocol.HEARTBEAT_STATES)
    commands = {
        k: v
        for k, v in _defines(root, "protocol.h", "LSVD_NMT_").items()
        if not k.startswith("STATE")
    } | _defines(root, "nmt.h", "LSVD_NMT_")
    assert commands == {name.upper(): v for name, v in protocol.NMT_COMMANDS.items()}
    faults = _defines(root, "controller.h", "LSVD_CTRL_")
    codes = {
        k.removeprefix("ERR_"): v for k, v in faults.items() if k == "OK" or k.startswith("ERR_")
    }
    assert codes == _named(protocol.FAULTS) and faults["FAULT_COUNT"] == len(protocol.FAULTS)


def test_the_docs_name_every_reason_and_code(root):
    text = (root / "README.md").read_text() + "".join(
        p.read_text() for p in sorted((root / "docs").glob("*.md"))
    )
    for name in protocol.REJECT_REASONS[1:]:
        assert f"`{name}`" in text or name in text, name
    for code in protocol.EMCY_CODES:
        assert f"0x{code:04X}" in text, hex(code)


def test_the_python_error_constants_are_the_firmwares(root):
    errors = _defines(root, "error.h", "LSVD_")
    mirrored = {k: v for k, v in vars(kernel).items() if k == "OK" or k.startswith("ERR_")}
    assert mirrored == errors and len(errors) == 24
    assert kernel.NOT_CONVERGED == _defines(root, "reference.h", "LSVD_")["NOT_CONVERGED"] > 0
    faults = _defines(root, "controller.h", "LSVD_CTRL_")
    faults.pop("METHOD_COUNT")
    assert faults.pop("FAULT_COUNT") == len(faults)
    mirrored = {k: v for k, v in vars(controller).items() if k == "OK" or k.startswith("ERR_")}
    assert mirrored == faults
    for code in [*errors.values(), *faults.values()]:
        assert kernel.error_text(code) != "unknown code", code
