"""lsvd-sim --robot-file: a robot file written here by hand (json.dump) with a preset's geometry,
as the firmware holds it, runs the preset's closed loop to the last digit; bad files are refused
in one line on stderr with exit status 2 and nothing written."""

from __future__ import annotations

import copy
import csv
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from lsvd import kernel
from lsvd.controller import PAPER_Q0_DEG
from simrun import SIM, SimRun, log_rows, sim

IDENTITY = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
TIMING = {"exec_ns", "exec_cycles"}  # the log's wall-clock columns
# the summary's keys that measure the host, not the run
HOST_KEYS = {"robot", "counter", "counter_hz", "preempted_calls"}  # preempted: the OS's doing
HOST_PREFIXES = ("exec_", "period_")


def robot_doc(preset: str, name: str = "my-arm") -> dict[str, Any]:
    """A robot file of the preset as the simulator's float firmware holds it: its axes, points,
    TCP (as the flange, with an identity tool) and limits, each float32 value written exactly;
    with keys this reader does not know, which it ignores."""
    g = kernel.geometry(preset, "float32")
    lim = kernel.limits(preset, "float32")
    joints = [
        {
            "name": f"joint_a{i + 1}",
            "type": "prismatic" if g["prismatic"] >> i & 1 else "revolute",
            "axis": g["axis"][i].tolist(),
            "point": g["point"][i].tolist(),
            "lower": float(lim["q_min"][i]),
            "upper": float(lim["q_max"][i]),
            "velocity": float(lim["qdot_max"][i]),
            "acceleration": None,  # the firmware's default, as the preset's
            "urdf_joint": {"effort": 100.0, "damping": [1, 2]},  # unknown: ignored
        }
        for i in range(6)
    ]
    return {
        "format": "lsvd-robot",
        "version": 1,
        "name": name,
        "structure": g["structure"],
        "joints": joints,
        "flange": {
            "rotation": g["tool_rotation"].tolist(),
            "position": g["tool_position"].tolist(),
        },
        "tool": {"rotation": IDENTITY, "position": [0.0, 0.0, 0.0]},
        "mount": {"rotation": IDENTITY, "position": [0.0, 0.0, 0.0]},
        "source": {"urdf": "arm.urdf", "links": ["base_link", "tool0"], "sha": None},
        "fit": {"residual": 0.0, "ok": True},
    }


def write(path: Path, doc: dict[str, Any] | str) -> Path:
    with open(path, "w") as f:
        if isinstance(doc, str):
            f.write(doc)
        else:
            json.dump(doc, f, indent=1)
    return path


