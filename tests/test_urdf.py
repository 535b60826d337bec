"""lsvd-robot import: real descriptions (the PyPI packages rtb-data and example-robot-data, never
copied here) read, fitted and compared with Pinocchio's reading of the same files; the
refusals, one line each with exit 2 and no file written."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pinocchio
import pytest
import rtbdata
from lsvd import family, importer, robot_cli, robotfile, urdf

RTB = Path(rtbdata.__file__).parent / "xacro"
KUKA = RTB / "kuka_description"
ERD = Path(pinocchio.__file__).parents[4] / "share" / "example-robot-data" / "robots"

URDFS = {
    "kr16_2": KUKA / "kuka_kr16/urdf/kr16_2.urdf",
    "kr210l150": KUKA / "kuka_kr210/urdf/kr210l150.urdf",
    "kr120r2500pro": KUKA / "kuka_kr120/urdf/kr120r2500pro.urdf",
}
XACROS = {  # name: (file, the package its $(find) names, that package's directory)
    name: (KUKA / f"kuka_{d}/urdf/{name}.xacro", f"kuka_{d}_support", KUKA / f"kuka_{d}")
    for name, d in (
        ("kr6r700sixx", "kr6"),
        ("kr6r900sixx", "kr6"),
        ("kr10r1100sixx", "kr10"),
        ("kr150_2", "kr150"),
        ("kr5_arc", "kr5"),
        ("kr3r540", "kr3"),
    )
}


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = robot_cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def expanded(tmp_path: Path, name: str) -> Path:
    """The URDF text of a xacro, written where Pinocchio (which cannot read xacro) reads it."""
    path, pkg, where = XACROS[name]
    out = tmp_path / f"{name}.urdf"
    out.write_text(urdf.expand_xacro(path, {pkg: where}))
    return out


def pinocchio_flange(path: Path, q: np.ndarray, tip: str = "tool0") -> np.ndarray:
    model = pinocchio.buildModelFromUrdf(str(path))
    data = model.createData()
    frame = model.getFrameId(tip)
    out = np.empty((len(q), 4, 4))
    for i, qi in enumerate(q):
        pinocchio.framesForwardKinematics(model, data, qi)
        out[i] = data.oMf[frame].homogeneous
    return out


@pytest.mark.parametrize("name", sorted(URDFS) + sorted(XACROS))
def test_a_real_arm_imports_and_its_exponentials_are_pinocchios_kinematics(tmp_path, capsys, name):
    if name in URDFS:
        source, argv = URDFS[name], [str(URDFS[name])]
    else:
        path, pkg, where = XACROS[name]
        source, argv = expanded(tmp_path, name), [str(path), "--package", f"{pkg}={where}"]
    out = tmp_path / "arm.json"
    code, text, err = run(capsys, "import", *argv, "-o", str(out))
    assert (code, err) == (0, ""), err
    assert "6R arm" in text
    desc = robotfile.load(out)
    doc = json.loads(out.read_text())
    assert doc["fit"]["deviation"] <= family.TOLERANCE
    chain = urdf.read(source)
    fitted = urdf.Chain(
        chain.name,
        chain.base_link,
        chain.tip_link,
        tuple(
            urdf.Joint(j.name, j.prismatic, j.axis, j.point, j.lower, j.upper, j.velocity)
            for j in desc.joints
        ),
        desc.flange,
    )
    q = family.samples(chain, 2000, seed=7)
    assert np.max(np.abs(family.forward(fitted, q) - pinocchio_flange(source, q))) < 1e-9
    # the limits are the URDF's own
    model = pinocchio.buildModelFromUrdf(str(source))
    assert np.allclose([j.lower for j in desc.joints], model.lowerPositionLimit, atol=0, rtol=0)
    assert np.allclose([j.velocity for j in desc.joints], model.velocityLimit, atol=0, rtol=0)


@pytest.mark.parametrize(
    ("path", "extra", "says"),
    [
        (
            RTB / "abb_irb140_description/urdf/irb140.urdf",
            (),
            "joint 6's axis misses the wrist centre by 20 mm",
        ),
        (
            ERD / "ur_description/urdf/ur5_robot.urdf",
            (),
            "joint 6's axis misses the wrist centre by 94.6 mm",
        ),
        (
            ERD / "panda_description/urdf/panda.urdf",
            ("--tip-link", "panda_hand"),
            "7 moving joints between panda_link0 and panda_hand",
        ),
    ],
)
def test_arms_outside_the_family_are_refused_with_the_condition_and_its_size(
    tmp_path, capsys, path, extra, says
):
    out = tmp_path / "arm.json"
    code, text, err = run(capsys, "import", str(path), *extra, "-o", str(out))
    assert code == 2 and text == ""
    assert says in err and err.count("\n") == 1, err
    assert not out.exists()


KR16 = URDFS["kr16_2"].read_text()


def edited(old: str, new: str, count: int = 1) -> str:
    assert old in KR16, old
    return KR16.replace(old, new, count)


BAD = {
    "malformed XML": (KR16[: len(KR16) // 2], (), "not well-formed XML"),
    "unknown link": (KR16, ("--tip-link", "flange9"), "unknown tip link 'flange9'"),
    "loop": (
        edited(
            "</robot>",
            '<joint name="back" type="fixed"><parent link="tool0"/>'
            '<child link="link_2"/></joint></robot>',
        ),
        (),
        "child of two joints",
    ),
    "prismatic chain": (re.sub('type="revolute"', 'type="prismatic"', KR16), (), "prismatic"),
    "5 joints": (
        edited('name="joint_a6" type="revolute"', 'name="joint_a6" type="fixed"'),
        (),
        "5 moving joints",
    ),
    "7 joints": (
        edited('name="joint_a6-tool0" type="fixed"', 'name="joint_a6-tool0" type="revolute"'),
        (),
        "7 moving joints",
    ),
    "NaN origin": (edited('xyz="0.26 0 0"', 'xyz="0.26 nan 0"'), (), "not 3 finite numbers"),
    "huge origin": (edited('xyz="0.26 0 0"', 'xyz="0.26 1e300 0"'), (), "more than 100 m"),
    "zero axis": (edited('<axis xyz="0 1 0"/>', '<axis xyz="0 0 0"/>'), (), "zero axis"),
    "limits crossed": (
        edited(
            'lower="-2.70526034059" upper="0.610865238198"', 'lower="0.7" upper="0.610865238198"'
        ),
        (),
        "lower limit 0.7 is above",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_is_one_line_exit_2_and_no_file(tmp_path, capsys, case):
    text, extra, says = BAD[case]
    src = tmp_path / "arm.urdf"
    src.write_text(text)
    out = tmp_path / "arm.json"
    out.write_text("the previous file\n")
    code, stdout, err = run(capsys, "import", str(src), *extra, "-o", str(out))
    assert code == 2 and stdout == ""
    assert says in err and err.count("\n") == 1, err
    assert out.read_text() == "the previous file\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["arm.json", "arm.urdf"]


def tilted(angle: float) -> str:
    """KR 16-2 with joint 5's axis tilted by ``angle`` towards joint 4's, as CAD rounds it."""
    joint5 = KR16.index('name="joint_a5"')
    at = KR16.index('<axis xyz="0 1 0"/>', joint5)
    axis = f'<axis xyz="{math.sin(angle):.17g} {math.cos(angle):.17g} 0"/>'
    return KR16[:at] + axis + KR16[at + len('<axis xyz="0 1 0"/>') :]


def test_cad_noise_is_fitted_and_the_deviation_reported_is_what_the_fit_moved(tmp_path, capsys):
    src = tmp_path / "arm.urdf"
    src.write_text(tilted(1e-5))
    out = tmp_path / "arm.json"
    code, _, err = run(capsys, "import", str(src), "-o", str(out))
    assert code == 0, err
    fit = json.loads(out.read_text())["fit"]
    raw = urdf.read(src)
    desc = robotfile.load(out)
    a = [np.array(j.axis) for j in desc.joints]
    assert abs(a[3] @ a[4]) < 1e-15 and abs(a[4] @ a[5]) < 1e-15
    fitted = urdf.Chain(
        raw.name,
        raw.base_link,
        raw.tip_link,
        tuple(
            urdf.Joint(j.name, j.prismatic, j.axis, j.point, j.lower, j.upper, j.velocity)
            for j in desc.joints
        ),
        desc.flange,
    )
    pos, ang = family.deviation(raw, fitted, n=family.SAMPLES)
    assert fit["position_deviation"] == pos and fit["angle_deviation"] == ang
    # rotating about an axis tilted by e instead of the fitted one differs by 2 sin(q/2) e
    assert 1.0e-5 < ang <= 2.0e-5 * (1 + 1e-9) and fit["deviation"] <= family.TOLERANCE
    # the same noise with a tolerance below it: refused, naming the condition
    code, _text, err = run(
        capsys, "import", str(src), "--tolerance", "1e-7", "-o", str(tmp_path / "b.json")
    )
    assert code == 2 and "joint 5's axis is off perpendicular to joint 4's" in err
    assert not (tmp_path / "b.json").exists()


def test_the_mount_and_the_tool_are_written_as_given(tmp_path, capsys):
    out = tmp_path / "arm.json"
    code, _, err = run(
        capsys,
        "import",
        str(URDFS["kr16_2"]),
        "--mount",
        "ceiling",
        "--tool",
        "0,0,0.2,0,0,1.5707963267948966",
        "-o",
        str(out),
    )
    assert code == 0, err
    d = robotfile.load(out)
    assert np.allclose(np.array(d.mount), np.diag([1.0, -1.0, -1.0, 1.0]), atol=1e-15)
    tool = np.array(d.tool)
    assert np.allclose(tool[:3, 3], [0, 0, 0.2]) and np.allclose(tool[:3, 0], [0, 1, 0], atol=1e-15)


def test_a_robot_file_round_trips_and_bad_files_name_the_key(tmp_path):
    out = tmp_path / "arm.json"
    assert robot_cli.main(["import", str(URDFS["kr210l150"]), "-o", str(out)]) == 0
    d = robotfile.load(out)
    robotfile.save(d, tmp_path / "again.json")
    assert robotfile.load(tmp_path / "again.json") == d
    doc = json.loads(out.read_text())
    cases = {
        "version": ({**doc, "version": 2}, "version: is 2; this lsvd reads version 1"),
        "joints": ({**doc, "joints": doc["joints"][:5]}, "joints: needs 6 joints, has 5"),
        "axis": (
            {**doc, "joints": [{**doc["joints"][0], "axis": [0, 0, 0]}, *doc["joints"][1:]]},
            "joints[0].axis: zero length",
        ),
        "mount": (
            {
                **doc,
                "mount": {"rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 2]], "position": [0, 0, 0]},
            },
            "mount.rotation: not a rotation",
        ),
    }
    for key, (bad, says) in cases.items():
        (tmp_path / "bad.json").write_text(json.dumps(bad))
        with pytest.raises(robotfile.RobotFileError, match=re.escape(says)):
            robotfile.load(tmp_path / "bad.json")
        assert key in says
    (tmp_path / "nan.json").write_text(
        out.read_text().replace('"lower": -', '"lower": NaN, "x": -', 1)
    )
    with pytest.raises(robotfile.RobotFileError, match="not JSON: NaN is not a JSON number"):
        robotfile.load(tmp_path / "nan.json")
    (tmp_path / "twice.json").write_text(
        out.read_text().replace('"name": ', '"name": "x", "name": ', 1)
    )
    with pytest.raises(robotfile.RobotFileError, match="key 'name' appears twice"):
        robotfile.load(tmp_path / "twice.json")


def _arm_file(tmp_path: Path, name: str, *extra: str) -> tuple[Path, Path]:
    """The robot file of a real arm and the URDF Pinocchio reads (a xacro expanded first)."""
    if name in URDFS:
        source, argv = URDFS[name], [str(URDFS[name])]
    else:
        path, pkg, where = XACROS[name]
        source, argv = expanded(tmp_path, name), [str(path), "--package", f"{pkg}={where}"]
    out = tmp_path / f"{name}.json"
    assert robot_cli.main(["import", *argv, *extra, "-o", str(out)]) == 0
    return out, source


def pinocchio_reference(source: Path, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio's tool0 frames (N, 4, 4) and Jacobians (N, 6, 6: [v; w] at the frame's origin,
    base axes, LOCAL_WORLD_ALIGNED)."""
    model = pinocchio.buildModelFromUrdf(str(source))
    data = model.createData()
    frame = model.getFrameId("tool0")
    T, J = np.empty((len(q), 4, 4)), np.empty((len(q), 6, 6))
    for i, qi in enumerate(q):
        pinocchio.computeJointJacobians(model, data, qi)
        pinocchio.updateFramePlacements(model, data)
        T[i] = data.oMf[frame].homogeneous
        J[i] = pinocchio.getFrameJacobian(model, data, frame, pinocchio.LOCAL_WORLD_ALIGNED)
    return T, J


