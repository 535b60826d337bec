"""The node's PDOs as a standard CANopen master uses them: canopen's PDO API (``node.rpdo``,
``node.tpdo``, read from the node by SDO) against lsvd-sim, compared frame for frame with the
DBC's encoding (cantools); the CiA 301 remapping procedure and its abort codes; the EDS under
eds-validate; the DBC's SDO and SYNC messages on real frames. Real processes throughout."""

from __future__ import annotations

import shutil
import subprocess
import sys
import time
from pathlib import Path

import can
import canopen
import numpy as np
import pytest
from cansim import SimProcess
from lsvd import eds, kernel, protocol, wire
from lsvd.controller import PAPER_Q0_DEG, Controller

EDS = str(protocol.eds_path())
TPDO_IDS = {p.cob_id(1): p.message for p in wire.TPDOS}


class Master:
    """canopen's Network and RemoteNode on the simulator's bus, the PDOs read from the node."""

    def __init__(self, sim: SimProcess) -> None:
        self.network = canopen.Network()
        self.network.connect(**sim.bus_kwargs())  # tcp_tune among them
        self.node = canopen.RemoteNode(1, EDS)
        self.network.add_node(self.node)
        self.node.rpdo.read()
        self.node.tpdo.read()

    def close(self) -> None:
        self.network.disconnect()


def _cycle(bus: can.BusABC, ids: set[int], timeout: float = 2.0) -> dict[int, can.Message]:
    """The frames of one cycle: one of each identifier in ids."""
    got: dict[int, can.Message] = {}
    end = time.monotonic() + timeout
    while set(got) != ids and time.monotonic() < end:
        msg = bus.recv(0.05)
        if msg is not None and msg.arbitration_id in ids:
            got[msg.arbitration_id] = msg
    assert set(got) == ids, f"frames of the cycle missing: {sorted(ids - set(got))}"
    return got


def _scale(var) -> float:
    return wire.obj(var.od.index, var.od.subindex).scale


def random_targets(n: int, seed: int = 31):
    """n targets around the paper's start pose: within 5 mm and 0.03 rad of it, feed-forward up
    to 0.05 m/s and 0.2 rad/s (all within the controller's jump, turn and tool limits)."""
    rng = np.random.default_rng(seed)
    T = kernel.forward("irb2000", np.radians(PAPER_Q0_DEG), precision="float32")
    for k in range(n):
        axis = rng.normal(size=3)
        angle = rng.uniform(-0.03, 0.03)
        a = axis / np.linalg.norm(axis) * angle
        K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
        R = T[:3, :3] @ (np.eye(3) + K + K @ K / 2)
        U, _, Vt = np.linalg.svd(R)
        p = T[:3, 3] + rng.uniform(-0.005, 0.005, 3)
        v = np.concatenate([rng.uniform(-0.05, 0.05, 3), rng.uniform(-0.2, 0.2, 3)])
        yield k, p, U @ Vt, v


def reference(targets):
    """The same targets through the firmware's codec (cantools' frames) and controller,
    in-process: the joint commands the node must give."""
    db = protocol.database()
    asm = protocol.FirmwareCodec("float32").assembler()
    ctrl = Controller("irb2000", scenario="stream", precision="float32")
    q = np.radians(PAPER_Q0_DEG).astype(np.float32).astype(np.float64)
    out = []
    for k, p, R, v in targets:
        for name, signals in protocol.target_messages(k, p, R, v):
            msg = db.get_message_by_name(name)
            values = db.decode_message(msg.frame_id, msg.encode(signals), decode_choices=False)
            rc, t = asm.feed(name, [values[s.name] for s in msg.signals])
        assert rc == 1
        ctrl.set_target(t["position"], t["rotation"], t["velocity"])
        _, q = ctrl.step(q)
        out.append(q.copy())
    return np.array(out)


def test_canopens_pdo_api_encodes_400_targets_as_the_dbc_and_the_node_follows_them():
    """400 random targets, each set variable by variable through canopen's node.rpdo[...] API
    (raw integers of the EDS's objects): every frame equals cantools' encoding of the same
    values with the DBC, the node accepts all 400 (0x2200:6, none refused), and the joint
    commands it answers with, decoded by canopen's node.tpdo[...], equal cantools' decoding and
    the in-process controller fed the same targets."""
    db = protocol.database()
    targets = list(random_targets(400))
    same = 0
    commands = []
    with SimProcess("--clock", "sync", "--duration", "0") as sim:
        m = Master(sim)
        node = m.node
        with can.Bus(**sim.bus_kwargs()) as bus:
            node.nmt.state = "OPERATIONAL"
            time.sleep(0.1)
            for k, p, R, v in targets:
                for n, (name, signals) in enumerate(protocol.target_messages(k, p, R, v), 1):
                    pdo = node.rpdo[n]
                    for var in pdo.map:
                        value = signals[wire.obj(var.od.index, var.od.subindex).signal]
                        var.raw = int(np.round(value / _scale(var)))
                    same += bytes(pdo.data) == db.encode_message(name, signals)
                    pdo.transmit()
                m.network.sync.transmit()
                frames = _cycle(bus, set(TPDO_IDS))
                commands.append(_decoded_equally(node, db, frames))
            accepted, refused = node.sdo[0x2200][6].raw, node.sdo[0x2200][7].raw
        m.close()
        summary = sim.stop()
    assert same == 5 * 400
    assert (accepted, refused) == (400, 0), summary["can"]
    np.testing.assert_allclose(np.array(commands), reference(targets), rtol=0, atol=2**-24)