def log_text(path: Path) -> list[list[str]]:
    """The log's rows as written, without the timing columns."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    keep = [k for k, name in enumerate(rows[0]) if name not in TIMING]
    return [[row[k] for k in keep] for row in rows]


def run_summary(r: SimRun) -> dict[str, Any]:
    return {
        k: v for k, v in r.summary.items() if k not in HOST_KEYS and not k.startswith(HOST_PREFIXES)
    }


def same_runs(tmp_path: Path, preset_args: list[str], file_args: list[str]) -> SimRun:
    """Runs the preset and the file on the simulated clock; asserts the same log digit for digit
    and the same summary but for the host's timings. Returns the file's run."""
    a, b = tmp_path / "preset.csv", tmp_path / "file.csv"
    ra = sim(*preset_args, "--clock", "fast", "--log", str(a), "--quiet")
    rb = sim(*file_args, "--clock", "fast", "--log", str(b), "--quiet")
    assert ra.code == 0, ra.stderr
    assert rb.code == 0, rb.stderr
    assert log_text(b) == log_text(a)
    assert len(log_text(a)) > 1000  # 8 s at 140 Hz, and the header
    assert run_summary(rb) == run_summary(ra)
    return rb


def test_the_irb2000_file_runs_the_presets_closed_loop_to_the_last_digit(tmp_path):
    doc = robot_doc("irb2000", "irb2000-by-hand")
    doc["home"] = [math.radians(d) for d in PAPER_Q0_DEG]  # the preset's home, in rad
    path = write(tmp_path / "arm.json", doc)
    r = same_runs(tmp_path, ["--robot", "irb2000"], ["--robot-file", str(path)])
    assert r.summary["robot"] == "irb2000-by-hand"
    # the paper's scenario did go through its singular regions and moved the arm
    assert r.summary["regions_seen"] and r.summary["pos_err_max"] > 0.0


def _turned(doc: dict[str, Any], R: list[list[float]]) -> dict[str, Any]:
    """The file's robot with its base frame turned by R^T: axes, points and flange re-expressed,
    and the mount R that puts the arm back where it was."""
    M = np.array(R)
    out = copy.deepcopy(doc)
    for j in out["joints"]:
        j["axis"] = (M.T @ np.array(j["axis"])).tolist()
        j["point"] = (M.T @ np.array(j["point"])).tolist()
    out["flange"]["rotation"] = (M.T @ np.array(doc["flange"]["rotation"])).tolist()
    out["flange"]["position"] = (M.T @ np.array(doc["flange"]["position"])).tolist()
    out["mount"] = {"rotation": R, "position": [0.0, 0.0, 0.0]}
    return out


def test_joint_1_along_minus_z_with_the_mount_that_turns_it_back_is_the_preset(tmp_path):
    # Rx(pi) turns exactly: the firmware's frame 0 is the preset's, its mount the identity
    doc = _turned(robot_doc("irb2000"), CEILING)
    assert doc["joints"][0]["axis"] == [0.0, -0.0, -1.0]
    doc["home"] = [math.radians(d) for d in PAPER_Q0_DEG]
    path = write(tmp_path / "arm.json", doc)
    same_runs(tmp_path, ["--robot", "irb2000"], ["--robot-file", str(path)])


def test_a_ceiling_mounted_arm_runs_the_upright_arms_motion_in_the_world_frame(tmp_path):
    doc = robot_doc("irb2000")
    doc["mount"] = {"rotation": CEILING, "position": [0.3, -0.2, 2.5]}
    path = write(tmp_path / "ceiling.json", doc)
    v = np.array([0.05, -0.08, 0.04])
    line = [
        "--scenario",
        "line",
        "--path-from-rest",
        "--q0-deg",
        "10,100,-70,20,40,0",
        "--clock",
        "fast",
        "--quiet",
    ]
    a, b = tmp_path / "upright.csv", tmp_path / "ceiling.csv"
    ra = sim("--robot", "irb2000", *line, "--path-velocity", ",".join(map(str, v)), "--log", str(a))
    world_v = np.array(CEILING) @ v  # the same motion of the arm, seen from the world
    rb = sim(
        "--robot-file",
        str(path),
        *line,
        "--path-velocity",
        ",".join(map(str, world_v)),
        "--log",
        str(b),
    )
    assert ra.code == 0 and rb.code == 0, ra.stderr + rb.stderr
    rows_a, rows_b = log_rows(a), log_rows(b)
    assert len(rows_a) == len(rows_b) > 1000
    q = [f"q{i}" for i in range(1, 7)]
    worst = max(abs(x[k] - y[k]) for x, y in zip(rows_a, rows_b, strict=True) for k in q)
    assert worst < 1e-4  # float rounding of the conversions, rad
    assert max(abs(x["q1"] - rows_a[0]["q1"]) for x in rows_a) > 0.05  # the arm did move


def test_a_scara_file_with_its_prismatic_joint_runs_the_presets_closed_loop(tmp_path):
    doc = robot_doc("scara")
    assert [j["type"] for j in doc["joints"]].count("prismatic") == 1
    path = write(tmp_path / "scara.json", doc)
    q0 = ["--q0-deg", "10,50,-0.05,20,30,-10"]
    r = same_runs(tmp_path, ["--robot", "scara", *q0], ["--robot-file", str(path), *q0])
    assert r.summary["robot"] == "my-arm"


def test_the_tcp_is_the_flange_times_the_tool(tmp_path):
    """The preset's TCP split into a flange and a tool (turned 30 degrees about z and offset):
    the file's robot is the preset's, but for the rounding of the product to float."""
    doc = robot_doc("irb2000")
    tcp_r = np.array(doc["flange"]["rotation"])
    tcp_p = np.array(doc["flange"]["position"])
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    tool_r = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    tool_p = np.array([0.01, -0.02, 0.05])
    flange_r = tcp_r @ tool_r.T
    doc["flange"] = {
        "rotation": flange_r.tolist(),
        "position": (tcp_p - flange_r @ tool_p).tolist(),
    }
    doc["tool"] = {"rotation": tool_r.tolist(), "position": tool_p.tolist()}
    doc["home"] = [math.radians(d) for d in PAPER_Q0_DEG]
    a, b = tmp_path / "preset.csv", tmp_path / "file.csv"
    ra = sim("--robot", "irb2000", "--log", str(a), "--quiet")
    rb = sim("--robot-file", str(write(tmp_path / "arm.json", doc)), "--log", str(b), "--quiet")
    assert ra.code == rb.code == 0, rb.stderr
    cols = [f"q{j}" for j in range(1, 7)] + ["x", "y", "z"]
    with open(a) as fa, open(b) as fb:
        ta = np.array([[float(r[k]) for k in cols] for r in csv.DictReader(fa)])
        tb = np.array([[float(r[k]) for k in cols] for r in csv.DictReader(fb)])
    np.testing.assert_allclose(tb, ta, rtol=0, atol=1e-4)


def test_given_acceleration_and_jerk_limits_are_the_robots(tmp_path):
    """The defaults written out (velocity / 0.1 s, then / 0.01 s, in float) give the same run;
    the limits are the firmware's for --joint-accel-max, which may not exceed them."""
    lim = kernel.limits("irb2000", "float32")
    doc = robot_doc("irb2000")
    doc["home"] = [math.radians(d) for d in PAPER_Q0_DEG]
    for i, joint in enumerate(doc["joints"]):
        joint["acceleration"] = float(lim["qddot_max"][i])
        joint["jerk"] = float(lim["qdddot_max"][i])
    path = write(tmp_path / "arm.json", doc)
    same_runs(tmp_path, ["--robot", "irb2000"], ["--robot-file", str(path)])
    doc["joints"][0]["acceleration"] = 5.0
    path = write(tmp_path / "slow.json", doc)
    r = sim("--robot-file", str(path), "--joint-accel-max", "6", "--quiet")
    assert r.code == 2 and "--joint-accel-max (joint 1) 6" in r.stderr


