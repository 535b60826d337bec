"""``make vcan-test``: the CAN link on a real Linux SocketCAN bus. This machine's kernel has no
AF_CAN, so a virtual machine provides one: QEMU (TCG, no KVM needed) boots Debian's stock kernel
(the linux-image package, fetched with `apt-get download` and unpacked, not installed) with a
busybox initramfs; the guest loads can, can-raw, can-dev and vcan, mounts this machine's file
system over 9p and runs tests/vcan/inside.py chrooted in it. Then this script judges what
happened, beside reference runs over socketcand on this machine, and writes
build/vm/report.json. Exits 1 when a check fails, 2 when the machine cannot be prepared.

Checked once each, with no second try: behaviour only, every step SYNC-driven, so that the
verdict depends neither on the emulator's speed nor on the load of the machine running it (but
for the host's liveness watchdogs, in wall time and generous: inside.py's make_run). Timing
inside an emulated machine means nothing; the realtime main job is tested on this machine, by
`make run` and tests/. The checks:
  - the main job over SocketCAN in --clock sync: 0 lost cycles, and joint commands bit-identical
    to the same SYNC-driven run over socketcand;
  - candump -L logged the run, and every frame of the log decodes with the project's DBC, but
    the host's reading of the settings by SDO (0x601 and 0x581, CANopen's own service, which the
    DBC does not describe: 8 bytes each);
  - cansend's remote, extended, wrong-length, error and CAN FD frames are each counted and
    refused as the hardening table says;
  - nodes 1 and 2 on one bus, each driven by its own host in turn: no cross-talk;
  - the cell, three arms (nodes 5, 6, 7, three robots) on vcan0 driven by one host, one SYNC for
    all: canopen's scanner finds them, exit 0, 0 lost cycles, each node's joint commands
    bit-identical to the same arm alone over socketcand on this machine;
  - the README's `make run`, as `make run SOCKETCAN=vcan0 SYNC=1`: exit 0, 0 lost cycles, and
    its joint commands bit-identical to the same SYNC-driven `lsvd-run --sync` over socketcand.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
VM = ROOT / "build" / "vm"
MODULES = (
    "drivers/virtio/virtio_ring.ko",
    "drivers/virtio/virtio.ko",
    "drivers/virtio/virtio_pci_legacy_dev.ko",
    "drivers/virtio/virtio_pci_modern_dev.ko",
    "drivers/virtio/virtio_pci.ko",
    "fs/netfs/netfs.ko",
    "fs/fscache/fscache.ko",
    "net/9p/9pnet.ko",
    "net/9p/9pnet_virtio.ko",
    "fs/9p/9p.ko",
    "net/can/can.ko",
    "net/can/can-raw.ko",
    "drivers/net/can/dev/can-dev.ko",
    "drivers/net/can/vcan.ko",
)


class Unprepared(Exception):
    """The machine cannot be prepared here (a package is missing)."""


def kernel() -> tuple[Path, Path]:
    """Debian's stock kernel, unpacked under build/vm/kernel (downloaded once)."""
    deps = subprocess.run(
        ["apt-cache", "depends", "linux-image-amd64"], capture_output=True, text=True
    ).stdout
    names = [w for w in deps.split() if w.startswith("linux-image-") and w != "linux-image-amd64"]
    if not names:
        raise Unprepared("apt-cache knows no linux-image-amd64 kernel package")
    unpacked = VM / "kernel" / names[0]
    if not unpacked.exists():
        VM.mkdir(parents=True, exist_ok=True)
        for old in VM.glob("linux-image-*.deb"):
            old.unlink()
        r = subprocess.run(
            ["apt-get", "download", names[0]], cwd=VM, capture_output=True, text=True
        )
        debs = list(VM.glob(f"{names[0]}_*.deb"))
        if r.returncode != 0 or not debs:
            raise Unprepared(f"apt-get download {names[0]} failed: {r.stderr.strip()[-300:]}")
        tmp = unpacked.parent / (unpacked.name + ".tmp")
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.parent.mkdir(parents=True, exist_ok=True)
        subprocess.run(["dpkg-deb", "-x", str(debs[0]), str(tmp)], check=True)
        tmp.rename(unpacked)
        debs[0].unlink()
    vmlinuz = next((unpacked / "boot").glob("vmlinuz-*"))
    modules = next((unpacked / "lib" / "modules").iterdir()) / "kernel"
    return vmlinuz, modules