def _decoded_equally(node, db, frames: dict[int, can.Message]) -> list[float]:
    """The joint command of one cycle's frames as canopen's TPDO maps decode them, checked
    against cantools' decoding with the DBC, variable by variable."""
    q = [0.0] * 6
    for ident, msg in frames.items():
        pdo = next(p for p in node.tpdo.values() if p.cob_id == ident)
        pdo.data = bytearray(msg.data)
        want = db.decode_message(ident, msg.data, decode_choices=False)
        assert len(pdo.map) == len(want)
        for var in pdo.map:
            o = wire.obj(var.od.index, var.od.subindex)
            assert var.raw * o.scale == want[o.signal], (TPDO_IDS[ident], o.signal)
            if o.index == 0x2001:
                q[o.sub - 1] = var.raw * o.scale
    return q


def test_the_cia_301_procedure_remaps_a_tpdo_and_an_rpdo():
    """canopen's PdoMap.save() (COB-ID bit 31 set, sub 0 = 0, the entries, the count, bit 31
    cleared): TPDO1 remapped to q1 alone and TPDO2 disabled, the node sends the new layout (q1
    equal to what it answers for 0x2001:1 by SDO); RPDO4 and RPDO5 disabled, a target without
    feed-forward completes with RPDO1-3 alone and is accepted. NMT reset communication restores
    the default mappings."""
    with SimProcess("--clock", "sync", "--duration", "0") as sim:
        m = Master(sim)
        node = m.node
        tpdo = node.tpdo[1]
        tpdo.clear()
        tpdo.add_variable(0x2001, 1)
        tpdo.save()
        node.tpdo[2].enabled = False
        node.tpdo[2].save()
        for n in (4, 5):
            node.rpdo[n].enabled = False
            node.rpdo[n].save()
        assert node.sdo[0x1A00][0].raw == 1 and node.sdo[0x1A00][1].raw == 0x20010120
        assert node.sdo[0x1801][1].raw == 0x80000281
        ids = {0x181, *(p.cob_id(1) for p in wire.TPDOS[2:])}
        with can.Bus(**sim.bus_kwargs()) as bus:
            node.nmt.state = "OPERATIONAL"
            time.sleep(0.1)
            k, p, R, v = next(random_targets(1))
            for n, (_, signals) in enumerate(protocol.target_messages(k, p, R, v)[:3], 1):
                for var in node.rpdo[n].map:
                    o = wire.obj(var.od.index, var.od.subindex)
                    var.raw = int(np.round(signals[o.signal] / o.scale))
                node.rpdo[n].transmit()
            m.network.sync.transmit()
            frames = _cycle(bus, ids)
            time.sleep(0.2)
            stray = [
                msg for msg in iter(lambda: bus.recv(0.05), None) if msg.arbitration_id == 0x281
            ]
        assert len(frames[0x181].data) == 4 and not stray  # TPDO2 is silent
        q1 = int.from_bytes(frames[0x181].data, "little", signed=True)
        assert q1 == node.sdo[0x2001][1].raw != 0
        assert node.sdo[0x2200][6].raw == 1 and node.sdo[0x2003][8].raw == 0  # no feed-forward
        node.nmt.state = "RESET COMMUNICATION"
        node.nmt.wait_for_bootup(2.0)
        assert node.sdo[0x1A00][0].raw == 3 and node.sdo[0x1801][1].raw == 0x281
        assert node.sdo[0x1403][1].raw == 0x501
        m.close()


