"""The firmware on an emulated Cortex-M4F (`make m4-test`): it runs, its trajectories are those of
the host's float build (lsvd.tools.m4 says why and where they may not be), the imported arms
compiled in from their robot files (build/arm/, lsvd.tools.arm) included, and its
stack stays within what GCC's static analysis allows. Runs where qemu-system-arm and
arm-none-eabi-gcc are installed (`make m4-test` installs them; the test suite installs nothing).
Instruction counts are reported, not asserted against a figure: they are a benchmark. The
report's Python part runs everywhere, on an output made up of the host's own trajectories."""

from __future__ import annotations

import dataclasses
import json
import shutil
import struct
import subprocess

import numpy as np
import pytest
from lsvd import kernel
from lsvd.tools import arm, docblock, results
from lsvd.tools import m4 as m4_report


@pytest.fixture(scope="module")
def report(root):
    missing = [t for t in ("qemu-system-arm", "arm-none-eabi-gcc") if shutil.which(t) is None]
    if missing:
        pytest.skip(f"{', '.join(missing)} not installed here; `make m4-test` installs them")
    proc = subprocess.run(["make", "-s", "m4-test"], cwd=root, capture_output=True, text=True)
    print(proc.stdout)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return json.loads((root / "build" / "m4" / "report.json").read_text())


