"""The closed-form inverse kinematics (firmware/include/lsvd/ik.h, ``lsvd.kernel.ik``) against
independent references: the product-of-exponentials forward kinematics (``kernel.forward``,
itself checked against reference_kinematics.py), a numerical multi-start solver written here
(damped Newton from many random starts, distinct converged solutions clustered) for the number
of solutions, and the reference frames for the meaning of the configuration flags."""

from __future__ import annotations

import numpy as np
import pytest
import reference_kinematics as ref
from conftest import ROBOTS
from lsvd import Robot, kernel

POSES = 10_000
TWO_PI = 2.0 * np.pi

# The PUMA 560 with joint 3 tilted by 0.003 degrees against joint 2: within lsvd_robot_finish's
# tolerances, not exact, so lsvd_ik refines the closed form by Newton's method.
PUMA_D, PUMA_A, PUMA_ALPHA = ref.DH_TABLES["puma560"]
TILTED = Robot.from_dh(
    PUMA_D,
    PUMA_A,
    [90.0, 0.003, -90.0, 90.0, -90.0, 0.0],
    degrees=True,
    name="puma560-tilted",
    q_min=np.radians([-160, -45, -225, -110, -100, -266]),
    q_max=np.radians([160, 225, 45, 170, 100, 266]),
)


def _imported() -> dict[str, Robot]:
    """Real arms from their descriptions (rtb-data's KUKA URDFs and xacros) as lsvd-robot import
    fits them, on the floor, and three of them mounted otherwise: the IK takes world-frame
    poses."""
    from pathlib import Path

    import rtbdata
    from lsvd import importer

    kuka = Path(rtbdata.__file__).parent / "xacro" / "kuka_description"
    urdfs = {"kr16_2": "kr16", "kr210l150": "kr210", "kr120r2500pro": "kr120"}
    xacros = {
        "kr6r700sixx": "kr6",
        "kr6r900sixx": "kr6",
        "kr10r1100sixx": "kr10",
        "kr150_2": "kr150",
        "kr5_arc": "kr5",
        "kr3r540": "kr3",
    }
    sources = {n: (kuka / f"kuka_{d}/urdf/{n}.urdf", {}) for n, d in urdfs.items()}
    sources |= {
        n: (kuka / f"kuka_{d}/urdf/{n}.xacro", {f"kuka_{d}_support": kuka / f"kuka_{d}"})
        for n, d in xacros.items()
    }
    mounts: list[tuple[str, str | tuple[float, ...]]] = [(n, "floor") for n in sources]
    mounts += [("kr210l150", "ceiling"), ("kr120r2500pro", (0.3, -0.2, 1.0, 0.2, -0.4, 0.7))]
    out = {}
    for name, mount in mounts:
        path, packages = sources[name]
        label = f"{name}-{mount if isinstance(mount, str) else 'tilted'}"
        desc = importer.describe(path, mount=mount, packages=packages)[0]
        out[label] = Robot.of_description(desc)
    return out


IMPORTED = _imported()


def _prismatic(robot: str | Robot) -> np.ndarray:
    return np.array([robot == "scara" and j == 2 for j in range(6)])


def _wrap(x: np.ndarray) -> np.ndarray:
    return (x + np.pi) % TWO_PI - np.pi


def _joint_diff(a: np.ndarray, b: np.ndarray, prismatic: np.ndarray) -> np.ndarray:
    """|a - b| per joint, revolute joints up to 2 pi shifts."""
    d = a - b
    return np.abs(np.where(prismatic, d, _wrap(d)))


def _random_q(robot: str | Robot, n: int, rng: np.random.Generator) -> np.ndarray:
    lim = kernel.limits(robot)
    return rng.uniform(lim["q_min"], lim["q_max"], (n, 6))


def _pose_error(Ta: np.ndarray, Tb: np.ndarray) -> np.ndarray:
    """The largest entry of Ta - Tb per pose (m and dimensionless)."""
    return np.abs(Ta - Tb).reshape(*Ta.shape[:-2], 16).max(axis=-1)