@pytest.mark.parametrize("name", sorted(URDFS) + sorted(XACROS))
def test_the_firmwares_kinematics_of_an_imported_arm_are_pinocchios(tmp_path, name):
    from lsvd import Robot, kernel

    path, source = _arm_file(tmp_path, name)
    robot = Robot.load(path)
    # the fit is exact to rounding: the 140 Hz path runs the structured kinematics, both builds
    assert all(kernel.geometry(robot, p)["structured"] for p in kernel.PRECISIONS)
    q = family.samples(urdf.read(source), 10_000, seed=3)
    T_ref, J_ref = pinocchio_reference(source, q)
    assert np.max(np.abs(kernel.forward(robot, q) - T_ref)) < 1e-9
    assert np.max(np.abs(kernel.jacobian(robot, q) - J_ref)) < 1e-9
    # the float build within its rounding: a few float ulps of the arm's size
    scale = float(np.max(np.abs(T_ref[:, :3, 3])))
    err32 = np.abs(kernel.forward(robot, q, precision="float32") - T_ref)
    assert np.max(err32[:, :3, :3]) < 2e-5 and np.max(err32[:, :3, 3]) < 2e-5 * scale
    assert np.max(np.abs(kernel.jacobian(robot, q, precision="float32") - J_ref)) < 2e-5 * scale