def test_what_the_firmware_cannot_serve_is_aborted_with_cia_301s_codes():
    with SimProcess("--clock", "sync", "--duration", "0") as sim:
        m = Master(sim)
        sdo = m.node.sdo

        def abort_of(index, sub, value, size=4):
            with pytest.raises(canopen.SdoAbortedError) as info:
                sdo.download(index, sub, value.to_bytes(size, "little"))
            return info.value.code

        # the mapping of an enabled PDO, an entry while sub 0 is not 0
        assert abort_of(0x1A00, 0, 0, 1) == 0x08000022
        sdo.download(0x1800, 1, (0x80000181).to_bytes(4, "little"))
        assert abort_of(0x1A00, 1, 0x20010120) == 0x08000022
        sdo.download(0x1A00, 0, b"\x00")
        assert abort_of(0x1A00, 1, 0x20030220) == 0x06040041  # a target object in a TPDO
        assert abort_of(0x1A00, 1, 0x20010110) == 0x06040041  # 16 bits of an INTEGER32
        assert abort_of(0x1A00, 1, 0x21000320) == 0x06040041  # a setting is not mapped
        for k in (1, 2, 3):
            sdo.download(0x1A00, k, (0x20010020 | k << 8).to_bytes(4, "little"))
        assert abort_of(0x1A00, 0, 3, 1) == 0x06040042  # 96 bits
        assert abort_of(0x1A00, 0, 9, 1) == 0x06090031  # more entries than the PDO has
        assert abort_of(0x1800, 1, 0x185) == 0x06090030  # another node's identifier
        assert abort_of(0x1800, 1, 0xA0000181) == 0x06090030  # an extended frame
        # an RPDO without the target's counter cannot be joined to the others
        sdo.download(0x1400, 1, (0x80000201).to_bytes(4, "little"))
        sdo.download(0x1600, 0, b"\x00")
        sdo.download(0x1600, 1, (0x20030220).to_bytes(4, "little"))
        assert abort_of(0x1600, 0, 1, 1) == 0x06040043
        assert abort_of(0x1600, 1, 0x20010120) == 0x06040041  # a joint command in an RPDO
        assert abort_of(0x2003, 2, 5) == 0x08000022  # a target object is written by its RPDO
        m.node.nmt.state = "OPERATIONAL"
        time.sleep(0.1)
        assert abort_of(0x1600, 0, 0, 1) == 0x08000022  # parameters only when not operational
        assert abort_of(0x1014, 0, 0x80000081) == 0x08000022
        m.close()


def _send_target(bus: can.BusABC, counters: list[int], bad: bool = False) -> None:
    """Targets with these counters, frame by frame on the default RPDOs: all zero, or with a
    quaternion that is no rotation (qx = qy = 0.9)."""
    q = round(0.9 / wire.QUATERNION).to_bytes(2, "little") if bad else bytes(2)
    for c in counters:
        for p in wire.RPDOS:
            data = bytes([c]) + (bytes(4) + q if p.number < 3 else bytes(p.length - 1))
            bus.send(can.Message(arbitration_id=p.cob_id(1), data=data, is_extended_id=False))


def test_the_cob_id_emcy_disables_the_emcy():
    """0x1014 (CiA 301): 0x80 + node id; bit 31 set, the node sends no EMCY (a refused target's
    0x8210 here) though it records it in 0x1003; cleared, it sends them again. Written only in
    pre-operational."""
    with SimProcess("--clock", "sync", "--duration", "0") as sim:
        m = Master(sim)
        sdo = m.node.sdo
        assert sdo[0x1014].raw == 0x81
        sdo[0x1014].raw = 0x80000081
        with can.Bus(**sim.bus_kwargs()) as bus:
            m.node.nmt.state = "OPERATIONAL"
            time.sleep(0.1)
            _send_target(bus, [0], bad=True)  # refused: invalid_quaternion
            time.sleep(0.3)
            silent = [
                msg for msg in iter(lambda: bus.recv(0.05), None) if msg.arbitration_id == 0x81
            ]
            history = sdo[0x1003][0].raw
            m.node.nmt.state = "PRE-OPERATIONAL"
            sdo[0x1014].raw = 0x81
            m.node.nmt.state = "OPERATIONAL"
            time.sleep(0.1)
            _send_target(bus, [1, 1])  # taken, then refused: duplicate_counter
            time.sleep(0.3)
            emcy = [msg for msg in iter(lambda: bus.recv(0.05), None) if msg.arbitration_id == 0x81]
        m.close()
    assert silent == [] and history >= 1
    assert emcy and emcy[0].data[:2] == b"\x10\x82"


