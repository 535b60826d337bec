"""The firmware's controller (``lsvd_controller_step``, the code behind ``next_path_point``).

``Controller`` runs one controller instance in-process through cffi, the same float or double
build of the firmware that the simulator links, so a trajectory computed here can be compared
with one from ``lsvd-sim`` or received over CAN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
import numpy.typing as npt

from . import kernel
from .robot import Robot

OK = 0
ERR_NOT_CONFIGURED = 1
ERR_INVALID_INPUT = 2
ERR_JOINT_LIMIT = 3
ERR_TARGET_TIMEOUT = 4
ERR_SOLVER = 5
ERR_NUMERIC = 6
ERR_INVALID_TARGET = 7
ERR_TARGET_UNREACHABLE = 8
ERR_TARGET_JUMP = 9
ERR_TARGET_FEEDFORWARD = 10
ERR_TARGET_TURN = 11
ERR_FORCE_LIMIT = 12
ERR_FORCE_SENSOR = 13

LIMIT_SPEED = 1
LIMIT_STEP = 2
LIMIT_POSITION = 4
LIMIT_TOOL = 8
LIMIT_ACCEL = 16  # a joint's acceleration or jerk limit bound its step (not in the Status frame)
# the tool's speed limits scaled a step past a joint's acceleration or jerk bound (not in the
# Status frame; controller.h: the speed limits come first)
LIMIT_TOOL_FIRST = 32

# lsvd_controller_config fields that bound the motion, in the binding's order
# (kernel.CONFIG_FIELDS); not given, they keep the preset's default (controller.h).
LIMIT_FIELDS = kernel.CONFIG_FIELDS[:7]
METHOD_PARAMETERS = kernel.CONFIG_FIELDS[7:]
"""The methods' own parameters and the second order's gains (``kp``, ``kd``), keyword arguments
of ``Controller`` as the limits are."""

SCENARIOS = {"paper": 0, "zebra": 1, "stream": 2}
PAPER_Q0_DEG = (0.0, 120.0, -60.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Status:
    """What the controller reports after a step (lsvd_controller_status).

    ``cycle``: steps so far, the last one included. ``fault``: the last step's return code (OK or
    an ERR_*). ``regions``: the singular regions of the last solved sample (``kernel.REGION_*``
    bits). ``limited``: the LIMIT_* bits of the limits that shaped the last command. ``t``: time of
    the last sample since the first, (cycle - 1) / rate_hz, s (a float of the firmware's
    precision; the path's own time is counted within its period). ``pos_err``: |p_d - p|, m.
    ``ori_err``: theta = |e_o|, rad in [0, pi], the angle between the tool's orientation and the
    target's, with e_o = theta k the logarithm of R_d R^T (``kernel.rotation_log``).
    ``position``: ``(3,)`` tool point p at current_angle, m, world frame (the robot's base
    frame placed by its mount, ``Robot.mounted``). ``qdot``: ``(6,)``
    joint rates commanded after the limits, rad/s (m/s for a prismatic joint). ``twist``:
    ``(6,)`` J(current_angle) qdot, the tool twist ``[v; w]`` commanded, m/s and rad/s, world
    frame. After a fault ``qdot`` and ``twist`` are zero; the fields the step did not reach keep
    their earlier values.
    """

    cycle: int
    fault: int
    regions: int
    limited: int
    t: float
    pos_err: float
    ori_err: float
    position: npt.NDArray[np.float64]
    qdot: npt.NDArray[np.float64]
    twist: npt.NDArray[np.float64]  # J(current_angle) qdot, the tool twist [v; w] commanded
    scale: float = 1.0  # servo: the singularity scale applied, 0 (halted) .. 1; else 1


@dataclass(frozen=True)
class Force:
    """The force sensor's settings and the hybrid force/position law (force.h; every bound 0 is
    off, and the defaults are all off: a controller without them runs as it always did).

    The reading: ``tool_mass`` (kg) and ``tool_com`` (m, sensor frame) of the tool whose weight
    is removed (gravity along the world's -z), ``filter_hz`` the first-order low-pass on the force
    the law reads (Hz). The guard (ERR_FORCE_LIMIT): ``force_max`` (N), ``torque_max`` (N m),
    ``rate_max`` (N/s). The sensor's faults (ERR_FORCE_SENSOR, a non-finite reading always):
    ``saturation_force`` (N), ``saturation_torque`` (N m), ``step_max`` (N: a larger change of the
    raw force in one sample), ``frozen_cycles`` (the same six values that many samples in a row).
    The hybrid law: ``select`` (bits 0..2: the task frame's x, y, z force-controlled), ``frame``
    (``"tool"`` or ``"world"``), ``setpoint`` F_d (N, the force the tool applies), ``gain`` K_f
    (m/(N s)), ``stiffness_max`` (N/m: K_f stiffness_max / rate_hz must stay below 1),
    ``approach_speed`` (m/s), ``contact_force`` and ``release_force`` (N), ``release_cycles``.
    """

    tool_mass: float = 0.0
    tool_com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    filter_hz: float = 0.0
    force_max: float = 0.0
    torque_max: float = 0.0
    rate_max: float = 0.0
    saturation_force: float = 0.0
    saturation_torque: float = 0.0
    step_max: float = 0.0
    frozen_cycles: int = 0
    select: int = 0
    frame: str = "tool"
    setpoint: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gain: float = 0.0
    stiffness_max: float = 0.0
    approach_speed: float = 0.0
    contact_force: float = 0.0
    release_force: float = 0.0
    release_cycles: int = 0

    def values(self) -> list[float]:
        """The binding's 23 values (lsvdpy_controller_force): the fields in their order, the
        vectors flattened, the frame as its code (0 tool, 1 world). Raises ValueError for a
        frame other than "tool" or "world"."""
        if self.frame not in ("tool", "world"):
            raise ValueError(f"frame must be 'tool' or 'world', got {self.frame!r}")
        out: list[float] = []
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "frame":
                value = 0 if value == "tool" else 1
            out.extend(value if isinstance(value, tuple) else [value])
        return out


class Controller:
    """One controller instance; ``step`` is one call of next_path_point.

    ``robot`` is a preset name or an ``lsvd.Robot``; its name also picks the defaults of the
    configuration (lsvd_controller_config_init): a preset's own (zebra0: 1 degree per step,
    0.25 m/s), irb2000's for a name that is not a preset. ``method`` is one of
    ``kernel.METHODS``. ``scenario`` is ``"paper"`` or ``"zebra"`` (that line path,
    docs/paper.md, scenarios, started at the tool pose of the first step) or ``"stream"``
    (targets from ``set_target``); ``None`` picks ``"zebra"`` for a robot named zebra0 and
    ``"paper"`` otherwise. ``eps`` is the singular-region bound (as in
    ``kernel.lsvd_solve``), ``gain`` the K of xdot = xdot_d + K e (1/s), ``rate_hz`` the sample
    rate (Hz; dt = 1 / rate_hz), all three finite and > 0. ``step_max`` is the largest
    |next - current| per joint and step (rad, m for a prismatic joint); 0 turns it off and
    ``None`` (or a negative value) keeps the default. ``target_timeout_cycles`` is how many
    steps a streamed target stays valid (a value <= 0 keeps the default). ``None`` is the
    firmware's default for each (``kernel.defaults(robot)``). ``precision`` is the firmware
    build, ``"float32"`` (the MCU's) by default.

    The keyword arguments of ``LIMIT_FIELDS`` override the default Cartesian limits and target
    checks: ``target_jump_max`` (m), ``target_turn_max`` (rad), ``tool_speed_max`` (m/s),
    ``tool_angular_speed_max`` (rad/s), ``tool_accel_max`` (m/s^2), ``tool_angular_accel_max``
    (rad/s^2) and ``limit_tolerance`` (rad, m for a prismatic joint: how far a reading may lie
    outside a joint limit). Each must be finite and >= 0; 0 turns a limit or check off (for
    ``limit_tolerance``: no tolerance); NaN keeps the default. The default accelerations are
    computed from the default gain and speeds (gain / 2 * v_max), not from the ones given here.
    The method parameters go the same way: ``wdls_lambda`` (the damping of ``"wdls"``, > 0)
    and ``wdls_eps`` (0, the default: that lambda on every singular value; > 0: KDL's
    ``ChainIkSolverVel_wdls`` schedule, the singular values below it damped by
    lambda sqrt(1 - (sigma_min / wdls_eps)^2); at most 1), ``svf_eps`` and ``svf_lambda_max``
    (``"svf"``: sigma_min alone damped below svf_eps, by svf_lambda_max at sigma_min = 0; each
    in (0, 1]), ``servo_lower`` / ``servo_hard_stop`` (the condition numbers where ``"servo"``
    starts scaling and halts, 0 < lower < hard stop; MoveIt Servo's by default) and
    ``servo_leaving`` (the leaving ramp's length over the approaching one, >= 1). Their defaults
    are the firmware's, ``kernel.defaults(robot)``.

    ``clik_order`` 2 selects the second-order CLIK of eq. (19) (controller.h): the joint
    accelerations qddot = J^+ (xddot_d - Jdot qdot + K_D edot + K_P e) of the method's inverse J^+
    integrated into the rates, which the same limits then bound; 1 (or ``None``) the first-order
    one. Its gains are the keywords ``kp`` (K_P, 1/s^2) and ``kd`` (K_D, 1/s); NaN or not given,
    ``lsvd_clik_gains_default`` of the ``gain`` and ``rate_hz`` given (both poles at
    exp(-gain / rate_hz)).

    Raises TypeError for an unknown limit keyword, and ValueError for an unknown method,
    scenario or precision, an unknown preset name or a refused robot, and a configuration the
    firmware refuses: a setting outside the ranges of ``lsvd_controller_config_check``
    (controller.h: eps in (0, 1], gain in (0, 1e4], a limit negative, not finite or above its
    range, ``target_timeout_cycles`` above rate_hz / 10, servo_hard_stop not above
    servo_lower), or a path scenario whose period 2 pi rate_hz / omega is not 2 to 2^23
    samples: ``"the controller refused the configuration: ... (code ...)"``.

    Attribute ``rate_hz``: the sample rate, Hz.
    """

    def __init__(
        self,
        robot: str | Robot = "irb2000",
        *,
        method: str = "lsvd",
        scenario: str | None = None,
        eps: float | None = None,
        gain: float | None = None,
        rate_hz: float | None = None,
        step_max: float | None = None,
        target_timeout_cycles: int | None = None,
        clik_order: int | None = None,
        precision: str = "float32",
        force: Force | None = None,
        **limits: float,
    ) -> None:
        known = LIMIT_FIELDS + METHOD_PARAMETERS
        unknown = set(limits) - set(known)
        if unknown:
            raise TypeError(f"unknown limits {sorted(unknown)}; known: {', '.join(known)}")
        if method not in kernel.METHODS:
            raise ValueError(f"method must be one of {tuple(kernel.METHODS)}, got {method!r}")
        model = Robot.of(robot)
        if scenario is None:
            scenario = "zebra" if model.name == "zebra0" else "paper"
        if scenario not in SCENARIOS:
            raise ValueError(f"scenario must be one of {tuple(SCENARIOS)}, got {scenario!r}")
        given = kernel.defaults(model)
        eps = given.eps if eps is None else eps
        gain = given.gain if gain is None else gain
        rate_hz = given.rate_hz if rate_hz is None else rate_hz
        self._mod = kernel._module(precision)
        ffi, lib = self._mod.ffi, self._mod.lib
        self._robot = kernel.c_robot(model, precision)
        self._ctrl = ffi.new("lsvd_controller *")
        rc = lib.lsvdpy_controller_init(
            self._ctrl,
            self._robot,
            model.name.encode(),
            kernel.METHODS[method],
            float(eps),
            float(gain),
            float(rate_hz),
            -1.0 if step_max is None else float(step_max),
            SCENARIOS[scenario],
            0 if target_timeout_cycles is None else int(target_timeout_cycles),
            ffi.from_buffer(
                "double[]",
                np.array([float(limits.get(k, math.nan)) for k in known]),
            ),
            _clik_order(clik_order),
        )
        if rc != 0:
            text = ffi.string(lib.lsvdpy_error_text(rc)).decode()
            raise ValueError(f"the controller refused the configuration: {text} (code {rc})")
        self.rate_hz = float(rate_hz)
        if force is not None:
            self._configure_force(force)

    def _configure_force(self, force: Force) -> None:
        """The force settings (lsvdpy_controller_force), before the first step. Raises
        ValueError when the firmware refuses them (lsvd_controller_config_check: a range, or
        the admittance's stability bound gain stiffness_max / rate_hz < 1)."""
        ffi, lib = self._mod.ffi, self._mod.lib
        values = np.array([float(v) for v in force.values()])
        rc = lib.lsvdpy_controller_force(self._ctrl, ffi.from_buffer("double[]", values))
        if rc != 0:
            text = ffi.string(lib.lsvdpy_error_text(rc)).decode()
            raise ValueError(f"the controller refused the force settings: {text} (code {rc})")

    def tare(self) -> int:
        """The force sensor's tare (lsvd_controller_tare): at rest, the bias becomes the last
        reading less the tool's gravity there; before the first step, that step's reading is
        tared. Returns 0, or kernel.ERR_ARGUMENT when the arm is moving or the last reading was
        not finite."""
        return int(self._mod.lib.lsvdpy_controller_tare(self._ctrl))

    def resume(self) -> int:
        """Ends a latched force stop (lsvd_controller_resume): at rest, the next step follows
        the path or a new target again. Returns 0, or kernel.ERR_ARGUMENT while the arm is still
        stopping."""
        return int(self._mod.lib.lsvdpy_controller_resume(self._ctrl))

    @property
    def force(self) -> tuple[npt.NDArray[np.float64], bool]:
        """The last step's compensated (and filtered) wrench ``(6,)`` [f; tau] in the sensor
        (tool) frame, N and N m, and whether the hybrid law is in contact."""
        out = np.empty(7)
        self._mod.lib.lsvdpy_controller_force_status(
            self._ctrl, self._mod.ffi.from_buffer("double[]", out)
        )
        return out[:6].copy(), bool(out[6])

    def step(
        self, current_angle: npt.ArrayLike, current_force: npt.ArrayLike | None = None
    ) -> tuple[int, npt.NDArray[np.float64]]:
        """One sample: ``(return code, next_angle)``. NaN inputs are passed on as they are (the
        firmware answers them with a safe stop).

        ``current_angle`` is the ``(6,)`` joint reading (rad; m for a prismatic joint);
        ``current_force`` ``(6,)`` is the force sensor's wrench [f; tau] in the tool frame (N,
        N m; zeros when ``None``), read as ``Force`` says. Returns OK or a fault
        (ERR_INVALID_INPUT, ERR_JOINT_LIMIT, ERR_TARGET_TIMEOUT, ERR_SOLVER, ERR_NUMERIC,
        ERR_FORCE_LIMIT, ERR_FORCE_SENSOR, or ERR_TARGET_JUMP / ERR_TARGET_TURN for a streamed
        target set before the first step), and ``next_angle`` ``(6,)`` float64, the command for
        the next sample (rad, m). On ERR_TARGET_TIMEOUT, ERR_TARGET_JUMP, ERR_TARGET_TURN,
        ERR_SOLVER, ERR_NUMERIC, ERR_FORCE_LIMIT or ERR_FORCE_SENSOR (the last two also forget a
        streamed target) the arm stops under control (the previous rates scaled toward rest
        within the joint and tool acceleration limits, then a hold); on the others it holds
        ``current_angle`` joint by joint (clamped into the joint limits when it reads within
        ``limit_tolerance`` outside them); a joint whose reading is not finite holds the last
        command (0 before any). Raises
        ValueError when an argument is not 6 numbers.
        """
        ffi, lib = self._mod.ffi, self._mod.lib
        cur = np.ascontiguousarray(np.asarray(current_angle, dtype=np.float64).reshape(6))
        force = np.zeros(6) if current_force is None else current_force
        f = np.ascontiguousarray(np.asarray(force, dtype=np.float64).reshape(6))
        nxt = np.empty(6)
        rc = lib.lsvdpy_controller_step(
            self._ctrl,
            ffi.from_buffer("double[]", cur),
            ffi.from_buffer("double[]", nxt),
            ffi.from_buffer("double[]", f),
        )
        return int(rc), nxt

    @property
    def status(self) -> Status:
        """A snapshot of the controller's ``Status`` after the last step (all zero before the
        first). Raises nothing."""
        out = np.empty(23)
        self._mod.lib.lsvdpy_controller_status(
            self._ctrl, self._mod.ffi.from_buffer("double[]", out)
        )
        return Status(
            cycle=int(out[0]),
            fault=int(out[1]),
            regions=int(out[2]),
            limited=int(out[3]),
            t=float(out[4]),
            pos_err=float(out[5]),
            ori_err=float(out[6]),
            position=out[7:10].copy(),
            qdot=out[10:16].copy(),
            twist=out[16:22].copy(),
            scale=float(out[22]),
        )

    def missed(self, periods: int) -> None:
        """The caller skipped ``periods`` samples (lsvd_controller_missed): the commanded tool
        twist restarts from zero (the acceleration limit ramps it up again) and a streamed target
        ages by ``periods`` cycles; 0 has no effect. Raises OverflowError for a negative value or
        one that does not fit 32 bits.
        """
        self._mod.lib.lsvdpy_controller_missed(self._ctrl, int(periods))

    def stop(self) -> None:
        """Stop under control (lsvd_controller_stop, as NMT stop or pre-operational does): the
        streamed target is forgotten, so the next steps decelerate to rest within the joint and
        tool acceleration limits and then hold (code ERR_TARGET_TIMEOUT), until a new target is
        set. A path scenario goes on. Raises nothing.
        """
        self._mod.lib.lsvdpy_controller_stop(self._ctrl)

    @property
    def at_rest(self) -> bool:
        """True when the last step commanded no motion (every joint rate 0): before the first
        step, after a hold, at the end of a controlled stop. The node changes settings only
        then."""
        return bool(self._mod.lib.lsvdpy_controller_at_rest(self._ctrl))

    def set_target(
        self, position: npt.ArrayLike, rotation: npt.ArrayLike, velocity: npt.ArrayLike
    ) -> int:
        """Streaming: the newest complete target (p_d, R_d, xdot_d). Returns 0 or the ERR_*
        code of the check that refused it (the previous target is kept).

        ``position`` ``(3,)`` is p_d (m), ``rotation`` ``(3, 3)`` (or 9 values, row-major) R_d,
        ``velocity`` ``(6,)`` the feed-forward twist ``[v; w]`` (m/s, rad/s), in the robot's
        world frame (its base frame placed by its mount; the firmware converts the target into
        its frame 0 once, here).
        Refusals: ERR_INVALID_TARGET (a value not finite, or R_d not a rotation to 1e-3),
        ERR_TARGET_UNREACHABLE, ERR_TARGET_FEEDFORWARD (above the tool speed limits),
        ERR_TARGET_JUMP, ERR_TARGET_TURN (against the measured tool pose; before the first step
        these two are checked at the first step instead). Only a ``"stream"`` controller uses the
        target; a path controller accepts it and ignores it. Raises ValueError when an argument
        does not have 3, 9 or 6 numbers.
        """
        ffi = self._mod.ffi
        p = np.ascontiguousarray(np.asarray(position, dtype=np.float64).reshape(3))
        r = np.ascontiguousarray(np.asarray(rotation, dtype=np.float64).reshape(9))
        v = np.ascontiguousarray(np.asarray(velocity, dtype=np.float64).reshape(6))
        return int(
            self._mod.lib.lsvdpy_controller_set_target(
                self._ctrl,
                ffi.from_buffer("double[]", p),
                ffi.from_buffer("double[]", r),
                ffi.from_buffer("double[]", v),
            )
        )


def _clik_order(order: int | None) -> int:
    """The binding's clik_order: 0 keeps the default (1); 1 or 2 as given; the firmware refuses
    any other (a negative one as 255)."""
    if order is None:
        return 0
    k = int(order)
    return k if 0 < k < 256 else 255


def fault_text(code: int) -> str:
    """The firmware's description of a step fault (ERR_*) or of a negative error code
    (``kernel.error_text``); ``"unknown code"`` for anything else."""
    return kernel.error_text(code)


def closed_loop(
    controller: Controller, q0: npt.ArrayLike, cycles: int
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int32]]:
    """The simulator's ideal plant in Python: the joints follow every command exactly.
    Returns the joint angles sampled at each cycle ``(cycles, 6)`` and the return codes.

    Starting from ``q0`` ``(6,)`` (rad; m for a prismatic joint), calls ``controller.step``
    ``cycles`` times, feeding back each command. Row k of the angles (float64) is the reading
    given to step k (row 0 is ``q0``; the last command is not included); the codes are an int32
    array ``(cycles,)``. Raises ValueError when ``cycles`` < 0, or (cycles > 0) when ``q0`` is
    not 6 numbers.
    """
    q = np.asarray(q0, dtype=np.float64).copy()
    qs = np.empty((cycles, 6))
    codes = np.empty(cycles, dtype=np.int32)
    for k in range(cycles):
        qs[k] = q
        codes[k], q = controller.step(q)
    return qs, codes
