"""The host's SDO client (lsvd.sdo): uploads from the real simulator (expedited and segmented),
aborts with the object and the CiA 301 meaning, the answers it must not take (python-can's
virtual bus and a scripted server), and the host's receive loop sharing the bus with it."""

from __future__ import annotations

import struct
import threading
import time

import can
import pytest
from cansim import SimProcess
from lsvd import sdo
from lsvd.host import Host
from lsvd.sdo import SdoAbortedError, SdoClient, SdoTimeoutError


@pytest.fixture(scope="module")
def sim():
    with SimProcess("--clock", "sync", "--duration", "0") as s:
        yield s


def test_abort_codes_carry_their_cia_301_meaning():
    assert sdo.abort_text(0x06020000) == "object does not exist in the object dictionary"
    assert sdo.abort_text(0x06090011) == "sub-index does not exist"
    assert sdo.abort_text(0x08000022).endswith("because of the present device state")
    assert sdo.abort_text(0x12345678) == "unknown abort code"
    exc = SdoAbortedError(0x2100, 3, 0x06090030)
    assert str(exc) == (
        "SDO upload of 0x2100:03: aborted by the node with 0x06090030 (invalid value for parameter)"
    )
    assert (exc.index, exc.sub, exc.code) == (0x2100, 3, 0x06090030)


def test_uploads_expedited_and_segmented_from_the_simulator(sim):
    with can.Bus(**sim.bus_kwargs()) as bus:
        client = SdoClient(bus, 1)
        assert client.upload(0x1008, 0) == b"lsvd controller"  # 15 bytes: three segments
        assert client.upload_string(0x1008, 0) == "lsvd controller"
        assert client.upload_string(0x1009, 0).startswith("lsvd-sim")
        assert client.upload_u32(0x1018, 2) == 0x4C535644
        assert client.upload_u16(0x1017, 0) == 100
        assert client.upload_u8(0x2100, 1) == 0  # method lsvd
        assert client.upload_real32(0x2100, 3) == 20.0
        assert client.upload(0x2100, 3) == struct.pack("<f", 20.0)


def test_aborts_name_the_object_and_the_code(sim):
    with can.Bus(**sim.bus_kwargs()) as bus:
        client = SdoClient(bus, 1)
        with pytest.raises(SdoAbortedError) as missing:
            client.upload(0x3000, 0)
        with pytest.raises(SdoAbortedError) as no_sub:
            client.upload(0x1018, 9)
        assert client.upload_real32(0x2100, 3) == 20.0  # and the channel goes on
    assert missing.value.code == sdo.OBJECT_DOES_NOT_EXIST
    assert "0x3000:00" in str(missing.value) and "0x06020000 (object does not exist" in str(
        missing.value
    )
    assert no_sub.value.code == sdo.SUBINDEX_DOES_NOT_EXIST
    assert "0x1018:09" in str(no_sub.value) and "sub-index does not exist" in str(no_sub.value)


def test_a_node_that_does_not_answer_times_out_and_is_told(sim):
    """Node 9 is not on the bus: SdoTimeoutError after the timeout, and the transfer aborted
    towards it with 0x05040000 (CiA 301: the client aborts)."""
    with can.Bus(**sim.bus_kwargs()) as bus, can.Bus(**sim.bus_kwargs()) as watch:
        client = SdoClient(bus, 9, timeout=0.3)
        t0 = time.monotonic()
        with pytest.raises(SdoTimeoutError) as info:
            client.upload(0x1008, 0)
        took = time.monotonic() - t0
        seen = []
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            m = watch.recv(0.05)
            if m is not None and m.arbitration_id == 0x609:
                seen.append(bytes(m.data))
    assert 0.3 <= took < 1.0 and "0x1008:00: no answer within 0.3 s" in str(info.value)
    assert seen[0][0] == 0x40 and seen[-1] == bytes([0x80, 0x08, 0x10, 0]) + struct.pack(
        "<I", sdo.PROTOCOL_TIMED_OUT
    )


def _scripted_server(channel: str, script: dict[int, list[bytes]], stop: threading.Event) -> None:
    """Answers on python-can's virtual bus: for the n-th request, the frames script[n] (as node 1
    on 0x581), in order."""
    with can.Bus(interface="virtual", channel=channel) as bus:
        n = 0
        while not stop.is_set():
            m = bus.recv(0.02)
            if m is None or m.arbitration_id != 0x601:
                continue
            for data in script.get(n, []):
                bus.send(can.Message(arbitration_id=0x581, data=data, is_extended_id=False))
            n += 1


