"""`make flops`: the shipped kernel, executed with a counting real_t, against the paper."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest
from lsvd import kernel
from lsvd.tools import arm, docblock
from lsvd.tools import flops as flops_doc

# The paper's figures (docs/paper.md, flop rules); the SCARA outside-the-regions case has no
# printed figure and is bounded by its worst case.
PAPER = {
    "pks_worst": 54,
    "pks_elbow_restricted": 48,
    "pks_outside_regions": 47,  # 19 + 6 + 22
    "scara_worst": 43,
    "scara_outside_regions": 43,
}


@pytest.fixture(scope="module")
def arms(root):
    """The imported arms' robot files that `make flops` counts (`make arms`: rtb-data's
    KR 16-2, `lsvd-robot import`ed into build/arm/)."""
    proc = subprocess.run(["make", "-s", "arms"], cwd=root, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return arm.files(root)


@pytest.fixture(scope="module")
def flops(root, arms, tmp_path_factory):
    """lsvd-flops with its defaults and the imported arms, as `make flops` runs it (the docs are
    written from that)."""
    given = flops_doc.arm_arguments(arms, tmp_path_factory.mktemp("arms"))
    proc = subprocess.run(
        [str(root / "build" / "lsvd-flops"), *given], capture_output=True, text=True, check=False
    )
    return proc


@pytest.fixture(scope="module")
def result(flops):
    return json.loads(flops.stdout.strip().splitlines()[-1])


def test_no_count_exceeds_the_paper(flops, result):
    """Exit 0 when every count is within the paper's and every cycle within its goal, 3 when
    only a cycle is above its goal (the tool fails on it, as the goal asks; never 1 here)."""
    rows = [ln.split() for ln in flops.stdout.splitlines() if ln.startswith("cycle ")]
    assert rows[0][-1] == "goal"  # the header: the goal is the last numeric column
    above = [r[1] for r in rows if r[1] != "robot" and int(r[2]) > int(r[8])]
    assert {r[1] for r in rows if r[1] != "robot" and "above" in r} == set(above)
    assert result["cycle_above_goal"] is bool(above)
    assert flops.returncode == (3 if above else 0), flops.stdout + flops.stderr
    assert ("FAIL: the worst whole cycle is above its goal" in flops.stdout) == bool(above)
    for key, paper in PAPER.items():
        assert result[key] <= paper, f"{key}: {result[key]} flops > paper's {paper}"
    assert result["exceeds_paper"] is False


def test_counts_are_the_expected_branches(flops, result):
    """The PKS meets the paper exactly; the SCARA's C2 is 2, not the printed 3 (errata.md#e5)."""
    assert result["pks_worst"] == 54
    assert result["pks_elbow_restricted"] == 48
    lines = [ln.split() for ln in flops.stdout.splitlines() if ln.startswith("scara ")]
    c2 = {int(cols[4]) for cols in lines}
    assert c2 == {2}


def test_the_docs_are_what_the_tool_counts(result):
    """Every block `make flops` writes (the tables and figures of docs/algorithm.md and the
    README's) is what a fresh count renders: a change of the firmware that changes a count makes
    this fail until `make flops` is run."""
    written = flops_doc.blocks(result)
    assert len(written) == len(flops_doc.BLOCKS) + 1
    for (path, name), text in written.items():
        assert docblock.extract(path, name) == text, f"{path.name}: block {name} is stale"


def test_the_json_is_what_the_tool_prints(flops, result):
    """The docs are rendered from the JSON; it holds what the tool's tables print."""
    printed = {}
    presets = flops_doc.presets(result)
    for ln in flops.stdout.splitlines():
        cols = ln.split()
        if len(cols) >= 7 and cols[0] in presets and all(c.isdigit() for c in cols[3:7]):
            printed[(cols[0], cols[1], cols[2])] = [int(c) for c in cols[3:7]]
    branches = {(b["robot"], b["method"], b["regions"]): b for b in result["branches"]}
    assert set(printed) == set(branches)
    for key, b in branches.items():
        assert printed[key] == [*b["c"], b["total"]], key
        assert b["total"] == sum(b["c"]) and not b["varies"], key
    for robot, cells in _printed(flops, "call").items():
        if robot in result["calls"]:
            shown = [c.split("-") for c in cells]
            want = [result["calls"][robot][r] for r in presets]
            assert [[int(x) for x in (c if len(c) == 2 else c * 2)] for c in shown] == want