def _solved(robot, n=POSES, seed=0, precision="float64", near=True):
    rng = np.random.default_rng(seed)
    q = _random_q(robot, n, rng)
    T = kernel.forward(robot, q)
    qs, flags, count, status = kernel.ik_batch(robot, T, q if near else None, precision=precision)
    return q, T, qs, flags, count, status


def _check_solutions(robot, T, qs, flags, count) -> None:
    """Every solution reaches T within the limits; those of a pose are distinct, in distinct
    configurations."""
    valid = np.arange(8)[None, :] < count[:, None]
    assert np.isnan(qs[~valid]).all() and not np.isnan(qs[valid]).any()
    reached = kernel.forward(robot, qs[valid])
    assert _pose_error(reached, np.repeat(T[:, None], 8, axis=1)[valid]).max() <= 1e-9
    lim = kernel.limits(robot)
    assert (qs[valid] >= lim["q_min"]).all() and (qs[valid] <= lim["q_max"]).all()
    # the configuration bits of one pose's solutions are distinct, and so are the solutions
    config = np.where(valid, flags & kernel.IK_CONFIGURATION, -1 - np.arange(8)[None, :])
    assert all(len(set(row)) == 8 for row in config)
    gaps = np.abs(qs[:, :, None, :] - qs[:, None, :, :]).max(axis=-1)
    pair = valid[:, :, None] & valid[:, None, :] & ~np.eye(8, dtype=bool)[None]
    assert gaps[pair].min() > 1e-6
    refined = not kernel.geometry(robot)["structured"]  # the closed form refined by Newton
    assert (((flags[valid] & kernel.IK_REFINED) != 0) == refined).all()


@pytest.mark.parametrize("robot", [*ROBOTS, *IMPORTED.values()], ids=[*ROBOTS, *IMPORTED])
def test_every_solution_reaches_the_pose_within_the_limits(robot):
    _, T, qs, flags, count, status = _solved(robot)
    assert (status == kernel.OK).all() and (count >= 1).all()
    _check_solutions(robot, T, qs, flags, count)


def test_a_robot_that_is_not_exact_is_refined():
    """TILTED: every solution returned is refined to the pose; the original configuration is
    found but for poses within the structure's tolerance band of a shoulder or elbow
    singularity (ik.h), where Newton's method, seeded at the nearest exact robot's singular
    configuration, converges too slowly."""
    q, T, qs, flags, count, status = _solved(TILTED)
    assert np.isin(status, [kernel.OK, kernel.ERR_IK_UNREACHABLE]).all()
    _check_solutions(TILTED, T, qs, flags, count)
    found = (_joint_diff(qs, q[:, None, :], _prismatic(TILTED)).max(axis=-1) <= 1e-8).any(axis=1)
    assert found.mean() >= 0.99
    for qi in q[~found]:
        near = ref.region_quantities("puma560", qi)
        assert abs(near["alpha"]) < 1e-2 or 1.0 - abs(near["elbow"]) < 1e-4, qi


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_original_configuration_comes_first_and_the_rest_nearest_first(robot):
    q, _, qs, _, count, _ = _solved(robot, seed=1)
    prismatic = _prismatic(robot)
    # the original q, up to 2 pi shifts, is the first solution, at distance 0
    assert _joint_diff(qs[:, 0], q, prismatic).max() <= 1e-8
    assert np.abs(qs[:, 0] - q).max() <= 1e-8  # its shifts are q's own: nearest q_near
    valid = np.arange(8)[None, :] < count[:, None]
    d2 = np.where(valid, ((np.nan_to_num(qs) - q[:, None, :]) ** 2).sum(axis=-1), 1e300)
    assert (np.diff(d2, axis=1)[valid[:, 1:]] >= 0).all()
    # each revolute joint of each solution is its shift within the limits nearest q_near
    lim = kernel.limits(robot)
    for shift in (-TWO_PI, TWO_PI):
        other = qs + shift
        inside = (other >= lim["q_min"]) & (other <= lim["q_max"]) & ~prismatic
        nearer = np.abs(other - q[:, None, :]) < np.abs(qs - q[:, None, :]) - 1e-12
        assert not (inside & nearer & valid[..., None]).any()


