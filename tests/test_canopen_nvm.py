"""Store and restore (CiA 301's 0x1010 and 0x1011) with the simulator's non-volatile memory, a
file (``lsvd-sim --nvm``): settings that survive a restart, 50 kills (SIGKILL) at random moments
of a loop of stores, each restart with the old set or the new one, a corrupt file refused with
EMCY 0x5530 and the defaults, and "load" bringing the defaults back at reset node. The standard
master is the canopen library (``RemoteNode.store()`` and ``.restore()``); the file is checked
with zlib's CRC-32, not the firmware's. Real processes throughout."""

from __future__ import annotations

import os
import random
import signal
import struct
import threading
import time
import zlib
from pathlib import Path

import can
import canopen
import pytest
from cansim import SimProcess
from lsvd import eds, protocol
from lsvd.sdo import SdoClient, SdoError

EDS = str(protocol.eds_path())
STORED = 0x80  # LSVD_OD_STORED: the entries 0x1010 stores (od.h)
HEADER = 20  # the block's header: magic, version, size, flags, count, layout
GAIN, EPS = (0x2100, 3), (0x2100, 2)
DEFAULT_GAIN = 20.0


def start(path: Path, *args: str) -> SimProcess:
    return SimProcess("--clock", "sync", "--duration", "0", "--nvm", str(path), *args)


class Master:
    """canopen's Network and RemoteNode 1 on the simulator's bus."""

    def __init__(self, sim: SimProcess) -> None:
        self.network = canopen.Network()
        self.network.connect(**sim.bus_kwargs())
        self.node = canopen.RemoteNode(1, EDS)
        self.network.add_node(self.node)

    def close(self) -> None:
        self.network.disconnect()


def slots() -> dict[tuple[int, int], int]:
    """Each stored entry's place among the block's values: the dictionary's order."""
    stored = [(e.index, e.sub) for e in eds.entries() if e.flags & STORED]
    return {key: k for k, key in enumerate(stored)}


def block_value(data: bytes, key: tuple[int, int]) -> bytes:
    at = HEADER + 4 * slots()[key]
    return data[at : at + 4]


def real32(x: float) -> bytes:
    return struct.pack("<f", x)


def test_settings_survive_a_restart_and_the_file_is_the_documented_block(tmp_path):
    """Gain, heartbeat and a consumer heartbeat set by SDO, canopen's store(), the simulator
    killed: restarted with the same file, the node has them; the file is the block node.h
    describes (magic, size, flags, count, CRC-32 of the rest), the gain's REAL32 at its place."""
    path = tmp_path / "node1.nvm"
    with start(path) as sim:
        m = Master(sim)
        assert m.node.sdo[0x1010][1].raw == 1 and m.node.sdo[0x1011][1].raw == 1
        m.node.sdo[0x2100][3].raw = 7.5
        m.node.sdo[0x1017].raw = 250
        m.node.sdo[0x1016][1].raw = 0x7F << 16 | 1000
        m.node.store()  # 0x1010:1 = "save": answered once the file is written
        m.close()
        sim.stop(signal.SIGKILL)
    data = path.read_bytes()
    assert data[:4] == b"LSVD" and len(data) == struct.unpack_from("<H", data, 6)[0]
    flags, count = struct.unpack_from("<II", data, 8)
    assert flags == 1 and count == len(slots()) and (HEADER + 4 * count + 4) == len(data)
    assert struct.unpack_from("<I", data, len(data) - 4)[0] == zlib.crc32(data[:-4])
    assert block_value(data, GAIN) == real32(7.5)
    assert not (tmp_path / "node1.nvm.tmp").exists()
    with start(path) as sim:
        m = Master(sim)
        assert m.node.sdo[0x2100][3].raw == 7.5
        assert m.node.sdo[0x1017].raw == 250 and m.node.sdo[0x1016][1].raw == 0x7F03E8
        assert m.node.sdo[0x1001].raw == 0 and m.node.sdo[0x2200][15].raw == 0
        m.close()
        summary = sim.stop()
    assert summary["can"]["nvm"]["restore"] == "restored"


