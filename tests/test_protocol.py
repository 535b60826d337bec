"""The protocol's one description (lsvd.wire) and what `make protocol` writes from it: the DBC,
the firmware's tables, the EDS (tests/test_canopen.py) and the bus load of docs/can.md are what
the generator gives now; the generated DBC is the firmware's layout, object for object."""

from __future__ import annotations

import cantools
import pytest
from lsvd import eds, protocol, wire
from lsvd.tools import busload, docblock
from lsvd.tools import protocol as generator


@pytest.mark.parametrize("path", list(generator.outputs()), ids=lambda p: p.name)
def test_the_committed_file_is_what_make_protocol_writes(path):
    assert path.read_text() == generator.outputs()[path], f"run `make protocol`: {path}"


def test_the_bus_load_block_is_the_mappings(root):
    assert docblock.extract(root / "docs" / "can.md", "busload") == busload.markdown()


def test_worst_case_stuffing_bits():
    """An 8-byte frame: 111 bits of frame, 24 stuff bits at most, 3 of interframe space; the
    empty SYNC: 47 and 8."""
    assert busload.frame_bits(8) == 135 and busload.frame_bits(8, False) == 111
    assert busload.frame_bits(0) == 55


def test_every_pdo_signal_is_a_whole_object_of_the_dictionary():
    """Each PDO message of the DBC: byte-aligned signals of 8, 16 or 32 bits, in the mapping's
    order, each the object of the dictionary with that type's size and the scale in its name;
    the default mappings fit their 8 bytes."""
    db = cantools.database.load_file(str(protocol.dbc_path()))
    entries = {(e.index, e.sub): e for e in eds.entries()}
    for p in wire.PDOS:
        msg = db.get_message_by_name(p.message)
        assert msg.frame_id == p.cob_id(1) and msg.length == p.length <= 8
        start = 0
        for sig, o in zip(msg.signals, p.entries, strict=True):
            assert (sig.name, sig.start, sig.length) == (o.signal, start, o.bits)
            assert sig.start % 8 == 0 and sig.is_signed == o.signed and sig.scale == o.scale
            e = entries[(o.index, o.sub)]
            assert e.name == o.name and e.data_type == wire.TYPES[o.type][0]
            start += o.bits
    counter = wire.obj(0x2003, 1).mapping
    assert all(counter in [o.mapping for o in p.entries] for p in wire.RPDOS)


def test_the_identifiers_of_pdo5_and_pdo6_are_the_other_half_of_the_range():
    """PDO5 and PDO6 borrow PDO1's and PDO2's identifiers of node id ^ 0x40: two nodes whose ids
    differ by 64 cannot share a bus, any others can."""
    taken: dict[int, int] = {}
    for node in range(1, 64):
        for p in wire.PDOS:
            ident = p.cob_id(node)
            assert taken.setdefault(ident, node) == node, (p.message, node, hex(ident))