def test_a_ceiling_mounted_arm_with_a_tool_is_pinocchios_arm_placed_and_extended(tmp_path):
    from lsvd import Robot, kernel

    tool = (0.01, -0.02, 0.2, 0.1, -0.2, 0.3)
    path, source = _arm_file(
        tmp_path,
        "kr16_2",
        "--mount",
        "0.5,0.2,3,3.141592653589793,0,0.4",
        "--tool",
        ",".join(map(str, tool)),
    )
    robot = Robot.load(path)
    q = family.samples(urdf.read(source), 2000, seed=4)
    T_ref, J_ref = pinocchio_reference(source, q)
    M = importer.pose_matrix((0.5, 0.2, 3.0, math.pi, 0.0, 0.4))
    X = importer.pose_matrix(tool)
    expect = M @ T_ref @ X
    assert np.max(np.abs(kernel.forward(robot, q) - expect)) < 1e-9
    # the Jacobian at the TCP, in world axes: Pinocchio's moved to the TCP point and turned
    r = expect[:, :3, 3] - (M @ T_ref)[:, :3, 3]
    v = J_ref[:, :3] + np.cross(J_ref[:, 3:], (M[:3, :3].T @ r.T).T[:, :, None], axis=1)
    J_tcp = np.concatenate([M[:3, :3] @ v, M[:3, :3] @ J_ref[:, 3:]], axis=1)
    assert np.max(np.abs(kernel.jacobian(robot, q) - J_tcp)) < 1e-9
    assert Robot.load(path) == robot  # a value: loads alike compare equal (the kernel caches it)


