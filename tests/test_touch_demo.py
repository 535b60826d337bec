"""The touch demonstration (make touch, host/lsvd/tools/touch.py) and lsvd-sim's options of the
hybrid law: the options' refusals; the admittance loop against a pure spring decays by
1 - K_f k dt per sample, the sampled law of force.h, with the simulator's default gain (half the
stability bound); the tool's short runs (the fast clock, the seeded noise: deterministic) meet
the physics it measures: the force settles to the setpoint within its noise, the stroke keeps
its path, the guard trips in the first cycle above its bound with the force the box's spring,
damper and the table's friction give there, and the arm at rest reads k d; and the committed
docs block is what the committed JSON renders."""

from __future__ import annotations

import json

import numpy as np
import pytest
from lsvd.tools import docblock, touch
from simrun import SIM, log_rows, sim

HYBRID = ["--force-axes", "z", "--force-frame", "world", "--force-setpoint", "0,0,-10"]
HYBRID += ["--force-stiffness-max", "1e5"]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--force-axes", "z"], "--force-axes needs --force-setpoint FX,FY,FZ (N), got 'nothing'"),
        (["--force-axes", "zz", "--force-setpoint", "0,0,1"], "some of x, y, z, each once"),
        (["--force-axes", "w"], "some of x, y, z, each once, got 'w'"),
        (["--force-gain", "1e-4"], "the hybrid law's options need --force-axes"),
        ([*HYBRID, "--force-frame", "base"], "--force-frame is tool or world, got 'base'"),
        (["--force-axes", "z", "--force-setpoint", "0,0,1"], "needs --force-stiffness-max K"),
        ([*HYBRID, "--force-setpoint", "1,0,0"], "needs a --force-setpoint that is not 0"),
        ([*HYBRID, "--force-gain", "0.0015"], "--force-gain 0.0015 is outside the controller's"),
        ([*HYBRID, "--force-gain", "0.0015"], "--force-gain * --force-stiffness-max / --rate-hz"),
        ([*HYBRID, "--release-force", "2"], "--release-force 2 must be below --contact-force (1)"),
        ([*HYBRID, "--approach-speed", "2"], "--approach-speed 2 is outside the controller's"),
        ([*HYBRID, "--release-cycles", "0"], "--release-cycles 0: must be in [1, 1000]"),
    ],
)
def test_bad_hybrid_options_are_refused(args, message):
    r = sim(*args)
    assert r.code == 2, r.stderr
    assert message in r.stderr, r.stderr
    assert "(try lsvd-sim --help)" in r.stderr
    assert r.stdout == ""


@pytest.mark.parametrize("k", [1e4, 1e5])
def test_the_force_error_decays_by_one_less_kf_k_dt_per_sample(tmp_path, k):
    """The arm holds above a pure spring (no damping, no friction; an ideal sensor) and presses
    10 N: after the touch's sample, which stops the axis and reads the same again, the error
    F_d - F shrinks by 1 - K_f k dt each sample, K_f the default
    half of the bound rate / stiffness_max (while the error is large against the float
    firmware's resolution of the pose), and the force settles at the setpoint."""
    z = touch.START[2] - touch.GAP
    log = tmp_path / "press.csv"
    args = ["--robot", "irb2000", "--q0-deg", touch.Q0, "--scenario", "line"]
    args += ["--path-velocity", "0,0,0", "--duration", "2", *HYBRID, "--log", str(log)]
    args += ["--contact", f"plane:z={z:.8g},k={k:g},c=0,mu=0", "--ft-noise", "0,0"]
    r = sim(*args, "--ft-bias", "0,0,0,0,0,0", "--quiet")
    assert r.code == 0, r.stderr
    f = np.array([row["cfz"] for row in log_rows(log)])
    touched = int(np.argmax(f >= 1.0))  # --contact-force's default: the law's touch
    first = touched + 1  # the touch's sample stops the axis (force.h): the same reading again
    assert f[first] == f[touched]
    err = touch.SETPOINT - f[first + 1 : first + 12]
    quantum = 2.4e-7 * k  # N: the float firmware's step of a pose near z = 2.3 m, times k
    err = err[np.abs(err) > 10 * quantum]
    pole = 1.0 - 0.5 * touch.RATE / 1e5 * k / touch.RATE
    assert len(err) >= 3
    np.testing.assert_allclose(err[1:], pole * err[:-1], rtol=0, atol=2 * quantum)
    assert f[-1] == pytest.approx(touch.SETPOINT, rel=1e-3)
    assert (f[touched:] > 0.0).all()


@pytest.fixture(scope="module")
def short(tmp_path_factory):
    out = tmp_path_factory.mktemp("touch")
    assert touch.main(["--sim", str(SIM), "--out", str(out), "--short"]) == 0
    return json.loads((out / "touch.json").read_text())


def test_on_both_tables_the_force_settles_and_the_stroke_keeps_its_path(short):
    """After five time constants the normal force's mean is the setpoint to the tare's error
    (the path moves from the first sample on, so the tare's mean is one reading: three of the
    sensor's 0.1 N standard deviations), its RMS error within the goal of 5%, and the
    tangential error within 1 mm."""
    for name in ("table-1e4", "table-1e5"):
        m = short["cases"][name]
        assert m["force_mean_n"] == pytest.approx(touch.SETPOINT, abs=0.3), name
        assert m["force_rms_pct"] < touch.GOALS["force_rms_pct"], name
        assert m["path_rms_mm"] < touch.GOALS["path_rms_mm"], name
        assert m["contact_t"] == pytest.approx(touch.GAP / 0.02, abs=2 / touch.RATE), name
    assert short["cases"]["table-1e4"]["contact_lost_samples"] == 0


def test_the_guard_trips_at_the_box_with_the_force_its_law_gives(short):
    """The first cycle above 30 N is the FORCE_LIMIT one, and its force is k d + c v + mu N to
    the speed's one-sample difference; at rest the box reads k d. The stop latches: no cycle
    after the trip runs the path again, and the peak is the trip's own reading."""
    b = short["cases"]["box"]
    assert b["resumed_cycles"] == 0 and b["peak_n"] == b["force_at_trip_n"]
    assert b["force_before_trip_n"] <= touch.FORCE_MAX < b["force_at_trip_n"]
    assert b["force_at_trip_n"] == pytest.approx(b["predicted_at_trip_n"], rel=0.03)
    assert b["final_n"] == pytest.approx(b["predicted_final_n"], rel=0.01)
    assert b["cycles_to_rest"] >= 1


def test_the_docs_block_is_the_committed_json():
    data = json.loads((touch.OUT / "touch.json").read_text())
    assert docblock.extract(touch.DOCS, "touch") == touch.render(data)
    for case in touch.cases():
        assert data["cases"][case.name]["command"] == "build/lsvd-sim " + " ".join(case.args())
