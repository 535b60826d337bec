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


def test_lsvd_never_halts_and_reaches_every_end(results):
    for name in results:
        m = _m(results, name, "lsvd")
        assert m["completed"] and m["reached_end"] and m["halted_cycles"] == 0, name


def test_servo_halts_at_the_wrist_and_lsvd_does_not(results):
    for name in ("irb2000-wrist", "irb2000-wrist-near", "puma560-wrist", "puma560-wrist-near"):
        servo = _m(results, name, "servo")
        assert servo["halted_cycles"] > 100 and not servo["reached_end"], name
        assert servo["pos_err_max"] > 10 * _m(results, name, "lsvd")["pos_err_max"], name


def test_at_the_singular_start_lsvd_leaves_and_servo_stays(results):
    assert _m(results, "paper", "lsvd")["leave_s"] < 0.5
    assert math.isinf(_m(results, "paper", "servo")["leave_s"])


def test_pinv_needs_the_joint_speed_limit_near_the_wrist_and_lsvd_does_not(results):
    for name in ("irb2000-wrist-near", "puma560-wrist-near"):
        assert _m(results, name, "pinv")["speed_limited_cycles"] > 20, name
        assert _m(results, name, "lsvd")["speed_limited_cycles"] == 0, name
        # and the damped methods trade that for a larger position error than lsvd's
        for damped in ("dlsi", "wdls"):
            assert (
                _m(results, name, damped)["pos_err_max"]
                > 2 * _m(results, name, "lsvd")["pos_err_max"]
            ), (name, damped)


def test_where_lsvd_is_worse(results):
    # the paper's start: the pseudo-inverse tracks the position closer (at the speed limit)
    assert _m(results, "paper", "pinv")["pos_err_max"] < _m(results, "paper", "lsvd")["pos_err_max"]
    # reaching past the Zebra-0's boundary: both damped methods track closer than lsvd, whose
    # peak comes as the target returns inwards (the path is farthest out at t = 2 s)
    lsvd = _m(results, "zebra0-elbow", "lsvd")
    for damped in ("dlsi", "wdls"):
        assert _m(results, "zebra0-elbow", damped)["pos_err_max"] < lsvd["pos_err_max"]
    assert 2.5 < lsvd["pos_err_max_t"] < 4.0


def test_the_elbow_restricted_variant_stops_in_the_elbow_region(results):
    for name in ("zebra0-elbow", "puma560-elbow", "scara-elbow"):
        m = _m(results, name, "lsvd-elbow-restricted")
        assert not m["completed"] and m["faults"].get("5", 0) > 0, name


def test_the_docs_table_is_the_committed_runs(root):
    data = json.loads((root / "bench" / "compare" / "compare.json").read_text())
    assert docblock.extract(compare.DOCS, "compare") == compare.table(data)
    assert set(data["scenarios"]) == {sc.name for sc in compare.scenarios()}