# The KUKA KR 5 arc as `lsvd-robot import` writes it from rtb-data's kr5_arc.xacro: per joint the
# axis and a point on it (base frame, q = 0, m), the limits (rad) and the speed limit (rad/s; joint
# 6 turns at 721 deg/s), and no acceleration or jerk limits; the flange is the TCP.
KR5_ARC_AXES = ((0, 0, 1), (0, -1, 0), (0, -1, 0), (-1, 0, 0), (0, -1, 0), (-1, 0, 0))
KR5_ARC_POINTS = ((0, 0, -0.4), (0.18, 0, -0.4), (0.78, 0, -0.4), *((1.4, 0, -0.52),) * 3)
KR5_ARC_LOWER = (
    -2.705260340591211,
    -3.141592653589793,
    -0.2617993877991494,
    -6.1086523819801535,
    -2.2689280275926285,
    -6.1086523819801535,
)
KR5_ARC_UPPER = (
    2.705260340591211,
    1.1344640137963142,
    2.7576202181510405,
    6.1086523819801535,
    2.2689280275926285,
    6.1086523819801535,
)
KR5_ARC_SPEED = (
    2.6878070480712677,
    2.6878070480712677,
    3.9793506945470716,
    5.98647933434055,
    6.702064327658226,
    12.583823906879116,
)
KR5_ARC_FLANGE = {
    "rotation": [[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]],
    "position": [1.515, 0.0, -0.52],
}


def kr5_arc_doc() -> dict[str, Any]:
    joints = [
        {
            "name": f"joint_a{i + 1}",
            "type": "revolute",
            "axis": [float(x) for x in KR5_ARC_AXES[i]],
            "point": [float(x) for x in KR5_ARC_POINTS[i]],
            "lower": KR5_ARC_LOWER[i],
            "upper": KR5_ARC_UPPER[i],
            "velocity": KR5_ARC_SPEED[i],
            "acceleration": None,
            "jerk": None,
        }
        for i in range(6)
    ]
    return {
        "format": "lsvd-robot",
        "version": 1,
        "name": "kuka_kr5_arc",
        "structure": "pks",
        "joints": joints,
        "flange": KR5_ARC_FLANGE,
        "tool": {"rotation": IDENTITY, "position": [0.0, 0.0, 0.0]},
        "mount": {"rotation": IDENTITY, "position": [0.0, 0.0, 0.0]},
    }