@pytest.mark.parametrize("robot", ROBOTS)
def test_without_q_near_the_configuration_order_and_shifts_nearest_zero(robot):
    q, _, qs, flags, count, status = _solved(robot, n=2000, seed=2, near=False)
    assert (status == kernel.OK).all()
    valid = np.arange(8)[None, :] < count[:, None]
    config = np.where(valid, flags & kernel.IK_CONFIGURATION, 99)
    assert all((np.diff(row[:n]) > 0).all() for row, n in zip(config, count, strict=True))
    # the original q is among the solutions, up to 2 pi shifts
    prismatic = _prismatic(robot)
    found = _joint_diff(qs, q[:, None, :], prismatic).max(axis=-1) <= 1e-8
    assert found.any(axis=1).all()
    lim = kernel.limits(robot)
    for shift in (-TWO_PI, TWO_PI):
        other = qs + shift
        inside = (other >= lim["q_min"]) & (other <= lim["q_max"]) & ~prismatic
        nearer = np.abs(other) < np.abs(qs) - 1e-12
        assert not (inside & nearer & valid[..., None]).any()


def _flags_from_frames(robot: str, q: np.ndarray) -> int:
    """The configuration bits of q from the reference frames (ik.h's definitions)."""
    fr = ref.frames(robot, q)
    z, o, o4 = fr["z"], fr["o"], fr["o4"]
    flip = np.cross(z[3], z[5]) @ z[4] < 0  # sin(q5 - gamma) = (z3 x z5) . z4
    if robot == "scara":
        se = np.cross(o[1] - o[0], o4 - o[1])[2]
        return int(flip) | (kernel.IK_ELBOW_LEFT if se < 0 else 0)
    ru = np.cross(z[0], z[1]) @ (o4 - o[0])
    se = z[1] @ np.cross(o[2] - o[1], o4 - o[2])  # the in-plane parts' cross product
    down = se * ru > 0
    return (
        int(flip)
        | (kernel.IK_ELBOW_DOWN if down else 0)
        | (kernel.IK_SHOULDER_BACK if ru < 0 else 0)
    )


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_flags_name_the_configuration(robot):
    q, T, qs, flags, count, _ = _solved(robot, n=150, seed=3)
    for row, fl, n in zip(qs, flags, count, strict=True):
        for qi, f in zip(row[:n], fl[:n], strict=True):
            assert f & kernel.IK_CONFIGURATION == _flags_from_frames(robot, qi)
    solutions = kernel.ik(robot, T[0], q[0])
    assert len(solutions) == count[0]
    first = solutions[0]
    assert first.flags == flags[0, 0] and np.array_equal(first.q, qs[0, 0])
    assert first.wrist == ("flip" if flags[0, 0] & kernel.IK_WRIST_FLIP else "noflip")
    if robot == "scara":
        assert first.shoulder is None and first.elbow in ("left", "right")
    else:
        assert first.shoulder in ("front", "back") and first.elbow in ("up", "down")


# ---- the number of solutions, against a numerical multi-start solver ----


def _rotation_error(R: np.ndarray, T: np.ndarray) -> np.ndarray:
    """0.5 sum_i r_i x t_i over the columns: the rotation from R to T, to first order."""
    return 0.5 * np.cross(R.transpose(0, 2, 1), T.transpose(0, 2, 1)).sum(axis=1)


def _residual(robot, T: np.ndarray, q: np.ndarray) -> np.ndarray:
    F = kernel.forward(robot, q)
    return np.concatenate(
        [T[:, :3, 3] - F[:, :3, 3], _rotation_error(F[:, :3, :3], T[:, :3, :3])], axis=1
    )