def initramfs(modules: Path) -> Path:
    """busybox, the modules and tests/vcan/init, as a newc cpio (busybox's own cpio)."""
    busybox = "/bin/busybox"
    if subprocess.run(["dpkg", "-s", "busybox-static"], capture_output=True).returncode != 0:
        raise Unprepared("busybox-static is not installed (a static busybox runs without a libc)")
    tree = VM / "initramfs"
    shutil.rmtree(tree, ignore_errors=True)
    for d in ("bin", "modules", "proc", "sys", "dev", "host"):
        (tree / d).mkdir(parents=True)
    shutil.copy(busybox, tree / "bin" / "busybox")
    shutil.copy(ROOT / "tests" / "vcan" / "init", tree / "init")
    (tree / "init").chmod(0o755)
    for m in MODULES:
        shutil.copy(modules / m, tree / "modules" / Path(m).name)
    image = VM / "initramfs.gz"
    files = subprocess.run(
        ["find", "."], cwd=tree, capture_output=True, text=True, check=True
    ).stdout
    cpio = subprocess.run(
        [busybox, "cpio", "-o", "-H", "newc"],
        cwd=tree,
        input=files.encode(),
        capture_output=True,
        check=True,
    ).stdout
    subprocess.run(["gzip", "-1"], input=cpio, stdout=image.open("wb"), check=True)
    return image


def boot(vmlinuz: Path, image: Path) -> str:
    """Boots the machine to run tests/vcan/inside.py; returns its console output."""
    script = VM / "inside.sh"
    script.write_text(f"{ROOT}/.venv/bin/python {ROOT}/tests/vcan/inside.py\n")
    (VM / "inside.json").unlink(missing_ok=True)
    cmd = [
        "qemu-system-x86_64",
        "-accel",
        "tcg,thread=multi",
        "-cpu",
        "max",
        "-smp",
        "2",
        "-m",
        "2048",
        "-nographic",
        "-no-reboot",
        "-kernel",
        str(vmlinuz),
        "-initrd",
        str(image),
        "-append",
        f"console=ttyS0 quiet panic=-1 lsvd_root={ROOT} lsvd_cmd={script}",
        "-virtfs",
        "local,path=/,mount_tag=hostroot,security_model=none,multidevs=remap",
    ]
    print("vcan-test: booting the test machine (QEMU, TCG)", flush=True)
    t0 = time.monotonic()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=2400)
    console = r.stdout + r.stderr
    (VM / "console.txt").write_text(console)
    print(f"vcan-test: the machine ran for {time.monotonic() - t0:.0f} s", flush=True)
    return console


def socketcand_reference() -> list[list[str]]:
    """The same SYNC-driven run as the main job, over socketcand on this machine."""
    sys.path.insert(0, str(ROOT / "tests"))
    from cansim import HOST_CLI, SimProcess, host_args

    with SimProcess("--clock", "sync", "--duration", "0") as sim:
        r = subprocess.run(
            [
                *HOST_CLI,
                *host_args(sim.port),
                "--sync",
                "--duration",
                "2",
                "--quiet",
                "--log",
                str(VM / "sync-socketcand.csv"),
            ],
            capture_output=True,
            text=True,
            timeout=300,
            cwd=ROOT,
        )
        sim.stop()
    if r.returncode != 0:
        raise AssertionError(f"the socketcand reference run failed: {r.stdout}{r.stderr}")
    return _commands(VM / "sync-socketcand.csv")


