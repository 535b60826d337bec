"""`make flops`: the shipped kernel, executed with a counting real_t, against the paper."""

from __future__ import annotations

import json
import subprocess

import pytest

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
def flops(root):
    proc = subprocess.run(
        [str(root / "build" / "lsvd-flops"), "--samples", "50000"],
        capture_output=True,
        text=True,
        check=False,
    )
    return proc


def test_no_count_exceeds_the_paper(flops):
    """Exit 0 when every count is within the paper's and every cycle within its goal, 3 when
    only a cycle is above its goal (the tool fails on it, as the goal asks; never 1 here)."""
    result = json.loads(flops.stdout.strip().splitlines()[-1])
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


def test_counts_are_the_expected_branches(flops):
    """The PKS meets the paper exactly; the SCARA's C2 is 2, not the printed 3 (errata.md#e5)."""
    result = json.loads(flops.stdout.strip().splitlines()[-1])
    assert result["pks_worst"] == 54
    assert result["pks_elbow_restricted"] == 48
    lines = [ln.split() for ln in flops.stdout.splitlines() if ln.startswith("scara ")]
    c2 = {int(cols[4]) for cols in lines}
    assert c2 == {2}


def test_the_docs_table_is_what_the_tool_counts(root, flops):
    """Every row of the flop table in docs/algorithm.md is a row the tool printed."""
    counted = {}
    for ln in flops.stdout.splitlines():
        cols = ln.split()
        if len(cols) >= 7 and cols[3:7] and all(c.isdigit() for c in cols[3:7]):
            counted[(cols[0], cols[1], cols[2])] = tuple(int(c) for c in cols[3:7])
    text = (root / "docs" / "algorithm.md").read_text()
    table = text[text.index('<a id="flops">') :].split("\n\n|", 1)[1].split("\n\n", 1)[0]
    rows = [r.strip("|").split("|") for r in ("|" + table).splitlines()[2:]]
    assert len(rows) >= 10
    for cells in rows:
        robot, method, regions = (c.strip() for c in cells[:3])
        key = regions.replace("(worst)", "").replace(" ", "")
        shown = tuple(int(c.strip().strip("*")) for c in cells[3:7])
        assert counted[(robot, method, key)] == shown, (robot, method, regions)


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


def test_the_whole_cycle_is_counted_for_every_preset(flops):
    """The cycle of every preset is counted (its kinematics, error, shaping, inverse, limits)
    with the structured kinematics and with the generic ones, run for run: the structured
    kinematics cost less than a ninth of the product of exponentials, and the worst cycle is
    cheaper by just that."""
    result = json.loads(flops.stdout.strip().splitlines()[-1])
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


def _printed(flops, prefix: str) -> dict[str, list[str]]:
    """The tool's rows that start with `prefix`, by robot: the cells after the name."""
    return {
        r[1]: r[2:]
        for r in (ln.split() for ln in flops.stdout.splitlines() if ln.startswith(prefix + " "))
        if r[1] != "robot"
    }


def _doc_rows(root, header: str) -> list[list[str]]:
    """The body rows of the docs/algorithm.md table whose header starts with `header`."""
    text = (root / "docs" / "algorithm.md").read_text()
    table = text[text.index(header) :].split("\n\n", 1)[0]
    return [[c.strip() for c in r.strip("|").split("|")] for r in table.splitlines()[2:]]


def test_the_cycle_table_is_what_the_tool_counts(root, flops):
    """Every row of the whole-cycle table in docs/algorithm.md is what the tool printed."""
    printed = {
        robot: [int(x) for x in cells[:7]] for robot, cells in _printed(flops, "cycle").items()
    }
    text = (root / "docs" / "algorithm.md").read_text()
    table = text[text.index('<a id="cycle">') :].split("\n\n|", 1)[1].split("\n\n", 1)[0]
    rows = [[c.strip() for c in r.strip("|").split("|")] for r in ("|" + table).splitlines()[2:]]
    assert {r[0] for r in rows} == set(printed)
    result = json.loads(flops.stdout.strip().splitlines()[-1])
    for r in rows:
        assert [int(c) for c in r[1:8]] == printed[r[0]], r[0]
        worst, mean, kinematics, _, _, through_joints = printed[r[0]][:6]
        assert through_joints == result[f"cycle_{r[0]}_through_joints"], r[0]
        # the cycle up to its joint bounds: more than its kinematics, at most the whole cycle
        assert kinematics < through_joints <= worst and mean <= worst, r[0]


def test_the_phase_table_is_what_the_tool_counts(root, flops):
    """The table of where the cycle's flops go (docs/algorithm.md) is what the tool printed, and
    its phases agree with the tool's other counts: the kinematics inside the cycle cost exactly
    what the pose alone costs at the home pose (no branch on the configuration in them, the
    region tests included), the inverse at most the kernel's worst case and v_w."""
    printed = {
        robot: [[int(x) for x in cell.split("/")] for cell in cells]
        for robot, cells in _printed(flops, "phase").items()
    }
    result = json.loads(flops.stdout.strip().splitlines()[-1])
    rows = _doc_rows(root, "| robot | reading |")
    presets = {"irb2000", "zebra0", "scara", "puma560", "irb140", "kr5"}
    assert {r[0] for r in rows} == set(printed) == presets
    for r in rows:
        assert [[int(x) for x in c.split("/")] for c in r[1:]] == printed[r[0]], r[0]
    for robot, phases in printed.items():
        kinematics, inverse = phases[1], phases[5]
        home = result[f"cycle_{robot}_kinematics"]
        assert kinematics[0] == kinematics[1] == home, robot
        kernel = result.get(f"{robot}_worst", result["scara_worst"])
        assert 0 < inverse[0] <= inverse[1] <= kernel + 12, robot  # v_w: 12 flops
        assert all(largest <= result[f"cycle_{robot}_max"] for _, largest in phases)


def test_the_lean_cycle_table_is_what_the_tool_counts(root, flops):
    """The table of the exact cycles (docs/algorithm.md: no singular region, no limit acting) is
    what the tool printed; there are such cycles on every preset's bent-wrist path, their median
    is at most their largest, which is at most the path's worst, and an exact cycle costs no more
    than a cycle of the default path at its worst."""
    printed = {
        robot: [int(x) for x in cells[:5]] for robot, cells in _printed(flops, "lean").items()
    }
    result = json.loads(flops.stdout.strip().splitlines()[-1])
    rows = _doc_rows(root, "| robot | exact cycles |")
    assert (
        {r[0] for r in rows}
        == set(printed)
        == {"irb2000", "zebra0", "scara", "puma560", "irb140", "kr5"}
    )
    for r in rows:
        assert [int(c) for c in r[1:]] == printed[r[0]], r[0]
    for robot, (exact, median, largest, path_max, goal) in printed.items():
        lean = result[f"lean_{robot}"]
        assert (lean["exact"], lean["median"], lean["max"], lean["path_max"]) == (
            exact,
            median,
            largest,
            path_max,
        )
        assert exact > 0 and 0 < median <= largest <= path_max, robot
        assert largest <= result[f"cycle_{robot}_max"], robot
        assert goal == result[f"cycle_{robot}_goal"], robot
