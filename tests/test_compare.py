"""`make compare`: the harness on a full run of every scenario and method (fast clock, about
half a minute), the properties docs/compare.md states, and the table it holds."""

from __future__ import annotations

import json
import math

import pytest
from lsvd import compare, docblock


@pytest.fixture(scope="module")
def results(root, tmp_path_factory):
    out = tmp_path_factory.mktemp("compare")
    status = compare.main(["--sim", str(root / "build" / "lsvd-sim"), "--out", str(out)])
    assert status == 0
    data = json.loads((out / "compare.json").read_text())
    assert {p.name for p in out.glob("*.png")} == {
        f"compare-{name}.png" for name in data["scenarios"]
    }
    return data["scenarios"]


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
    """The largest joint acceleration of every run, from its commanded rates, is within that
    joint's limit, whatever the method; above it only where the tool speed limit comes first
    (the Jacobian grows faster than a joint may decelerate: the pseudo-inverse at the PUMA 560's
    shoulder, 2% over), and by at most 3%."""
    over = []
    for name, sc in results.items():
        for method, m in sc["methods"].items():
            assert 0.0 <= m["qddot_ratio"] <= 1.03, (name, method, m["qddot_ratio"])
            if m["qddot_ratio"] > 1.0001:
                assert m["speed_limited_cycles"] > 0, (name, method)
                over.append((name, method))
    assert len(over) <= 2, over


def test_lsvd_never_halts_and_reaches_every_end_but_one(results):
    for name in results:
        m = _m(results, name, "lsvd")
        assert m["completed"] and m["halted_cycles"] == 0, name
        # grazing the PUMA 560's offset cylinder, lsvd, DLSI and wdls end off the orientation
        assert m["reached_end"] == (name != "puma560-shoulder"), name
    for method in ("lsvd", "dlsi", "wdls"):
        assert _m(results, "puma560-shoulder", method)["ori_err_final"] > 10.0, method


def test_servo_halts_at_the_wrist_and_lsvd_does_not(results):
    for name in ("irb2000-wrist", "irb2000-wrist-near", "puma560-wrist", "puma560-wrist-near"):
        servo = _m(results, name, "servo")
        assert servo["halted_cycles"] > 900 and not servo["reached_end"], name
        assert servo["pos_err_max"] > 0.15, name
    # an exact singularity halts it for good
    for name in ("paper", "zebra"):
        assert _m(results, name, "servo")["halted_cycles"] == 1120, name


def test_at_the_singular_start_lsvd_leaves_and_servo_stays(results):
    assert _m(results, "paper", "lsvd")["leave_s"] < 0.5
    assert math.isinf(_m(results, "paper", "servo")["leave_s"])


def test_through_the_wrist_every_moving_method_tracks(results):
    for name in ("irb2000-wrist", "puma560-wrist"):
        for method in ("lsvd", "dlsi", "pinv", "wdls"):
            assert _m(results, name, method)["pos_err_max"] < 0.0005, (name, method)


def test_beside_the_wrist_pinv_turns_round_it_and_lsvd_cuts_through(results):
    for name in ("irb2000-wrist-near", "puma560-wrist-near"):
        pinv, lsvd = _m(results, name, "pinv"), _m(results, name, "lsvd")
        assert pinv["q5_min_deg"] > 0.3  # the exact solution misses q5 = 0
        assert pinv["speed_limited_cycles"] > 50 and pinv["ori_err_max"] > 4.0, name
        assert lsvd["q5_min_deg"] < 0.1 and lsvd["speed_limited_cycles"] == 0, name
        assert lsvd["qdot_max"] < 0.6 and lsvd["ori_err_max"] < 1.6, name
        # the damped methods trade the joint rates for a larger position error than lsvd's
        for damped in ("dlsi", "wdls"):
            assert _m(results, name, damped)["pos_err_max"] > 0.01, (name, damped)
            assert _m(results, name, damped)["pos_err_max"] > 3 * lsvd["pos_err_max"]


def test_where_lsvd_is_worse(results):
    # the paper's start: the pseudo-inverse tracks the position closer (at the speed limit)
    assert _m(results, "paper", "pinv")["pos_err_max"] < _m(results, "paper", "lsvd")["pos_err_max"]
    assert _m(results, "paper", "pinv")["speed_limited_cycles"] > 0
    # past the Zebra-0's reach: lsvd is worse than every damped method, only the pseudo-inverse
    # (held to the joint accelerations) worse still; its peak comes on the way back (the path
    # is farthest out at t = 4 s)
    lsvd = _m(results, "zebra0-elbow", "lsvd")
    for name in ("dlsi", "wdls", "servo"):
        assert _m(results, "zebra0-elbow", name)["pos_err_max"] < lsvd["pos_err_max"], name
    assert _m(results, "zebra0-elbow", "pinv")["pos_err_max"] > lsvd["pos_err_max"]
    assert 4.5 < lsvd["pos_err_max_t"] < 7.0
    # grazing the PUMA 560's offset cylinder: both damped methods peak lower
    for damped in ("dlsi", "wdls"):
        assert (
            _m(results, "puma560-shoulder", damped)["pos_err_max"]
            < _m(results, "puma560-shoulder", "lsvd")["pos_err_max"]
        )
    # near the irb2000's base axis the pseudo-inverse is exact, lsvd within a millimetre
    assert _m(results, "irb2000-shoulder", "pinv")["pos_err_max"] < 1e-4
    assert _m(results, "irb2000-shoulder", "lsvd")["pos_err_max"] < 0.001


def test_the_elbow_restricted_variant_stops_in_the_elbow_region(results):
    for name in ("zebra0-elbow", "puma560-elbow", "scara-elbow"):
        m = _m(results, name, "lsvd-elbow-restricted")
        assert not m["completed"] and m["faults"].get("5", 0) > 0, name


def test_the_docs_table_is_the_committed_runs(root):
    data = json.loads((root / "bench" / "compare" / "compare.json").read_text())
    assert docblock.extract(compare.DOCS, "compare") == compare.table(data)
    assert set(data["scenarios"]) == {sc.name for sc in compare.scenarios()}