def cell_reference() -> dict[int, list[list[str]]]:
    """Each arm of the cell alone on its own bus, over socketcand on this machine, with the
    options inside.py's cell gives its host: node id -> its joint commands."""
    sys.path.insert(0, str(ROOT / "tests"))
    from cansim import CELL, HOST_CLI, SimProcess, cell_args, host_args

    found = {}
    for n, robot, path in CELL:
        out = VM / f"cell-alone{n}.csv"
        sync = ("--scenario", "stream", "--clock", "sync", "--duration", "0")
        heartbeat = ("--heartbeat-ms", "1000")  # as inside.py's (it changes no command)
        with SimProcess("--node-id", str(n), "--robot", robot, *sync, *heartbeat) as sim:
            r = subprocess.run(
                [
                    *HOST_CLI,
                    *host_args(sim.port),
                    *cell_args([(n, robot, path)]),
                    *("--sync", "--duration", "1", "--quiet", *heartbeat, "--log", str(out)),
                ],
                capture_output=True,
                text=True,
                timeout=300,
                cwd=ROOT,
            )
            sim.stop()
        if r.returncode != 0:
            raise AssertionError(f"the socketcand reference of node {n} failed: {r.stdout}")
        found[n] = _commands(out)
    return found


def judge_cell(cell: dict) -> dict[str, object]:
    """The checks of inside.py's cell (its CSVs beside inside.json)."""
    checks: dict[str, object] = {}
    if "error" in cell:  # inside.py's step raised: no_errors_inside names it
        return {"cell_ran": cell["error"]}
    host = cell["host"]
    checks["cell_scanner_finds_5_6_7"] = cell["scanner"] == [5, 6, 7] or cell["scanner"]
    checks["cell_host_exit_0"] = (
        host["exit"] == 0 and "3 nodes on one bus, exit 0" in host["stdout"]
    ) or host
    checks["cell_0_lost"] = host["stdout"].count("(0 lost, 0 incomplete") == 3 or host
    targets = [s.get("can", {}).get("targets") for s in cell["sims"]]
    checks["cell_each_took_its_own_targets"] = targets == [140] * 3 or targets
    reference = cell_reference()
    differ = [
        n
        for n in (5, 6, 7)
        if _same_commands(VM / f"cell-node{n}.csv", lambda n=n: reference[n]) is not True
    ]
    checks["cell_each_node_bit_identical_to_the_arm_alone"] = not differ or differ
    return checks