def test_make_runs_main_job_runs_an_imported_arm_on_the_ceiling(root, tmp_path):
    """`make run ROBOT=arm.json`'s command (lsvd-run --robot-file), SYNC-driven so that it does
    not depend on the machine's speed: the simulator and the host both take the file, the
    KR 16-2 hangs from the ceiling, and the run follows the paper's path in the world frame."""
    import subprocess
    import sys

    arm = tmp_path / "kr16-ceiling.json"
    assert (
        robot_cli.main(["import", str(URDFS["kr16_2"]), "--mount", "ceiling", "-o", str(arm)]) == 0
    )
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "lsvd.run",
            "--sim",
            str(root / "build" / "lsvd-sim"),
            "--out",
            str(tmp_path / "out"),
            "--sync",
            "--robot-file",
            str(arm),
            "--duration",
            "4",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=root,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert f"--robot-file {arm}" in r.stderr
    assert "exit 0: the robot followed the stream" in r.stdout
    final = re.search(r"tracking error \|[^|]*\|: max ([\d.]+) mm", r.stdout)
    assert final is not None and float(final.group(1)) < 10.0


@pytest.mark.parametrize("name", sorted(URDFS) + sorted(XACROS))
def test_every_imported_arm_runs_through_a_wrist_singularity_of_its_own(root, tmp_path, name):
    """The closed loop (lsvd-sim --robot-file, the simulated clock) on the scenarios
    lsvd-compare designs for a robot file's arm from its home, as for the presets: the line
    through a q5 = 0 pose, the one 10 mm beside it, and out past the reach and back."""
    from lsvd.tools import compare

    path, _ = _arm_file(tmp_path, name)
    for sc in compare.file_scenarios(path):
        m, _ = compare.run_one(root / "build" / "lsvd-sim", sc, "lsvd", tmp_path)
        assert m.completed and m.reached_end and m.within_limits and m.finite, (sc.name, m)
        if sc.name.endswith("-wrist"):
            assert m.region_s > 0.0 and m.q5_min_deg < 1.0, (sc.name, m)  # it met the singularity
            assert m.pos_err_max < 0.005, (sc.name, m)