def test_counter_detects_an_excess(root, tmp_path):
    """The check can fail: a kernel with one extra flop in C2 is reported and exits 1."""
    src = (root / "firmware" / "src" / "lsvd.c").read_text()
    patched = src.replace("f2z = w[2] - f11;", "f2z = (w[2] - f11) * LSVD_R(1.0);", 1)
    assert patched != src
    (tmp_path / "lsvd.c").write_text(patched)
    exe = tmp_path / "flops"
    fw = root / "firmware"
    # the same sources as the Makefile's FLOP_SRC, with the patched kernel
    sources = [
        fw / "src" / f
        for f in (
            "robot.c",
            "kinematics.c",
            "pose.c",
            "controller.c",
            "config_check.c",
            "path.c",
            "reference.c",
            "servo.c",
            "solve.c",
            "jerk.c",
            "ik.c",
            "force.c",
        )
    ] + [tmp_path / "lsvd.c"]
    subprocess.run(
        [
            "g++",
            "-std=c++17",
            "-O0",
            "-include",
            "flop_count.hpp",
            f"-I{fw / 'include'}",
            f"-I{fw / 'tools'}",
            str(fw / "tools" / "flops.cpp"),
            "-x",
            "c++",
            *map(str, sources),
            "-o",
            str(exe),
        ],
        check=True,
    )
    proc = subprocess.run([str(exe), "--samples", "2000"], capture_output=True, text=True)
    assert proc.returncode == 1
    assert "EXCEEDS THE PAPER" in proc.stdout
    assert json.loads(proc.stdout.strip().splitlines()[-1])["exceeds_paper"] is True


def test_help_and_bad_arguments(root):
    exe = str(root / "build" / "lsvd-flops")
    assert "usage" in subprocess.run([exe, "--help"], capture_output=True, text=True).stdout
    bad = subprocess.run([exe, "--bogus"], capture_output=True, text=True)
    assert bad.returncode == 2 and "unknown argument" in bad.stderr


def test_the_whole_cycle_is_counted_for_every_preset(flops, result):
    """The cycle of every preset is counted (its kinematics, error, shaping, inverse, limits)
    with the structured kinematics and with the generic ones, run for run: the structured
    kinematics cost less than a ninth of the product of exponentials, and the worst cycle is
    cheaper by just that."""
    rows = [ln.split() for ln in flops.stdout.splitlines() if ln.startswith("cycle ")]
    table = {
        r[1]: [int(x) for x in (r[2], r[4], r[5], r[6], r[8])] for r in rows if r[1] != "robot"
    }
    assert set(table) == {"irb2000", "zebra0", "scara", "puma560", "irb140", "kr5"}
    for robot, (worst, kinematics, generic_worst, generic_kinematics, goal) in table.items():
        assert result[f"cycle_{robot}_max"] == worst
        assert result[f"cycle_{robot}_generic_max"] == generic_worst
        kernel = result.get(f"{robot}_worst", result["scara_worst"])
        assert worst > kinematics > kernel
        assert 9 * kinematics < generic_kinematics, robot
        # the rest of the cycle is the same code on nearly the same path: the worst cycles
        # differ by what the kinematics differ by, and at most by one blend of the motion
        # (about 250 flops) where rounding decides whether a cycle near a limit needs it
        extra = (generic_worst - worst) - (generic_kinematics - kinematics)
        assert -250 <= extra <= 250, robot
        assert goal == (350 if robot in ("puma560", "irb140", "kr5") else 300)
        assert (
            "above the goal"
            in next(ln for ln in flops.stdout.splitlines() if ln.startswith(f"cycle {robot} "))
        ) == (worst > goal)


def test_the_cycle_counts_are_consistent(flops, result):
    """The whole-cycle counts the tool prints are its JSON's, and bound one another: the cycle up
    to its joint bounds costs more than its kinematics and at most the whole cycle."""
    printed = {
        robot: [int(x) for x in cells[:7]] for robot, cells in _printed(flops, "cycle").items()
    }
    assert set(printed) == set(flops_doc.presets(result))
    for robot, (worst, mean, kinematics, generic, generic_kin, through, goal) in printed.items():
        assert worst == result[f"cycle_{robot}_max"]
        assert mean == round(result[f"cycle_{robot}_mean"])
        assert kinematics == result[f"cycle_{robot}_kinematics"]
        assert generic == result[f"cycle_{robot}_generic_max"]
        assert generic_kin == result[f"cycle_{robot}_generic_kinematics"]
        assert through == result[f"cycle_{robot}_through_joints"]
        assert goal == result[f"cycle_{robot}_goal"]
        assert kinematics < through <= worst and mean <= worst, robot
    methods = {m["method"]: m for m in result["cycle_methods"]}
    assert methods["lsvd"]["max"] == result["cycle_irb2000_max"]
    assert methods["lsvd"]["mean"] == result["cycle_irb2000_mean"]