def _store_until_killed(sim: SimProcess, confirmed: int, kill_after: float) -> tuple[int, int]:
    """Sets confirmed + 1, + 2, ... (each a gain and an eps written, then "save") until the
    simulator is killed, kill_after s after its first answer; returns (the last set whose store
    was confirmed, the last set begun)."""
    begun = confirmed
    killer = threading.Timer(kill_after, os.kill, (sim.proc.pid, signal.SIGKILL))
    with can.Bus(**sim.bus_kwargs()) as bus:
        sdo = SdoClient(bus, 1, timeout=0.3)
        sdo.upload(0x1000, 0)  # the connection's first answer, then the kills' random moments
        killer.start()
        try:
            while True:
                k = begun = begun + 1
                sdo.download(*GAIN, real32(gain_of(k)))
                sdo.download(*EPS, real32(eps_of(k)))
                sdo.download(0x1010, 1, b"save")
                confirmed = k
        except (SdoError, can.CanError, OSError):
            pass  # the simulator died
        finally:
            killer.join()
    sim.proc.wait(10)
    return confirmed, begun


def gain_of(k: int) -> float:
    return 1.0 + 0.25 * (k % 4000)


def eps_of(k: int) -> float:
    return 0.01 + 0.01 * (k % 97)


def _read_set(sim: SimProcess) -> tuple[float, float, int]:
    """The gain, the eps and the count of refused sets (0x2200:15) of the node."""
    with can.Bus(**sim.bus_kwargs()) as bus:
        sdo = SdoClient(bus, 1)
        return (
            sdo.upload_real32(*GAIN),
            sdo.upload_real32(*EPS),
            sdo.upload_u32(0x2200, 15),
        )


def test_kill_9_during_stores_leaves_the_old_or_the_new_set_50_times(tmp_path):
    """The simulator is killed (SIGKILL) at a random moment of a loop of stores, 50 times; each
    restart with the same file comes back with the set last confirmed or the one whose store was
    under way, both values of one set, never a refused file (EMCY 0x5530, 0x2200:15). A kill
    between the temporary file's creation and its rename leaves FILE.tmp (counted, printed)."""
    path = tmp_path / "node1.nvm"
    rng = random.Random(31)
    sim = start(path)
    with can.Bus(**sim.bus_kwargs()) as bus:
        sdo = SdoClient(bus, 1)
        sdo.download(*GAIN, real32(gain_of(0)))
        sdo.download(*EPS, real32(eps_of(0)))
        sdo.download(0x1010, 1, b"save")
    confirmed, outcomes = 0, {"old": 0, "new": 0, "killed in a write": 0}
    for _ in range(50):
        confirmed, begun = _store_until_killed(sim, confirmed, rng.uniform(0.0, 0.1))
        outcomes["killed in a write"] += (tmp_path / "node1.nvm.tmp").exists()
        sim = start(path)
        gain, eps, refused = _read_set(sim)
        assert refused == 0 and "refused" not in sim.stderr
        sets = {j: (gain_of(j), eps_of(j)) for j in (confirmed, begun)}
        want = {j: tuple(struct.unpack("<f", real32(v))[0] for v in s) for j, s in sets.items()}
        got = [j for j, s in want.items() if s == (gain, eps)]
        assert got, (gain, eps, confirmed, begun)
        outcomes["old" if got[0] == confirmed else "new"] += 1
        confirmed = got[0]
    summary = sim.stop()
    assert summary["can"]["nvm"]["restore"] == "restored"
    print(f"50 kills: the restart had the set confirmed (old) or under way (new): {outcomes}")


def _corrupt(path: Path, at: int) -> None:
    data = bytearray(path.read_bytes())
    data[at] ^= 0x01
    path.write_bytes(bytes(data))