def _newton(robot, T: np.ndarray, q: np.ndarray, steps: int = 60) -> tuple[np.ndarray, np.ndarray]:
    """Damped Newton (Levenberg-Marquardt with a fixed small damping, steps clipped to 0.3 rad)
    from each row of q towards its row of T, then undamped Newton steps, which converge
    quadratically near a root however small the Jacobian's least singular value: the final q
    and the largest entry of the pose error."""
    for k in range(steps + 8):
        e = _residual(robot, T, q)
        J = kernel.jacobian(robot, q)
        step = np.zeros_like(q)
        if k < steps:
            Jt = J.transpose(0, 2, 1)
            step = np.linalg.solve(Jt @ J + 1e-6 * np.eye(6), Jt @ e[..., None])[..., 0]
        else:
            ok = np.abs(np.linalg.det(J)) > 1e-12
            step[ok] = np.linalg.solve(J[ok], e[ok][..., None])[..., 0]
        big = np.abs(step).max(axis=1, keepdims=True)
        q = q + step * np.minimum(1.0, 0.3 / np.maximum(big, 1e-300))
    return q, np.abs(_residual(robot, T, q)).max(axis=1)


def _distinct_within_limits(robot, q: np.ndarray) -> list[np.ndarray]:
    """The distinct (up to 2 pi shifts) rows of q that have a shift within the joint limits."""
    lim = kernel.limits(robot)
    prismatic = _prismatic(robot)
    lo, hi = lim["q_min"], lim["q_max"]
    # the smallest shift of each joint at or above q_min; within the limits if <= q_max
    shifted = np.where(prismatic, q, lo + np.mod(q - lo, TWO_PI))
    inside = ((shifted <= hi + 1e-9) & (shifted >= lo - 1e-9)).all(axis=1)
    kept: list[np.ndarray] = []
    for row in shifted[inside]:
        # 1e-4 rad: near a singularity a converged row is less precise than its residual
        if all(_joint_diff(row, k, prismatic).max() > 1e-4 for k in kept):
            kept.append(row)
    return kept


@pytest.mark.parametrize(
    "robot",
    [*ROBOTS, TILTED, *IMPORTED.values()],
    ids=[*ROBOTS, "puma560-tilted", *IMPORTED],
)
def test_the_number_of_solutions_is_what_a_multistart_solver_finds(robot):
    """250 starts per pose, uniform over the joint ranges and a tenth beyond; TILTED may lose
    solutions within its structure's band of a shoulder or elbow singularity (ik.h), and there
    its solutions are among the solver's."""
    rng = np.random.default_rng(4)
    n, starts = 30, 250
    q = _random_q(robot, n, rng)
    T = kernel.forward(robot, q)
    qs, _, count, _ = kernel.ik_batch(robot, T, q)
    lim = kernel.limits(robot)
    span = lim["q_max"] - lim["q_min"]
    q0 = lim["q_min"] - 0.1 * span + 1.2 * span * rng.random((n * starts, 6))
    qn, err = _newton(robot, np.repeat(T, starts, axis=0), q0)
    prismatic = _prismatic(robot)
    for i in range(n):
        rows = qn[i * starts : (i + 1) * starts][err[i * starts : (i + 1) * starts] < 1e-10]
        numeric = _distinct_within_limits(robot, rows)
        for s in qs[i, : count[i]]:
            assert min(_joint_diff(k, s, prismatic).max() for k in numeric) < 1e-4
        near = ref.region_quantities("puma560", q[i])
        if robot is TILTED and (abs(near["alpha"]) < 1e-2 or 1 - abs(near["elbow"]) < 1e-4):
            assert count[i] <= len(numeric)
        else:
            assert count[i] == len(numeric), (i, len(numeric), count[i])


# ---- the edges: unreachable, limits, singular poses, precision, bad arguments ----


