"""The firmware's CAN codec against cantools decoding and encoding of the same DBC."""

from __future__ import annotations

import numpy as np
import pytest
from lsvd import kernel
from lsvd.protocol import MESSAGES, FirmwareCodec, database, frame_id, target_messages


def raw_range(sig):
    """The raw integers of a signal, within its DBC range where that is narrower."""
    if sig.is_signed:
        lo, hi = -(1 << (sig.length - 1)), (1 << (sig.length - 1)) - 1
    else:
        lo, hi = 0, (1 << sig.length) - 1
    if sig.minimum is not None:
        lo = max(lo, int(np.ceil(sig.minimum / sig.scale - 1e-9)))
    if sig.maximum is not None:
        hi = min(hi, int(np.floor(sig.maximum / sig.scale + 1e-9)))
    return lo, hi


def random_values(msg, rng, extreme=None):
    """Values on the signals' grids: random raw integers, or all minima / all maxima."""
    out = {}
    for sig in msg.signals:
        lo, hi = raw_range(sig)
        raw = {"min": lo, "max": hi}.get(extreme, int(rng.integers(lo, hi + 1)))
        out[sig.name] = raw * sig.scale
    return out


@pytest.mark.parametrize("precision", ["float64", "float32"])
@pytest.mark.parametrize("name", MESSAGES)
def test_firmware_pack_equals_cantools_decode_and_back(name, precision):
    db = database()
    msg = db.get_message_by_name(name)
    codec = FirmwareCodec(precision)
    rng = np.random.default_rng(hash(name) & 0xFFFF)
    cases = [random_values(msg, rng) for _ in range(300)]
    cases += [random_values(msg, rng, "min"), random_values(msg, rng, "max")]
    for values in cases:
        ordered = [values[s.name] for s in msg.signals]
        # C -> cantools
        ident, data = codec.pack(name, ordered)
        assert ident == msg.frame_id and len(data) == msg.length
        decoded = db.decode_message(ident, data, decode_choices=False, scaling=True)
        for s in msg.signals:
            # float32 holds 24 bits: the 32-bit joint angles and positions round there
            tol = 0 if precision == "float64" else abs(values[s.name]) * 2**-23
            assert decoded[s.name] == pytest.approx(values[s.name], abs=tol), s.name
        # cantools -> C
        encoded = db.encode_message(name, values, scaling=True, strict=True)
        if precision == "float64":
            assert encoded == data
        back = codec.unpack(name, ident, encoded)
        tols = [0 if precision == "float64" else abs(v) * 2**-23 for v in ordered]
        np.testing.assert_allclose(back, ordered, rtol=0, atol=max(tols, default=0))


def test_identifiers_follow_canopen_for_other_nodes():
    codec = FirmwareCodec()
    assert frame_id("Target1", 5) == 0x205 and frame_id("JointCommand3", 5) == 0x385
    assert frame_id("NMT", 5) == 0 and frame_id("SYNC", 5) == 0x80
    # PDO5 and PDO6: PDO1's and PDO2's identifiers of node id ^ 0x40
    assert frame_id("Target5", 5) == 0x245 and frame_id("JointCommand6", 5) == 0x2C5
    assert frame_id("Target5", 70) == 0x206 and frame_id("JointCommand5", 70) == 0x186
    for name in MESSAGES:
        ident, _ = codec.pack(name, [0] * len(database().get_message_by_name(name).signals), 70)
        assert ident == frame_id(name, 70) and codec.classify(ident, node=70) == name
    ident, _ = codec.pack("Heartbeat", [5], node=9)
    assert ident == 0x709
    assert codec.classify(0x709, node=9) == "Heartbeat"
    assert codec.classify(0x709, node=1) is None
    assert codec.classify(0x123) is None


def test_errors_length_range_not_finite():
    codec = FirmwareCodec()
    ident, data = codec.pack("Target4", [1, 0.1, 0.2, 0.3])
    assert len(data) == 7 and codec.unpack("Target4", ident, data[:6]) == kernel.ERR_LENGTH
    with pytest.raises(ValueError, match=f"code {kernel.ERR_RANGE}"):
        codec.pack("Target4", [1, 5.0, 0, 0])  # 5 m/s does not fit +-4 m/s
    with pytest.raises(ValueError, match=f"code {kernel.ERR_NOT_FINITE}"):
        codec.pack("Target4", [1, float("nan"), 0, 0])
    with pytest.raises(ValueError, match=f"code {kernel.ERR_RANGE}"):
        codec.pack("JointCommand6", [256, 0])  # the counter is an UNSIGNED8
    with pytest.raises(ValueError, match=f"code {kernel.ERR_RANGE}"):
        codec.pack("JointCommand6", [0, 128.0])  # an INTEGER32 of 2^-24 rad holds +-128


def test_assembler_joins_one_counter_and_never_two():
    codec = FirmwareCodec()
    db = database()
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # 90 deg about z
    parts_a = target_messages(7, [0.5, -0.25, 1.0], R, [0.1, 0.2, 0.3, 0.0, 0.0, 0.5])
    parts_b = target_messages(8, [0.1, 0.1, 0.1], np.eye(3), np.zeros(6))

    def values(name, signals):
        msg = db.get_message_by_name(name)
        data = db.encode_message(name, signals)
        return db.decode_message(msg.frame_id, data, decode_choices=False), msg

    asm = codec.assembler()
    # four parts of target 7, then target 8 arrives: 7 must never complete
    for name, sig in parts_a[:4]:
        d, msg = values(name, sig)
        assert asm.feed(name, [d[s.name] for s in msg.signals])[0] == 0
    results = []
    for name, sig in parts_b:
        d, msg = values(name, sig)
        results.append(asm.feed(name, [d[s.name] for s in msg.signals]))
    assert [r[0] for r in results] == [0, 0, 0, 0, 1]
    done = results[-1][1]
    np.testing.assert_allclose(done["position"], [0.1, 0.1, 0.1], atol=1e-5)
    np.testing.assert_allclose(done["rotation"], np.eye(3), atol=1e-9)
    # and a complete target 7 in any order
    for name, sig in reversed(parts_a):
        d, msg = values(name, sig)
        rc, t = asm.feed(name, [d[s.name] for s in msg.signals])
    assert rc == 1
    np.testing.assert_allclose(t["rotation"], R, atol=1e-4)
    np.testing.assert_allclose(t["velocity"], [0.1, 0.2, 0.3, 0, 0, 0.5], atol=1e-3)


def test_assembler_refuses_an_impossible_quaternion():
    asm = FirmwareCodec().assembler()
    asm.feed("Target1", [1, 0, 0.9])  # qx
    asm.feed("Target2", [1, 0, 0.9])  # qy: 0.81 + 0.81 > 1
    asm.feed("Target3", [1, 0, 0.0])
    asm.feed("Target4", [1, 0, 0, 0])
    rc, _ = asm.feed("Target5", [1, 0, 0, 0])
    assert rc == kernel.ERR_QUATERNION
