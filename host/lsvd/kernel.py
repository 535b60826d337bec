"""numpy-facing wrappers of the firmware kernel (cffi, API mode).

Every function takes one configuration ``q`` of shape ``(6,)`` or a batch of shape ``(N, 6)``
(looped in C) and returns float64 arrays. ``precision`` picks the firmware build: ``"float64"``
(``real_t`` = double) or ``"float32"`` (``real_t`` = float, what a Cortex-M4F runs).
Every Cartesian quantity is in the robot's world frame: its base frame, placed by its mount
(``Robot.mounted``, a ``from_joints`` robot's mount) when it has one (firmware robot.h, frames;
the firmware's kinematics work in its frame 0 and convert at this boundary, a Jacobian as
J_world = blockdiag(M, M) J_0). Velocities ``xdot`` are ``[v; w]`` of the tool point in that
frame, linear part first (m/s, rad/s); joint angles are in rad and joint rates in rad/s (m and
m/s for a prismatic joint, the SCARA's joint 3). ``robot`` is a preset name (``lsvd.PRESETS``)
or an ``lsvd.Robot``.

Every function raises ValueError for a bad argument (the message names it), and ImportError when
the extension modules are not built (``make build``).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from types import ModuleType
from typing import Any

import numpy as np
import numpy.typing as npt

from .robot import Robot

REGION_SHOULDER = 1
REGION_ELBOW = 2
REGION_WRIST = 4
# the firmware's error codes (firmware/include/lsvd/error.h; tests/test_protocol_names.py checks
# that these are its values); error_text() names any of them
OK = 0
ERR_ARGUMENT = -1
ERR_ELBOW_RESTRICTED = -2
"""Status of ``lsvd-elbow-restricted`` called inside the elbow region (qdot is zero)."""
ERR_RANGE = -3
ERR_NOT_FINITE = -4
ERR_LENGTH = -5
ERR_QUATERNION = -6
ERR_AXIS = -7
ERR_BASE_AXIS = -8
ERR_SHOULDER = -9
ERR_ELBOW_PARALLEL = -10
ERR_WRIST_POINT = -11
ERR_WRIST_ORTHO = -12
ERR_SCARA_AXES = -13
ERR_LINK_LENGTH = -14
ERR_PRISMATIC = -15
ERR_LIMITS = -16
NOT_CONVERGED = 8
ERR_SETTING_LOW = -18
ERR_SETTING_HIGH = -19
ERR_SETTING_ORDER = -20
ERR_MOUNT = -21
ERR_IK_UNREACHABLE = -22
ERR_IK_LIMITS = -23
ERR_STORED = -24

# lsvd_ik's configuration flags (firmware/include/lsvd/ik.h)
IK_WRIST_FLIP = 0x01
IK_ELBOW_DOWN = 0x02
IK_ELBOW_LEFT = 0x02
IK_SHOULDER_BACK = 0x04
IK_WRIST_SINGULAR = 0x08
IK_ELBOW_SINGULAR = 0x10
IK_SHOULDER_SINGULAR = 0x20
IK_REFINED = 0x40
IK_CONFIGURATION = 0x07
IK_MAX_SOLUTIONS = 8

METHODS = {
    "lsvd": 0,
    "lsvd-elbow-restricted": 1,
    "dlsi": 2,
    "pinv": 3,
    "wdls": 4,
    "servo": 5,
    "svf": 6,
}
"""The controller's methods, by name (firmware/include/lsvd/controller.h, lsvd_ctrl_method)."""
PRECISIONS = ("float64", "float32")

ArrayF = npt.NDArray[np.float64]

_modules: dict[str, ModuleType] = {}
_robots: dict[tuple[str, Robot], Any] = {}


def _module(precision: str) -> ModuleType:
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}")
    if precision not in _modules:
        try:
            if precision == "float64":
                from . import _kernel_f64 as mod  # type: ignore[attr-defined]
            else:
                from . import _kernel_f32 as mod  # type: ignore[attr-defined]
        except ImportError as exc:  # pragma: no cover - only before `make build`
            raise ImportError(
                "the lsvd extension modules are not built; run `make build` at the repository root"
            ) from exc
        _modules[precision] = mod
    return _modules[precision]


@dataclasses.dataclass(frozen=True)
class Defaults:
    """The firmware's defaults of a controller's configuration (``lsvd_controller_config_init``,
    controller.h, where each field is described): the one source of every default of the Python
    API and the tools, read by ``defaults``.

    ``method``: a name of ``METHODS``. ``eps``: the singular-region bound (and DLSI's threshold).
    ``gain``: K, 1/s. ``rate_hz``: the sample rate, Hz. ``step_max``: the largest step per joint
    and sample, rad (0: none). ``target_timeout_cycles``: how long a streamed target stays valid.
    Then the Cartesian limits and target checks (m, rad, m/s, rad/s, m/s^2, rad/s^2;
    ``limit_tolerance`` rad), and the methods' own parameters: ``wdls_lambda`` and ``wdls_eps``
    (``wdls``), ``servo_lower``, ``servo_hard_stop`` and ``servo_leaving`` (MoveIt Servo's
    thresholds, servo.h), ``svf_eps`` and ``svf_lambda_max`` (``svf``); ``kp`` (1/s^2) and ``kd``
    (1/s), the second-order CLIK's K_P and K_D (``lsvd_clik_gains_default``: critically damped
    at the sampling rate with the first order's decay), and ``clik_order`` (1, or 2 for the
    second-order CLIK of eq. (19)).
    """

    method: str
    eps: float
    gain: float
    rate_hz: float
    step_max: float
    target_timeout_cycles: int
    # the fields the binding sets and reads by position (_binding.c, CONFIG_FIELDS), in its order
    target_jump_max: float
    target_turn_max: float
    tool_speed_max: float
    tool_angular_speed_max: float
    tool_accel_max: float
    tool_angular_accel_max: float
    limit_tolerance: float
    wdls_lambda: float
    servo_lower: float
    servo_hard_stop: float
    servo_leaving: float
    wdls_eps: float
    svf_eps: float
    svf_lambda_max: float
    kp: float
    kd: float
    # after the binding's fields: the CLIK's order, 1 or 2 (controller.h)
    clik_order: int