@pytest.mark.parametrize("robot", ROBOTS)
def test_a_pose_beyond_reach_has_no_solution(robot):
    rng = np.random.default_rng(5)
    q = _random_q(robot, 200, rng)
    T = kernel.forward(robot, q)
    lengths = ref.arm_lengths(robot)
    reach = lengths["upper"] + lengths["fore"] + lengths["h"] + lengths["lateral"] + 1.0
    # out along the horizontal, away from joint 1's axis (the base's origin on it)
    out = T[:, :3, 3] * [1.0, 1.0, 0.0]
    T[:, :3, 3] = T[:, :3, 3] + reach * out / np.linalg.norm(out, axis=1, keepdims=True)
    qs, _, count, status = kernel.ik_batch(robot, T)
    assert (status == kernel.ERR_IK_UNREACHABLE).all() and (count == 0).all()
    assert np.isnan(qs).all()
    assert kernel.ik(robot, T[0]) == []


def test_the_lateral_offset_keeps_the_wrist_centre_off_joint_1s_axis():
    """puma560: the wrist centre, its tool point, is 0.15005 m from joint 1's axis in every
    configuration; a pose 0.022 m from it is out of reach."""
    T = kernel.forward("puma560", np.radians([10, 40, -20, 30, 50, 60]))
    T[:3, 3] = [0.01, 0.02, 0.9]
    _, _, count, status = kernel.ik_batch("puma560", T)
    assert status[0] == kernel.ERR_IK_UNREACHABLE and count[0] == 0


def test_a_pose_only_beyond_the_limits_is_told_apart():
    """The SCARA's quill beyond its stroke: reachable by the arm, not within the limits."""
    q = np.array([0.3, 1.0, -0.1, 0.2, 0.5, 0.1])
    T = kernel.forward("scara", q)
    T[2, 3] += 0.5
    _, _, count, status = kernel.ik_batch("scara", T)
    assert status[0] == kernel.ERR_IK_LIMITS and count[0] == 0
    assert kernel.ik("scara", T) == []
    assert "joint limits" in kernel.error_text(kernel.ERR_IK_LIMITS)


@pytest.mark.parametrize("robot", ROBOTS)
def test_at_the_wrist_singularity_q4_is_kept_from_q_near(robot):
    """Configurations with q5 at the wrist singularity and the arm away from its own (where
    the arm's angles round worse than the wrist's band, ik.h)."""
    rng = np.random.default_rng(6)
    q = _random_q(robot, 80, rng)
    home = ref.frames(robot, np.zeros(6))["z"]
    q[:, 4] = 0.0 if home[3] @ home[5] > 0 else np.pi  # sin(q5 - gamma) = 0, gamma 0 or pi
    regions = [ref.region_quantities(robot, qi) for qi in q]
    q = q[[abs(r["alpha"]) > 0.05 and 1 - abs(r["elbow"]) > 0.01 for r in regions]][:50]
    T = kernel.forward(robot, q)
    near = q.copy()
    near[:, 3] = _random_q(robot, 50, rng)[:, 3]
    qs, flags, count, status = kernel.ik_batch(robot, T, near)
    assert (status == kernel.OK).all() and len(q) == 50
    prismatic = _prismatic(robot)
    valid = np.arange(8)[None, :] < count[:, None]
    reached = kernel.forward(robot, qs[valid])
    assert _pose_error(reached, np.repeat(T[:, None], 8, axis=1)[valid]).max() <= 1e-9
    # the original arm's solution (the others' wrists are not singular): one, q4 from q_near
    arm = (_joint_diff(qs[..., :3], q[:, None, :3], prismatic[:3]).max(axis=-1) < 1e-8) & valid
    assert (arm.sum(axis=1) == 1).all()
    assert (flags[arm] & kernel.IK_WRIST_SINGULAR).all()
    assert not (flags[arm] & kernel.IK_WRIST_FLIP).any()
    assert np.abs(qs[arm][:, 3] - near[:, 3]).max() < 1e-9
    # without q_near, q4 is 0
    qs, flags, count, _ = kernel.ik_batch(robot, T)
    singular = (flags & kernel.IK_WRIST_SINGULAR) != 0
    assert singular.sum(axis=1).min() >= 1 and np.abs(qs[singular][:, 3]).max() < 1e-12
    solution = next(s for s in kernel.ik(robot, T[0], near[0]) if s.singular)
    assert solution.singular == ("wrist",) and solution.wrist == "noflip"