def test_a_corrupt_file_is_refused_with_emcy_0x5530_and_the_defaults(tmp_path):
    """A byte flipped in the stored values: the checksum fails, the node starts with the
    defaults, its error history holds EMCY 0x5530 (detail 2, the checksum) and 0x2200:15 counts
    it; a store from there writes a good file again."""
    path = tmp_path / "node1.nvm"
    with start(path) as sim:
        m = Master(sim)
        m.node.sdo[0x2100][3].raw = 9.0
        m.node.store()
        m.close()
    _corrupt(path, HEADER + 4 * slots()[GAIN] + 1)
    with start(path) as sim:
        m = Master(sim)
        assert m.node.sdo[0x2100][3].raw == DEFAULT_GAIN
        error = m.node.sdo[0x1003][1].raw
        assert error & 0xFFFF == 0x5530 and error >> 16 == 2  # LSVD_NODE_STORE_BAD_CHECKSUM
        assert m.node.sdo[0x1001].raw != 0 and m.node.sdo[0x2200][15].raw == 1
        m.node.sdo[0x2100][3].raw = 9.0
        m.node.store()
        m.close()
        summary = sim.stop()
    assert summary["can"]["nvm"]["restore"] == "refused"
    assert "checksum does not match" in sim.stderr
    with start(path) as sim:
        m = Master(sim)
        assert m.node.sdo[0x2100][3].raw == 9.0 and m.node.sdo[0x2200][15].raw == 0
        m.close()


def test_a_file_of_the_wrong_size_is_refused_too(tmp_path):
    path = tmp_path / "node1.nvm"
    path.write_bytes(b"LSVD" + bytes(40))
    with start(path) as sim:
        m = Master(sim)
        error = m.node.sdo[0x1003][1].raw
        assert error & 0xFFFF == 0x5530 and error >> 16 == 1  # LSVD_NODE_STORE_BAD_SIZE
        m.close()


def test_load_brings_the_defaults_back_at_reset_node_and_at_the_next_start(tmp_path):
    """canopen's restore() (0x1011:1 = "load"): nothing changes until NMT reset node, which
    comes back with the defaults; the file then holds the defaults' block (flags 0)."""
    path = tmp_path / "node1.nvm"
    with start(path) as sim:
        m = Master(sim)
        m.node.sdo[0x2100][3].raw = 9.0
        m.node.sdo[0x1017].raw = 200
        m.node.store()
        m.node.nmt.state = "RESET"
        m.node.nmt.wait_for_bootup(2.0)
        assert m.node.sdo[0x2100][3].raw == 9.0 and m.node.sdo[0x1017].raw == 200
        m.node.restore()
        assert m.node.sdo[0x2100][3].raw == 9.0  # at the next reset
        m.node.nmt.state = "RESET"
        m.node.nmt.wait_for_bootup(2.0)
        assert m.node.sdo[0x2100][3].raw == DEFAULT_GAIN and m.node.sdo[0x1017].raw == 100
        m.close()
    assert struct.unpack_from("<I", path.read_bytes(), 8)[0] == 0
    with start(path) as sim:
        m = Master(sim)
        assert m.node.sdo[0x2100][3].raw == DEFAULT_GAIN and m.node.sdo[0x2200][15].raw == 0
        m.close()


def test_wrong_signatures_and_a_node_without_memory_are_refused(tmp_path):
    """A signature other than "save" or "load": 0x08000020; a store while operational:
    0x08000022; without --nvm the simulator has no non-volatile memory: 0x06060000."""
    with start(tmp_path / "node1.nvm") as sim:
        m = Master(sim)
        for index, data in ((0x1010, b"SAVE"), (0x1011, b"save")):
            with pytest.raises(canopen.SdoAbortedError) as e:
                m.node.sdo.download(index, 1, data)
            assert e.value.code == 0x08000020
        m.node.nmt.state = "OPERATIONAL"
        time.sleep(0.05)
        with pytest.raises(canopen.SdoAbortedError) as e:
            m.node.store()
        assert e.value.code == 0x08000022
        m.close()
    assert not (tmp_path / "node1.nvm").exists()
    with SimProcess("--clock", "sync", "--duration", "0") as sim:
        m = Master(sim)
        with pytest.raises(canopen.SdoAbortedError) as e:
            m.node.store()
        assert e.value.code == 0x06060000
        m.close()