CONFIG_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(Defaults))[6:-1]
"""The configuration's fields that ``lsvdpy_controller_init`` takes by position (NaN: the
default), in the binding's order: the Cartesian limits, then the methods' parameters."""


def defaults(robot: str | Robot = "irb2000") -> Defaults:
    """The firmware's defaults of a controller for ``robot`` (a preset name or an ``lsvd.Robot``):
    ``lsvd_controller_config_init`` of its name, so a preset's own (zebra0: 1 degree per step,
    0.25 m/s), irb2000's for a robot that is not a preset. Read once per name from the float64
    build, where each value is the decimal the firmware's source writes (the float32 build holds
    it rounded to a float); a float32 controller rounds them as the firmware does.

    Raises ValueError as ``Robot.of`` does (an unknown preset name, a value of another type),
    ImportError when the extension modules are not built.
    """
    return _defaults(Robot.of(robot).name)


@functools.cache
def _defaults(name: str) -> Defaults:
    mod: Any = _module("float64")
    out = np.zeros(len(dataclasses.fields(Defaults)))
    rc = mod.lib.lsvdpy_controller_defaults(name.encode(), mod.ffi.from_buffer("double[]", out))
    if rc != 0:  # pragma: no cover - irb2000's defaults pass the firmware's own check
        raise ValueError(f"the firmware has no defaults for {name!r}: {error_text(rc)}")
    method = next(k for k, v in METHODS.items() if v == int(out[0]))
    v = [float(x) for x in out]
    return Defaults(method, v[1], v[2], v[3], v[4], int(v[5]), *v[6:-1], int(v[-1]))


@functools.cache
def joint_rate_times() -> tuple[float, float]:
    """The firmware's ``LSVD_JOINT_ACCEL_TIME`` and ``LSVD_JOINT_JERK_TIME`` (robot.h), s: a joint
    whose acceleration limit is not given has its speed limit over the first, one whose jerk
    limit is not given its acceleration limit over the second (what the simulator gives a robot
    file's joint without them). Read from the float64 build, where each is the decimal the
    firmware's source writes. Raises ImportError when the extension modules are not built.
    """
    mod: Any = _module("float64")
    out = mod.ffi.new("double[2]")
    mod.lib.lsvdpy_joint_rate_times(out, out + 1)
    return float(out[0]), float(out[1])


def error_text(code: int) -> str:
    """The firmware's description of any code it returns: 0, a negative error (error.h) or a
    positive controller fault (``lsvd.controller.ERR_*``); ``"unknown code"`` otherwise.

    ``code`` is any C int; an unknown one is not an error (OverflowError only outside the C int
    range, ImportError when unbuilt).
    """
    mod: Any = _module("float64")
    return str(mod.ffi.string(mod.lib.lsvdpy_error_text(code)).decode())


def c_robot(robot: str | Robot, precision: str = "float64") -> Any:
    """The firmware's ``lsvd_robot`` for ``robot``, built once per (precision, robot) and cached.

    Builds the preset, the custom PKS or SCARA, the DH robot or the robot from its joints, places
    it by ``Robot.mount`` when set (``lsvd_robot_mount``), then applies the limits the ``Robot``
    sets (the others keep the firmware's; jerk limits not set are the firmware's default, the
    acceleration limits used over 0.01 s) and lets the firmware check the structure.
    ``precision`` is ``"float64"`` or ``"float32"``. Returns a cffi ``lsvd_robot *`` of that
    build's module (owned by the cache; do not free it).

    Raises ValueError for an unknown precision, a ``robot`` that is neither a known preset name
    nor a ``Robot``, an unknown ``Robot.kind``, or a robot the firmware refuses (``"robot ... is
    refused: <reason> (code <error code>)"``: a bad length, a structure outside the family, an
    axis of zero length, a mount that is not a rotation, or limits that are not finite, with
    min > max or a speed, acceleration or jerk limit <= 0).
    """
    model = Robot.of(robot)
    key = (precision, model)
    if key in _robots:
        return _robots[key]
    mod = _module(precision)
    ffi, lib = mod.ffi, mod.lib
    r = ffi.new("lsvd_robot *")
    if model.kind == "preset":
        rc = lib.lsvdpy_robot_preset(r, model.name.encode())
    elif model.kind == "pks":
        rc = lib.lsvdpy_robot_pks(r, *model.params)
    elif model.kind == "scara":
        rc = lib.lsvdpy_robot_scara(r, *model.params)
    else:
        rc = _build_other(model, r, lib, ffi)
    if rc == 0 and model.mount:
        mount = np.asarray(model.mount, dtype=np.float64)
        rc = lib.lsvdpy_robot_mount(
            r,
            ffi.from_buffer("double[]", mount[:9].copy()),
            ffi.from_buffer("double[]", mount[9:].copy()),
        )
    accel = model.qddot_max
    if accel is None and model.qdot_max is not None:
        # the firmware's rule (robot.h): a speed limit over LSVD_JOINT_ACCEL_TIME
        accel = tuple(v / joint_rate_times()[0] for v in model.qdot_max)  # type: ignore[assignment]
    given = (model.q_min, model.q_max, model.qdot_max, accel)
    if rc == 0 and (any(given) or model.qdddot_max):
        held = robot_limits_of(r, lib, ffi)[:4]
        # jerk limits not given: NULL, the firmware's default of the acceleration limits set
        jerk = model.qdddot_max
        rc = lib.lsvdpy_robot_set_limits(
            r,
            *(
                ffi.from_buffer("double[]", np.ascontiguousarray(g or h))
                for g, h in zip(given, held, strict=True)
            ),
            ffi.NULL if jerk is None else ffi.from_buffer("double[]", np.array(jerk, np.float64)),
        )
    if rc != 0:
        text = ffi.string(lib.lsvdpy_error_text(rc)).decode()
        raise ValueError(f"robot {model.name!r} is refused: {text} (code {rc})")
    _robots[key] = r
    return r


