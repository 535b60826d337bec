"""``lsvd.sdo``: a small SDO client (CiA 301) on a python-can bus: expedited and segmented upload,
expedited download (values of up to 4 bytes), the requests on 0x600 + node id and the responses
on 0x580 + node id (the default SDO channel).

    with can.Bus(interface="socketcand", channel="vcan0", host="127.0.0.1", port=29536) as bus:
        sdo = SdoClient(bus, node_id=1)
        sdo.upload_string(0x1008, 0)        # 'lsvd controller' (segmented: 15 bytes)
        sdo.upload_real32(0x2100, 3)        # the gain K
        sdo.upload(0x1018, 2)               # the raw little-endian bytes
        sdo.download(0x2100, 3, struct.pack("<f", 10.0))   # write the gain (expedited)

A refused transfer raises :class:`SdoAbortedError` with the object's index:sub and the abort code
with its CiA 301 meaning; no answer within ``timeout`` raises :class:`SdoTimeoutError` (and the
transfer is aborted towards the server with 0x05040000, as CiA 301 has the client do).

Alone, the client reads the bus itself (``bus.recv``) and drops every frame that is not its
answer. Beside another reader of the same bus (``lsvd.host.Host`` and its receive loop), it
takes two hooks instead: ``send(msg)`` puts a request on the bus, ``receive(timeout)`` reads the
bus for up to ``timeout`` seconds, handing each frame of 0x580 + node id to :meth:`feed`. The
client is then driven by the other reader's loop and no frame is taken from it.

The default SDO channel is one per node, shared by every master on the bus: the node answers all
of them on 0x580 + node id. An answer is taken only when it fits the transfer (its command
specifier, the object's index and sub-index in an initiate answer or an abort, the toggle bit in a
segment), so another master's answers are skipped; the client keeps no answer from before its
request.
"""

from __future__ import annotations

import struct
import time
from collections import deque
from collections.abc import Callable

import can

from .errors import HostError

# CiA 301, 7.2.4.3.17: the SDO abort codes and their meanings.
ABORT_CODES: dict[int, str] = {
    0x05030000: "toggle bit not alternated",
    0x05040000: "SDO protocol timed out",
    0x05040001: "client/server command specifier not valid or unknown",
    0x05040002: "invalid block size",
    0x05040003: "invalid sequence number",
    0x05040004: "CRC error",
    0x05040005: "out of memory",
    0x06010000: "unsupported access to an object",
    0x06010001: "attempt to read a write-only object",
    0x06010002: "attempt to write a read-only object",
    0x06020000: "object does not exist in the object dictionary",
    0x06040041: "object cannot be mapped to the PDO",
    0x06040042: "the number and length of the objects to be mapped would exceed the PDO length",
    0x06040043: "general parameter incompatibility",
    0x06040047: "general internal incompatibility in the device",
    0x06060000: "access failed due to a hardware error",
    0x06070010: "data type does not match, length of service parameter does not match",
    0x06070012: "data type does not match, length of service parameter too high",
    0x06070013: "data type does not match, length of service parameter too low",
    0x06090011: "sub-index does not exist",
    0x06090030: "invalid value for parameter",
    0x06090031: "value of parameter written too high",
    0x06090032: "value of parameter written too low",
    0x06090036: "maximum value is less than minimum value",
    0x060A0023: "resource not available: SDO connection",
    0x08000000: "general error",
    0x08000020: "data cannot be transferred or stored to the application",
    0x08000021: "data cannot be transferred or stored to the application because of local control",
    0x08000022: "data cannot be transferred or stored to the application because of the present "
    "device state",
    0x08000023: "object dictionary dynamic generation fails or no object dictionary is present",
    0x08000024: "no data available",
}
OBJECT_DOES_NOT_EXIST = 0x06020000
SUBINDEX_DOES_NOT_EXIST = 0x06090011
PROTOCOL_TIMED_OUT = 0x05040000
TOGGLE_NOT_ALTERNATED = 0x05030000
GENERAL_ERROR = 0x08000000

REQUEST_BASE = 0x600  # client -> server, + node id
RESPONSE_BASE = 0x580  # server -> client, + node id
MAX_UPLOAD = 65536  # bytes; a segmented upload that announces or sends more is aborted

# command specifiers (the top three bits of byte 0)
_CS_UPLOAD_SEGMENT = 0  # server's upload segment response
_CS_INITIATE_UPLOAD = 2  # server's initiate upload response
_CS_INITIATE_DOWNLOAD = 3  # server's initiate download response
_CS_ABORT = 4
_CCS_INITIATE_DOWNLOAD = 1 << 5  # client's initiate download request
_CCS_INITIATE_UPLOAD = 2 << 5  # client's initiate upload request
_CCS_UPLOAD_SEGMENT = 3 << 5  # client's upload segment request


def abort_text(code: int) -> str:
    """The CiA 301 meaning of an SDO abort code ("unknown abort code" for others)."""
    return ABORT_CODES.get(code, "unknown abort code")


