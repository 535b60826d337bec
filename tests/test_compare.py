"""`make compare`: the harness on a full run of every scenario and method (fast clock, about
half a minute), the properties docs/compare.md states, and the table it holds."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from lsvd.tools import compare, docblock


@pytest.fixture(scope="module")
def everything(root, tmp_path_factory):
    out = tmp_path_factory.mktemp("compare")
    status = compare.main(["--sim", str(root / "build" / "lsvd-sim"), "--out", str(out)])
    assert status == 0
    data = json.loads((out / "compare.json").read_text())
    assert {p.name for p in out.glob("*.png")} == {
        f"compare-{name}.png" for name in data["scenarios"]
    }
    return data


@pytest.fixture(scope="module")
def results(everything):
    return everything["scenarios"]


def _m(results, scenario, method):
    return results[scenario]["methods"][method]


def test_every_scenario_meets_its_singularity(results):
    assert set(results) == {sc.name for sc in compare.scenarios()}
    for name, sc in results.items():
        lsvd = sc["methods"]["lsvd"]
        assert lsvd["region_s"] > 0, name  # the path enters a singular region
        assert set(sc["methods"]) == set(compare.METHODS), name


def test_every_method_stays_finite_and_within_the_limits(results):
    for name, sc in results.items():
        for method, m in sc["methods"].items():
            assert m["finite"] and m["within_limits"], (name, method)


def test_every_run_keeps_its_joint_accelerations(results):
    """The largest joint acceleration and jerk of every run, from its commanded rates, are
    within that joint's limits, whatever the method, except in the cycles where the tool's
    speed limits came first (the Jacobian grows faster than a joint may decelerate) and those
    after them that start outside the limits; such cycles are rare and counted."""
    for name, sc in results.items():
        for method, m in sc["methods"].items():
            assert 0.0 <= m["qddot_ratio"] <= 1.0001, (name, method, m["qddot_ratio"])
            assert 0.0 <= m["qdddot_ratio"] <= 1.001, (name, method, m["qdddot_ratio"])
            assert m["tool_first_cycles"] <= 20, (name, method, m["tool_first_cycles"])


def test_lsvd_never_halts_and_reaches_every_end_but_one(results):
    for name in results:
        m = _m(results, name, "lsvd")
        assert m["completed"] and m["halted_cycles"] == 0, name
        # grazing the PUMA 560's offset cylinder, lsvd, DLSI and wdls end off the orientation
        assert m["reached_end"] == (name != "puma560-shoulder"), name
    for method in ("lsvd", "dlsi", "wdls", "wdls-kdl", "svf"):
        assert _m(results, "puma560-shoulder", method)["ori_err_final"] > 10.0, method


def test_servo_halts_at_the_wrist_and_lsvd_does_not(results):
    for name in ("irb2000-wrist", "irb2000-wrist-near", "puma560-wrist", "puma560-wrist-near"):
        servo = _m(results, name, "servo")
        assert servo["halted_cycles"] > 900 and not servo["reached_end"], name
        assert servo["pos_err_max"] > 0.15, name
        # tuned, it moves at first and its peak error falls to 0.10-0.19 m, but it halts
        tuned = _m(results, name, "servo-tuned")
        assert tuned["scaled_cycles"] > 0 and not tuned["reached_end"], name
        assert 800 < tuned["halted_cycles"] < 900, name
        assert 0.10 < tuned["pos_err_max"] < min(0.19, servo["pos_err_max"]), name
    # an exact singularity halts it for good, tuned or not
    for name in ("paper", "zebra"):
        for row in ("servo", "servo-tuned"):
            assert _m(results, name, row)["halted_cycles"] == 1120, (name, row)


def test_at_the_singular_start_lsvd_leaves_and_servo_stays(results):
    assert _m(results, "paper", "lsvd")["leave_s"] < 0.5
    assert math.isinf(_m(results, "paper", "servo")["leave_s"])
    assert math.isinf(_m(results, "paper", "servo-tuned")["leave_s"])
    # lsvd peaks at 12.8 mm, the pseudo-inverse lower, at the speed limit and with a 17 degree
    # excursion; the damped rows peak at about 34 mm
    paper = results["paper"]["methods"]
    assert paper["pinv"]["pos_err_max"] < paper["lsvd"]["pos_err_max"] < 0.0129
    assert paper["pinv"]["speed_limited_cycles"] > 0 and paper["pinv"]["ori_err_max"] > 16.0
    for row in ("dlsi", "wdls", "wdls-kdl", "svf"):
        assert 0.033 < paper[row]["pos_err_max"] < 0.035, row
    # the Zebra-0: lsvd and pinv reach the end, the damped rows stay about 15 mm off
    zebra = results["zebra"]["methods"]
    assert zebra["lsvd"]["reached_end"] and zebra["pinv"]["reached_end"]
    for row in ("dlsi", "wdls", "wdls-kdl", "svf"):
        assert 0.014 < zebra[row]["pos_err_final"] < 0.016 and not zebra[row]["reached_end"]


def test_through_the_wrist_every_moving_method_tracks(results):
    for name in ("irb2000-wrist", "puma560-wrist"):
        for method in ("lsvd", "dlsi", "pinv", "wdls", "wdls-kdl", "svf"):
            assert _m(results, name, method)["pos_err_max"] < 0.0005, (name, method)


def test_beside_the_wrist_pinv_turns_round_it_and_lsvd_cuts_through(results):
    for name in ("irb2000-wrist-near", "puma560-wrist-near"):
        pinv, lsvd = _m(results, name, "pinv"), _m(results, name, "lsvd")
        assert pinv["q5_min_deg"] > 0.3  # the exact solution misses q5 = 0
        assert pinv["speed_limited_cycles"] > 50 and pinv["ori_err_max"] > 4.0, name
        assert lsvd["q5_min_deg"] < 0.1 and lsvd["speed_limited_cycles"] == 0, name
        assert lsvd["qdot_max"] < 0.6 and lsvd["ori_err_max"] < 1.6, name
        # the damped methods trade the joint rates for a larger position error than lsvd's
        for damped in ("dlsi", "wdls", "wdls-kdl", "svf"):
            assert 0.01 < _m(results, name, damped)["pos_err_max"] < 0.012, (name, damped)
            assert _m(results, name, damped)["pos_err_max"] > 3 * lsvd["pos_err_max"]


def test_where_lsvd_is_worse(results):
    # the paper's start: the pseudo-inverse tracks the position closer (at the speed limit)
    assert _m(results, "paper", "pinv")["pos_err_max"] < _m(results, "paper", "lsvd")["pos_err_max"]
    assert _m(results, "paper", "pinv")["speed_limited_cycles"] > 0
    # past the Zebra-0's reach: lsvd is worse than every damped method, Servo's defaults and the
    # pseudo-inverse, only the tuned Servo (which halts) worse still; its peak comes on the way
    # back (the path is farthest out at t = 4 s)
    lsvd = _m(results, "zebra0-elbow", "lsvd")
    for name in ("dlsi", "wdls", "wdls-kdl", "svf", "servo", "pinv"):
        assert _m(results, "zebra0-elbow", name)["pos_err_max"] < lsvd["pos_err_max"], name
    assert _m(results, "zebra0-elbow", "servo-tuned")["pos_err_max"] > lsvd["pos_err_max"]
    assert 4.5 < lsvd["pos_err_max_t"] < 7.0
    # the PUMA 560's elbow: the fixed-lambda WDLS closer than lsvd, lsvd than the other damped
    # rows; on the SCARA lsvd about level with them (within 1 mm)
    puma = results["puma560-elbow"]["methods"]
    assert puma["wdls"]["pos_err_max"] < puma["lsvd"]["pos_err_max"]
    for row in ("dlsi", "wdls-kdl", "svf"):
        assert puma[row]["pos_err_max"] > puma["lsvd"]["pos_err_max"], row
    assert puma["pinv"]["ori_err_max"] > 90.0
    scara = results["scara-elbow"]["methods"]
    for row in ("dlsi", "wdls", "wdls-kdl", "svf"):
        assert abs(scara[row]["pos_err_max"] - scara["lsvd"]["pos_err_max"]) < 0.001, row
    # grazing the PUMA 560's offset cylinder: every damped row peaks lower
    for damped in ("dlsi", "wdls", "wdls-kdl", "svf"):
        assert (
            _m(results, "puma560-shoulder", damped)["pos_err_max"]
            < _m(results, "puma560-shoulder", "lsvd")["pos_err_max"]
        )
    # near the irb2000's base axis the pseudo-inverse is exact, lsvd within a millimetre
    assert _m(results, "irb2000-shoulder", "pinv")["pos_err_max"] < 1e-4
    assert _m(results, "irb2000-shoulder", "lsvd")["pos_err_max"] < 0.001


def test_the_three_placements_of_one_damping(results):
    """DLSI, KDL's WDLS and filtering: peak position errors within 0.6 mm of each other on every
    path where no two singular values are below 0.04 at once; on the Zebra-0's path, two below
    0.04 in 280 cycles, DLSI and KDL's WDLS still within 0.6 mm, filtering's peak 6.3 mm above
    both, its orientation error the largest (6.2 degrees), then KDL's (3.1), then DLSI's (1.1);
    on every other path filtering's run is KDL's figure for figure. All three act in the same
    share of cycles of a run (sigma_min < 0.04)."""
    for name, sc in results.items():
        m = sc["methods"]
        peaks = [m[row]["pos_err_max"] for row in ("dlsi", "wdls-kdl", "svf")]
        assert m["dlsi"]["acts_frac"] == m["wdls-kdl"]["acts_frac"] == m["svf"]["acts_frac"]
        if name == "zebra":
            assert m["svf"]["two_small_cycles"] == 280
            assert abs(peaks[0] - peaks[1]) < 0.0006
            assert 0.0062 < peaks[2] - max(peaks[:2]) < 0.0065, peaks
            ori = [m[row]["ori_err_max"] for row in ("svf", "wdls-kdl", "dlsi")]
            assert ori == sorted(ori, reverse=True) and ori[0] > 6.0 and ori[2] < 1.5, ori
        else:
            assert max(peaks) - min(peaks) < 0.0006, name
            assert m["svf"]["two_small_cycles"] == 0, name
            svf, kdl = dict(m["svf"]), dict(m["wdls-kdl"])
            for k in ("command", "exec_us_p50", "exec_us_max"):
                svf.pop(k), kdl.pop(k)
            assert svf == kdl, name


def test_servo_tuned_for_each_arm(everything, results):
    """The tuned thresholds, their rule and values in the JSON, each above Servo's defaults;
    where tuning helps (the irb2000's shoulder: it reaches the end within 4.2 mm, scaled every
    cycle) and where it hurts (every elbow path, which the defaults finish: it halts for good,
    71-124 mm off, the step before the halt still scaled by about 0.6 on the Zebra-0 and the
    PUMA 560; the PUMA 560's shoulder, lost by 0.33 m)."""
    tuned = everything["servo_tuned"]
    assert set(tuned) == {"irb2000", "puma560", "scara", "zebra0"}
    for robot, t in tuned.items():
        assert (t["lower"], t["hard_stop"]) == compare.servo_thresholds(robot)
        assert t["lower"] > 17.0 and t["hard_stop"] > 30.0, robot
    assert tuned["irb2000"] == {"lower": 22.9, "hard_stop": 148.0}
    assert tuned["zebra0"] == {"lower": 93.2, "hard_stop": 609.0}
    assert "75th and 95th percentiles" in everything["servo_tuned_rule"]
    cmd = _m(results, "paper", "servo-tuned")["command"]
    assert "--servo-lower 22.9 --servo-hard-stop 148" in cmd
    shoulder = _m(results, "irb2000-shoulder", "servo-tuned")
    assert shoulder["reached_end"] and shoulder["pos_err_max"] < 0.0043
    assert shoulder["scaled_cycles"] == 1120 and shoulder["halted_cycles"] == 0
    assert not _m(results, "irb2000-shoulder", "servo")["reached_end"]
    for name in ("zebra0-elbow", "puma560-elbow", "scara-elbow"):
        default, t = _m(results, name, "servo"), _m(results, name, "servo-tuned")
        assert default["reached_end"] and default["halted_cycles"] == 0, name
        assert not t["reached_end"] and t["halted_cycles"] > 500, name
        assert 0.071 < t["pos_err_final"] < 0.125, name
    for name in ("zebra0-elbow", "puma560-elbow"):
        assert 0.55 < _m(results, name, "servo-tuned")["scale_before_halt"] < 0.65, name
    t = _m(results, "puma560-shoulder", "servo-tuned")
    assert t["pos_err_max"] > 0.3 and t["halted_cycles"] > 0 and not t["reached_end"]


def test_the_size_of_each_region(everything, results):
    """lsvd's wrist region is |q5| < 16.3 degrees whatever the other joints; sigma_min < 0.04 is a
    median of 5.5 (irb2000), 9.2 (PUMA 560), 3.4 (SCARA) and 20.8 degrees (Zebra-0, at least
    13.7 in three configurations of four); the fixed-lambda WDLS acts everywhere (every cycle of
    every run); the pseudo-inverse at q5 = 0 only; Servo's defaults scale within 18.3 and halt
    within 10.0 degrees on the irb2000, tuned 13.2 and 2.0."""
    w = everything["wrist_half_width_deg"]
    assert set(w) == {"irb2000", "puma560", "scara", "zebra0"}
    for robot, rows in w.items():
        assert rows["lsvd"]["p25"] == rows["lsvd"]["median"] == rows["lsvd"]["p75"] == 16.3
        assert rows["wdls"]["median"] == rows["wdls"]["p25"] == 90.0, robot
        assert rows["pinv"]["p75"] == 0.1, robot
        for row in ("wdls-kdl", "svf"):
            assert rows[row] == rows["dlsi"], (robot, row)
    medians = {robot: round(rows["dlsi"]["median"], 1) for robot, rows in w.items()}
    assert medians == {"irb2000": 5.5, "puma560": 9.2, "scara": 3.4, "zebra0": 20.8}
    assert round(w["zebra0"]["dlsi"]["p25"], 1) == 13.7
    assert 2.8 < w["irb2000"]["lsvd"]["median"] / w["irb2000"]["dlsi"]["median"] < 3.2
    servo, tuned = w["irb2000"]["servo"], w["irb2000"]["servo-tuned"]
    assert (round(servo["median"], 1), round(servo["halt_median"], 1)) == (18.3, 10.0)
    assert (round(tuned["median"], 1), round(tuned["halt_median"], 1)) == (13.2, 2.0)
    for name, sc in results.items():
        assert sc["methods"]["wdls"]["acts_frac"] == 1.0, name
        assert sc["methods"]["pinv"]["acts_frac"] < 0.01, name
        assert 0.0 < sc["methods"]["dlsi"]["acts_frac"] <= 1.0, name


def test_the_elbow_restricted_variant_stops_in_the_elbow_region(results):
    for name in ("zebra0-elbow", "puma560-elbow", "scara-elbow"):
        m = _m(results, name, "lsvd-elbow-restricted")
        assert not m["completed"] and m["faults"].get("5", 0) > 0, name


def test_the_docs_table_is_the_committed_runs(root):
    data = json.loads((root / "bench" / "compare" / "compare.json").read_text())
    assert docblock.extract(compare.DOCS, "compare") == compare.table(data)
    assert docblock.extract(compare.DOCS, "compare-regions") == compare.widths_table(data)
    assert set(data["scenarios"]) == {sc.name for sc in compare.scenarios()}


def test_the_committed_runs_are_what_this_code_produces(root, everything):
    """bench/compare/compare.json (and so docs/compare.md's table, checked against it above) is
    what today's firmware and simulator produce: every figure but the timings, regenerated by
    the fixture's full run, equals the committed one. A change to the controller that moves a
    figure fails here until `make compare` is run again."""
    committed = json.loads((root / "bench" / "compare" / "compare.json").read_text())
    timings = {"exec_us_p50", "exec_us_max"}
    for key in ("settings", "servo_tuned", "wrist_half_width_deg", "methods"):
        assert everything[key] == committed[key], key
    assert everything["scenarios"].keys() == committed["scenarios"].keys()
    for name, sc in everything["scenarios"].items():
        assert sc["methods"].keys() == committed["scenarios"][name]["methods"].keys(), name
        for method, m in sc["methods"].items():
            old = committed["scenarios"][name]["methods"][method]
            for k, v in m.items():
                if k in timings:
                    continue
                if isinstance(v, float) and math.isnan(v):
                    assert isinstance(old[k], float) and math.isnan(old[k]), (name, method, k)
                elif isinstance(v, float):
                    assert v == pytest.approx(old[k], rel=1e-9, abs=1e-12), (name, method, k)
                else:
                    assert v == old[k], (name, method, k)


def test_the_second_order_rows_decay_as_eq_21_says(results):
    """Every scenario has second-order rows, and eq. (21) holds outside the regions: the double
    pole fitted to the decay of the position and the orientation error of each is the designed
    exp(-K dt) to 1e-3 (the float build's rounding), the fit within 1% of the initial error."""
    for name, sc in results.items():
        for row in compare.SECOND_ORDER:
            m = sc["methods"][row]
            assert m["decay_at"], (name, row)
            for z in (m["decay_z"], m["decay_z_orientation"]):
                assert abs(z - m["decay_z_design"]) < 1e-3, (name, row, z)
            assert m["decay_residual"] < 0.01, (name, row)


def test_the_fit_finds_a_known_pole():
    """fit_pole recovers the pole of a sampled (c1 + c2 k) z^k and of a pure exponential."""
    k = np.arange(60)
    for z, c1, c2 in ((0.8669, 1.0, 0.133), (0.7, 2.0, 0.1), (0.95, 1.0, 0.0)):
        got, residual = compare.fit_pole((c1 + c2 * k) * z**k)
        assert abs(got - z) < 1e-6 and residual < 1e-6, (z, got)


def test_where_the_second_order_tracks_closer_and_where_not(results):
    """docs/compare.md's statements of the second order over the local inverse: closer than the
    first on the paper's and the Zebra-0's paths and at every elbow; worse beside the irb2000's
    wrist and through the PUMA 560's shoulder offset, by far the most there."""

    def peak(name, row):
        return _m(results, name, row)["pos_err_max"]

    for name in ("paper", "zebra", "zebra0-elbow", "puma560-elbow", "scara-elbow"):
        assert peak(name, "lsvd-clik2") < peak(name, "lsvd"), name
    ratios = {
        name: peak(name, "lsvd-clik2") / peak(name, "lsvd")
        for name in ("irb2000-wrist-near", "puma560-shoulder")
    }
    assert min(ratios.values()) > 1.0, ratios
    assert ratios["puma560-shoulder"] == max(
        peak(n, "lsvd-clik2") / peak(n, "lsvd") for n in results
    ), ratios
