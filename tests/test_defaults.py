"""One source for every default: the firmware's lsvd_controller_config_init, read through the
binding by kernel.defaults, is what the node starts with, what a controller given no settings
runs, and what the solvers and the tools take when a setting is not given."""

from __future__ import annotations

import dataclasses
import inspect
import math
import struct

import numpy as np
import pytest
from lsvd import PRESETS, Robot, eds, kernel
from lsvd.controller import Controller, closed_loop
from lsvd.tools import bench, compare, paper, results, sweep

# 0x2100 of the node's object dictionary (od.c): subindex -> the field of the configuration, and
# a word of the entry's name that says so
OD_SETTINGS = {
    1: ("method", "Method"),
    2: ("eps", "Singular-region bound"),
    3: ("gain", "gain"),
    4: ("target_timeout_cycles", "Target timeout"),
    5: ("target_jump_max", "jump"),
    6: ("target_turn_max", "turn"),
    7: ("step_max", "Step limit"),
    8: ("tool_speed_max", "Tool speed"),
    9: ("tool_angular_speed_max", "angular speed"),
    10: ("tool_accel_max", "Tool acceleration"),
    11: ("tool_angular_accel_max", "angular acceleration"),
    12: ("wdls_lambda", "wdls damping"),
    13: ("servo_lower", "scaling starts"),
    14: ("servo_hard_stop", "halts"),
    15: ("servo_leaving", "leaving"),
    16: ("wdls_eps", "KDL's threshold"),
    17: ("svf_eps", "svf: bound"),
    18: ("svf_lambda_max", "lambda_max"),
    19: ("clik_order", "CLIK order"),
    20: ("kp", "K_P"),
    21: ("kd", "K_D"),
}


def test_the_defaults_are_the_settings_a_node_starts_with():
    """A node started with the irb2000's defaults holds them in 0x2100 (read by the node's own
    lsvd_node_od_read, not by the binding's copy of the configuration): every field but the rate
    and the limit tolerance, which the dictionary does not hold, in the float build."""
    d = kernel.defaults("irb2000")
    od = {e.sub: e for e in eds.entries() if e.index == 0x2100 and e.sub > 0}
    assert set(od) == set(OD_SETTINGS)
    for sub, (field, word) in OD_SETTINGS.items():
        entry = od[sub]
        assert word in entry.name, (sub, entry.name)
        value = getattr(d, field)
        if entry.data_type == eds.REAL32 and field in ("kp", "kd"):
            # computed by lsvd_clik_gains_default in the build's own precision (an exp and
            # products): the float build's to its rounding, a few ulps
            assert struct.unpack("<f", entry.default)[0] == pytest.approx(value, rel=1e-6), field
        elif entry.data_type == eds.REAL32:
            assert struct.unpack("<f", entry.default)[0] == np.float32(value), field
        elif field == "method":
            assert int.from_bytes(entry.default, "little") == kernel.METHODS[value]
        else:
            assert int.from_bytes(entry.default, "little") == value, field


def _start(robot: str) -> np.ndarray:
    """A start well inside the joint limits, away from the singular configurations."""
    lim = kernel.limits(robot)
    mid = (lim["q_min"] + lim["q_max"]) / 2
    return mid + 0.3 * (lim["q_max"] - lim["q_min"]) / 2 * np.array([0.3, 0.4, 0.5, 0.2, 0.6, 0.1])


@pytest.mark.parametrize("robot", PRESETS)
def test_a_controller_given_the_defaults_commands_what_one_given_nothing_does(robot):
    """For every preset and method: a controller given kernel.defaults' value of every setting
    the binding passes (its limits and method parameters, the step limit, the timeout) commands
    bit for bit what one given none of them does (lsvd_controller_config_init's own values)."""
    d = kernel.defaults(robot)
    given = {name: getattr(d, name) for name in kernel.CONFIG_FIELDS}
    q0 = _start(robot)
    for method in kernel.METHODS:
        implicit = Controller(robot, method=method)
        explicit = Controller(
            robot,
            method=method,
            eps=d.eps,
            gain=d.gain,
            rate_hz=d.rate_hz,
            step_max=d.step_max,
            target_timeout_cycles=d.target_timeout_cycles,
            **given,
        )
        qa, codes_a = closed_loop(implicit, q0, 300)
        qb, codes_b = closed_loop(explicit, q0, 300)
        np.testing.assert_array_equal(qa, qb, err_msg=f"{robot} {method}")
        np.testing.assert_array_equal(codes_a, codes_b)
        if method == "lsvd":
            assert (codes_a == 0).mean() > 0.9, codes_a  # it moved: the comparison is not idle
    slower = Controller(robot, tool_speed_max=d.tool_speed_max / 4)
    assert not np.array_equal(closed_loop(slower, q0, 300)[0], qa)