def test_at_the_shoulder_singularity_q1_is_kept_from_q_near():
    """irb2000's home pose: the wrist centre on joint 1's axis (no lateral offset)."""
    q = np.radians([0.0, 120.0, -60.0, 10.0, 40.0, 20.0])
    T = kernel.forward("irb2000", q)
    near = q + np.array([0.7, 0, 0, 0, 0, 0])
    solutions = kernel.ik("irb2000", T, near)
    assert solutions and all("shoulder" in s.singular for s in solutions)
    assert all(s.shoulder == "front" for s in solutions)
    assert all(abs(s.q[0] - near[0]) < 1e-9 for s in solutions)
    reached = kernel.forward("irb2000", np.array([s.q for s in solutions]))
    assert _pose_error(reached, T[None]).max() <= 1e-9


def test_the_stretched_elbow_has_one_solution():
    q = np.radians([20.0, 50.0, 0.0, 10.0, 40.0, 20.0])  # zebra0: q3 = 0, the arm stretched
    T = kernel.forward("zebra0", q)
    solutions = kernel.ik("zebra0", T, q)
    assert [s.singular for s in solutions] == [("elbow",)] * len(solutions)
    assert len({(s.shoulder, s.wrist) for s in solutions}) == len(solutions)
    np.testing.assert_allclose(solutions[0].q, q, atol=1e-7)
    reached = kernel.forward("zebra0", np.array([s.q for s in solutions]))
    assert _pose_error(reached, T[None]).max() <= 1e-9


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_float32_build_within_its_rounding(robot):
    q, T, _, _, count, _ = _solved(robot, n=2000, seed=7)
    q32, _, count32, status32 = kernel.ik_batch(robot, T, q, precision="float32")
    assert (status32 == kernel.OK).all()
    valid = np.arange(8)[None, :] < count32[:, None]
    reached = kernel.forward(robot, q32[valid])
    # float rounding of the pose (arms of about a metre), through the solution
    assert _pose_error(reached, np.repeat(T[:, None], 8, axis=1)[valid]).max() <= 5e-5
    # the original first, but where float rounding moves q4 and q6 of a nearly singular wrist
    assert (np.abs(q32[:, 0] - q).max(axis=1) <= 1e-3).mean() >= 0.99
    # the count differs only within float rounding's band of a singularity or a limit
    assert (count32 == count).mean() >= 0.995


def test_the_rotation_and_position_pair_and_single_poses():
    q = np.radians([10.0, 40.0, -20.0, 30.0, 50.0, 60.0])
    T = kernel.forward("kr5", q)
    a = kernel.ik("kr5", T, q)
    b = kernel.ik("kr5", (T[:3, :3], T[:3, 3]), q)
    assert [s.flags for s in a] == [s.flags for s in b]
    assert all(np.array_equal(s.q, t.q) for s, t in zip(a, b, strict=True))
    np.testing.assert_allclose(a[0].q, q, atol=1e-10)


@pytest.mark.parametrize(
    ("T", "message"),
    [
        (np.eye(3), "shape"),
        (np.full((4, 4), np.nan), "finite"),
        (np.diag([1.0, 1.0, 1.0, 2.0]), "last row"),
        (np.diag([1.0, 1.0, 1.1, 1.0]), "not a rotation"),
        (np.diag([1.0, 1.0, -1.0, 1.0]), "not a rotation"),
    ],
)
def test_a_bad_pose_raises_value_error(T, message):
    with pytest.raises(ValueError, match=message):
        kernel.ik("irb2000", T)


def test_a_bad_q_near_raises_value_error():
    T = kernel.forward("irb2000", np.zeros(6))
    with pytest.raises(ValueError, match="finite"):
        kernel.ik("irb2000", T, [np.nan] * 6)
    with pytest.raises(ValueError, match="shape"):
        kernel.ik("irb2000", T, [0.0] * 5)
    with pytest.raises(ValueError, match="rows"):
        kernel.ik_batch("irb2000", np.stack([T] * 3), np.zeros((2, 6)))
