"""lsvd-sim as a real process: deadline and abort, clock modes, limits, the paper's scenario."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from lsvd import Robot, eds, kernel
from lsvd.controller import PAPER_Q0_DEG, Controller, closed_loop
from simrun import log_rows, read_log, sim

PERIOD_US = 1e6 / 140.0
SUMMARY_KEYS = {
    "cycles",
    "aborted",
    "abort_cycle",
    "exit_reason",
    "exec_us_p50",
    "exec_us_p99",
    "exec_us_max",
    "exec_cycles_max",
    "deadline_us",
    "period_us_mean",
    "period_us_max",
    "regions_seen",
    "pos_err_max",
    "pos_err_final",
    "ori_err_max",
}


def test_fast_mode_100k_cycles_no_overrun_consistent_statistics():
    r = sim("--duration", "715", "--quiet")  # 100,100 cycles
    assert r.code == 0, r.stderr
    s = r.summary
    assert SUMMARY_KEYS <= s.keys()
    assert s["cycles"] == 100_100 and not s["aborted"] and s["abort_cycle"] == -1
    assert s["exit_reason"] == "completed"
    assert 0 < s["exec_us_p50"] <= s["exec_us_p99"] <= s["exec_us_max"]
    # the max in microseconds is the max in cycles at the calibrated counter rate
    assert s["exec_us_max"] == pytest.approx(1e6 * s["exec_cycles_max"] / s["counter_hz"], rel=1e-3)
    assert s["faults"] == {}
    # on a shared machine the host may preempt a call: then it went over the deadline, was
    # replayed within it and counted, never hidden (and the run did not abort)
    assert (s["exec_us_max"] > s["deadline_us"]) <= (s["preempted_calls"] >= 1)


@pytest.mark.parametrize("k", [0, 57, 500])
def test_injected_overrun_aborts_at_that_cycle_and_the_robot_stays(tmp_path, k):
    log = tmp_path / "run.csv"
    r = sim("--inject-overrun-at", str(k), "--post-abort-cycles", "50", "--log", str(log))
    assert r.code == 3, r.stdout + r.stderr
    s = r.summary
    assert s["aborted"] and s["abort_cycle"] == k and s["cycles"] == k + 1
    assert s["exit_reason"] == "deadline_overrun"
    assert s["exec_us_max"] > s["deadline_us"]
    assert "ABORTED" in r.stdout
    rows = log_rows(log)
    assert [int(row["status"]) for row in rows[k:]] == [-2] + [-1] * 50
    stopped = [[row[f"q{j}"] for j in range(1, 7)] for row in rows[k:]]
    assert all(q == stopped[0] for q in stopped), "the joints moved after the abort"
    # the plant holds double positions, the log shows the float32 encoder reading
    np.testing.assert_allclose(s["final_q"], stopped[0], rtol=0, atol=1e-6)
    # and before the abort they were moving
    if k > 10:
        assert rows[k - 10]["q1"] != rows[k]["q1"] or rows[k - 10]["q2"] != rows[k]["q2"]


def test_a_host_preemption_is_counted_not_aborted_unless_wall_clock_is_asked_for():
    """A call that overruns in wall time but not in the thread's CPU time was preempted by the
    host operating system: counted; --deadline-clock wall aborts on it like strict hardware."""
    r = sim("--duration", "1", "--inject-preemption-at", "30", "--quiet")
    assert r.code == 0 and not r.summary["aborted"]
    assert r.summary["preempted_calls"] == 1
    assert r.summary["exec_us_max"] > r.summary["deadline_us"]
    r = sim(
        "--duration", "1", "--inject-preemption-at", "30", "--deadline-clock", "wall", "--quiet"
    )
    assert r.code == 3 and r.summary["abort_cycle"] == 30


def test_a_tighter_deadline_is_honoured():
    loose = sim("--duration", "2", "--quiet")
    assert loose.code == 0
    # a deadline below the measured median call time must abort, at the first call that misses
    tight = loose.summary["exec_us_p50"] / 4
    r = sim("--duration", "2", "--deadline-us", f"{tight:.6f}", "--quiet")
    assert r.code == 3
    assert r.summary["deadline_us"] == pytest.approx(tight, abs=1e-1)
    assert r.summary["exec_us_max"] > r.summary["deadline_us"]
    assert r.summary["cycles"] == r.summary["abort_cycle"] + 1


def test_realtime_mode_keeps_the_140_hz_grid():
    """Absolute-time sleeps on a fixed grid: however late the host wakes the loop (this shared
    machine's hypervisor takes tens of milliseconds at times), every cycle starts on a slot of the
    1/140 s grid, and slots the loop woke too late for are counted as missed, not shifted. So
    the time from the first to the last cycle is (cycles - 1 + missed) periods, up to the lateness
    of those two wake-ups (under a period each unless they were counted as missed)."""
    r = sim("--clock", "realtime", "--duration", "2.5", "--quiet", "--stall-max", "0", timeout=30)
    assert r.code == 0, r.stderr
    s = r.summary
    assert s["cycles"] == 350
    span = s["period_us_mean"] * (s["cycles"] - 1)
    slots = (s["cycles"] - 1 + s["missed_periods"]) * PERIOD_US
    assert abs(span - slots) < 2 * PERIOD_US, (span, slots, s["missed_periods"])
    assert s["period_us_max"] >= s["period_us_mean"] >= s["period_us_min"] > 0
    assert s["longest_gap_periods"] <= s["missed_periods"]


def test_sync_mode_runs_one_cycle_per_sync():
    r = sim("--clock", "sync", "--duration", "10", "--quiet", stdin="\n" * 123)
    assert r.code == 0
    assert r.summary["cycles"] == 123 and r.summary["exit_reason"] == "sync_ended"


def test_sync_mode_is_deterministic(tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    sim("--clock", "sync", "--log", str(a), "--quiet", stdin="\n" * 300)
    sim("--clock", "sync", "--log", str(b), "--quiet", stdin="\n" * 300)
    qa, qb = read_log(a), read_log(b)
    for j in range(1, 7):
        np.testing.assert_array_equal(qa[f"q{j}"], qb[f"q{j}"])


def test_deadline_is_enforced_in_sync_and_realtime_modes():
    r = sim("--clock", "sync", "--inject-overrun-at", "5", "--quiet", stdin="\n" * 50)
    assert r.code == 3 and r.summary["abort_cycle"] == 5
    r = sim("--clock", "realtime", "--duration", "1", "--inject-overrun-at", "20", "--quiet")
    assert r.code == 3 and r.summary["abort_cycle"] == 20


@pytest.mark.parametrize(
    ("method", "options", "settings"),
    [
        ("lsvd", [], {}),
        ("lsvd-elbow-restricted", [], {}),
        ("dlsi", [], {}),
        ("pinv", [], {}),
        (
            "svf",
            ["--svf-eps", "0.05", "--svf-lambda-max", "0.03"],
            {"svf_eps": 0.05, "svf_lambda_max": 0.03},
        ),
        (
            "wdls",
            ["--wdls-eps", "0.04", "--wdls-lambda", "0.05"],
            {"wdls_eps": 0.04, "wdls_lambda": 0.05},
        ),
    ],
)
def test_binary_and_cffi_give_the_same_trajectory(tmp_path, method, options, settings):
    """The simulator (ideal plant) and the in-process controller run the same float firmware,
    the methods' own settings passed the same way by both."""
    log = tmp_path / "run.csv"
    r = sim("--method", method, *options, "--duration", "4", "--log", str(log), "--quiet")
    assert r.code == 0
    run = read_log(log)
    ctrl = Controller("irb2000", method=method, precision="float32", **settings)
    qs, codes = closed_loop(ctrl, np.radians(PAPER_Q0_DEG), len(run["t"]))
    binary = np.column_stack([run[f"q{j}"] for j in range(1, 7)])
    # the log prints 9 significant digits: float32 round-trips exactly
    np.testing.assert_array_equal(binary.astype(np.float32), qs.astype(np.float32))
    assert np.all(codes == 0)


@pytest.mark.parametrize(
    "options, limits",
    [
        # the jerk limits follow the acceleration limits given (over 0.01 s), as the firmware's
        # default and Robot's do
        (["--joint-accel-max", "5"], {"qddot_max": [5.0] * 6}),
        (
            ["--joint-accel-max", "5,6,7,8,9,10", "--joint-jerk-max", "40"],
            {"qddot_max": [5.0, 6.0, 7.0, 8.0, 9.0, 10.0], "qdddot_max": [40.0] * 6},
        ),
        (["--joint-jerk-max", "50,60,70,80,90,100"], {"qdddot_max": [50, 60, 70, 80, 90, 100]}),
    ],
)
def test_the_joint_limits_given_are_those_of_the_cffi_robot(tmp_path, options, limits):
    """--joint-accel-max and --joint-jerk-max set the robot's limits as Robot(...) does: the
    simulator's run is the in-process controller's on the preset with those limits."""
    log = tmp_path / "run.csv"
    r = sim(*options, "--duration", "4", "--log", str(log), "--quiet")
    assert r.code == 0, r.stderr
    run = read_log(log)
    given = {k: tuple(float(x) for x in v) for k, v in limits.items()}
    robot = Robot(kind="preset", name="irb2000", **given)
    held = kernel.limits(robot, precision="float32")
    if "qdddot_max" not in limits:
        np.testing.assert_array_equal(held["qdddot_max"], np.float32(5.0) / np.float32(0.01))
    ctrl = Controller(robot, precision="float32")
    qs, _ = closed_loop(ctrl, np.radians(PAPER_Q0_DEG), len(run["t"]))
    binary = np.column_stack([run[f"q{j}"] for j in range(1, 7)])
    np.testing.assert_array_equal(binary.astype(np.float32), qs.astype(np.float32))


def test_zebra0_steps_within_one_degree(tmp_path):
    log = tmp_path / "zebra.csv"
    r = sim("--robot", "zebra0", "--duration", "10", "--log", str(log), "--quiet")
    assert r.code == 0 and r.summary["scenario"] == "zebra"
    assert r.summary["step_max_deg"] <= 1.0 + 1e-6
    run = read_log(log)
    q = np.column_stack([run[f"q{j}"] for j in range(1, 7)])
    assert np.abs(np.diff(q, axis=0)).max() <= math.radians(1.0) + 1e-6


@pytest.mark.parametrize("robot", ["irb2000", "zebra0", "scara", "puma560", "irb140", "kr5"])
def test_every_step_respects_the_speed_limits(tmp_path, robot):
    log = tmp_path / "run.csv"
    # a high gain drives the rates into the limits
    r = sim("--robot", robot, "--duration", "3", "--gain", "400", "--log", str(log), "--quiet")
    assert r.code == 0, r.stdout + r.stderr
    run = read_log(log)
    vmax = kernel.limits(robot, precision="float32")["qdot_max"]
    q = np.column_stack([run[f"q{j}"] for j in range(1, 7)])
    rates = np.abs(np.diff(q, axis=0)) * 140.0
    assert np.all(rates <= vmax * (1 + 1e-5) + 1e-6)
    qd = np.column_stack([run[f"qd{j}"] for j in range(1, 7)])
    assert np.all(np.abs(qd) <= vmax * (1 + 1e-5) + 1e-6)


def test_section_3_tracks_the_path(tmp_path):
    """The bounds in docs/simulator.md (measured 11.2 mm at 0.25 s, 2.5 mm after 1 s, 1.2 mm at the
    end, z1.xp = 0 after one period), with margin."""
    log = tmp_path / "paper.csv"
    r = sim("--duration", "8", "--log", str(log), "--quiet")
    assert r.code == 0
    run = read_log(log)
    t, pe = run["t"], run["pos_err"]
    k = int(np.argmax(pe))
    assert t[k] < 0.6, "the error must peak early"
    assert 0.005 < pe[k] < 0.02
    assert pe[t >= 1.0].max() < 0.005, "and converge"
    assert pe[-1] < 0.003
    i4 = int(np.searchsorted(t, 4.0))
    q1 = run["q1"][i4]
    assert abs(0.05 * math.cos(q1) + 0.2 * math.sin(q1)) < 1e-3  # Fig. 4: z1 . xp = 0
    assert r.summary["regions_seen"] and all(m & 4 for m in r.summary["regions_seen"])


def test_plant_options_servo_lag_encoder_and_contact(tmp_path):
    log = tmp_path / "run.csv"
    r = sim(
        "--servo-tau",
        "0.02",
        "--encoder-counts",
        "65536",
        "--contact-z",
        "2.4",
        "--duration",
        "2",
        "--log",
        str(log),
        "--quiet",
    )
    assert r.code == 0
    run = read_log(log)
    quantum = 2 * math.pi / 65536
    steps = run["q2"] / quantum
    assert np.allclose(steps, np.round(steps), atol=1e-3)  # the encoder reading is quantised
    # the tool starts at z = 2.31 m, below the contact plane at 2.4 m: the spring pushes up
    # (the force uses the true joints, z the quantised reading: one encoder step apart)
    assert run["cfz"][0] == pytest.approx(10000 * (2.4 - run["z"][0]), rel=1e-3)
    assert run["depth"][0] == pytest.approx(2.4 - run["z"][0], rel=1e-3)
    assert r.summary["pos_err_max"] < 0.05


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--robot", "ur5"], "unknown --robot 'ur5'"),
        (["--method", "svd"], "unknown --method"),
        (["--clock", "slow"], "unknown --clock"),
        (["--scenario", "circle"], "unknown --scenario"),
        (["--duration", "abc"], "finite number"),
        (["--duration", "-1"], "--duration -1: must be in [0, 1e+09]"),
        (["--heartbeat-ms", "nan"], "--heartbeat-ms nan: not a finite number"),
        (["--deadline-us", "9.3e15"], "--deadline-us 9.3e15: must be in (0, 1e+06]"),
        (["--node-id", "0"], "--node-id 0: must be in [1, 127]"),
        (["--node-id", "200"], "--node-id 200: must be in [1, 127]"),
        (["--target-timeout", "2.5"], "not a whole number"),
        # the firmware's one validation, said in the options' terms (the node's SDO writes
        # meet the same ranges: test_stops)
        (["--gain", "1e30"], "--gain 1e+30 is outside the controller's range (0, 10000]"),
        (["--eps", "3.4e38"], "--eps 3.4e+38 is outside the controller's range (0, 1]"),
        (["--svf-eps", "0"], "--svf-eps 0 is outside the controller's range (0, 1]"),
        (["--svf-lambda-max", "2"], "--svf-lambda-max 2 is outside the controller's range (0, 1]"),
        (["--wdls-eps", "-1"], "--wdls-eps -1 is outside the controller's range [0, 1]"),
        (["--target-timeout", "1000000"], "--target-timeout 1e+06 is outside the controller's"),
        (["--tool-accel-max", "1e-45"], "--tool-accel-max 1.4013e-45 is outside the controller"),
        (["--joint-speed-max", "-1"], "--joint-speed-max (joint 1) -1 is outside"),
        (
            ["--joint-speed-max", "3"],
            "--joint-speed-max (joint 1) 3 is outside the controller's range [0.001, 2.01]",
        ),
        (["--joint-accel-max", "1,2,3"], "one number or six comma-separated numbers"),
        (["--joint-jerk-max", "1,2,3"], "one number or six comma-separated numbers"),
        (["--joint-jerk-max", "0"], "--joint-jerk-max (joint 1) 0 is outside"),
        (
            # the preset's own: 20.1 rad/s^2 over 0.01 s
            ["--joint-jerk-max", "3000"],
            "--joint-jerk-max (joint 1) 3000 is outside the controller's range [0.1, 2010]",
        ),
        (
            # looser than the preset on joint 4 (48.9 rad/s^2 over 0.01 s) only
            ["--joint-jerk-max", "100,100,100,6000,100,100"],
            "--joint-jerk-max (joint 4) 6000 is outside the controller's range [0.1, 4890]",
        ),
        (["--servo-lower", "40"], "--servo-hard-stop must be above --servo-lower (40)"),
        (["--can", "socketcand:127.0.0.1:29631abc"], "PORT 0..65535"),
        (["--can", "socketcand:127.0.0.1:99999"], "PORT 0..65535"),
        (["--can", "socketcand:127.0.0.1:0:" + "b" * 64], "at most 63 characters"),
        (["--can", "socketcand:no-such-host.invalid:0"], "cannot resolve"),
        (["--can", "socketcan:" + "x" * 16], "1..15 characters"),
        (["--can", "a:1", "--can", "b:2", "--can", "c:3"], "given more than 2 times"),
        (["--encoder-counts"], "a value is missing"),
        (["--q0-deg", "1,2,3"], "six comma-separated numbers"),
        (["--q0-deg", "0,0,0,0,0,0"], "outside its limits"),
        (["--bogus"], "unknown option"),
        (["--log", "/nonexistent/dir/x.csv"], "cannot write the log"),
        (
            ["--scenario", "line", "--path-velocity", "0.1,0,0", "--path-omega", "500"],
            "omega 500 rad/s at --rate-hz 140 gives a period of 1.759292 samples; it must be 2",
        ),
        (
            ["--scenario", "line", "--path-velocity", "0.1,0,0", "--path-omega", "1e-5"],
            "(omega from 0.000105 to 439.8 rad/s)",
        ),
        (["--rate-hz", "0.2"], "omega 1.5708 rad/s at --rate-hz 0.2 gives a period of 0.8"),
        (
            # 2 samples in double, just under 2 in the firmware's float: the sim says so
            [
                *("--scenario", "line", "--path-velocity", "0.1,0,0", "--rate-hz", "250"),
                *("--path-omega", "785.3981633974483"),
            ],
            "gives a period of 1.9999999 samples",
        ),
    ],
)
def test_bad_arguments_are_reported(args, message):
    r = sim(*args)
    assert r.code in (2, 4)
    assert message in r.stderr
    assert r.code == 4 or "(try lsvd-sim --help)" in r.stderr