def object_name(index: int, sub: int) -> str:
    """``0x2100:03``: an object's index and sub-index as CANopen tools write them."""
    return f"0x{index:04X}:{sub:02X}"


class SdoError(HostError):
    """An SDO transfer that did not give the object's value, or did not write it (``transfer``:
    "upload" or "download"; exit status 1 where it ends a command)."""

    def __init__(self, index: int, sub: int, text: str, transfer: str = "upload") -> None:
        super().__init__(f"SDO {transfer} of {object_name(index, sub)}: {text}")
        self.index = index
        self.sub = sub
        self.transfer = transfer


class SdoAbortedError(SdoError):
    """The server (or this client, ``by_client``) aborted the transfer with ``code``."""

    def __init__(
        self, index: int, sub: int, code: int, by_client: bool = False, transfer: str = "upload"
    ) -> None:
        who = "aborted by the client" if by_client else "aborted by the node"
        super().__init__(index, sub, f"{who} with 0x{code:08X} ({abort_text(code)})", transfer)
        self.code = code
        self.by_client = by_client


class SdoTimeoutError(SdoError):
    """No fitting answer within the client's timeout."""

    def __init__(self, index: int, sub: int, timeout: float, transfer: str = "upload") -> None:
        super().__init__(index, sub, f"no answer within {timeout:g} s", transfer)
        self.timeout = timeout


