"""A robot mounted anyhow (floor, ceiling, wall, tilted) and a joint 1 along any direction: every
Cartesian quantity of the API in the world frame, against the upright robot placed by numpy."""

from __future__ import annotations

import numpy as np
import pytest
import reference_kinematics as ref
from lsvd import Robot, kernel

ROBOTS = ("irb2000", "kr5", "scara")


def rx(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def ry(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rz(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def random_rotation(seed: int) -> np.ndarray:
    """A rotation from the QR factors of a Gaussian matrix (det +1)."""
    q, r = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    q = q @ np.diag(np.sign(np.diag(r)))
    return q if np.linalg.det(q) > 0 else -q


MOUNTS = {
    "floor": (np.eye(3), np.zeros(3)),
    "ceiling": (rx(np.pi), np.array([0.4, -0.3, 3.2])),
    "wall": (ry(np.pi / 2), np.array([-1.5, 0.2, 1.1])),
    "tilt": (random_rotation(7), np.array([0.3, 0.8, -0.6])),
}


def homogeneous(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def blockdiag(R: np.ndarray) -> np.ndarray:
    B = np.zeros((6, 6))
    B[:3, :3] = R
    B[3:, 3:] = R
    return B


def configurations(robot: str, n: int, seed: int) -> np.ndarray:
    return ref.random_q(robot, np.random.default_rng(seed), n)


@pytest.mark.parametrize("mount", MOUNTS)
@pytest.mark.parametrize("robot", ROBOTS)
def test_the_mount_places_forward_kinematics_and_the_jacobians(robot, mount):
    R, t = MOUNTS[mount]
    placed = Robot.preset(robot).mounted(R, t)
    qs = configurations(robot, 40, 1)
    np.testing.assert_allclose(
        kernel.forward(placed, qs), homogeneous(R, t) @ kernel.forward(robot, qs), atol=1e-12
    )
    for of in (kernel.jacobian, kernel.wrist_jacobian):
        np.testing.assert_allclose(of(placed, qs), blockdiag(R) @ of(robot, qs), atol=1e-12)
    # float32: the same to the rounding of the float build (lengths of about 2 m)
    np.testing.assert_allclose(
        kernel.forward(placed, qs, precision="float32"),
        homogeneous(R, t) @ kernel.forward(robot, qs),
        atol=2e-5,
    )
    np.testing.assert_allclose(
        kernel.jacobian(placed, qs, precision="float32"),
        blockdiag(R) @ kernel.jacobian(robot, qs),
        atol=2e-5,
    )


def test_the_floor_mount_changes_nothing():
    """An identity mount is no mount: bit for bit the upright robot's figures."""
    for robot in ROBOTS:
        placed = Robot.preset(robot).mounted(np.eye(3), np.zeros(3))
        qs = configurations(robot, 20, 2)
        x = np.random.default_rng(3).normal(size=(20, 6))
        np.testing.assert_array_equal(kernel.forward(placed, qs), kernel.forward(robot, qs))
        np.testing.assert_array_equal(kernel.jacobian(placed, qs), kernel.jacobian(robot, qs))
        np.testing.assert_array_equal(
            kernel.lsvd_solve(placed, qs, x)[0], kernel.lsvd_solve(robot, qs, x)[0]
        )


def geometry(robot: str) -> dict[str, np.ndarray]:
    """The preset's joints at q = 0 in its base frame, from the independent numpy reference."""
    return ref.frames(robot, np.zeros(6))


def turned(robot: str, G: np.ndarray, c: np.ndarray) -> Robot:
    """The preset's geometry given in a base frame turned by G and moved by c (every direction
    G v, every point G p + c), with the mount that undoes it: the preset's own world."""
    fr = geometry(robot)
    return Robot.from_joints(
        "scara" if robot == "scara" else "pks",
        [robot == "scara" and i == 2 for i in range(6)],
        fr["z"] @ G.T,
        fr["o"] @ G.T + c,
        G @ fr["R"],
        G @ fr["o6"] + c,
        G.T,
        -G.T @ c,
    )


TURNS = {
    "joint 1 along -z": rx(np.pi),
    "joint 1 along x": ry(np.pi / 2),
    "joint 1 along -y, turned": rx(np.pi / 2) @ rz(0.4),
    "joint 1 anywhere": random_rotation(11),
}


@pytest.mark.parametrize("turn", TURNS)
@pytest.mark.parametrize("robot", ROBOTS)
def test_joint_1_along_any_direction_reproduces_the_presets_world(robot, turn):
    G = TURNS[turn]
    r = turned(robot, G, np.array([0.2, -0.4, 0.7]))
    qs = configurations(robot, 40, 4)
    np.testing.assert_allclose(kernel.forward(r, qs), kernel.forward(robot, qs), atol=1e-12)
    np.testing.assert_allclose(kernel.jacobian(r, qs), kernel.jacobian(robot, qs), atol=1e-12)
    # the local inverse is exact there, outside the regions: its structure holds in frame 0
    q = qs[0] if robot != "scara" else np.array([0.3, 1.0, -0.1, 0.4, 1.0, 0.2])
    x = np.random.default_rng(5).normal(size=6)
    qdot, regions = kernel.lsvd_solve(r, q, x)
    if regions == 0:
        np.testing.assert_allclose(qdot, np.linalg.solve(kernel.jacobian(r, q), x), rtol=1e-9)
    want, _ = kernel.lsvd_solve(robot, q, x)
    np.testing.assert_allclose(qdot, want, rtol=1e-9, atol=1e-9)


def test_joints_at_their_own_mount_are_the_mounted_preset():
    """from_joints' mount and Robot.mounted are one placement: the upright geometry with a
    ceiling mount given to the constructor is the preset mounted there."""
    R, t = MOUNTS["ceiling"]
    fr = geometry("irb2000")
    r = Robot.from_joints("pks", 0, fr["z"], fr["o"], fr["R"], fr["o6"], R, t)
    qs = configurations("irb2000", 20, 6)
    placed = Robot.preset("irb2000").mounted(R, t)
    np.testing.assert_allclose(kernel.forward(r, qs), kernel.forward(placed, qs), atol=1e-12)
    # and a further placement composes: ceiling, then a turn of the whole cell
    G, c = random_rotation(12), np.array([1.0, 2.0, 3.0])
    twice = placed.mounted(G, c)
    np.testing.assert_allclose(
        kernel.forward(twice, qs),
        homogeneous(G, c) @ kernel.forward(placed, qs),
        atol=1e-12,
    )
    np.testing.assert_allclose(
        kernel.forward(r.mounted(G, c), qs), kernel.forward(twice, qs), atol=1e-12
    )


@pytest.mark.parametrize("mount", MOUNTS)
@pytest.mark.parametrize("robot", ROBOTS)
def test_a_world_twist_gives_the_upright_robots_rates_for_the_turned_twist(robot, mount):
    R, t = MOUNTS[mount]
    placed = Robot.preset(robot).mounted(R, t)
    qs = configurations(robot, 24, 8)  # three whole blocks of the batch
    xw = np.random.default_rng(9).normal(size=(24, 6))
    x0 = xw @ blockdiag(R)  # blockdiag(R^T) x, row by row
    got, regions = kernel.lsvd_solve(placed, qs, xw)
    want, want_regions = kernel.lsvd_solve(robot, qs, x0)
    np.testing.assert_array_equal(regions, want_regions)
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-10)
    # one row as the batch's rows: lsvd_solve's own path
    single, _ = kernel.lsvd_solve(placed, qs[0], xw[0])
    np.testing.assert_array_equal(single, got[0])
    for solve in (kernel.dlsi_solve, kernel.pinv_solve, kernel.wdls_solve, kernel.svf_solve):
        np.testing.assert_allclose(
            solve(placed, qs[:4], xw[:4]), solve(robot, qs[:4], x0[:4]), rtol=1e-9, atol=1e-9
        )
    qd, scale = kernel.servo_solve(placed, qs[:4], xw[:4])
    qd0, scale0 = kernel.servo_solve(robot, qs[:4], x0[:4])
    np.testing.assert_allclose(qd, qd0, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(scale, scale0, atol=1e-12)
    # and the rates realise the world twist through the world Jacobian
    q = qs[0]
    qdot, reg = kernel.lsvd_solve(placed, q, xw[0])
    if reg == 0:
        np.testing.assert_allclose(kernel.jacobian(placed, q) @ qdot, xw[0], atol=1e-9)


def test_a_dh_robot_on_a_tilted_base_is_taken():
    """lsvd_robot_from_dh with a base that tilts joint 1 (refused before) goes the same way."""
    puma = ref.DH_TABLES["puma560"]
    for R in (rx(np.pi), ry(np.pi / 2), random_rotation(13)):
        base = homogeneous(R, np.array([0.1, 0.2, 2.5]))
        r = Robot.from_dh(*puma, degrees=True, base=base)
        qs = configurations("puma560", 20, 14)
        np.testing.assert_allclose(
            kernel.forward(r, qs), base @ kernel.forward("puma560", qs), atol=1e-12
        )
        np.testing.assert_allclose(
            kernel.jacobian(r, qs), blockdiag(R) @ kernel.jacobian("puma560", qs), atol=1e-12
        )


def test_mounted_robots_are_frozen_hashable_values():
    R, t = MOUNTS["wall"]
    a = Robot.preset("irb2000").mounted(R, t)
    b = Robot.preset("irb2000").mounted(R.tolist(), list(t))
    assert a == b and hash(a) == hash(b) and a != Robot.preset("irb2000")
    assert a.name == "irb2000"  # the preset's controller defaults
    assert len({a, b, Robot.preset("irb2000")}) == 2
    with pytest.raises(AttributeError):
        a.mount = ()  # type: ignore[misc]


def joints_of(robot: str, **change) -> dict:
    fr = geometry(robot)
    args = {
        "structure": "pks",
        "prismatic": 0,
        "axes": fr["z"].copy(),
        "points": fr["o"].copy(),
        "tool_rotation": fr["R"],
        "tool_position": fr["o6"],
    }
    args.update(change)
    return args


def test_bad_joints_and_mounts_are_refused_with_the_firmwares_code():
    axes = geometry("irb2000")["z"].copy()
    axes[3] = 0.0
    with pytest.raises(ValueError, match=rf"not a unit vector \(code {kernel.ERR_AXIS}\)"):
        kernel.forward(Robot.from_joints(**joints_of("irb2000", axes=axes)), np.zeros(6))
    shear = np.eye(3)
    shear[0, 1] = 1e-3
    for bad in (shear, np.diag([1.0, 1.0, -1.0]), 1.01 * np.eye(3)):  # sheared, reflection, scaled
        refused = rf"mount rotation is not a rotation .*\(code {kernel.ERR_MOUNT}\)"
        with pytest.raises(ValueError, match=refused):
            kernel.forward(Robot.preset("kr5").mounted(bad), np.zeros(6))
        with pytest.raises(ValueError, match=refused):
            kernel.forward(
                Robot.from_joints(**joints_of("irb2000"), mount_rotation=bad), np.zeros(6)
            )
    # within the tolerance (1e-5): a rotation rounded to 1e-7 is taken
    near = np.round(random_rotation(15), 7)
    kernel.forward(Robot.preset("kr5").mounted(near), np.zeros(6))
    points = geometry("irb2000")["o"].copy()
    points[2, 1] = np.nan
    with pytest.raises(ValueError, match="points must be finite"):
        Robot.from_joints(**joints_of("irb2000", points=points))
    with pytest.raises(ValueError, match="rotation must be finite"):
        Robot.preset("irb2000").mounted(np.full((3, 3), np.inf))
    with pytest.raises(ValueError, match=r"axes must have shape \(6, 3\)"):
        Robot.from_joints(**joints_of("irb2000", axes=axes[:5]))
    with pytest.raises(ValueError, match="structure must be one of"):
        Robot.from_joints(**joints_of("irb2000", structure="delta"))
    # a structure outside the family is named as before, whatever the frame
    wrong = geometry("irb2000")["z"] @ rx(0.3).T
    wrong[2] = wrong[0]  # joint 3 along joint 1: not parallel to joint 2
    with pytest.raises(ValueError, match="joint 3 is not parallel to joint 2"):
        kernel.forward(Robot.from_joints(**joints_of("irb2000", axes=wrong)), np.zeros(6))


def test_the_codes_texts():
    assert "frame 0's z axis" in kernel.error_text(kernel.ERR_BASE_AXIS)
    assert "mount rotation" in kernel.error_text(kernel.ERR_MOUNT)