def test_each_preset_has_its_own_defaults():
    """The Zebra-0's are its own (1 degree per step, a quarter of the tool speed, and the
    acceleration that follows from it, K v_max / 2); every other preset, and a robot that is not a
    preset, has the irb2000's."""
    base = kernel.defaults("irb2000")
    zebra = kernel.defaults("zebra0")
    assert zebra.step_max == math.radians(1.0) and base.step_max == 0.0
    assert zebra.tool_speed_max == base.tool_speed_max / 4
    assert zebra.tool_accel_max == zebra.gain / 2 * zebra.tool_speed_max
    own = ("step_max", "tool_speed_max", "tool_accel_max")
    assert dataclasses.replace(zebra, **{k: getattr(base, k) for k in own}) == base
    for robot in set(PRESETS) - {"irb2000", "zebra0"}:
        assert kernel.defaults(robot) == base, robot
    assert kernel.defaults(Robot.pks(0.75, 0.85, 0.85, 0.10)) == base
    assert base.method == "lsvd" and isinstance(base.target_timeout_cycles, int)
    with pytest.raises(ValueError, match="unknown robot preset"):
        kernel.defaults("nonesuch")


def test_no_signature_holds_a_default_of_its_own():
    """The settings' keyword defaults are None, meaning the firmware's."""
    for fn, names in (
        (kernel.lsvd_solve, ("eps",)),
        (kernel.dlsi_solve, ("eps",)),
        (kernel.wdls_solve, ("damping", "eps")),
        (kernel.svf_solve, ("eps", "lambda_max")),
        (kernel.servo_solve, ("lower", "hard_stop", "leaving")),
        (Controller, ("eps", "gain", "rate_hz", "step_max", "target_timeout_cycles")),
    ):
        params = inspect.signature(fn).parameters
        for name in names:
            assert params[name].default is None, (fn.__name__, name)


@pytest.mark.parametrize("robot", PRESETS)
def test_the_solvers_take_the_firmware_s_defaults(robot):
    """Each solver given nothing computes what it computes given kernel.defaults' values, and
    another value changes the result on these inputs (half of them about the wrist singularity),
    so the parameter is used."""
    d = kernel.defaults(robot)
    rng = np.random.default_rng(3)
    q = rng.uniform(-np.pi, np.pi, (400, 6))
    q[:200, 4] = rng.uniform(-0.3, 0.3, 200)
    x = rng.normal(size=(400, 6))
    cases = (
        (
            kernel.lsvd_solve(robot, q, x)[0],
            kernel.lsvd_solve(robot, q, x, d.eps)[0],
            kernel.lsvd_solve(robot, q, x, 2 * d.eps)[0],
        ),
        (
            kernel.dlsi_solve(robot, q, x),
            kernel.dlsi_solve(robot, q, x, d.eps),
            kernel.dlsi_solve(robot, q, x, 2 * d.eps),
        ),
        (
            kernel.wdls_solve(robot, q, x),
            kernel.wdls_solve(robot, q, x, d.wdls_lambda, eps=d.wdls_eps),
            kernel.wdls_solve(robot, q, x, 2 * d.wdls_lambda),
        ),
        (
            kernel.svf_solve(robot, q, x),
            kernel.svf_solve(robot, q, x, d.svf_eps, lambda_max=d.svf_lambda_max),
            kernel.svf_solve(robot, q, x, lambda_max=2 * d.svf_lambda_max),
        ),
        (
            kernel.servo_solve(robot, q, x)[1],
            kernel.servo_solve(
                robot,
                q,
                x,
                lower=d.servo_lower,
                hard_stop=d.servo_hard_stop,
                leaving=d.servo_leaving,
            )[1],
            kernel.servo_solve(robot, q, x, lower=d.servo_lower / 2)[1],
        ),
    )
    for k, (default, same, other) in enumerate(cases):
        np.testing.assert_array_equal(default, same, err_msg=str(k))
        assert not np.array_equal(default, other), k


def test_the_tools_take_the_firmware_s_defaults(capsys):
    """The comparison's settings, the sweep's bound, the paper's wrist region and the bench's
    prose are the firmware's defaults."""
    d = kernel.defaults()
    assert (compare.EPS, compare.KDL_EPS, compare.RATE_HZ) == (d.eps, d.eps, d.rate_hz)
    assert (compare.KDL_LAMBDA, compare.SVF_EPS) == (d.wdls_lambda, d.svf_eps)
    assert compare.SVF_LAMBDA_MAX == d.svf_lambda_max
    assert compare.ROW_ARGS["wdls-kdl"][1] == [
        "--wdls-eps",
        f"{d.eps:g}",
        "--wdls-lambda",
        f"{d.wdls_lambda:g}",
    ]
    assert paper.WRIST_BAND_DEG == math.degrees(math.acos(1.0 - d.eps))
    assert sweep.main(["--robot", "irb2000", "--samples", "10"]) == 0
    assert f"eps = {d.eps}\n" in capsys.readouterr().out
    text = bench.markdown(results.load("bench-irb2000"))
    assert f"`setEps({d.eps:g})` and `setLambda({d.wdls_lambda:g})`" in text
    assert f"Realtime scheduler at {d.rate_hz:g} Hz" in text