def test_the_phases_are_consistent(flops, result):
    """Where the cycle's flops go: the tool's table is its JSON's, and the phases agree with its
    other counts: the kinematics inside the cycle cost exactly what the pose alone costs at the
    home pose and on random configurations (no branch on the configuration in them, the region
    tests included), the inverse at most the kernel's worst case and v_w, and the phases' means
    add up to the cycle's."""
    printed = {
        robot: [[int(x) for x in cell.split("/")] for cell in cells]
        for robot, cells in _printed(flops, "phase").items()
    }
    presets = {"irb2000", "zebra0", "scara", "puma560", "irb140", "kr5"}
    assert set(printed) == presets
    for robot, phases in printed.items():
        json_phases = result[f"phases_{robot}"]
        assert [[round(m), x] for m, x in json_phases] == phases, robot
        kinematics, inverse = phases[1], phases[6]
        home = result[f"cycle_{robot}_kinematics"]
        assert kinematics[0] == kinematics[1] == home, robot
        assert result["calls"]["lsvd_pose_eval"][robot] == [home, home], robot
        kernel = result.get(f"{robot}_worst", result["scara_worst"])
        assert 0 < inverse[0] <= inverse[1] <= kernel + 12, robot  # v_w: 12 flops
        assert all(largest <= result[f"cycle_{robot}_max"] for _, largest in phases)
        assert sum(m for m, _ in json_phases) == pytest.approx(
            result[f"cycle_{robot}_mean"], abs=0.01
        )


def test_the_lean_cycles_are_consistent(flops, result):
    """The exact cycles (no singular region, no limit acting): the tool's table is its JSON's;
    there are such cycles on every preset's bent-wrist path but the PUMA 560's (its joint 5
    starts 10 degrees from its 100-degree limit and is held at it whenever the arm is outside
    the shoulder region, measured), their median is
    at most their largest, which is at most the path's worst, and an exact cycle costs no more
    than a cycle of the default path at its worst."""
    printed = {
        robot: [int(x) for x in cells[:5]] for robot, cells in _printed(flops, "lean").items()
    }
    assert set(printed) == {"irb2000", "zebra0", "scara", "puma560", "irb140", "kr5"}
    for robot, (exact, median, largest, path_max, goal) in printed.items():
        lean = result[f"lean_{robot}"]
        assert (lean["exact"], lean["median"], lean["max"], lean["path_max"]) == (
            exact,
            median,
            largest,
            path_max,
        )
        assert goal == result[f"cycle_{robot}_goal"], robot
        if robot == "puma560":
            assert exact == median == largest == 0, robot
            continue
        assert exact > 0 and 0 < median <= largest <= path_max, robot
        assert largest <= result[f"cycle_{robot}_max"], robot


def test_the_calls_agree_with_the_other_counts(result):
    """The flops per call (docs/algorithm.md#calls) agree with the kernel's table and with one
    another: the inverse is the kernel's worst branch and v_w at most, lsvd_solve is the pose's
    factors, the parameters and the inverse, and the generic pose the frames and the factors
    and the levers."""
    calls = result["calls"]
    for robot in flops_doc.presets(result):
        kernel = result.get(f"{robot}_worst", result["scara_worst"])
        vw = {b["vw"] for b in result["branches"] if b["robot"] == robot}
        assert calls["lsvd_inverse"][robot][1] == kernel + max(vw), robot
        lo, hi = calls["lsvd_solve"][robot]
        factors = calls["lsvd_pose_eval_factors"][robot][0]
        params = result["calls_any_robot"]["lsvd_params_init"][0]
        inverse = calls["lsvd_inverse"][robot]
        assert (lo, hi) == (factors + params + inverse[0], factors + params + inverse[1]), robot
        frames, factorise = calls["lsvd_frames_eval"][robot][0], calls["lsvd_factorise"][robot][0]
        assert frames + factorise <= calls["lsvd_pose_eval_generic"][robot][0], robot
        for name in ("lsvd_dlsi_inverse", "lsvd_pinv_inverse", "lsvd_wdls_inverse"):
            assert calls[name][robot][0] > calls["lsvd_svd6"][robot][0], (name, robot)
    assert sum(result["svd6_not_converged"].values()) <= 0.01 * 6 * result["calls_samples"]


