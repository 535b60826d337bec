"""`make vcan-test`'s judge (tests/vcan/run.py) and its README main job inside the machine
(tests/vcan/inside.py), without the machine: a synthetic inside.json and the files beside it,
the socketcand reference runs replaced by the reference commands they would return."""

from __future__ import annotations

import copy
import csv
import subprocess
import types
from importlib.machinery import SourceFileLoader
from pathlib import Path

import numpy as np
import pytest
from lsvd import protocol

ROOT = Path(__file__).resolve().parents[1]
COLUMNS = ["t", "cycle", "counter", *(f"q{j}" for j in range(1, 7)), "pos_err"]


def _load(name: str):
    loader = SourceFileLoader(f"vcan_{name[:-3]}", str(ROOT / "tests" / "vcan" / name))
    module = types.ModuleType(loader.name)
    module.__file__ = loader.path
    loader.exec_module(module)
    return module


def _host_csv(path: Path, rows: int, bump: int | None = None) -> list[list[str]]:
    """A host CSV of `rows` cycles (q as the host writes them); row `bump` one ulp off."""
    rng = np.random.default_rng(rows)
    q = rng.normal(size=(rows, 6)).astype(np.float32).astype(np.float64)
    if bump is not None:
        q[bump, 2] = np.nextafter(np.float32(q[bump, 2]), np.float32(9)).astype(np.float64)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for k in range(rows):
            w.writerow([k / 140, k + 1, (k + 1) % 256, *(float(x) for x in q[k]), 0.001])
    with open(path, newline="") as f:
        return [[r[f"q{j}"] for j in range(1, 7)] for r in csv.DictReader(f)]


def _candump(path: Path, targets: int, sdo: int) -> None:
    """candump -L lines: `targets` targets (four frames each, the DBC's) and `sdo` SDO frames."""
    db = protocol.database()
    lines = []
    t = 1.7e9
    for k in range(targets):
        for name, signals in protocol.target_messages(k, [0.1, 0.2, 0.3], np.eye(3), np.zeros(6)):
            m = db.get_message_by_name(name)
            lines.append(f"({t:.6f}) vcan0 {m.frame_id:03X}#{m.encode(signals).hex().upper()}")
            t += 1e-4
    for k in range(sdo):
        lines.append(f"({t:.6f}) vcan0 {0x601 if k % 2 == 0 else 0x581:03X}#4000210100000000")
        t += 1e-4
    path.write_text("\n".join(lines) + "\n")


GOOD = {
    "setup": {"links": "vcan0 vcan1"},
    "main_job": {
        "host": {"exit": 0, "stdout": "280 cycles received (0 lost, 0 incomplete, 12 late)"},
        "sim": {"_exit": 0},
    },
    "bad_frames": {
        "sent": {n: {"exit": 0, "stderr": ""} for n in ("remote", "extended", "fd")},
        "sim": {"can": {"rejected": {"not_classic": 5, "wrong_length": 1}}},
    },
    "two_nodes": {
        "hosts": [{"exit": 0, "stdout": "(56 SDO, 0 not for us, 0 conflicting)"}] * 2,
        "sims": [{"can": {"targets": 140, "rejected": {}}}] * 2,
    },
    "cell": {
        "scanner": [5, 6, 7],
        "host": {
            "exit": 0,
            "stdout": "lsvd-host: node 5 (irb2000, paper): 140 of 140 targets streamed, 141 "
            "cycles received (0 lost, 0 incomplete, 0 late)\n"
            * 3
            + "lsvd-host: 3 nodes on one bus, exit 0 (node 5 0, node 6 0, node 7 0)\n",
        },
        "sims": [{"can": {"targets": 140}}] * 3,
    },
    "make_run": {
        "exit": 0,
        "stdout": "lsvd-host: 1120 of 1120 targets streamed, 1121 cycles received "
        "(0 lost, 0 incomplete, 40 late)\n  exit 0: the robot followed the stream\n",
        "stderr": "",
    },
}


@pytest.fixture
def judge(tmp_path, monkeypatch):
    """run.judge on the files of tmp_path; returns (judge, the reference commands of the main
    job and of make run)."""
    run = _load("run.py")
    monkeypatch.setattr(run, "VM", tmp_path)
    main_ref = _host_csv(tmp_path / "sync-host.csv", 280)
    make_ref = _host_csv(tmp_path / "make-run.csv", 1120)
    _candump(tmp_path / "candump.log", 300, 2 * 2 * 21)
    monkeypatch.setattr(run, "socketcand_reference", lambda: main_ref)
    monkeypatch.setattr(run, "make_run_reference", lambda: make_ref)
    cell_ref = {n: _host_csv(tmp_path / f"cell-node{n}.csv", 140 + n) for n in (5, 6, 7)}
    monkeypatch.setattr(run, "cell_reference", lambda: cell_ref)
    return run.judge, tmp_path