def make_run_reference() -> list[list[str]]:
    """`make run SYNC=1` over socketcand on this machine: lsvd-run --sync, as the Makefile runs
    it, its output under build/vm/run-reference."""
    out = VM / "run-reference"
    r = subprocess.run(
        [
            str(ROOT / ".venv" / "bin" / "lsvd-run"),
            "--sim",
            str(ROOT / "build" / "lsvd-sim"),
            "--out",
            str(out),
            "--sync",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
    )
    if r.returncode != 0:
        raise AssertionError(f"the socketcand reference of make run failed: {r.stdout}{r.stderr}")
    return _commands(out / "run.csv")


def _same_commands(path: Path, reference) -> object:
    """True when the host CSV at `path` holds exactly the commands `reference()` returns; else
    what differs (the check's value in report.json)."""
    if not path.exists():
        return f"{path.name} was not written"
    got, want = _commands(path), reference()
    if got == want:
        return True
    if len(got) != len(want):
        return f"{len(got)} commands, the reference {len(want)}"
    first = next(k for k, (a, b) in enumerate(zip(got, want, strict=True)) if a != b)
    return f"first difference at row {first + 1}: {got[first]} against {want[first]}"


def _commands(path: Path) -> list[list[str]]:
    """The joint commands of a host CSV, as written (exact decimal text of each float)."""
    import csv

    with open(path, newline="") as f:
        return [[row[f"q{j}"] for j in range(1, 7)] for row in csv.DictReader(f)]


def judge(inside: dict) -> dict:
    import can
    import cantools

    checks: dict[str, object] = {}
    errors = {k: v["error"] for k, v in inside.items() if isinstance(v, dict) and "error" in v}
    checks["no_errors_inside"] = errors or True
    job = inside["main_job"]
    checks["main_job_host_exit_0"] = job["host"]["exit"] == 0 or job["host"]
    checks["main_job_0_lost"] = "(0 lost, 0 incomplete" in job["host"]["stdout"] or job["host"]
    checks["main_job_bit_identical_to_socketcand"] = (
        _commands(VM / "sync-host.csv") == socketcand_reference()
    )
    db = cantools.database.load_file(str(ROOT / "firmware" / "lsvd.dbc"))
    frames = list(can.LogReader(str(VM / "candump.log")))
    undecoded = []
    sdo = 0
    for m in frames:
        if m.arbitration_id in (0x601, 0x581):  # SDO: the host reads the node's settings
            sdo += 1
            if len(m.data) != 8:
                undecoded.append(f"{m.arbitration_id:03X}#{m.data.hex()}: SDO not 8 bytes")
            continue
        try:
            db.decode_message(m.arbitration_id, m.data)
        except Exception as exc:  # every frame must decode: list those that do not
            undecoded.append(f"{m.arbitration_id:03X}#{m.data.hex()}: {exc}")
    checks["candump_every_frame_decodes"] = (len(frames) > 280 * 4 and not undecoded) or undecoded
    # before NMT start and after the run: 21 requests and answers each time, at least
    checks["candump_settings_read_by_sdo"] = sdo >= 4 * 21 or sdo
    bad = inside["bad_frames"]
    rejected = bad["sim"].get("can", {}).get("rejected", {})
    sent = bad["sent"]
    checks["cansend_all_sent"] = all(v["exit"] == 0 for v in sent.values()) or sent
    # remote, extended, error and CAN FD frames: not classic; the short Target1: wrong length
    checks["bad_frames_not_classic"] = rejected.get("not_classic", 0) >= 5 or rejected
    checks["bad_frames_wrong_length"] = rejected.get("wrong_length", 0) >= 1 or rejected
    two = inside["two_nodes"]
    checks["two_nodes_hosts_exit_0"] = [h["exit"] for h in two["hosts"]] == [0, 0] or two["hosts"]
    streamed = [140, 140]
    targets = [s.get("can", {}).get("targets") for s in two["sims"]]
    checks["two_nodes_each_took_its_own_targets"] = targets == streamed or targets
    conflicts = [
        s.get("can", {}).get("rejected", {}).get("identifier_conflict", 0) for s in two["sims"]
    ]
    checks["two_nodes_no_identifier_conflict"] = conflicts == [0, 0] or conflicts
    checks["two_nodes_hosts_saw_no_conflict"] = all(
        "0 conflicting" in h["stdout"] for h in two["hosts"]
    ) or [h["stdout"] for h in two["hosts"]]
    checks.update(judge_cell(inside["cell"]))
    run = inside["make_run"]
    checks["make_run_sync_exit_0"] = run.get("exit") == 0 or run
    checks["make_run_sync_0_lost"] = "(0 lost, 0 incomplete" in run.get("stdout", "") or run
    checks["make_run_sync_bit_identical_to_socketcand"] = _same_commands(
        VM / "make-run.csv", make_run_reference
    )
    return checks


def main() -> int:
    import can

    missing = [
        t
        for t in ("qemu-system-x86_64", "candump", "cansend", "busybox", "dpkg-deb")
        if shutil.which(t) is None
    ]
    try:
        if missing:
            raise Unprepared(f"not installed: {', '.join(missing)} (make vcan-test installs them)")
        vmlinuz, modules = kernel()
        image = initramfs(modules)
    except Unprepared as exc:
        print(f"vcan-test: cannot prepare the test machine: {exc}", file=sys.stderr)
        return 2
    console = boot(vmlinuz, image)
    result = VM / "inside.json"
    if not result.exists():
        print(console[-3000:])
        print("vcan-test: FAILED: the test machine wrote no result", file=sys.stderr)
        return 1
    inside = json.loads(result.read_text())
    checks = judge(inside)
    report = {
        "checks": checks,
        "seconds": {k: v for k, v in inside.items() if k.endswith("_seconds")},
        "kernel": vmlinuz.name,
        "links": inside.get("setup", {}).get("links", ""),
        "bad_frames_rejected": inside["bad_frames"]["sim"].get("can", {}).get("rejected", {}),
        "two_nodes_targets": [s.get("can", {}).get("targets") for s in inside["two_nodes"]["sims"]],
    }
    report["candump_frames"] = len(list(can.LogReader(str(VM / "candump.log"))))
    (VM / "report.json").write_text(json.dumps(report, indent=1))
    failed = {k: v for k, v in checks.items() if v is not True}
    for name, value in checks.items():
        mark = "ok" if name not in failed else "FAILED"
        print(f"vcan-test: {mark:6s} {name}" + ("" if mark == "ok" else f": {value}"))
    print(f"vcan-test: wrote {VM / 'report.json'}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