def test_the_eds_passes_eds_validate_and_describes_the_pdos():
    """eds-validate (eds-utils) reports no error; 0x1014 is there; every object a PDO can map
    says so, the RPDOs' rww and the TPDOs' ro; each default mapping's length is its object's."""
    exe = shutil.which("eds-validate", path=str(Path(sys.executable).parent))
    assert exe, "eds-validate is missing: the dev extra installs eds-utils"
    r = subprocess.run([exe, EDS], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout + r.stderr == "", r.stdout + r.stderr
    od = canopen.import_od(EDS, 1)
    assert od[0x1014].default == 0x81
    # the ranges of the node's integer entries: LowLimit and HighLimit
    assert (od[0x1600][0].min, od[0x1600][0].max) == (0, 8)
    assert (od[0x1019].min, od[0x1019].max) == (0, 240) and od[0x1017].max == 65535
    assert (od[0x2301][2].min, od[0x2301][2].max) == (0, 63)
    entries = {(e.index, e.sub): e for e in eds.entries()}
    for o in wire.OBJECTS:
        var = od[o.index][o.sub]
        assert var.pdo_mappable and len(var) == o.bits, (o.index, o.sub)
        assert var.access_type == ("rww" if o.rx else "ro")
    assert not any(e.flags & eds.OD_PDO for k, e in entries.items() if k[0] < 0x2000)
    for p in wire.PDOS:
        mapping = od[(0x1600 if p.rx else 0x1A00) + p.number - 1]
        assert mapping[0].default == len(p.entries)
        for k, o in enumerate(p.entries, 1):
            assert mapping[k].default == o.mapping


def test_the_dbc_decodes_sdo_and_sync_frames_from_the_simulator():
    """The DBC's SDO_request/SDO_response and SYNC/SYNC_counter on real frames: canopen's
    upload of 0x1018:2 and a SYNC with its counter, seen by a second client."""
    db = protocol.database()
    with SimProcess("--clock", "sync", "--duration", "0") as sim:
        m = Master(sim)
        with can.Bus(**sim.bus_kwargs()) as watcher:
            time.sleep(0.1)
            product = m.node.sdo[0x1018][2].raw
            m.network.sync.transmit()
            m.network.send_message(0x80, bytes([7]))
            time.sleep(0.3)
            seen = list(iter(lambda: watcher.recv(0.05), None))
        m.close()
    answers = [
        db.decode_message(x.arbitration_id, x.data) for x in seen if x.arbitration_id == 0x581
    ]
    requests = [
        db.decode_message(x.arbitration_id, x.data) for x in seen if x.arbitration_id == 0x601
    ]
    assert requests[-1]["index"] == 0x1018 and requests[-1]["subindex"] == 2
    assert answers[-1]["index"] == 0x1018 and answers[-1]["data"] == product == 0x4C535644
    syncs = [x for x in seen if x.arbitration_id == 0x80]
    assert [len(x.data) for x in syncs] == [0, 1]
    assert db.decode_message(0x80, syncs[0].data) == {}
    counter = db.get_message_by_name("SYNC_counter").decode(syncs[1].data)
    assert counter == {"counter": 7}


def test_the_eds_limits_of_the_real_settings_are_what_the_node_accepts():
    """The REAL32 settings' LowLimit and HighLimit (eds.real_range: the firmware's own table of
    ranges) against the node: in pre-operational, each 0x2100 setting whose range has no envelope
    or partner takes its HighLimit and refuses a little more (0x06090031), and a joint limit
    (0x2101-0x2103, always on) refuses a little less than its LowLimit (0x06090032)."""
    import canopen
    from lsvd import eds

    ranges = {
        (e.index, e.sub): eds.real_range(e) for e in eds.entries() if e.data_type == eds.REAL32
    }
    assert ranges[(0x2100, 3)] == (0.0, 1e4) and ranges[(0x2101, 1)] == (1e-3, 100.0)
    import configparser

    text = configparser.ConfigParser()
    text.read(EDS)
    for (index, sub), limits in ranges.items():
        if limits is not None:
            section = text[f"{index:04X}sub{sub:X}"]
            written = (float(section["LowLimit"]), float(section["HighLimit"]))
            assert written == pytest.approx(limits, rel=1e-8)
    # canopen 2.x reads a REAL32's limits with int(): the whole-number ones come through
    od = canopen.import_od(str(EDS))
    assert (od[0x2100][3].min, od[0x2100][3].max) == (0, 10000)
    with SimProcess("--clock", "sync", "--duration", "0") as sim:
        m = Master(sim)
        sdo = m.node.sdo
        for sub in (2, 3, 15):  # eps, the gain, servo's leaving ramp
            low, high = ranges[(0x2100, sub)]
            was = sdo[0x2100][sub].raw
            sdo[0x2100][sub].raw = high
            assert sdo[0x2100][sub].raw == pytest.approx(high, rel=1e-7)
            with pytest.raises(canopen.SdoAbortedError) as above:
                sdo[0x2100][sub].raw = high * 1.01
            assert above.value.code == 0x06090031
            sdo[0x2100][sub].raw = was
        low, _ = ranges[(0x2102, 1)]
        with pytest.raises(canopen.SdoAbortedError) as below:
            sdo[0x2102][1].raw = low * 0.99
        assert below.value.code == 0x06090032
        m.close()