def _build_joints(model: Robot, r: Any, lib: Any, ffi: Any) -> int:
    v = np.asarray(model.params, dtype=np.float64)
    if v.shape != (62,):
        raise ValueError(f"a joints robot has 62 params, got {v.shape[0]}")
    parts = [
        np.ascontiguousarray(v[a:b])
        for a, b in ((2, 20), (20, 38), (38, 47), (47, 50), (50, 59), (59, 62))
    ]
    return int(
        lib.lsvdpy_robot_from_joints(
            r, int(v[0]), int(v[1]), *(ffi.from_buffer("double[]", x) for x in parts)
        )
    )


def _build_other(model: Robot, r: Any, lib: Any, ffi: Any) -> int:
    if model.kind == "joints":
        return _build_joints(model, r, lib, ffi)
    if model.kind != "dh":
        raise ValueError(f"unknown robot kind {model.kind!r}")
    cols = np.asarray(model.params, dtype=np.float64).reshape(4, 6)
    mask = int(dict(model.extra).get("prismatic", 0.0))
    keep = [np.ascontiguousarray(c) for c in cols]
    transforms = []
    for label in ("base", "tool"):
        t = model.transform(label)
        transforms.append(
            ffi.NULL if t is None else ffi.from_buffer("double[]", np.asarray(t, dtype=np.float64))
        )
    return int(
        lib.lsvdpy_robot_from_dh(
            r, *(ffi.from_buffer("double[]", c) for c in keep), mask, *transforms
        )
    )


def robot_limits_of(r: Any, lib: Any, ffi: Any) -> tuple[ArrayF, ArrayF, ArrayF, ArrayF, ArrayF]:
    """The limits held by a built robot: ``(q_min, q_max, qdot_max, qddot_max, qdddot_max)``,
    each ``(6,)`` float64.

    ``r`` is an ``lsvd_robot *`` from ``c_robot`` and ``lib``, ``ffi`` the cffi module's parts of
    the same precision. Positions in rad (m for a prismatic joint), speeds in rad/s (m/s),
    accelerations in rad/s^2 (m/s^2), jerks in rad/s^3 (m/s^3). Raises nothing of its own.
    """
    out = tuple(np.zeros(6) for _ in range(5))
    lib.lsvdpy_robot_limits(r, *(ffi.from_buffer("double[]", a) for a in out))
    return out[0], out[1], out[2], out[3], out[4]


def model(robot: str | Robot, precision: str = "float64") -> dict[str, Any]:
    """:func:`geometry` and :func:`limits` in one dict, ``"structure"`` as the firmware's number
    (0 PKS, 1 SCARA): what a node's robot objects hold (lsvd.geometry). Raises ValueError as
    ``c_robot`` does."""
    g = geometry(robot, precision)
    return {**g, "structure": ("pks", "scara").index(g["structure"]), **limits(robot, precision)}


def home(robot: str | Robot) -> ArrayF:
    """Where a simulated arm starts (rad; m for a prismatic joint): a preset's home
    (``lsvd_robot_preset_home``; the skeletons' is the paper's q0), a robot file's ``home``
    (``Robot.load``; the importer writes one), zeros for any other robot. Raises ValueError as
    ``c_robot`` does."""
    model = Robot.of(robot)
    if model.kind == "preset":
        mod: Any = _module("float64")
        out = np.zeros(6)
        mod.lib.lsvdpy_robot_preset_home(model.name.encode(), mod.ffi.from_buffer("double[]", out))
        prismatic = geometry(model)["prismatic"]
        return np.array([v if prismatic >> i & 1 else np.radians(v) for i, v in enumerate(out)])
    if model.file is not None:
        from .robotfile import load

        given = load(model.file).home
        if given is not None:
            return np.array(given, dtype=np.float64)
    return np.zeros(6)


def limits(robot: str | Robot, precision: str = "float64") -> dict[str, ArrayF]:
    """The robot's joint limits as the firmware holds them (after rounding to ``precision``).

    Returns a dict with ``"q_min"``, ``"q_max"`` (rad, m for a prismatic joint),
    ``"qdot_max"`` (rad/s, m/s), ``"qddot_max"`` (rad/s^2, m/s^2) and ``"qdddot_max"`` (rad/s^3,
    m/s^3), each a ``(6,)`` float64 array. Raises ValueError as ``c_robot`` does (unknown
    precision or preset, a refused robot, e.g. a speed, acceleration or jerk limit <= 0).
    """
    mod = _module(precision)
    held = robot_limits_of(c_robot(robot, precision), mod.lib, mod.ffi)
    names = ("q_min", "q_max", "qdot_max", "qddot_max", "qdddot_max")
    return dict(zip(names, held, strict=True))