class SdoClient:
    """The client side of a node's default SDO channel, on a python-can bus.

    ``bus``: the bus (``can.BusABC``); ``node_id``: 1..127; ``timeout``: seconds to wait for each
    answer. ``send`` and ``receive``: the hooks of another reader of the bus (module docstring);
    by default ``bus.send`` and ``bus.recv``. One transfer at a time: not for several threads.
    """

    def __init__(
        self,
        bus: can.BusABC,
        node_id: int,
        timeout: float = 1.0,
        *,
        send: Callable[[can.Message], None] | None = None,
        receive: Callable[[float], None] | None = None,
    ) -> None:
        if not 1 <= int(node_id) <= 127:
            raise ValueError(f"a CANopen node id is 1..127, got {node_id}")
        self.bus = bus
        self.node_id = int(node_id)
        self.timeout = timeout
        self.request_id = REQUEST_BASE + self.node_id
        self.response_id = RESPONSE_BASE + self.node_id
        self._send = send if send is not None else self._bus_send
        self._receive = receive if receive is not None else self._bus_receive
        self._inbox: deque[bytes] = deque(maxlen=64)  # answers read while a transfer waits
        self._waiting = False
        # the object (index, sub) of the download this client waits on: its acknowledgement is
        # this client's, not another master's write
        self.downloading: tuple[int, int] | None = None

    # the frames of the channel
    def feed(self, msg: can.Message) -> bool:
        """Hand over a frame read from the bus. True when it is an SDO response of this node
        (kept while a transfer waits, dropped otherwise), False for any other frame."""
        if msg.arbitration_id != self.response_id or msg.is_extended_id:
            return False
        if msg.is_error_frame or msg.is_remote_frame:
            return False
        if self._waiting and len(msg.data) == 8:
            self._inbox.append(bytes(msg.data))
        return True

    @property
    def has_response(self) -> bool:
        """An answer waits to be looked at (a reader's loop may stop waiting for frames)."""
        return bool(self._inbox)

    def _bus_send(self, msg: can.Message) -> None:
        self.bus.send(msg)

    def _bus_receive(self, timeout: float) -> None:
        msg = self.bus.recv(timeout)
        if msg is not None:
            self.feed(msg)

    def _request(self, data: bytes) -> None:
        self._send(
            can.Message(
                arbitration_id=self.request_id,
                data=data,
                is_extended_id=False,
                timestamp=time.time(),
                is_rx=False,
            )
        )

    def _abort(self, index: int, sub: int, code: int) -> None:
        """Tell the server the transfer is over (CiA 301: an abort is not answered)."""
        self._request(struct.pack("<BHBI", _CS_ABORT << 5, index, sub, code))

    def _answer(
        self,
        index: int,
        sub: int,
        fits: Callable[[bytes], bool],
        segmented: bool = False,
        transfer: str = "upload",
    ) -> bytes:
        """The next answer that `fits` the transfer or is its abort; SdoTimeoutError when none
        comes within the timeout, SdoAbortedError for an abort. `segmented`: the transfer is in
        its segments, where a node may abort without quoting the object (index and sub 0)."""
        deadline = time.monotonic() + self.timeout
        while True:
            while self._inbox:
                data = self._inbox.popleft()
                if data[0] >> 5 == _CS_ABORT:
                    a_index, a_sub, code = struct.unpack_from("<HBI", data, 1)
                    # the node quotes the object, or none for a segment it has no transfer for
                    unquoted = segmented and (a_index, a_sub) == (0, 0)
                    if (a_index, a_sub) == (index, sub) or unquoted:
                        raise SdoAbortedError(index, sub, code, transfer=transfer)
                    continue  # another master's transfer
                if fits(data):
                    return data
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                self._abort(index, sub, PROTOCOL_TIMED_OUT)
                raise SdoTimeoutError(index, sub, self.timeout, transfer)
            self._receive(remaining)

    # downloads
    def download(self, index: int, sub: int, data: bytes) -> None:
        """Write the object's value (its little-endian bytes, 1 to 4: an expedited transfer with
        the size indicated). Returns when the node confirmed it; raises SdoAbortedError when the
        node refused it, SdoTimeoutError, or ValueError for a value of another length."""
        if not 1 <= len(data) <= 4:
            raise ValueError(f"an expedited download carries 1 to 4 bytes, not {len(data)}")
        mux = struct.pack("<HB", index, sub)
        empty = 4 - len(data)  # n: the bytes of the 4 that hold no data

        def confirmed(answer: bytes) -> bool:
            return answer[0] >> 5 == _CS_INITIATE_DOWNLOAD and answer[1:4] == mux

        self._inbox.clear()  # nothing from before this request is its answer
        self._waiting = True
        self.downloading = (index, sub)
        try:
            self._request(
                bytes([_CCS_INITIATE_DOWNLOAD | empty << 2 | 0x03]) + mux + data + bytes(empty)
            )
            self._answer(index, sub, confirmed, transfer="download")
        finally:
            self._waiting = False
            self.downloading = None
            self._inbox.clear()

    # uploads
    def upload(self, index: int, sub: int) -> bytes:
        """The object's value as the node sends it (little-endian bytes), expedited or
        segmented. Raises SdoAbortedError, SdoTimeoutError, or SdoError for a malformed one."""
        self._inbox.clear()  # nothing from before this request is its answer
        self._waiting = True
        try:
            return self._upload(index, sub)
        finally:
            self._waiting = False
            self._inbox.clear()

    def _upload(self, index: int, sub: int) -> bytes:
        def initiated(data: bytes) -> bool:
            return data[0] >> 5 == _CS_INITIATE_UPLOAD and data[1:4] == mux

        mux = struct.pack("<HB", index, sub)
        self._request(bytes([_CCS_INITIATE_UPLOAD]) + mux + bytes(4))
        data = self._answer(index, sub, initiated)
        expedited, sized = bool(data[0] & 0x02), bool(data[0] & 0x01)
        if expedited:
            # n: the bytes of the 4 that hold no data, when the size is indicated
            return data[4 : 8 - ((data[0] >> 2) & 3)] if sized else data[4:8]
        size = struct.unpack_from("<I", data, 4)[0] if sized else None
        if size is not None and size > MAX_UPLOAD:
            self._abort(index, sub, GENERAL_ERROR)
            raise SdoError(index, sub, f"the node announces {size} bytes (at most {MAX_UPLOAD})")
        value = bytearray()
        toggle = 0
        while True:

            def segment(data: bytes, toggle: int = toggle) -> bool:
                return data[0] >> 5 == _CS_UPLOAD_SEGMENT and (data[0] >> 4) & 1 == toggle

            self._request(bytes([_CCS_UPLOAD_SEGMENT | toggle << 4]) + bytes(7))
            data = self._answer(index, sub, segment, segmented=True)
            value += data[1 : 8 - ((data[0] >> 1) & 7)]
            if len(value) > (size if size is not None else MAX_UPLOAD):
                self._abort(index, sub, GENERAL_ERROR)
                most = f"the {size} bytes announced" if size is not None else f"{MAX_UPLOAD} bytes"
                raise SdoError(index, sub, f"more than {most}")
            if data[0] & 0x01:  # c: the last segment
                break
            toggle ^= 1
        if size is not None and len(value) != size:
            raise SdoError(index, sub, f"{len(value)} bytes for the {size} announced")
        return bytes(value)

    def _sized(self, index: int, sub: int, size: int, what: str) -> bytes:
        data = self.upload(index, sub)
        if len(data) != size:
            raise SdoError(index, sub, f"{len(data)} bytes, a {what} is {size}")
        return data

    def upload_u8(self, index: int, sub: int) -> int:
        return self._sized(index, sub, 1, "UNSIGNED8")[0]

    def upload_u16(self, index: int, sub: int) -> int:
        return int(struct.unpack("<H", self._sized(index, sub, 2, "UNSIGNED16"))[0])

    def upload_u32(self, index: int, sub: int) -> int:
        return int(struct.unpack("<I", self._sized(index, sub, 4, "UNSIGNED32"))[0])

    def upload_i32(self, index: int, sub: int) -> int:
        return int(struct.unpack("<i", self._sized(index, sub, 4, "INTEGER32"))[0])

    def upload_real32(self, index: int, sub: int) -> float:
        return float(struct.unpack("<f", self._sized(index, sub, 4, "REAL32"))[0])

    def upload_string(self, index: int, sub: int) -> str:
        """A VISIBLE_STRING (ASCII; a trailing NUL, which some nodes send, is dropped)."""
        return self.upload(index, sub).rstrip(b"\0").decode("ascii", errors="replace")