def _printed(flops, prefix: str) -> dict[str, list[str]]:
    """The tool's rows that start with `prefix`, by their first cell: the cells after it."""
    return {
        r[1]: r[2:]
        for r in (ln.split() for ln in flops.stdout.splitlines() if ln.startswith(prefix + " "))
        if r[1] not in ("robot", "function")
    }


def test_the_makefile_imports_the_arms_the_tools_name(root):
    """The robot files the Makefile writes (ARM_FILES) are lsvd.tools.arm.FILES, in that order."""
    line = next(ln for ln in (root / "Makefile").read_text().splitlines() if "ARM_FILES :=" in ln)
    assert line.split(":=")[1].split() == [f"$(ARM)/{name}.json" for name in arm.FILES]


def test_an_imported_arm_is_the_hosts_robot(result, arms):
    """lsvd-flops builds each imported arm from lsvd.tools.arm's text (hexadecimal, through
    firmware/tools/arm.h) as the host's double build builds it from the robot file (cffi,
    lsvd_robot_from_joints): the same structured kinematics, the same mount, the same constant
    rotations of the wrist (whose flops the kinematics show)."""
    counted = {a["label"]: a for a in result["arms"]}
    assert list(counted) == [arm.label(p) for p in arms] == list(arm.FILES)
    for path in arms:
        a = counted[arm.label(path)]
        g = kernel.geometry(arm.reference_robot(path), "float64")
        assert a["structured"] is bool(g["structured"]) is True
        assert a["mounted"] is bool(g["mounted"])
        offset = float(np.abs(np.asarray(g["mount_rotation"]) - np.eye(3)).max())
        assert a["mount_offset"] == pytest.approx(offset, rel=1e-12, abs=0.0)
        assert a["pose_eval"][0] == a["pose_eval"][1] == a["kinematics"]


def _placing(robot) -> int:
    """The flops of placing the tool point in the world (lsvd_point_to_world, kinematics.c): 0
    without a mount; with a signed permutation, its negated columns and the translation's 3
    sums; with any other rotation, M p + t: 9 products and 9 sums."""
    g = kernel.geometry(robot, "float64")
    if not g["mounted"]:
        return 0
    M = np.asarray(g["mount_rotation"])
    if np.all(np.isin(M, (-1.0, 0.0, 1.0))):
        return int((M < 0).sum()) + 3
    return 18


def test_an_imported_arm_counts_as_its_preset_but_for_its_mount(result, flops, arms):
    """The imported arm's cycle against the closest preset's (lsvd.tools.arm.CLOSEST): the same
    inverse per call (the same branches: no lateral offset on either), and a cycle whose phases
    are the preset's code: the kinematics phase is the pose plus, on a mounted robot, the tool
    point placed in the world (_placing), and the phases add up to the cycle. The tool's table
    is its JSON's."""
    near = arm.CLOSEST
    printed = _printed(flops, "arm")
    robots = {arm.label(p): arm.reference_robot(p) for p in arms}
    for a in result["arms"]:
        assert a["inverse"] == result["calls"]["lsvd_inverse"][near]
        kinematics = a["phases"][1]
        placed = _placing(robots[a["label"]])
        assert kinematics[0] == kinematics[1] == a["kinematics"] + placed, a["label"]
        assert sum(m for m, _ in a["phases"]) == pytest.approx(a["mean"], abs=0.01)
        assert all(largest <= a["max"] for _, largest in a["phases"])
        cells = printed[a["label"]]
        assert cells[0] == ("yes" if a["mounted"] else "no")
        assert [int(x) for x in cells[1:3]] == [a["max"], round(a["mean"])]
        assert int(cells[4]) == a["kinematics"] and int(cells[5]) == a["generic_max"]


def test_the_ceiling_turns_back_the_arm_whose_joint_1_points_down(result, arms):
    """The KR 16-2's joint 1 turns about -z of its base: the firmware's frame 0 is the base
    turned by Rx(pi). On the floor that turn is its mount (a signed permutation: conversions
    without products); on the ceiling the importer's exact Rx(pi) cancels it: not mounted, no
    conversion, the kinematics phase the pose alone, and a cycle below the floor arm's."""
    counted = {a["label"]: a for a in result["arms"]}
    floor, ceiling = counted["kr16_2"], counted["kr16_2-ceiling"]
    assert floor["mounted"] and floor["mount_offset"] == 2.0  # Rx(pi): two entries 1 -> -1
    assert not ceiling["mounted"] and ceiling["mount_offset"] == 0.0
    assert ceiling["phases"][1][1] == ceiling["kinematics"] == floor["kinematics"]
    assert ceiling["mean"] < floor["mean"]