def geometry(robot: str | Robot, precision: str = "float64") -> dict[str, Any]:
    """The robot's geometry as the firmware holds it (after rounding to ``precision``), in its
    frame 0 (joint 1 along z) at q = 0, and the mount that places frame 0 in the world.

    Returns a dict: ``"structure"`` (``"pks"`` or ``"scara"``), ``"prismatic"`` (the mask, bit i
    for joint i + 1), ``"axis"`` and ``"point"`` (``(6, 3)``: each joint's unit direction and a
    point on it, m), ``"tool_rotation"`` (``(3, 3)``, its columns the tool frame's axes) and
    ``"tool_position"`` (``(3,)``, m), float64 arrays, ``"structured"`` (the structure holds to
    rounding, so the 140 Hz path runs the structured kinematics of pose.h rather than the
    product of exponentials) and ``"mounted"`` (a mount other than the identity: the cycle
    converts to and from the world frame), ``"mount_rotation"`` (3, 3) and ``"mount_position"``
    (3,): world <- frame 0. Raises ValueError as ``c_robot`` does.
    """
    mod = _module(precision)
    ffi, lib = mod.ffi, mod.lib
    r = c_robot(robot, precision)
    structure, prismatic = ffi.new("int *"), ffi.new("int *")
    structured, mounted = ffi.new("int *"), ffi.new("int *")
    axis, point = np.zeros((6, 3)), np.zeros((6, 3))
    rotation, position = np.zeros((3, 3)), np.zeros(3)
    arrays = (ffi.from_buffer("double[]", a) for a in (axis, point, rotation, position))
    mount_r, mount_p = np.zeros((3, 3)), np.zeros(3)
    lib.lsvdpy_robot_geometry(
        r,
        structure,
        prismatic,
        *arrays,
        structured,
        mounted,
        ffi.from_buffer("double[]", mount_r),
        ffi.from_buffer("double[]", mount_p),
    )
    return {
        "structure": ("pks", "scara")[structure[0]],
        "prismatic": int(prismatic[0]),
        "axis": axis,
        "point": point,
        "tool_rotation": rotation,
        "tool_position": position,
        "structured": bool(structured[0]),
        "mounted": bool(mounted[0]),
        "mount_rotation": mount_r,
        "mount_position": mount_p,
    }