def test_a_file_without_accelerations_is_the_same_robot_to_the_host_and_the_simulator(tmp_path):
    """docs/robot-file.md: absent acceleration and jerk limits are the speed limit over 0.1 s and
    that over 0.01 s. The host's robot of the file (Robot.load, which lsvd-compare measures a
    run against) holds them as the simulator's firmware does: the irb2000 written as a file has
    the preset's own limits, the KR 5 arc its speed limits over those times in float, and the
    simulator takes exactly those as its --joint-accel-max and --joint-jerk-max envelope."""
    from lsvd import Robot

    doc = robot_doc("irb2000")
    loaded = kernel.limits(Robot.load(write(tmp_path / "irb2000.json", doc)), "float32")
    preset = kernel.limits("irb2000", "float32")
    for key in ("qddot_max", "qdddot_max"):
        np.testing.assert_allclose(loaded[key], preset[key], rtol=1e-6, atol=0)
    path = write(tmp_path / "kr5_arc.json", kr5_arc_doc())
    held = kernel.limits(Robot.load(path), "float32")
    speed = np.array(KR5_ARC_SPEED, dtype=np.float32)
    # the simulator's float arithmetic (sim/robotfile.c); the host's division in double rounds
    # to the same floats for these speeds
    accel = speed / np.float32(0.1)
    np.testing.assert_array_equal(held["qddot_max"], accel)
    np.testing.assert_array_equal(held["qdddot_max"], accel / np.float32(0.01))
    for option, key in (("--joint-accel-max", "qddot_max"), ("--joint-jerk-max", "qdddot_max")):
        values = [f"{v:.9g}" for v in held[key]]
        r = sim("--robot-file", str(path), option, ",".join(values), "--duration", "0.1", "--quiet")
        assert r.code == 0, r.stderr
        for i in range(6):
            above = values.copy()
            above[i] = f"{held[key][i] * 1.001:.9g}"
            r = sim("--robot-file", str(path), option, ",".join(above), "--quiet")
            assert r.code == 2 and f"{option} (joint {i + 1})" in r.stderr, r.stderr


def test_the_kr5_arcs_elbow_and_wrist_regions_keep_its_joint_limits(tmp_path, monkeypatch):
    """lsvd-compare's elbow scenario of the KR 5 arc: the wrist centre runs 5 mm past the reach
    and back, through the elbow and the wrist regions at once. Every joint's commanded rate
    changes by at most qddot_max dt and that change by at most qdddot_max dt^2 (controller.h)
    against the robot's own limits, measured as lsvd-compare measures a run."""
    from lsvd import Robot
    from lsvd.tools import compare

    path = write(tmp_path / "kr5_arc.json", kr5_arc_doc())
    monkeypatch.setitem(compare.FILES, "kuka_kr5_arc", Robot.load(path))
    sc = compare.Scenario(
        "kuka_kr5_arc-elbow",
        "kuka_kr5_arc",
        "the elbow and the wrist",
        [-29.500182, -18.395158, 114.421953, -167.942111, 56.939460, -134.220816],
        [0.140897086, -0.0797163265, 0.0997810032],
    )
    m, log = compare.run_one(SIM, sc, "lsvd", tmp_path)
    assert (log["regions"] == kernel.REGION_ELBOW | kernel.REGION_WRIST).any()  # both at once
    assert m.completed and m.reached_end, m
    assert m.qddot_ratio <= 1 + 1e-4 and m.qdddot_ratio <= 1 + 1e-3, m
    assert m.within_limits, m


def test_without_home_each_joint_starts_at_0_or_the_middle_of_its_limits(tmp_path):
    doc = robot_doc("irb2000")
    lim = kernel.limits("irb2000", "float32")
    expected = [
        0.0 if lo <= 0.0 <= hi else (lo + hi) / 2
        for lo, hi in zip(lim["q_min"], lim["q_max"], strict=True)
    ]
    assert expected[2] != 0.0  # irb2000's joint 3 is elbow-restricted: 0 is outside
    log = tmp_path / "run.csv"
    r = sim(
        "--robot-file",
        str(write(tmp_path / "arm.json", doc)),
        "--duration",
        "0.1",
        "--log",
        str(log),
        "--quiet",
    )
    assert r.code == 0, r.stderr
    with open(log) as f:
        first = next(csv.DictReader(f))
    np.testing.assert_allclose([float(first[f"q{j}"]) for j in range(1, 7)], expected, atol=1e-6)