def _serve(script: dict[int, list[bytes]]) -> tuple[str, threading.Event, threading.Thread]:
    channel = f"sdo-{time.monotonic_ns()}"
    stop = threading.Event()
    t = threading.Thread(target=_scripted_server, args=(channel, script, stop), daemon=True)
    t.start()
    time.sleep(0.05)
    return channel, stop, t


def test_answers_of_another_transfer_are_skipped():
    """The node answers every master on 0x581: an abort and an initiate answer for other objects,
    a download answer and a segment with the wrong toggle are another master's; the client takes
    only those of its own transfer, here a segmented upload of 0x1008:00."""
    name = b"lsvd controller"
    script = {
        0: [
            bytes([0x80, 0x00, 0x30, 0x00]) + struct.pack("<I", 0x06020000),  # 0x3000:00
            bytes([0x4F, 0x00, 0x21, 0x01, 0x00, 0, 0, 0]),  # 0x2100:01, expedited
            bytes([0x60, 0x00, 0x21, 0x03, 0, 0, 0, 0]),  # a download answer
            bytes([0x41, 0x08, 0x10, 0x00]) + struct.pack("<I", len(name)),  # ours: 15 bytes
        ],
        1: [
            bytes([0x10]) + name[7:14],  # toggle 1: not the answer to the first segment
            bytes([0x00]) + name[:7],
        ],
        2: [bytes([0x10]) + name[7:14]],
        3: [bytes([0x0D]) + name[14:] + bytes(6)],  # toggle 0, 6 bytes empty, the last
    }
    channel, stop, t = _serve(script)
    try:
        with can.Bus(interface="virtual", channel=channel) as bus:
            assert SdoClient(bus, 1, timeout=1.0).upload(0x1008, 0) == name
    finally:
        stop.set()
        t.join()


def test_an_abort_during_the_segments_and_an_overlong_upload():
    """An abort that quotes no object (the server lost the transfer) ends a segmented upload; a
    server that sends more than it announced is aborted by the client."""
    script = {
        0: [bytes([0x41, 0x08, 0x10, 0x00]) + struct.pack("<I", 15)],
        1: [bytes([0x80, 0, 0, 0]) + struct.pack("<I", 0x05040001)],
    }
    channel, stop, t = _serve(script)
    try:
        with can.Bus(interface="virtual", channel=channel) as bus:
            with pytest.raises(SdoAbortedError) as info:
                SdoClient(bus, 1).upload(0x1008, 0)
    finally:
        stop.set()
        t.join()
    assert info.value.code == 0x05040001 and "0x1008:00" in str(info.value)
    script = {
        0: [bytes([0x41, 0x08, 0x10, 0x00]) + struct.pack("<I", 3)],
        1: [bytes([0x00]) + b"toolong"],
    }
    channel, stop, t = _serve(script)
    try:
        with can.Bus(interface="virtual", channel=channel) as bus:
            with pytest.raises(sdo.SdoError, match="more than the 3 bytes announced"):
                SdoClient(bus, 1).upload(0x1008, 0)
    finally:
        stop.set()
        t.join()


def test_the_host_shares_the_bus_with_its_sdo_client(sim):
    """Host.sdo waits through the host's own receive loop: the SDO answers are SDO traffic, not
    frames 'not for us' nor conflicts; the heartbeats read meanwhile keep the link judged alive,
    and a cycle completed during a transfer comes out of the next poll."""
    with can.Bus(**sim.bus_kwargs()) as bus, Host(bus) as host:
        assert host.sdo.upload_string(0x1008, 0) == "lsvd controller"
        assert host.sdo.upload_real32(0x2100, 3) == 20.0
        c = host.counters
        assert c.unknown_frames == 0 and c.conflicts == 0
        assert c.sdo_frames == 5 and c.frames_sent == 5  # 3 + 1 + 1 requests, as many answers
        host.start()
        host.send_sync()
        time.sleep(0.3)  # the cycle's four frames wait in the bus with the heartbeats
        assert host.sdo.upload_u32(0x1018, 2) == 0x4C535644
        got = host.poll(0.0)
        assert len(got) == 1 and host.counters.cycles == 1
        assert host.counters.unknown_frames == 0 and host.counters.conflicts == 0
        assert host.heartbeat_state == 5  # operational, from the heartbeats read by the transfer