def _square(robot, q_start: np.ndarray, side: float = 0.2) -> str:
    """A CSV path of poses: a square of `side` m in the world's horizontal plane, 2 s a side,
    its first corner 7 cm from the tool at q_start, the orientation held."""
    from lsvd import kernel

    T0 = kernel.forward(robot, q_start)
    R = T0[:3, :3]
    w = math.sqrt(1.0 + np.trace(R)) / 2.0
    quat = (
        w,
        (R[2, 1] - R[1, 2]) / (4 * w),
        (R[0, 2] - R[2, 0]) / (4 * w),
        (R[1, 0] - R[0, 1]) / (4 * w),
    )
    start = T0[:3, 3] + np.array([0.05, 0.05, 0.0])
    corners = [
        start + side * np.array(c) for c in ([0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 0])
    ]
    rows = ["t,x,y,z,qw,qx,qy,qz"]
    rows += [",".join(map(str, (2.0 * k + 1.0, *p, *quat))) for k, p in enumerate(corners)]
    return "\n".join(rows) + "\n"


def test_a_path_of_poses_starts_where_the_ik_puts_the_arm_on_it(root, tmp_path):
    """lsvd-run with a CSV path of poses: the simulated arm starts in the configuration of the
    path's first pose nearest its home (the firmware's closed-form IK), so the stream starts on
    the path (a start 7 cm off would be refused as a jump); a pose beyond the reach is named
    before anything runs."""
    import subprocess
    import sys

    from lsvd import Robot, kernel, paths

    arm = tmp_path / "kr16-ceiling.json"
    assert (
        robot_cli.main(["import", str(URDFS["kr16_2"]), "--mount", "ceiling", "-o", str(arm)]) == 0
    )
    robot = Robot.load(arm)
    csv = tmp_path / "square.csv"
    csv.write_text(_square(robot, kernel.home(robot)))
    path = paths.CsvPath(csv)
    q0 = paths.start_configuration(path, robot, kernel.home(robot))
    T = kernel.forward(robot, q0)
    assert (
        np.max(np.abs(T[:3, 3] - path.p[0])) < 1e-9 and np.max(np.abs(T[:3, :3] - path.R[0])) < 1e-9
    )
    run = [
        sys.executable,
        "-m",
        "lsvd.run",
        "--sim",
        str(root / "build" / "lsvd-sim"),
        "--sync",
        "--robot-file",
        str(arm),
        "--duration",
        "10",
    ]
    r = subprocess.run(
        [*run, "--out", str(tmp_path / "out"), "--path", str(csv)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=root,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "--q0-deg " + ",".join(f"{math.degrees(v):.9g}" for v in q0) in r.stderr
    worst = re.search(r"tracking error \|[^|]*\|: max ([\d.]+) mm", r.stdout)
    assert worst is not None and float(worst.group(1)) < 5.0
    far = tmp_path / "far.csv"
    far.write_text(_square(robot, kernel.home(robot), side=2.5))
    r = subprocess.run(
        [*run, "--out", str(tmp_path / "out2"), "--path", str(far)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=root,
    )
    assert r.returncode == 2 and "(row 2, at" in r.stderr and "beyond the arm's reach" in r.stderr


def test_the_home_is_the_presets_or_the_files():
    from lsvd import Robot, kernel

    assert np.allclose(kernel.home("irb2000"), np.radians([0, 120, -60, 0, 0, 0]))
    assert kernel.home(Robot.pks(0.5, 0.4, 0.4, 0.1)).tolist() == [0.0] * 6


def test_every_written_robot_file_is_valid_by_the_json_schema(root, tmp_path):
    """docs/robot-file.schema.json, checked with the jsonschema package: the importer's files
    pass, a wrong version, five joints and a missing flange do not."""
    import jsonschema

    schema = json.loads((root / "docs" / "robot-file.schema.json").read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    out = tmp_path / "arm.json"
    assert robot_cli.main(["import", str(URDFS["kr16_2"]), "--mount", "wall", "-o", str(out)]) == 0
    doc = json.loads(out.read_text())
    jsonschema.validate(doc, schema)
    for bad in (
        {**doc, "version": 2},
        {**doc, "joints": doc["joints"][:5]},
        {k: v for k, v in doc.items() if k != "flange"},
    ):
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate(bad, schema)


def test_the_fitted_parameters_are_the_datasheets(tmp_path):
    """KUKA's published DH lengths of the KR 16-2 (a1 260, a2 680, a3 35, d4 670, d6 158 mm)
    from the file's fitted parameters."""
    out = tmp_path / "kr16.json"
    assert robot_cli.main(["import", str(URDFS["kr16_2"]), "-o", str(out)]) == 0
    got = json.loads(out.read_text())["fit"]["parameters"]
    want = {
        "shoulder_offset": 0.26,
        "upper_arm": 0.68,
        "forearm": math.hypot(0.67, 0.035),
        "lateral_offset": 0.0,
        "flange": 0.158,
    }
    assert got == pytest.approx(want, abs=1e-12)


SCARA = """<robot name="scara_test">
  <link name="base_link"/><link name="l1"/><link name="l2"/><link name="quill"/>
  <link name="w1"/><link name="w2"/><link name="w3"/><link name="tool0"/>
  <joint name="j1" type="revolute"><parent link="base_link"/><child link="l1"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 0 1"/>
    <limit effort="0" lower="-2.5" upper="2.5" velocity="3"/>
    </joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.35 0 0"/><axis xyz="0 0 1"/>
    <limit effort="0" lower="-2.5" upper="2.5" velocity="3"/>
    </joint>
  <joint name="j3" type="prismatic"><parent link="l2"/><child link="quill"/>
    <origin xyz="0.30 0 0"/><axis xyz="0 0 -1"/>
    <limit effort="0" lower="0" upper="0.2" velocity="1"/>
    </joint>
  <joint name="j4" type="revolute"><parent link="quill"/><child link="w1"/>
    <origin xyz="0 0 -0.1"/><axis xyz="0 0 -1"/>
    <limit effort="0" lower="-3" upper="3" velocity="6"/>
    </joint>
  <joint name="j5" type="revolute"><parent link="w1"/><child link="w2"/>
    <origin xyz="0 0 0"/><axis xyz="0 1 0"/>
    <limit effort="0" lower="-2" upper="2" velocity="6"/>
    </joint>
  <joint name="j6" type="revolute"><parent link="w2"/><child link="w3"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 -1"/>
    <limit effort="0" lower="-3" upper="3" velocity="6"/>
    </joint>
  <joint name="flange" type="fixed"><parent link="w3"/><child link="tool0"/>
    <origin xyz="0 0 -0.08" rpy="3.141592653589793 0 0"/>
    </joint>
</robot>
"""


def test_a_scara_with_a_spherical_wrist_imports_and_is_pinocchios(tmp_path, capsys):
    from lsvd import Robot, kernel

    src = tmp_path / "scara.urdf"
    src.write_text(SCARA)
    out = tmp_path / "scara.json"
    code, text, err = run(capsys, "import", str(src), "-o", str(out))
    assert code == 0, err
    assert "SCARA" in text
    doc = json.loads(out.read_text())
    assert doc["structure"] == "scara" and doc["joints"][2]["type"] == "prismatic"
    assert doc["fit"]["parameters"] == pytest.approx(
        {"shoulder_offset": 0.35, "upper_arm": 0.30, "flange": 0.08}, abs=1e-12
    )
    robot = Robot.load(out)
    q = family.samples(urdf.read(src), 2000, seed=5)
    T_ref, J_ref = pinocchio_reference(src, q)
    assert np.max(np.abs(kernel.forward(robot, q) - T_ref)) < 1e-9
    assert np.max(np.abs(kernel.jacobian(robot, q) - J_ref)) < 1e-9
    assert kernel.geometry(robot)["structured"]
    # the IK of the SCARA: every solution reaches the pose
    T = kernel.forward(robot, q[:50])
    for Ti in T:
        sols = kernel.ik(robot, Ti)
        assert sols and all(np.max(np.abs(kernel.forward(robot, s.q) - Ti)) < 1e-9 for s in sols)


def test_show_prints_what_the_file_holds(tmp_path, capsys):
    out = tmp_path / "kr210.json"
    assert (
        robot_cli.main(["import", str(URDFS["kr210l150"]), "--mount", "ceiling", "-o", str(out)])
        == 0
    )
    capsys.readouterr()
    code, text, err = run(capsys, "show", str(out))
    assert code == 0 and err == ""
    lines = text.splitlines()
    assert lines[0] == "kuka_kr210: pks" and sum("revolute" in ln for ln in lines) == 6
    assert "joint_a4" in text and "[-6.109, 6.109]" in text
    code, _, err = run(capsys, "show", str(tmp_path / "none.json"))
    assert code == 2 and "cannot be read" in err