def test_help_documents_the_option_and_the_home_rule():
    r = sim("--help")
    assert r.code == 0
    assert "--robot-file FILE.json" in r.stdout
    assert '"home"' in r.stdout and "the middle of" in r.stdout


def _edit(change: Callable[[dict[str, Any]], None]) -> Callable[[], dict[str, Any]]:
    def make() -> dict[str, Any]:
        doc = robot_doc("irb2000")
        change(doc)
        return doc

    return make


def _set(path: str, value: Any) -> Callable[[dict[str, Any]], None]:
    """A change of the document at path ("joints.2.axis"), or its deletion (value DELETE)."""

    def change(doc: dict[str, Any]) -> None:
        *parents, last = path.split(".")
        node: Any = doc
        for key in parents:
            node = node[int(key)] if isinstance(node, list) else node[key]
        key: Any = int(last) if isinstance(node, list) else last
        if value is DELETE:
            del node[key]
        else:
            node[key] = copy.deepcopy(value)

    return change


DELETE = object()
PERPENDICULAR = kernel.error_text(kernel.ERR_SHOULDER)
CEILING = [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]  # Rx(pi), exact in binary

BAD_FILES: dict[str, tuple[Callable[[], dict[str, Any]], str]] = {
    "version 2": (
        _edit(_set("version", 2)),
        "version: 2 is not supported (this reader reads version 1)",
    ),
    "another format": (_edit(_set("format", "urdf")), "format: 'urdf' is not \"lsvd-robot\""),
    "5 joints": (_edit(lambda d: d["joints"].pop()), "joints: 5 joints, a robot file has 6"),
    "no flange": (_edit(_set("flange", DELETE)), "missing key 'flange'"),
    "no point": (_edit(_set("joints.3.point", DELETE)), "joints[3]: missing key 'point'"),
    "zero axis": (_edit(_set("joints.2.axis", [0, 0, 0])), "joints[2].axis: zero length"),
    "short axis": (_edit(_set("joints.2.axis", [1, 0])), "joints[2].axis: 2 numbers, expected 3"),
    "lower > upper": (_edit(_set("joints.1.lower", 3.5)), "joints[1]: lower 3.5 > upper 3.31"),
    "velocity 0": (
        _edit(_set("joints.4.velocity", 0)),
        "joints[4].velocity: 0 is out of range (0,",
    ),
    "velocity a string": (
        _edit(_set("joints.4.velocity", "fast")),
        "joints[4].velocity: expected a number, found a string",
    ),
    "velocity above the controller's range": (
        _edit(_set("joints.0.velocity", 200)),
        "joints[0].velocity 200 is outside the controller's range [0.001, 100]",
    ),
    "an unknown joint type": (
        _edit(_set("joints.0.type", "continuous")),
        "joints[0].type: 'continuous' is not revolute or prismatic",
    ),
    "an unknown structure": (
        _edit(_set("structure", "delta")),
        "structure: 'delta' is not pks or scara",
    ),
    "joint 2 not perpendicular to joint 1": (
        _edit(_set("joints.1.axis", [0.8, 0.0, 0.6])),
        f"the firmware refuses the robot: {PERPENDICULAR}",
    ),
    "a flange not orthonormal": (
        _edit(_set("flange.rotation", [[1.01, 0, 0], [0, 0, 1], [0, -1, 0]])),
        "flange.rotation: not orthonormal",
    ),
    "a reflected tool": (
        _edit(_set("tool.rotation", [[-1, 0, 0], [0, 1, 0], [0, 0, 1]])),
        "tool.rotation: a reflection (determinant -1), not a rotation",
    ),
    "a sheared mount": (
        _edit(_set("mount.rotation", [[1, 0.1, 0], [0, 1, 0], [0, 0, 1]])),
        "mount.rotation: not orthonormal",
    ),
    "home outside the limits": (
        _edit(_set("home", [0, 0, 0, 0, 0, 0])),
        "home[2]: 0 is outside joints[2]'s limits",
    ),
    "a name too long": (_edit(_set("name", "x" * 200)), "name: longer than 127 bytes"),
}