def _rows(name: str, a: npt.ArrayLike, width: int = 6) -> tuple[ArrayF, bool]:
    """(N, width) contiguous float64 rows and whether the input was a single row."""
    try:
        arr = np.asarray(a, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric, got {a!r}") from exc
    single = arr.ndim == 1
    if single:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != width:
        raise ValueError(f"{name} must have shape ({width},) or (N, {width}), got {arr.shape}")
    arr = np.ascontiguousarray(arr)
    # A NaN or an infinity makes the sum of squares non-finite; so do finite values above about
    # 1e154, which the elementwise test then lets through. One BLAS pass, half the time of
    # numpy's isfinite and all, for the batches that are finite.
    flat = arr.ravel()
    with np.errstate(over="ignore", invalid="ignore"):
        squares = flat @ flat
    if not np.isfinite(squares) and not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite (no NaN or Inf)")
    return arr, single


def _eps(eps: float) -> float:
    e = float(eps)
    if not np.isfinite(e) or e <= 0.0:
        raise ValueError(f"eps must be finite and > 0, got {eps!r}")
    return e


def forward(robot: str | Robot, q: npt.ArrayLike, *, precision: str = "float64") -> ArrayF:
    """Homogeneous tool pose at ``q``: ``(4, 4)`` for ``q`` of shape ``(6,)``, ``(N, 4, 4)`` for
    ``(N, 6)``.

    ``q`` holds joint angles (rad; m for a prismatic joint). The columns are x6, y6, z6 (the tool
    frame's axes) and o6 (the tool point, m) in the world frame: the base frame (the world frame of
    ``base`` for a DH robot) placed by the robot's mount; the last row is ``[0, 0, 0, 1]``.

    Raises ValueError for an unknown robot or precision, a refused robot, or a ``q`` that is not
    numeric, not finite, or not of shape ``(6,)`` or ``(N, 6)``.
    """
    mod = _module(precision)
    r = c_robot(robot, precision)
    qs, single = _rows("q", q)
    out = np.empty((qs.shape[0], 4, 4))
    mod.lib.lsvdpy_forward(
        r, qs.shape[0], mod.ffi.from_buffer("double[]", qs), mod.ffi.from_buffer("double[]", out)
    )
    return out[0] if single else out


def rotation_log(
    rotation: npt.ArrayLike, *, precision: str = "float64"
) -> tuple[ArrayF, ArrayF | float]:
    """The rotation's logarithm (firmware kinematics.h, ``lsvd_rotation_log``): ``(w, theta)``
    with ``w = theta k`` (rad), ``theta`` in [0, pi] the angle and ``k`` the unit axis of
    ``rotation = exp([w]x)``; what the controller's orientation error is of R_d R^T.

    ``rotation`` is ``(3, 3)`` (``w`` then ``(3,)`` and ``theta`` a float) or ``(N, 3, 3)``
    (``(N, 3)`` and ``(N,)``), a rotation matrix to rounding. At a half turn, where ``+-pi k``
    are both logarithms, ``w``'s component of largest magnitude is positive where R is exactly
    symmetric; near it the sign follows the skew part.

    Raises ValueError for a ``rotation`` that is not numeric, not finite or not of shape
    ``(3, 3)`` or ``(N, 3, 3)``.
    """
    mod = _module(precision)
    arr = np.asarray(rotation, dtype=np.float64)
    if arr.shape[-2:] != (3, 3) or arr.ndim not in (2, 3):
        raise ValueError(f"rotation must have shape (3, 3) or (N, 3, 3), got {arr.shape}")
    rows, _ = _rows("rotation", arr.reshape(-1, 9), 9)
    w = np.empty((rows.shape[0], 3))
    theta = np.empty(rows.shape[0])
    mod.lib.lsvdpy_rotation_log(
        rows.shape[0],
        mod.ffi.from_buffer("double[]", rows),
        mod.ffi.from_buffer("double[]", w),
        mod.ffi.from_buffer("double[]", theta),
    )
    return (w[0], float(theta[0])) if arr.ndim == 2 else (w, theta)


def _jac(robot: str | Robot, q: npt.ArrayLike, which: int, precision: str) -> ArrayF:
    mod = _module(precision)
    r = c_robot(robot, precision)
    qs, single = _rows("q", q)
    out = np.empty((qs.shape[0], 6, 6))
    mod.lib.lsvdpy_jacobian(
        r,
        qs.shape[0],
        mod.ffi.from_buffer("double[]", qs),
        which,
        mod.ffi.from_buffer("double[]", out),
    )
    return out[0] if single else out


def jacobian(robot: str | Robot, q: npt.ArrayLike, *, precision: str = "float64") -> ArrayF:
    """End-effector Jacobian of the tool point o6 at ``q``, eq. (2): ``(6, 6)`` for ``q`` of
    shape ``(6,)``, ``(N, 6, 6)`` for ``(N, 6)``.

    Column i is ``[z_i x (o6 - o_i); z_i]`` (``[z_i; 0]`` for a prismatic joint): it maps joint
    rates (rad/s, m/s) to the tool twist ``[v; w]`` (m/s, rad/s) in the world frame (for a mount
    M, blockdiag(M, M) times the frame-0 Jacobian), linear rows first. ``q`` in rad (m for a
    prismatic joint).

    Raises ValueError as ``forward`` does (robot, precision, shape or values of ``q``).
    """
    return _jac(robot, q, 0, precision)


def wrist_jacobian(robot: str | Robot, q: npt.ArrayLike, *, precision: str = "float64") -> ArrayF:
    """Wrist Jacobian J_w of eq. (4) at ``q``: ``(6, 6)`` or ``(N, 6, 6)`` like ``jacobian``.

    Column i is ``[z_i x (o4 - o_i); z_i]`` (``[0; z_i]`` for the wrist joints 4..6, whose axes
    pass through o4; ``[z_i; 0]`` for a prismatic joint): the twist of the wrist centre o4
    instead of the tool point (world frame as ``jacobian``, linear rows first; the mount turns
    its blocks, which stay block lower-triangular). Raises ValueError as ``forward`` does.
    """
    return _jac(robot, q, 1, precision)


def jdot_qdot(
    robot: str | Robot,
    q: npt.ArrayLike,
    qdot: npt.ArrayLike,
    *,
    generic: bool = False,
    precision: str = "float64",
) -> ArrayF:
    """The velocity product ``Jdot(q) qdot`` of eq. (19): ``(6,)`` for ``q`` and ``qdot`` of shape
    ``(6,)``, ``(N, 6)`` for ``(N, 6)``.

    The tool point's acceleration and the tool's angular acceleration ``[a; alpha]`` (m/s^2,
    rad/s^2, world frame as ``jacobian``) that the joint rates ``qdot`` (rad/s, m/s) give with
    zero joint accelerations, ``d/dt J(q + qdot t) qdot`` at ``t = 0``, in closed form from the
    structured kinematics (pose.h's ``lsvd_pose_jdot_qdot``); ``generic``: from the pose of the
    product of exponentials. Raises ValueError as ``forward`` does, or for shapes that differ.
    """
    mod = _module(precision)
    r = c_robot(robot, precision)
    qs, single = _rows("q", q)
    qd, single_d = _rows("qdot", qdot)
    if qd.shape != qs.shape or single != single_d:
        raise ValueError(f"q and qdot differ in shape: {qs.shape} and {qd.shape}")
    out = np.empty((qs.shape[0], 6))
    mod.lib.lsvdpy_jdot_qdot(
        r,
        qs.shape[0],
        mod.ffi.from_buffer("double[]", qs),
        mod.ffi.from_buffer("double[]", qd),
        1 if generic else 0,
        mod.ffi.from_buffer("double[]", out),
    )
    return out[0] if single else out


def _solve(
    robot: str | Robot,
    q: npt.ArrayLike,
    xdot: npt.ArrayLike,
    eps: float,
    method: str,
    precision: str,
    extra: ArrayF | None = None,
) -> tuple[ArrayF, npt.NDArray[np.int32], bool]:
    if method not in METHODS:
        raise ValueError(f"method must be one of {tuple(METHODS)}, got {method!r}")
    mod = _module(precision)
    r = c_robot(robot, precision)
    qs, single_q = _rows("q", q)
    xs, single_x = _rows("xdot", xdot)
    n = qs.shape[0]
    if xs.shape[0] not in (1, n):
        raise ValueError(f"q has {n} rows but xdot has {xs.shape[0]}; give one xdot or one per q")
    stride = 0 if xs.shape[0] == 1 else 6
    qdot = np.empty((n, 6))
    status = np.empty(n, dtype=np.int32)
    # servo: the three thresholds, then one scale per row (written by the firmware); wdls: KDL's
    # threshold (0: a fixed lambda); svf: lambda_max; the other methods read none of it
    extra = np.zeros(3) if extra is None else extra
    ffi = mod.ffi
    mod.lib.lsvdpy_solve(
        r,
        n,
        ffi.from_buffer("double[]", qs),
        ffi.from_buffer("double[]", xs),
        stride,
        _eps(eps),
        METHODS[method],
        ffi.from_buffer("double[]", qdot),
        ffi.from_buffer("int[]", status),
        ffi.from_buffer("double[]", extra),
    )
    return qdot, status, single_q and single_x


def lsvd_solve(
    robot: str | Robot,
    q: npt.ArrayLike,
    xdot: npt.ArrayLike,
    eps: float | None = None,
    *,
    method: str = "lsvd",
    precision: str = "float64",
) -> tuple[ArrayF, Any]:
    """Local SVD inverse (paper section 2): joint rates ``qdot`` that realise the tool twist
    ``xdot``, and the singular regions met, ``(qdot, regions)``.

    ``q`` is ``(6,)`` or ``(N, 6)`` (rad; m for a prismatic joint). ``xdot`` is ``[v; w]`` of the
    tool point (m/s, rad/s), ``(6,)`` or ``(N, 6)``: one row is used for every ``q``, otherwise
    one row per ``q``. ``eps`` is the singular-region bound (docs/errata.md#e4): a region is
    active when ``|alpha| < eps`` (m, the shoulder) or ``1 - c < eps`` or ``1 + c < eps`` (c = c3
    for the elbow, c5 for the wrist); inside, the clamped value is replaced by ``eps``; ``None``
    is the firmware's (``defaults(robot).eps``). ``method`` is ``"lsvd"`` or
    ``"lsvd-elbow-restricted"`` (eq. 14 only).

    Returns ``qdot`` (rad/s, m/s), ``(6,)`` when both ``q`` and ``xdot`` are single rows and
    ``(N, 6)`` otherwise, and ``regions``: the bit mask of the active regions (REGION_SHOULDER |
    REGION_ELBOW | REGION_WRIST), an int for one configuration or an int32 array ``(N,)`` for a
    batch. A negative value is an error code (ERR_ELBOW_RESTRICTED, the elbow-restricted method
    inside the elbow region), with that row of ``qdot`` zero.

    Raises ValueError for a ``method`` other than these two, ``eps`` not finite and > 0, ``q``
    and ``xdot`` with different numbers of rows (other than one ``xdot``), and the errors of
    ``forward`` (robot, precision, shape or values of ``q`` and ``xdot``).
    """
    if method not in ("lsvd", "lsvd-elbow-restricted"):
        raise ValueError(f"method must be 'lsvd' or 'lsvd-elbow-restricted', got {method!r}")
    if eps is None:
        eps = defaults(robot).eps
    qdot, status, single = _solve(robot, q, xdot, eps, method, precision)
    if single:
        return qdot[0], int(status[0])
    return qdot, status


def dlsi_solve(
    robot: str | Robot,
    q: npt.ArrayLike,
    xdot: npt.ArrayLike,
    eps: float | None = None,
    *,
    precision: str = "float64",
) -> ArrayF:
    """DLSI with the exact sigma_min, eqs. (16)/(17), on the full Jacobian (Jacobi SVD).

    ``q``, ``xdot`` and the shapes are those of ``lsvd_solve``. ``eps`` is the damping
    threshold: lambda^2 = eps^2 - sigma_min^2 when sigma_min < eps, 0 otherwise
    (docs/errata.md#e6); ``None`` is the firmware's region bound (``defaults(robot).eps``).
    Returns ``qdot`` (rad/s, m/s), ``(6,)`` for single rows, ``(N, 6)`` otherwise; the
    firmware's status (e.g. the SVD's sweep bound reached) is discarded.

    Raises ValueError for ``eps`` not finite and > 0, mismatched rows, and the errors of
    ``forward``.
    """
    if eps is None:
        eps = defaults(robot).eps
    qdot, _, single = _solve(robot, q, xdot, eps, "dlsi", precision)
    return qdot[0] if single else qdot


def pinv_solve(
    robot: str | Robot, q: npt.ArrayLike, xdot: npt.ArrayLike, *, precision: str = "float64"
) -> ArrayF:
    """SVD pseudo-inverse (one-sided Jacobi in the firmware) of the full Jacobian.

    Singular values below 6 * machine epsilon * sigma_max count as zero (numpy.linalg.pinv's
    tolerance, in the build's precision). ``q``, ``xdot`` and the shapes are those of
    ``lsvd_solve``. Returns ``qdot`` (rad/s, m/s), ``(6,)`` for single rows, ``(N, 6)``
    otherwise; the firmware's status is discarded.

    Raises ValueError for mismatched rows and the errors of ``forward``.
    """
    qdot, _, single = _solve(robot, q, xdot, 1.0, "pinv", precision)
    return qdot[0] if single else qdot


def wdls_solve(
    robot: str | Robot,
    q: npt.ArrayLike,
    xdot: npt.ArrayLike,
    damping: float | None = None,
    *,
    eps: float | None = None,
    precision: str = "float64",
) -> ArrayF:
    """Damped least squares on the full Jacobian. With ``eps`` 0 (the firmware's default), the
    textbook form, a fixed damping factor on every singular value: qdot = (J^T J + lambda^2 I)^-1
    J^T xdot. With ``eps`` > 0, Orocos KDL's ``ChainIkSolverVel_wdls`` as its users set it
    (``setEps``, ``setLambda``): each singular value below ``eps`` becomes sigma / (sigma^2 +
    l^2) with l^2 = (1 - (sigma_min / eps)^2) lambda^2, the others 1 / sigma.

    ``damping`` is lambda, finite and > 0. ``None`` for either is the firmware's default
    (``defaults(robot).wdls_lambda``, ``.wdls_eps``). ``q``, ``xdot`` and the shapes are those
    of ``lsvd_solve``. Returns ``qdot`` (rad/s, m/s), ``(6,)`` for single rows, ``(N, 6)``
    otherwise. Raises ValueError for ``damping`` not finite and > 0, ``eps`` not finite and
    >= 0, mismatched rows, and the errors of ``forward``.
    """
    given = defaults(robot)
    damping = given.wdls_lambda if damping is None else damping
    eps = given.wdls_eps if eps is None else eps
    if not (math.isfinite(eps) and eps >= 0.0):
        raise ValueError(f"eps must be finite and >= 0, got {eps!r}")
    extra = np.array([float(eps), 0.0, 0.0])
    qdot, _, single = _solve(robot, q, xdot, damping, "wdls", precision, extra)
    return qdot[0] if single else qdot


def svf_solve(
    robot: str | Robot,
    q: npt.ArrayLike,
    xdot: npt.ArrayLike,
    eps: float | None = None,
    *,
    lambda_max: float | None = None,
    precision: str = "float64",
) -> ArrayF:
    """Singular-value filtering (Chiaverini, the paper's reference 8) on the full Jacobian: the
    pseudo-inverse, except that the smallest singular value, when below ``eps``, becomes
    sigma_min / (sigma_min^2 + l^2) with l^2 = (1 - (sigma_min / eps)^2) lambda_max^2; every
    other singular value is inverted (those at or below the pseudo-inverse's cut-off count as
    zero).

    ``eps`` and ``lambda_max`` are finite and > 0; ``None`` is the firmware's default
    (``defaults(robot).svf_eps``, ``.svf_lambda_max``). ``q``, ``xdot`` and the shapes are those
    of ``lsvd_solve``. Returns ``qdot`` (rad/s, m/s), ``(6,)`` for single
    rows, ``(N, 6)`` otherwise. Raises ValueError for ``eps`` or ``lambda_max`` not finite and
    > 0, mismatched rows, and the errors of ``forward``.
    """
    given = defaults(robot)
    eps = given.svf_eps if eps is None else eps
    lambda_max = given.svf_lambda_max if lambda_max is None else lambda_max
    if not (math.isfinite(lambda_max) and lambda_max > 0.0):
        raise ValueError(f"lambda_max must be finite and > 0, got {lambda_max!r}")
    extra = np.array([float(lambda_max), 0.0, 0.0])
    qdot, _, single = _solve(robot, q, xdot, eps, "svf", precision, extra)
    return qdot[0] if single else qdot


def servo_solve(
    robot: str | Robot,
    q: npt.ArrayLike,
    xdot: npt.ArrayLike,
    *,
    lower: float | None = None,
    hard_stop: float | None = None,
    leaving: float | None = None,
    precision: str = "float64",
) -> tuple[ArrayF, Any]:
    """MoveIt Servo's singularity handling (firmware/include/lsvd/servo.h): the pseudo-inverse,
    scaled down linearly as the Jacobian's condition number goes from ``lower`` to
    ``hard_stop`` while ``xdot`` moves towards the singularity (a ramp ``leaving`` times longer
    when it moves away), and zero (a halt) at or above ``hard_stop``; ``None`` is the firmware's
    default, MoveIt Servo's (``defaults(robot).servo_lower``, ``.servo_hard_stop``,
    ``.servo_leaving``). Returns
    ``(qdot, scale)``: ``qdot`` as ``pinv_solve`` gives it times ``scale``, and ``scale`` in
    [0, 1], a float for single rows or an array ``(N,)``. Raises ValueError as ``pinv_solve``
    and for thresholds the firmware refuses (not finite, 0 < lower < hard_stop, leaving >= 1).
    """
    given = defaults(robot)
    lower = given.servo_lower if lower is None else lower
    hard_stop = given.servo_hard_stop if hard_stop is None else hard_stop
    leaving = given.servo_leaving if leaving is None else leaving
    qs, _ = _rows("q", q)
    xs, _ = _rows("xdot", xdot)
    n = max(qs.shape[0], xs.shape[0])
    if not (0 < lower < hard_stop and leaving >= 1 and math.isfinite(hard_stop + leaving)):
        raise ValueError(
            f"servo thresholds need 0 < lower < hard_stop and leaving >= 1, finite; got "
            f"{lower}, {hard_stop}, {leaving}"
        )
    extra = np.concatenate([[lower, hard_stop, leaving], np.ones(n)])
    qdot, _, single = _solve(robot, q, xdot, 1.0, "servo", precision, extra)
    if single:
        return qdot[0], float(extra[3])
    return qdot, extra[3:].copy()


@dataclasses.dataclass(frozen=True, eq=False)
class IkSolution:
    """One solution of ``ik``: the joint positions and the configuration they are in.

    ``q``: ``(6,)`` float64, rad (m for the SCARA's joint 3), within the joint limits.
    ``shoulder``: ``"front"`` or ``"back"`` (the PKS's wrist centre on the side of joint 1's axis
    that u = z0 x z1 points to, or behind it); ``None`` for the SCARA. ``elbow``: ``"up"`` or
    ``"down"`` for the PKS (the elbow above or below the line from joint 2's axis to the wrist
    centre, for an arm reaching out from joint 1's axis), ``"right"`` or ``"left"`` for the
    SCARA (seen from above, of the line from joint 1's axis to the wrist centre). ``wrist``:
    ``"noflip"`` or ``"flip"`` (sin(q5 - wrist offset) >= 0 or < 0). ``singular``: the
    singularities the pose is at, among ``"wrist"`` (q4 kept from ``q_near``), ``"elbow"`` and
    ``"shoulder"``. ``refined``: Newton's method refined the closed form (a robot whose
    structure is not exact). ``flags``: the firmware's bits (``IK_*``), all of the above.
    """

    q: ArrayF
    shoulder: str | None
    elbow: str
    wrist: str
    singular: tuple[str, ...]
    refined: bool
    flags: int

    @classmethod
    def of(cls, q: ArrayF, flags: int, scara: bool) -> IkSolution:
        """The solution of the firmware's ``q`` and ``flags`` (a SCARA's when ``scara``)."""
        elbow = flags & IK_ELBOW_DOWN
        singular = tuple(
            name
            for name, bit in (
                ("wrist", IK_WRIST_SINGULAR),
                ("elbow", IK_ELBOW_SINGULAR),
                ("shoulder", IK_SHOULDER_SINGULAR),
            )
            if flags & bit
        )
        return cls(
            q=q,
            shoulder=None if scara else ("back" if flags & IK_SHOULDER_BACK else "front"),
            elbow=("left" if elbow else "right") if scara else ("down" if elbow else "up"),
            wrist="flip" if flags & IK_WRIST_FLIP else "noflip",
            singular=singular,
            refined=bool(flags & IK_REFINED),
            flags=int(flags),
        )


_LAST_ROW = np.array([0.0, 0.0, 0.0, 1.0])


def _poses(T: npt.ArrayLike | tuple[npt.ArrayLike, npt.ArrayLike]) -> tuple[ArrayF, bool]:
    """(N, 4, 4) contiguous float64 poses from a (4, 4) or (N, 4, 4) T or a pair (R, p), and
    whether a single pose was given."""
    if isinstance(T, tuple):
        if len(T) != 2:
            raise ValueError("T must be a 4x4 transform or a pair (rotation, position)")
        R, _ = _rows("rotation", np.reshape(np.asarray(T[0], dtype=np.float64), (-1, 9)), 9)
        p, _ = _rows("position", np.reshape(np.asarray(T[1], dtype=np.float64), (-1, 3)), 3)
        if R.shape[0] != p.shape[0]:
            raise ValueError(f"{R.shape[0]} rotations but {p.shape[0]} positions")
        out = np.zeros((R.shape[0], 4, 4))
        out[:, :3, :3] = R.reshape(-1, 3, 3)
        out[:, :3, 3] = p
        out[:, 3, 3] = 1.0
        return out, np.ndim(T[1]) == 1
    arr = np.asarray(T, dtype=np.float64)
    single = arr.ndim == 2
    if arr.shape[-2:] != (4, 4) or arr.ndim not in (2, 3):
        raise ValueError(f"T must have shape (4, 4) or (N, 4, 4), got {arr.shape}")
    flat, _ = _rows("T", arr.reshape(-1, 16), 16)
    poses = flat.reshape(-1, 4, 4)
    # the last row [0, 0, 0, 1] to 1e-12 (np.allclose costs more than the closed form itself)
    if float(np.abs(poses[:, 3, :] - _LAST_ROW).max()) > 1e-12:
        raise ValueError("T's last row must be [0, 0, 0, 1]")
    return poses, single


def ik_batch(
    robot: str | Robot,
    T: npt.ArrayLike | tuple[npt.ArrayLike, npt.ArrayLike],
    q_near: npt.ArrayLike | None = None,
    *,
    precision: str = "float64",
) -> tuple[ArrayF, npt.NDArray[np.int32], npt.NDArray[np.int32], npt.NDArray[np.int32]]:
    """``lsvd_ik`` (firmware/include/lsvd/ik.h) of N poses in one call, looped in C.

    ``T``: ``(N, 4, 4)`` (or ``(4, 4)``) homogeneous tool poses in the world frame (the mount's;
    m), or a pair ``(R, p)`` of ``(N, 3, 3)`` rotations and ``(N, 3)`` positions. ``q_near``:
    ``None``, one ``(6,)`` row for every pose, or ``(N, 6)``; the solutions come nearest to it
    first, and its joints choose the 2 pi shifts (``ik``). Returns ``(q, flags, count,
    status)``: ``q`` ``(N, 8, 6)`` with the rows past each pose's count NaN, ``flags``
    ``(N, 8)`` (``IK_*``, 0 past the count), ``count`` ``(N,)`` and ``status`` ``(N,)``, the
    firmware's code per pose: 0, ``ERR_IK_UNREACHABLE``, ``ERR_IK_LIMITS``, or
    ``ERR_QUATERNION`` for a rotation that is not one (orthonormal to 1e-5, det > 0).

    Raises ValueError for the errors of ``forward`` (robot, precision), a ``T`` or ``q_near``
    of the wrong shape, non-finite, or a last row of ``T`` other than ``[0, 0, 0, 1]``.
    """
    mod = _module(precision)
    r = c_robot(robot, precision)
    poses, _ = _poses(T)
    n = poses.shape[0]
    ffi = mod.ffi
    near = ffi.NULL
    stride = 0
    if q_near is not None:
        qn, _ = _rows("q_near", q_near)
        if qn.shape[0] not in (1, n):
            raise ValueError(f"T has {n} poses but q_near has {qn.shape[0]} rows")
        stride = 0 if qn.shape[0] == 1 else 6
        near = ffi.from_buffer("double[]", qn)
    q = np.empty((n, IK_MAX_SOLUTIONS, 6))
    flags = np.empty((n, IK_MAX_SOLUTIONS), dtype=np.int32)
    count = np.empty(n, dtype=np.int32)
    status = np.empty(n, dtype=np.int32)
    mod.lib.lsvdpy_ik(
        r,
        n,
        ffi.from_buffer("double[]", poses),
        near,
        stride,
        ffi.from_buffer("double[]", q),
        ffi.from_buffer("int[]", flags),
        ffi.from_buffer("int[]", count),
        ffi.from_buffer("int[]", status),
    )
    return q, flags, count, status


def ik(
    robot: str | Robot,
    T: npt.ArrayLike | tuple[npt.ArrayLike, npt.ArrayLike],
    q_near: npt.ArrayLike | None = None,
    *,
    precision: str = "float64",
) -> list[IkSolution]:
    """Every joint configuration within the joint limits that puts the tool frame at ``T``: the
    firmware's closed-form inverse kinematics (``lsvd_ik``, docs/algorithm.md#ik).

    ``T``: a ``(4, 4)`` homogeneous pose of the tool frame in the world frame (columns x6, y6, z6,
    o6 as ``forward`` gives them; m), or a pair ``(R, p)``. ``q_near``: ``(6,)`` (rad, m) or
    ``None``. Returns a list of ``IkSolution`` (at most 8: shoulder x elbow x wrist flip for the
    6R arms, elbow x flip for the SCARA), nearest to ``q_near`` first (squared joint distance;
    ties, and every solution without ``q_near``, in the configuration order: front before back,
    up (right) before down (left), no flip before flip). A revolute joint takes the 2 pi shift
    within its limits nearest ``q_near``'s (0 without). At a singular wrist, q4 is ``q_near``'s
    (0 without). An empty list when no configuration reaches the pose or none is within the
    joint limits (``ik_batch`` tells these apart).

    Raises ValueError as ``ik_batch`` does, and for a rotation that is not one (orthonormal to
    1e-5, det > 0).
    """
    q, flags, count, status = ik_batch(robot, T, q_near, precision=precision)
    if q.shape[0] != 1:
        raise ValueError(f"T must be one pose, got {q.shape[0]}; ik_batch solves several")
    if status[0] == ERR_QUATERNION:
        raise ValueError("T's rotation is not a rotation (orthonormal to 1e-5, det > 0)")
    scara = _module(precision).lib.lsvdpy_robot_structure(c_robot(robot, precision)) == 1
    return [IkSolution.of(q[0, i].copy(), int(flags[0, i]), scara) for i in range(count[0])]