@pytest.fixture(scope="module")
def arms(root):
    """The imported arms' robot files (`make arms`, as `make m4-test` makes them)."""
    proc = subprocess.run(["make", "-s", "arms"], cwd=root, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return arm.files(root)


def test_the_m4f_runs_every_scenario_as_the_host_does(report):
    assert report["finished"] and report["refused"] == []
    scenarios = [("irb2000", 1120), (m4_report.FORCE_LABEL, 1120), ("zebra0", 1400)]
    scenarios += [(arm.CLOSEST, 1120)]
    scenarios += [(name, 1120) for name in arm.FILES]
    assert set(report["trajectories"]) == {name for name, _ in scenarios}
    for name, calls in scenarios:
        t = report["trajectories"][name]
        assert t["calls"] == calls
        assert t["checked_difference_rad"] <= report["trajectory_bound_rad"]
    # the paper's scenario never reaches the elbow singularity: compared over the whole run
    assert report["trajectories"]["irb2000"]["first_elbow_singular_cycle"] is None
    assert report["unknown_scenarios"] == report["wrong_starts"] == []


def test_the_force_controlled_cycle_is_run_compared_and_reported(report):
    """The paper's scenario with the force settings on (main.c's run_force, m4.FORCE): the M4F's
    commands are the host's float build's with the same settings and readings, within the bound;
    the host's reference of that run never faulted and stayed in contact (so the cycle measured
    is the force-controlled one: the reading, its guard and the admittance); its instructions are
    reported beside the cycle without force, and its stack within the cycle's bound."""
    label = m4_report.FORCE_LABEL
    t = report["trajectories"][label]
    assert t["calls"] == 1120 and t["checked_difference_rad"] <= report["trajectory_bound_rad"]
    f = report["force"]
    assert f["label"] == label and f["settings"] == json.loads(
        json.dumps(dataclasses.asdict(m4_report.FORCE))
    )
    assert f["fault_calls"] == 0 and f["contact_calls"] == f["calls"] == 1120
    mine, plain = report["instructions"][label], report["instructions"]["irb2000"]
    assert mine["calls"] == plain["calls"] == 1120
    assert 0 < mine["median_instructions"] <= mine["worst_instructions"]
    # the same cycle plus the force reading, its guard and the hybrid law: more work at the median
    assert mine["median_instructions"] > plain["median_instructions"]
    assert 0 < report["stack_bytes"][f"next_path_point_{label}"] <= 768


def test_the_force_reference_runs_the_force_law():
    """The host's reference of the force scenario, against the one without force: the settings
    are accepted, the readings are in contact from the first call (|F| above contact_force), the
    hybrid law moves the tool along the world's z (the commands differ from the paper's), and
    every reading is exact in float (the M4F computes the same values in float)."""
    calls = 50
    plain = m4_report.host_trajectory("irb2000", calls)
    q, codes, contact = m4_report.host_run("irb2000", calls, force=m4_report.FORCE)
    assert (codes == 0).all() and contact.all()
    assert np.abs(q - plain).max() > 0
    for k in range(calls):
        r = m4_report.force_reading(k)
        assert (r.astype(np.float32).astype(float) == r).all()
    assert len({tuple(m4_report.force_reading(k)) for k in range(5)}) == 5  # never frozen


def test_each_imported_arm_is_compared_with_the_closest_preset(report, arms):
    """Every imported arm is reported beside the closest preset: its instructions per call and
    the preset's, their ratios, and what the host's float build says of its robot (mounted,
    the structured kinematics). The ratios are a benchmark: reported, not bounded here."""
    assert list(report["arms"]) == list(arm.FILES)
    for path in arms:
        a = report["arms"][arm.label(path)]
        mine, near = report["instructions"][arm.label(path)], report["instructions"][arm.CLOSEST]
        assert a["closest"] == arm.CLOSEST
        assert a["median_ratio"] == mine["median_instructions"] / near["median_instructions"]
        assert a["worst_ratio"] == mine["worst_instructions"] / near["worst_instructions"]
        within = all(
            abs(r - 1) <= report["arm_ratio_goal"] for r in (a["median_ratio"], a["worst_ratio"])
        )
        assert a["within_goal"] is within
        g = kernel.geometry(arm.reference_robot(path), "float32")
        assert a["mounted"] is bool(g["mounted"]) and a["structured"] is bool(g["structured"])


def test_the_counts_are_consistent_and_the_stack_bounded(report):
    ins = report["instructions"]
    assert report["instructions_per_tick"] > 0
    # the parts of a cycle are each smaller than the cycle; the structured kinematics cost less
    # than the generic ones, and their sines and cosines less than they do
    for part in ("pose_eval", "sincos_6", "factorise", "jacobian", "lsvd_inverse"):
        assert 0 < ins[part]["median_instructions"] < ins["irb2000"]["median_instructions"]
    assert ins["sincos_6"]["median_instructions"] < ins["pose_eval"]["median_instructions"]
    # the firmware's sine and cosine, six of them, against newlib's sinf and cosf, six of each
    assert ins["sincos_6"]["median_instructions"] < ins["sin_cos_6"]["median_instructions"]
    assert ins["pose_eval"]["median_instructions"] < ins["frames_eval"]["median_instructions"]
    assert ins["sin_cos_6"]["median_instructions"] < ins["frames_eval"]["median_instructions"]
    stack = report["stack_bytes"]
    assert 0 < stack["lsvd_inverse"] <= 128  # GCC's call graph: 72 bytes
    # the local inverse's cycle: the other methods' frames and J are in a frame of their own,
    # not in the cycle's (680 bytes measured; GCC's call graph bounds the Servo method's path)
    assert 0 < stack["next_path_point_irb2000"] <= 768


def _bits(q) -> str:
    return " ".join(f"{struct.unpack('<I', struct.pack('<f', float(x)))[0]:08x}" for x in q)


KR5_HOME = np.array([0.0, 30.0, 30.0, 0.0, 45.0, 0.0], np.float32) * np.float32(
    0.017453292519943295
)
"""The kr5's home pose (robot.c's preset table, degrees), in float as main.c converts it."""


def _output(arms, skip: str = "", start: dict | None = None) -> str:
    """What lsvd-m4.elf prints, made of the host's float build's own commands: the calibration,
    where each scenario starts, the commands, the SysTick counts and the stack marks (the
    scenario `skip` left out, and the starts of `start` printed instead of the true ones)."""
    lines = ["CAL 40000 200000"]
    paper = m4_report.PAPER_Q0
    scenarios = [
        ("irb2000", 1120, "irb2000", paper, None),
        (m4_report.FORCE_LABEL, 1120, "irb2000", paper, m4_report.FORCE),
        ("zebra0", 1400, "zebra0", paper, None),
        (arm.CLOSEST, 1120, arm.CLOSEST, tuple(float(x) for x in KR5_HOME), None),
    ]
    for path in arms:
        scenarios.append(
            (arm.label(path), 1120, arm.reference_robot(path), arm.values(path)[1]["home"], None)
        )
    for label, calls, robot, q0, force in scenarios:
        if label == skip:
            continue
        lines.append(f"START {label} " + _bits((start or {}).get(label, np.float32(q0))))
        for k, q in enumerate(m4_report.host_trajectory(robot, calls, q0, force)):
            lines.append(f"Q {label} {k} " + _bits(q))
        lines.append(f"T {label} 100 400 500")
    for name in results.M4_CALLS:
        if name not in dict.fromkeys(s[0] for s in scenarios):
            lines.append(f"T {name} 100 400 500")
    lines += [
        "STACK next_path_point_irb2000 672",
        f"STACK next_path_point_{m4_report.FORCE_LABEL} 680",
    ]
    lines += ["STACK lsvd_inverse 56", "DONE"]
    return "\n".join(lines) + "\n"


def _arm_arguments(arms) -> list[str]:
    return [a for path in arms for a in ("--arm", str(path))]


def test_the_report_records_its_revision_and_leaves_the_docs(root, tmp_path, arms):
    """lsvd.tools.m4 writes build/m4/report.json with the firmware revision, and touches
    nothing tracked unless asked (make m4-test DOCS=1)."""
    (tmp_path / "output.txt").write_text(_output(arms))
    tracked = [root / "docs" / "platforms.md", root / "README.md", root / "bench" / "m4.json"]
    before = [p.read_bytes() for p in tracked]
    assert m4_report.main([str(tmp_path), *_arm_arguments(arms)]) == 0
    report = json.loads((tmp_path / "report.json").read_text())
    assert len(report["revision"]["firmware"]) == 12
    for name in ("irb2000", m4_report.FORCE_LABEL, arm.CLOSEST, *arm.FILES):
        assert report["trajectories"][name]["largest_difference_rad"] == 0
    assert report["instructions"]["irb2000"]["median_instructions"] == 2000
    assert report["force"]["contact_calls"] == 1120 and report["force"]["fault_calls"] == 0
    assert report["arms"][arm.FILES[0]]["median_ratio"] == 1.0
    assert [p.read_bytes() for p in tracked] == before


def test_the_report_fails_without_an_arm_or_off_its_start(tmp_path, arms):
    """The check fails when a scenario is missing (an arm's robot file given, its run not in the
    output; the force scenario), when an arm or the force scenario starts elsewhere than its
    reference (the compiled-in data are not the file's), when a scenario is one it cannot check
    (no robot file for it), and when the force scenario's reference leaves contact."""
    name = arm.FILES[0]
    cases = {
        "missing": (_output(arms, skip=name), _arm_arguments(arms)),
        "started": (_output(arms, start={name: np.zeros(6)}), _arm_arguments(arms)),
        "unknown": (_output(arms), _arm_arguments(arms[1:])),
    }
    # the force scenario: missing, started elsewhere than the paper's start, out of contact
    label = m4_report.FORCE_LABEL
    for text, why in (
        (_output(arms, skip=label), f"no scenario {label}"),
        (_output(arms, start={label: np.zeros(6)}), f"{label} started away"),
    ):
        (tmp_path / "output.txt").write_text(text)
        assert m4_report.main([str(tmp_path), *_arm_arguments(arms)]) == 1, why
        report = json.loads((tmp_path / "report.json").read_text())
        assert any(f.startswith(why) for f in m4_report.failures(report, {})), why
    assert m4_report.failures(report, {arm.label(p): p for p in arms}) == [
        f"{label} started away from its reference's start"
    ]
    report["force"]["contact_calls"] -= 1  # a call out of contact: not the cycle it reports
    assert any(f.startswith(f"{label}: ") for f in m4_report.failures(report, {}))
    for case, (text, given) in cases.items():
        (tmp_path / "output.txt").write_text(text)
        assert m4_report.main([str(tmp_path), *given]) == 1, case
        report = json.loads((tmp_path / "report.json").read_text())
        failed = m4_report.failures(report, {arm.label(p): p for p in arms})
        assert any(name in f for f in failed), (case, failed)


def test_recording_a_report_writes_its_file_and_blocks(root, tmp_path):
    """make m4-test DOCS=1: the report becomes bench/m4.json, and the blocks of platforms.md and
    the README are rendered from it, with its revision (here in copies of the docs)."""
    (tmp_path / "docs").mkdir()
    shutil.copy(root / "docs" / "platforms.md", tmp_path / "docs" / "platforms.md")
    shutil.copy(root / "README.md", tmp_path / "README.md")
    report = {**results.load("m4"), "revision": {"firmware": "0123456789ab", "commit": None}}
    assert results.record("m4", report, root=tmp_path) == []
    assert json.loads((tmp_path / "bench" / "m4.json").read_text()) == report
    block = docblock.extract(tmp_path / "docs" / "platforms.md", "m4")
    assert block == results.m4_markdown(report) and "firmware 0123456789ab" in block
    for name in arm.FILES:  # each imported arm's row and its comparison with the preset
        assert f"`next_path_point`, `{name}`" in block and f"`{name}` (" in block
    # the force-controlled cycle beside the cycle without force, its counts read from the json
    mine, plain = (report["instructions"][k] for k in (m4_report.FORCE_LABEL, "irb2000"))
    sentence = next(line for line in block.splitlines() if line.startswith("With force control"))
    for v in (mine, plain):
        for k in ("median_instructions", "worst_instructions"):
            assert f"{v[k]:.0f}" in sentence
    for k in ("median_instructions", "worst_instructions"):
        assert f"{mine[k] - plain[k]:+.0f} (" in sentence
    assert (
        f"| {results.M4_CALLS[m4_report.FORCE_LABEL]} | {mine['median_instructions']:.0f} |"
        in block
    )
    readme = docblock.extract(tmp_path / "README.md", "readme-m4")
    assert readme == results.m4_readme(report) and "bit for bit" in readme