def refused(tmp_path: Path, path: Path) -> str:
    """Runs the file; asserts the refusal: exit status 2, one line on stderr that names the
    file, nothing on stdout, no log. Returns what the line says after the file's name."""
    log = tmp_path / "run.csv"
    r = sim("--robot-file", str(path), "--log", str(log))
    assert r.code == 2, r.stdout + r.stderr
    lines = r.stderr.splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith(f"lsvd-sim: {path}: ")
    assert r.stdout == "" and not log.exists()
    return lines[0].removeprefix(f"lsvd-sim: {path}: ")


@pytest.mark.parametrize("case", BAD_FILES, ids=list(BAD_FILES))
def test_a_bad_robot_file_is_refused_in_one_line(tmp_path, case):
    make, says = BAD_FILES[case]
    assert says in refused(tmp_path, write(tmp_path / "arm.json", make()))


def _good_text() -> str:
    return json.dumps(robot_doc("irb2000"), indent=1)


def _json_line(text: str) -> int:
    """The line Python's json module reports for text it refuses (the independent reference)."""
    with pytest.raises(json.JSONDecodeError) as err:
        json.loads(text)
    return err.value.lineno


def _cut(text: str) -> str:
    return text[: text.rindex(",", 0, len(text) // 2) + 1]


def _no_comma(text: str) -> str:
    at = text.index('"velocity"', len(text) // 2)
    before = text.rindex(",", 0, at)
    return text[:before] + text[before + 1 :]


def _token(text: str, token: str) -> str:
    at = text.index('"velocity": ', len(text) // 3) + len('"velocity": ')
    end = text.index(",", at)
    return text[:at] + token + text[end:]


NOT_JSON: dict[str, tuple[Callable[[str], str], str]] = {
    "not JSON": (lambda t: "robot: irb2000\n", "expected a value, found 'r'"),
    "empty": (lambda t: "", "expected a value, found the end of the file"),
    "truncated": (_cut, "found the end of the file"),
    "a missing comma": (_no_comma, "expected ',' or '}', found '\"'"),
    "a trailing comma": (lambda t: t[: t.rindex("}")] + ",}", "expected a key (a string)"),
    "two values": (lambda t: t + "\n{}", "expected the end of the file after the JSON value"),
    "a single quote": (lambda t: t.replace('"pks"', "'pks'"), "expected a value, found '''"),
}


@pytest.mark.parametrize("case", NOT_JSON, ids=list(NOT_JSON))
def test_text_that_is_not_json_is_refused_at_its_line(tmp_path, case):
    spoil, says = NOT_JSON[case]
    text = spoil(_good_text())
    said = refused(tmp_path, write(tmp_path / "arm.json", text))
    assert said == f"line {_json_line(text)}: " + said.split(": ", 1)[1]
    assert says in said


@pytest.mark.parametrize(
    ("token", "says"),
    [
        ("NaN", "NaN and Infinity are not JSON numbers"),
        ("-Infinity", "NaN and Infinity are not JSON numbers"),
        ("1e999", "the number 1e999 is out of range (beyond a double)"),
    ],
)
def test_numbers_json_does_not_have_are_refused_at_their_line(tmp_path, token, says):
    # Python's json module reads all three (as nan and inf): the refusal is this reader's own
    text = _token(_good_text(), token)
    line = text[: text.index(token)].count("\n") + 1
    said = refused(tmp_path, write(tmp_path / "arm.json", text))
    assert said == f"line {line}: {says}"


def test_a_key_the_reader_reads_given_twice_is_refused(tmp_path):
    text = _good_text().replace('"version": 1,', '"version": 1,\n "version": 1,', 1)
    said = refused(tmp_path, write(tmp_path / "arm.json", text))
    assert said.startswith("the key 'version' appears twice")


def test_a_file_that_cannot_be_read_is_refused_in_one_line(tmp_path):
    assert refused(tmp_path, tmp_path / "absent.json").startswith("cannot open it")
    assert refused(tmp_path, tmp_path).startswith("cannot read it")


def test_robot_and_robot_file_together_are_refused(tmp_path):
    path = write(tmp_path / "arm.json", robot_doc("irb2000"))
    r = sim("--robot", "irb2000", "--robot-file", str(path))
    assert r.code == 2 and "--robot and --robot-file" in r.stderr