def test_a_good_run_passes_every_check(judge):
    fn, _ = judge
    checks = fn(copy.deepcopy(GOOD))
    assert {k for k, v in checks.items() if v is not True} == set(), checks
    assert {"make_run_sync_exit_0", "make_run_sync_0_lost"} <= set(checks)
    assert checks["make_run_sync_bit_identical_to_socketcand"] is True


@pytest.mark.parametrize(
    "change, failing",
    [
        ({"exit": 6}, "make_run_sync_exit_0"),
        ({"stdout": "1120 cycles received (2 lost, 0 incomplete, 0 late)"}, "make_run_sync_0_lost"),
        ({"error": "Traceback ...: TimeoutExpired"}, "make_run_sync_exit_0"),
    ],
)
def test_a_failed_make_run_fails_its_check_at_once(judge, change, failing):
    """One run, one verdict: a make run that failed fails the test (no second try; inside.json
    holds no attempts), whatever the other checks say."""
    fn, _ = judge
    inside = copy.deepcopy(GOOD)
    inside["make_run"] = (
        change if "error" in change else {**inside["make_run"], **change, "stderr": ""}
    )
    checks = fn(inside)
    assert checks[failing] is not True
    others = {k for k, v in checks.items() if v is not True} - {failing, "no_errors_inside"}
    assert others <= {"make_run_sync_0_lost"}, checks


def test_commands_other_than_the_reference_fail(judge):
    fn, vm = judge
    _host_csv(vm / "make-run.csv", 1120, bump=700)  # one float ulp of q3 in cycle 701
    verdict = fn(copy.deepcopy(GOOD))["make_run_sync_bit_identical_to_socketcand"]
    assert str(verdict).startswith("first difference at row 701"), verdict
    (vm / "make-run.csv").write_text(",".join(COLUMNS) + "\n")
    assert fn(copy.deepcopy(GOOD))["make_run_sync_bit_identical_to_socketcand"] == (
        "0 commands, the reference 1120"
    )
    (vm / "make-run.csv").unlink()
    assert fn(copy.deepcopy(GOOD))["make_run_sync_bit_identical_to_socketcand"] == (
        "make-run.csv was not written"
    )


def test_make_run_inside_runs_once_sync_driven(tmp_path, monkeypatch):
    """inside.py's make_run: `make run SOCKETCAN=vcan0 SYNC=1` once, failed or not, and a stale
    out/run.csv is not taken for its result."""
    inside = _load("inside.py")
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "run.csv").write_text("stale\n")
    (tmp_path / "vm").mkdir()
    monkeypatch.setattr(inside, "ROOT", tmp_path)
    monkeypatch.setattr(inside, "OUT", tmp_path / "vm")
    calls = []

    def fake_run(cmd, **kw):
        calls.append(cmd)
        return subprocess.CompletedProcess(cmd, 6, "exit 6: the robot did not follow", "")

    monkeypatch.setattr(inside.subprocess, "run", fake_run)
    result = inside.make_run()
    assert calls == [["make", "run", "SOCKETCAN=vcan0", "SYNC=1", "HEARTBEAT_MS=1000"]]
    assert result["exit"] == 6 and "attempts" not in result
    assert not (tmp_path / "vm" / "make-run.csv").exists()


def test_a_cell_node_other_than_its_arm_alone_fails(judge):
    """One node of the cell one float ulp off the same arm alone: the cell's check names it;
    a scanner that missed a node fails its own."""
    fn, vm = judge
    _host_csv(vm / "cell-node6.csv", 146, bump=100)
    inside = copy.deepcopy(GOOD)
    inside["cell"]["scanner"] = [5, 7]
    checks = fn(inside)
    assert checks["cell_each_node_bit_identical_to_the_arm_alone"] == [6]
    assert checks["cell_scanner_finds_5_6_7"] == [5, 7]
    assert {k for k, v in checks.items() if v is not True} == {
        "cell_each_node_bit_identical_to_the_arm_alone",
        "cell_scanner_finds_5_6_7",
    }
