"""A cell of arms on one bus without kernel CAN: lsvd-bus (a socketcand server with no node),
lsvd-sim joining it as a client (--can socketcand-client:HOST:PORT), python-can and canopen
clients on the same bus, and one `lsvd-host run` driving several nodes. Real processes, every
run SYNC-driven (--clock sync), so that each node's joint commands are exact and the same
however loaded the machine is: compared with the same arm alone on its own bus."""

from __future__ import annotations

import contextlib
import csv
import random
import re
import socket
import subprocess
import threading
import time
from pathlib import Path

import can
import canopen
import pytest
from cansim import BUS, CELL, HOST_CLI, ROOT, SIM, SimProcess, cell_args
from lsvd.simulator import BusServer, Simulator

HEARTBEAT_MS = "1000"  # the host declares a node lost after three silent periods: a loaded machine


def arm(join: list[str], node: int, robot: str) -> Simulator:
    """A simulated arm, SYNC-driven, on the bus `join` names (lsvd-sim's --can options)."""
    return Simulator(
        [
            *join,
            *("--node-id", str(node), "--robot", robot, "--scenario", "stream"),
            *("--clock", "sync", "--duration", "0", "--heartbeat-ms", HEARTBEAT_MS),
        ],
        sim=SIM,
    )


def host_run(
    bus_args: list[str], arms, out: Path, duration: str = "1"
) -> subprocess.CompletedProcess[str]:
    """One `lsvd-host run --sync` driving every node of `arms` on the bus of `bus_args`."""
    return subprocess.run(
        [
            *HOST_CLI,
            "run",
            *bus_args,
            *cell_args(arms),
            *("--sync", "--duration", duration, "--quiet", "--heartbeat-ms", HEARTBEAT_MS),
            *("--log", str(out / "run.csv")),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
    )


def commands(path: Path) -> list[list[str]]:
    """The joint commands of a host CSV, as written (the exact decimal text of each float)."""
    with open(path, newline="") as f:
        return [[row[f"q{j}"] for j in range(1, 7)] for row in csv.DictReader(f)]


def node_block(stdout: str, node: int) -> str:
    """The summary lines of one node in a run of several."""
    m = re.search(rf"^lsvd-host: node {node} \(.*?(?=^lsvd-host: )", stdout, re.S | re.M)
    assert m, stdout
    return m.group(0)


@pytest.fixture(scope="module")
def alone(tmp_path_factory) -> dict[int, list[list[str]]]:
    """Each arm of CELL alone on its own bus (its simulator's own socketcand server), driven by a
    host of one node: the joint commands the cell must reproduce."""
    out = tmp_path_factory.mktemp("alone")
    found = {}
    for n, robot, path in CELL:
        with arm(["--can", "socketcand:127.0.0.1:0"], n, robot) as sim:
            r = host_run(sim.bus_args(), [(n, robot, path)], out / str(n))
            sim.stop()
        assert r.returncode == 0, r.stdout + r.stderr
        found[n] = commands(out / str(n) / "run.csv")
    return found


def test_three_arms_on_one_bus_each_follow_their_own_path(alone, tmp_path):
    """Three arms (nodes 5, 6, 7, three robots) join lsvd-bus as clients; one host drives them
    all with one SYNC per cycle: each follows its own path, no cycle is lost, and each node's
    joint commands are exactly those of the same arm alone on its own bus."""
    with BusServer(exe=BUS) as server:
        arms = [arm(server.join_args(), n, robot) for n, robot, _ in CELL]
        r = host_run(server.bus_args(), CELL, tmp_path)
        sims = [a.stop() for a in arms]
        bus = server.stop()
    assert r.returncode == 0, r.stdout + r.stderr
    assert "3 nodes on one bus, exit 0 (node 5 0, node 6 0, node 7 0)" in r.stdout
    for n, robot, path in CELL:
        block = node_block(r.stdout, n)
        assert f"node {n} ({robot}, {path}): 140 of 140 targets streamed" in block, block
        assert "141 cycles received (0 lost, 0 incomplete" in block, block
        assert "0 not for us, 0 conflicting" in block, block
        assert commands(tmp_path / f"run-node{n}.csv") == alone[n], f"node {n}"
    for s, (n, _, _) in zip(sims, CELL, strict=True):
        c = s["can"]
        assert (c["node_id"], c["targets"], c["syncs"]) == (n, 140, 141), c
        assert c["join_connects"] == 1 and c["join_tx_dropped"] == 0, c
        # a bus carries every frame to every node: each saw the others' PDOs and heartbeats
        assert c["rejected"]["unknown_identifier"] > 2 * 140 * 4, c
        assert c["rejected"].get("identifier_conflict", 0) == 0, c
    assert bus["clients_max"] == 4 and bus["client_tx_dropped"] == 0, bus
    assert bus["bad_lines"] == 0 and bus["slow_readers"] == 0, bus


def test_a_simulator_serves_the_bus_the_other_arms_join(alone, tmp_path):
    """No lsvd-bus: node 5's simulator serves socketcand, nodes 6 and 7 join its bus as clients;
    canopen's scanner finds the three nodes there, and a host drives them as on lsvd-bus."""
    n5, robot5, _ = CELL[0]
    with arm(["--can", "socketcand:127.0.0.1:0"], n5, robot5) as server:
        join = ["--can", f"socketcand-client:127.0.0.1:{server.port}:vcan0"]
        others = [arm(join, n, robot) for n, robot, _ in CELL[1:]]
        network = canopen.Network()
        network.connect(**server.bus_config())
        try:
            found = scan(network, {5, 6, 7})
        finally:
            network.disconnect()
        r = host_run(server.bus_args(), CELL, tmp_path, duration="0.5")
        for o in others:
            o.stop()
        server.stop()
    assert found == [5, 6, 7]
    assert r.returncode == 0, r.stdout + r.stderr
    for n, _, _ in CELL:
        got = commands(tmp_path / f"run-node{n}.csv")
        assert len(got) == 70 and got == alone[n][:70], f"node {n}"


def scan(network: canopen.Network, expect: set[int], seconds: float = 3.0) -> list[int]:
    """canopen's NodeScanner.search() (an SDO read of 0x1000 sent to every node id), and what it
    found once `expect` answered or `seconds` passed."""
    network.scanner.search()
    end = time.monotonic() + seconds
    while time.monotonic() < end and not expect <= set(network.scanner.nodes):
        time.sleep(0.05)
    return sorted(network.scanner.nodes)


def test_canopen_scanner_finds_every_node_of_the_cell():
    with BusServer(exe=BUS) as server:
        arms = [arm(server.join_args(), n, robot) for n, robot, _ in CELL]
        network = canopen.Network()
        network.connect(**server.bus_config())
        try:
            found = scan(network, {5, 6, 7})
        finally:
            network.disconnect()
        sims = [a.stop() for a in arms]
    assert found == [5, 6, 7]
    # each answered its own request of the scan, the others' were not its own
    assert all(s["can"]["sdo_requests"] == 1 for s in sims), [s["can"] for s in sims]


def can_bits(msg: can.Message) -> int:
    """A classic CAN data frame's length on the bus, in bits, from ISO 11898-1's frame format:
    SOF, identifier, control bits, DLC, data and CRC-15 (polynomial 0x4599), with a bit of the
    other level stuffed after five equal ones, then CRC delimiter, ACK slot and delimiter, end of
    frame (7) and intermission (3)."""
    if msg.is_extended_id:
        head = f"0{msg.arbitration_id >> 18:011b}11{msg.arbitration_id & 0x3FFFF:018b}000"
    else:
        head = f"0{msg.arbitration_id:011b}000"
    stream = head + f"{msg.dlc:04b}" + "".join(f"{b:08b}" for b in msg.data)
    crc = 0
    for bit in stream:
        top = (crc >> 14) & 1
        crc = (crc << 1) & 0x7FFF
        if int(bit) ^ top:
            crc ^= 0x4599
    stream += f"{crc:015b}"
    stuffed, run, last = 0, 0, ""
    for bit in stream:
        run = run + 1 if bit == last else 1
        last = bit
        if run == 5:
            stuffed += 1
            last, run = ("1" if bit == "0" else "0"), 1
    return len(stream) + stuffed + 13


def test_lsvd_bus_carries_every_frame_to_every_other_client():
    """Three python-can clients on lsvd-bus: each receives every frame the others send, in
    their order, never its own; the bus counts the frames and their bits on a classic CAN bus,
    stuff bits included (the reference: an empty frame of identifier 0 is 34 zero bits before
    its fixed tail, 6 stuff bits among them, 13 fixed: 53)."""
    rng = random.Random(31)
    assert can_bits(can.Message(arbitration_id=0, data=b"", is_extended_id=False)) == 53
    sent: list[list[can.Message]] = [[], [], []]
    with BusServer(exe=BUS) as server:
        clients = [can.Bus(**server.bus_config()) for _ in range(3)]
        try:
            for _ in range(40):
                i = rng.randrange(3)
                ext = rng.random() < 0.25
                msg = can.Message(
                    arbitration_id=rng.randrange(1 << 29 if ext else 1 << 11),
                    data=bytes(rng.randrange(256) for _ in range(rng.randrange(9))),
                    is_extended_id=ext,
                )
                clients[i].send(msg)
                sent[i].append(msg)
            got = [
                drain(c, sum(len(s) for s in sent) - len(sent[i])) for i, c in enumerate(clients)
            ]
        finally:
            for c in clients:
                c.shutdown()
        summary = server.stop()
    everything = [m for s in sent for m in s]
    for i in range(3):
        others = [m for j in range(3) if j != i for m in sent[j]]
        key = sorted((m.arbitration_id, m.is_extended_id, bytes(m.data)) for m in others)
        assert sorted(key_of(m) for m in got[i]) == key, i
        for j in range(3):  # each sender's frames in the order sent
            if j != i:
                mine = [key_of(m) for m in sent[j]]
                assert [key_of(m) for m in got[i] if key_of(m) in mine] == mine
    assert summary["frames"] == len(everything)
    assert summary["bits"] == sum(can_bits(m) for m in everything)
    assert summary["clients_max"] == 3 and summary["client_tx_dropped"] == 0


def key_of(m: can.Message) -> tuple[int, bool, bytes]:
    return (m.arbitration_id, m.is_extended_id, bytes(m.data))


def drain(bus: can.BusABC, n: int, seconds: float = 5.0) -> list[can.Message]:
    """The next `n` frames (fewer when `seconds` pass first)."""
    got: list[can.Message] = []
    end = time.monotonic() + seconds
    while len(got) < n and time.monotonic() < end:
        m = bus.recv(0.1)
        if m is not None:
            got.append(m)
    return got


class FakeServer:
    """A socketcand server on a plain TCP socket, to send the simulator's client transport
    whatever it likes; each connection's handshake is served from a thread."""

    def __init__(self) -> None:
        self.listener = socket.create_server(("127.0.0.1", 0))
        self.port = self.listener.getsockname()[1]
        self.conns: list[socket.socket] = []
        self.said: list[str] = []  # the client's handshake lines
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        self.listener.settimeout(10)
        try:
            conn, _ = self.listener.accept()
        except OSError:
            return
        conn.settimeout(5)
        conn.sendall(b"< hi >")
        for reply in (b"< ok >", b"< ok >"):
            self.said.append(conn.recv(256).decode())
            conn.sendall(reply)
        self.conns.append(conn)

    def next_connection(self, timeout: float = 5.0) -> socket.socket:
        self._thread.join(timeout)
        assert self.conns, "the simulator did not connect"
        return self.conns[-1]

    def accept_again(self) -> None:
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def lines(self, conn: socket.socket, seconds: float) -> list[str]:
        """Every "< ... >" the client sent within the time."""
        data = b""
        end = time.monotonic() + seconds
        conn.settimeout(0.05)
        while time.monotonic() < end:
            try:
                chunk = conn.recv(65536)
            except TimeoutError:
                continue
            if not chunk:
                break
            data += chunk
        return re.findall(r"<[^<>]*>", data.decode())


def test_the_client_transport_survives_a_hostile_server_and_rejoins_it():
    """A server that sends garbage, overlong and malformed commands, an error frame and an
    extended frame: each is counted and none keeps the good frames after it from the node (an
    NMT start and a SYNC, answered with the node's PDOs). When the server closes the connection,
    the node is off the bus (its frames dropped) and joins again as soon as it listens."""
    fake = FakeServer()
    sim = Simulator(
        ["--can", f"socketcand-client:127.0.0.1:{fake.port}", "--clock", "sync", "--duration", "0"],
        sim=SIM,
    )
    try:
        conn = fake.next_connection()
        assert fake.said == ["< open vcan0 >", "< rawmode >"]
        garbage = [
            "\x00\xff junk >>",
            "< frame " + "A" * 300 + " >",  # overlong
            "< frame 12G 1.000000 00 >",  # not hex
            "< frame 123 soon 00 >",  # not a time
            "< frame 123 1.000000 001 >",  # half a byte
            "< frame 123 1.000000 001122334455667788 >",  # nine bytes
            "< what is this >",
            "< frame 123 1.000000",  # unfinished: the next '<' starts anew
            "< error 20000004 1.000000 >",
            "< frame 00000123 1.000000 00 >",  # an extended frame: the node refuses it
        ]
        good = "< frame 000 1.000000 0100 >< frame 080 1.000000  >"  # NMT start all, SYNC
        conn.sendall(("".join(garbage) + good).encode("latin-1"))
        answered = fake.lines(conn, 1.0)
        assert "< send 181 " in " ".join(answered), answered  # TPDO1, its layout lsvd.wire's
        fake.accept_again()
        conn.close()
        again = fake.next_connection(timeout=10)
        again.sendall(b"< frame 080 1.000000  >")  # the node, back on the bus, runs a cycle
        assert "< send 481 " in " ".join(fake.lines(again, 1.0))
    finally:
        summary = sim.stop()
        fake.listener.close()
    c = summary["can"]
    assert (c["join_connects"], c["join_disconnects"]) == (2, 1), c
    assert c["join_bad_lines"] >= 8 and c["join_error_frames"] == 1, c
    assert c["rejected"]["not_classic"] == 1 and c["syncs"] == 2, c
    assert sim.returncode == 0


@pytest.mark.parametrize(
    ("arg", "status", "said"),
    [
        ("socketcand-client:127.0.0.1:0", 2, "PORT 1..65535"),
        ("socketcand-client:127.0.0.1", 2, "socketcand-client:HOST:PORT"),
        ("socketcand-client:127.0.0.1:{closed}", 4, "cannot join the socketcand server"),
    ],
)
def test_a_bus_that_cannot_be_joined_is_a_clear_error(arg, status, said):
    with socket.create_server(("127.0.0.1", 0)) as s:
        closed = s.getsockname()[1]  # a port nothing will listen on once closed
    r = subprocess.run(
        [str(SIM), "--can", arg.format(closed=closed), "--clock", "sync", "--duration", "0"],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert r.returncode == status and said in r.stderr, r.stderr


def test_a_run_of_several_nodes_ends_on_the_first_error_with_its_status(tmp_path):
    """Node 5 is there, node 8 is not: the run ends when node 8 does not answer (exit 3, the
    error's status, not the others' consequences), and node 5's summary says why it ended."""
    with SimProcess("--clock", "sync", "--duration", "0", "--node-id", "5") as sim:
        r = subprocess.run(
            [*HOST_CLI, *sim.host_args(), "--node-id", "5", "--node-id", "8", "--sync"],
            capture_output=True,
            text=True,
            timeout=60,
            cwd=ROOT,
        )
        sim.stop()
    assert r.returncode == 3, r.stdout + r.stderr
    assert "2 nodes on one bus, exit 3 (node 5 6, node 8 3)" in r.stdout
    assert "the run ended early, on node 8's error: node 8 does not answer SDO" in r.stdout


def test_a_shared_bus_gives_each_node_its_own_frames():
    """SharedBus on python-can's virtual bus: each node's view gets its node's frames and NMT,
    whichever view reads the bus; another node's frames and a foreign SYNC reach neither (counted
    as unrouted); the logger sees every frame once; a view's queue is bounded."""
    from lsvd import shared

    logged: list[can.Message] = []
    with (
        can.Bus(interface="virtual", channel="cell", receive_own_messages=False) as nodes,
        can.Bus(interface="virtual", channel="cell", receive_own_messages=False) as bus,
    ):
        sb = shared.SharedBus(bus, on_message=logged.append)
        with sb.view(5) as v5, sb.view(6) as v6:
            ids = [0x185, 0x186, 0x705, 0x000, 0x080, 0x187, 0x586, 0x285]
            for i in ids:
                nodes.send(can.Message(arbitration_id=i, data=b"\x01", is_extended_id=False))
            got6 = [v6.recv(0.5) for _ in range(3)]  # reading 6 first queues 5's frames
            got5 = [v5.recv(0.5) for _ in range(4)]
            assert v5.recv(0.05) is None and v6.recv(0.0) is None
            assert [m.arbitration_id for m in got5] == [0x185, 0x705, 0x000, 0x285]
            assert [m.arbitration_id for m in got6] == [0x186, 0x000, 0x586]
            assert sb.unrouted == 2 and [m.arbitration_id for m in logged] == ids
            v5.send(can.Message(arbitration_id=0x205, data=b"\x02", is_extended_id=False))
            echo = nodes.recv(0.5)
            assert echo is not None and echo.arbitration_id == 0x205 and logged[-1] is not None
            assert v6.recv(0.05) is None  # one master: a view's frame is not the others'
            for _ in range(shared.QUEUE_MAX + 10):
                nodes.send(can.Message(arbitration_id=0x186, data=b"", is_extended_id=False))
            assert v5.recv(0.2) is None  # the reading queued 6's frames, up to the bound
            assert len(v6.queue) == shared.QUEUE_MAX and v6.dropped == 10


def test_the_per_node_options_broadcast_or_are_refused():
    from lsvd.cli import build_parser
    from lsvd.errors import UsageError
    from lsvd.session import RunOptions

    parse = build_parser().parse_args
    one = RunOptions.from_namespace(parse(["run", "--path", "zebra"]))
    assert (one.node_id, one.robot, one.path) == (1, "irb2000", "zebra")
    assert [(a.node_id, a.robot, a.path, a.log) for a in one.arms()] == [
        (1, "irb2000", "zebra", None)
    ]
    args = ["run", "--node-id", "5", "--node-id", "6", "--robot", "kr5", "--log", "o/r.csv"]
    cell = RunOptions.from_namespace(parse(args))
    assert [(a.node_id, a.robot, a.path, str(a.log)) for a in cell.arms()] == [
        (5, "kr5", "paper", "o/r-node5.csv"),
        (6, "kr5", "paper", "o/r-node6.csv"),
    ]
    for bad, said in (
        (["--node-id", "5", "--node-id", "5"], "each node id once"),
        (
            ["--node-id", "5", "--node-id", "6", "--path", "a", "--path", "b", "--path", "c"],
            "--path given 3 times for 2 nodes",
        ),
        (["--robot", "kr5", "--robot", "irb140"], "--robot given 2 times for 1 node:"),
    ):
        with pytest.raises(UsageError, match=said):
            RunOptions.from_namespace(parse(["run", *bad])).arms()


def test_the_host_opens_socketcand_with_tcp_tune_unless_told_otherwise():
    """lsvd.bus.open_bus: TCP_NODELAY on python-can's socket by default, and as given when the
    configuration says (given explicitly or not, never twice)."""
    from lsvd.bus import open_bus

    def nodelay(bus: can.BusABC) -> int:
        sock = bus._SocketCanDaemonBus__socket  # python-can's socket: the option's real effect
        return sock.getsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY)

    with BusServer(exe=BUS) as server:
        where = {"host": "127.0.0.1", "port": server.port}
        with open_bus("socketcand", "vcan0", **where) as bus:
            assert nodelay(bus) != 0
        with open_bus("socketcand", "vcan0", **where, tcp_tune=True) as bus:
            assert nodelay(bus) != 0
        with open_bus("socketcand", "vcan0", **where, tcp_tune=False) as bus:
            assert nodelay(bus) == 0
        server.stop()


def free_port() -> int:
    with socket.create_server(("127.0.0.1", 0)) as s:
        return s.getsockname()[1]


def doc_block(doc: str, lang: str, word: str) -> str:
    text = (ROOT / doc).read_text()
    return next(b for b in re.findall(rf"```{lang}\n(.*?)```", text, re.S) if word in b)


def test_the_documented_cell_runs(tmp_path):
    """docs/can.md's cell, run as written (its port free, its run 1 s instead of 8, its CSV
    here): lsvd-bus, three simulators joining it, one host of the three nodes: exit 0."""
    import os
    import signal

    port = str(free_port())
    script = doc_block("docs/can.md", "sh", "lsvd-bus --port")
    script = script.replace("29536", port).replace("--duration 8", "--duration 1")
    script = script.replace("out/cell.csv", str(tmp_path / "cell.csv"))
    said = tmp_path / "said.txt"  # a file: the background processes keep a pipe open
    with open(said, "w") as f:
        shell = subprocess.Popen(
            ["bash", "-c", script], cwd=ROOT, stdout=f, stderr=f, start_new_session=True
        )
        try:
            shell.wait(timeout=120)
        finally:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(shell.pid, signal.SIGTERM)  # the bus and the simulators
    out = said.read_text()
    assert shell.returncode == 0, out
    assert "3 nodes on one bus, exit 0" in out
    assert all(len(commands(tmp_path / f"cell-node{n}.csv")) == 140 for n in (5, 6, 7))


@pytest.mark.parametrize("doc", ["docs/can.md", "docs/canopen.md"])
def test_the_documented_scan_of_a_cell_runs(doc):
    """The canopen code of the cell in the docs, run as written against three arms on
    lsvd-bus (its port the bus's): the scanner finds 5, 6 and 7 before any PDO flows (canopen's
    scanner takes every TPDO identifier's low seven bits for a node id, so once the arms run,
    TPDO5-8's identifiers, node id ^ 0x40, read as nodes 69-71 to it: canopen.md says so)."""
    import os

    code = doc_block(doc, "python", "scanner.search()")
    with BusServer(exe=BUS) as server:
        arms = [arm(server.join_args(), n, robot) for n, robot, _ in CELL]
        scope: dict = {}
        cwd = os.getcwd()
        os.chdir(ROOT)
        try:
            exec(code.replace("port=29536", f"port={server.port}"), scope)
        finally:
            os.chdir(cwd)
            scope["network"].disconnect()
        sims = [a.stop() for a in arms]
    found = scope["arms"] if "arms" in scope else scope["nodes"]
    assert sorted(found) == [5, 6, 7]
    if "sync.transmit" in code:  # canopen.md's: each arm started and ran one cycle
        assert [s["can"]["syncs"] for s in sims] == [1, 1, 1]
        started = [(s["can"]["nmt_commands"], s["can"]["rejected"]["nmt_other_node"]) for s in sims]
        assert started == [(1, 2)] * 3  # its own NMT start carried out, the others' ignored


def test_the_round_trip_measurement_gets_every_cycle():
    """`make cell`'s SYNC round trip (lsvd.tools.cell), a few of them, through lsvd-bus: every
    target and SYNC gets its cycle back (how long it takes is `make cell`'s figure, not a
    test's)."""
    from lsvd.tools import cell

    sync = ["--clock", "sync", "--duration", "0", "--scenario", "stream"]
    with BusServer(exe=BUS) as server:
        with Simulator([*server.join_args(), *sync], sim=SIM) as node:
            times = cell.round_trips(server.bus_config(), 20)
            node.stop()
        server.stop()
    figures = cell.spread(times)
    assert figures["n"] == figures["answered"] == 20
    assert 0 < figures["p50_ms"] <= figures["p99_ms"] <= figures["max_ms"]