def test_help():
    r = sim("--help")
    assert r.code == 0 and "--inject-overrun-at" in r.stdout and "exit status" in r.stdout


def _option_helps(text: str) -> dict[str, str]:
    """Each option's help in the usage text, its continuation lines joined."""
    helps: dict[str, str] = {}
    name = None
    for line in text.splitlines():
        m = re.match(r"  (--[a-z0-9-]+)(?: \S+)?\s*(.*)$", line)
        if m:
            name = m.group(1)
            helps[name] = m.group(2)
        elif name is not None and line.startswith(" " * 27):
            helps[name] += " " + line.strip()
        else:
            name = None
    return helps


def test_the_help_states_the_firmware_defaults():
    """The defaults --help states are the firmware's (lsvd_controller_config_init for irb2000,
    lsvd_node_identity_init), as its object dictionary reports them through the binding."""
    od = {(e.index, e.sub): e.default for e in eds.entries()}

    def real(index: int, sub: int) -> float:
        return float(np.frombuffer(od[(index, sub)], "<f4")[0])

    def setting(sub: int) -> float:
        return real(0x2100, sub)

    method = {v: k for k, v in kernel.METHODS.items()}[od[(0x2100, 1)][0]]
    timeout = int.from_bytes(od[(0x2100, 4)], "little")
    heartbeat = int.from_bytes(od[(0x1017, 0)], "little")
    assert setting(7) == 0.0  # irb2000: no step limit
    stated = {
        "--robot": "the robot preset (irb2000)",  # the preset whose defaults the dictionary has
        "--method": f"the inverse ({method}):",
        "--eps": f"singular-region bound ({setting(2):g})",
        "--gain": f"K = k I ({setting(3):g})",
        "--target-timeout": f"target ({timeout}; at most",
        "--target-jump-max": f"measured tool ({setting(5):g}; 0: off)",
        "--target-turn-max-deg": f"measured tool ({math.degrees(setting(6)):.3g}; 0: off)",
        "--step-max-deg": "else off)",
        "--tool-speed-max": f"m/s ({setting(8):g}; zebra0",
        "--tool-angular-speed-max": f"rad/s ({setting(9):g}; 0: off)",
        "--wdls-lambda": f"lambda ({setting(12):g});",
        "--servo-lower": f"scaling starts ({setting(13):g})",
        "--servo-hard-stop": f"it halts ({setting(14):g})",
        "--servo-leaving": f"approaching one ({setting(15):g})",
        "--wdls-eps": f"wdls: {setting(16):g} (default)",
        "--svf-eps": f"below E ({setting(17):g})",
        "--svf-lambda-max": f"L^2 ({setting(18):g})",
        "--joint-accel-max": f"speed limits over {real(0x2101, 1) / real(0x2102, 1):.3g} s",
        "--joint-jerk-max": f"limits over {real(0x2102, 1) / real(0x2103, 1):.3g} s",
        "--heartbeat-ms": f"0x1017 ({heartbeat}; 0: none)",
    }
    helps = _option_helps(sim("--help").stdout)
    for option, text in stated.items():
        assert text in helps[option], (option, helps[option])


def test_stream_scenario_without_targets_holds():
    r = sim("--scenario", "stream", "--duration", "1", "--quiet")
    assert r.code == 0
    assert r.summary["faults"] == {"4": 140}  # target timeout, every cycle
    np.testing.assert_allclose(r.summary["final_q"], np.radians(PAPER_Q0_DEG), atol=1e-7)
