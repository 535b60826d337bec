"""``lsvd-bench --urdf ARM.urdf``: the firmware on a real arm's description against the libraries
a user of that description would reach for, side by side in one run.

- **Velocity inverse** (``velocity``): ``build/bench/pin-bench`` (bench/pin_bench.cpp) times
  Pinocchio's tip-frame Jacobian with Eigen's LU solve against the firmware's ``lsvd_solve`` on
  the importer's robot of the same file, in one C++ process, and the joint rates of both are
  compared here: outside the singular regions both are J^-1 xdot.
- **Inverse kinematics** (``ik``): the firmware's closed form (``kernel.ik_batch``) against
  Pinocchio's closed-loop IK as its documentation writes it (the log of the pose error, a damped
  pseudo-inverse step, ``integrate``) and ikpy's optimiser on a chain read from the same file,
  all from Python, each pose solved by every solver in turn, from the same seed.

Figures are this machine's, at the firmware revision each section records; ``markdown`` and
``ik_markdown`` render the blocks of docs/benchmarks.md from them."""

from __future__ import annotations

import json
import subprocess
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from .. import kernel
from ..robot import Robot
from . import ROOT
from .revision import describe

BIN = ROOT / "build" / "bench"
TOL = 1e-9
"""The IK tolerance: the norm of the log of the pose error, |log6(T(q)^-1 T_target)| (m and rad
of the twist that closes it), which every solver's answer is checked against."""
SEED_SPREAD = 0.2
"""The IK seeds: each pose's own configuration, every joint moved by up to this much (rad)."""
CLIK_STEPS = (1.0, 0.1)
"""Pinocchio's CLIK step sizes: a whole Gauss-Newton step, and its documentation's DT."""
CLIK_DAMP = 1e-12
CLIK_IT_MAX = 1000
IKPY_ROUNDS = 5
"""ikpy runs again from its own answer while that is not within TOL, at most this many times."""


def _source(path: Path) -> str:
    """The description as the docs name it: rtb-data's files by their path in the package."""
    try:
        import rtbdata

        return f"rtb-data's `{path.relative_to(Path(rtbdata.__file__).parent)}`"
    except (ImportError, ValueError):
        return f"`{path.name}`"


def arm(path: Path) -> tuple[Robot, str, str]:
    """The importer's robot of the description (``Robot.from_urdf``, as ``lsvd-robot import``
    with its defaults: from the URDF's root, which is Pinocchio's world, to ``tool0``), and its
    base and tip links."""
    from .. import urdf

    chain = urdf.read(path)
    return Robot.from_urdf(path), chain.base_link, chain.tip_link


def singular_angles(robot: Robot) -> tuple[float, float]:
    """The joint 3 and joint 5 values (mod pi) at which the arm is stretched or folded and the
    wrist's axes 4 and 6 line up: the angle that turns joint 3's lever to the wrist centre into
    line with joint 2's, and the one that turns axis 6 about axis 5 onto axis 4 (frame 0, q = 0)."""
    g = kernel.geometry(robot)
    a, p = g["axis"], g["point"]

    def angle(axis: np.ndarray, v: np.ndarray, u: np.ndarray) -> float:
        v, u = v - (v @ axis) * axis, u - (u @ axis) * axis
        return float(np.arctan2(axis @ np.cross(v, u), v @ u))

    return angle(a[2], p[3] - p[2], p[2] - p[1]), angle(a[4], a[5], a[3])


def inputs(robot: Robot, n: int, seed: int = 11) -> tuple[np.ndarray, np.ndarray]:
    """n configurations uniform within the joint limits, 40% of them with joint 5 within
    0.35 rad of a wrist singularity and 20% with joint 3 within 0.35 rad of an elbow one (one of
    ``singular_angles``' values plus a multiple of pi within the limits, clipped to them);
    random tool twists."""
    lim = kernel.limits(robot)
    lo, hi = lim["q_min"], lim["q_max"]
    rng = np.random.default_rng(seed)
    q = rng.uniform(lo, hi, (n, 6))
    elbow, wrist = singular_angles(robot)
    for joint, angle, share in ((4, wrist, 0.4), (2, elbow, 0.2)):
        centres = [c for c in angle + np.pi * np.arange(-3, 4) if lo[joint] <= c <= hi[joint]]
        near = rng.random(n) < share
        k = int(near.sum())
        if centres:
            q[near, joint] = rng.choice(centres, k) + rng.uniform(-0.35, 0.35, k)
    return np.clip(q, lo, hi), rng.normal(size=(n, 6))


def _run(cmd: list[str]) -> dict[str, Any]:
    """The JSON object on the last line of cmd's output; a non-zero exit status raises."""
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise subprocess.CalledProcessError(proc.returncode, cmd, proc.stdout, proc.stderr)
    return dict(json.loads(proc.stdout.strip().splitlines()[-1]))


def velocity(path: Path, n: int, tmp: Path, exe: Path = BIN / "pin-bench") -> dict[str, Any]:
    """``pin-bench`` on n configurations of the arm (``inputs``; n a multiple of its 16-call
    samples): its rows and chunk groups, and the checks of its joint rates: its lsvd rows against
    ``kernel.lsvd_solve`` (the same firmware from Python), each Pinocchio row against lsvd's
    outside every region (the largest relative difference)."""
    robot, _, tip = arm(path)
    q, x = inputs(robot, n)
    tmp.mkdir(parents=True, exist_ok=True)
    np.asarray(robot.params, dtype=np.float64).tofile(tmp / "robot.bin")
    np.concatenate([q, x], axis=1).astype(np.float64).tofile(tmp / "in.bin")
    eps = kernel.defaults(robot).eps
    prefix = tmp / "pin"
    cmd = [str(exe), str(path), tip, str(tmp / "robot.bin"), str(tmp / "in.bin"), repr(eps)]
    r = _run([*cmd, str(prefix)])
    out = {k: np.fromfile(f"{prefix}.{k}.bin").reshape(-1, 6) for k in r["solvers"]}
    want, regions = kernel.lsvd_solve(robot, q, x, eps)
    outside = regions == 0
    ours = out["lsvd_from_q"]
    checks: dict[str, float] = {"lsvd_vs_kernel_max_abs": float(np.abs(ours - want).max())}
    for name in r["solvers"]:
        if name.startswith("pin_"):
            d = np.linalg.norm(out[name][outside] - ours[outside], axis=1)
            rel = d / np.linalg.norm(ours[outside], axis=1)
            checks[f"{name}_vs_lsvd_max_rel"] = float(rel.max())
    return {
        "source": _source(path),
        "robot": robot.name,
        "tip": tip,
        "versions": _versions(),
        "eps": eps,
        "outside_fraction": float(outside.mean()),
        **r,
        "checks": checks,
    }


def _pose_error(model: Any, data: Any, frame: int, q: np.ndarray, target: Any) -> float:
    """|log6(T(q)^-1 T_target)| of the tip frame (``TOL``'s measure)."""
    import pinocchio

    pinocchio.framesForwardKinematics(model, data, q)
    return float(np.linalg.norm(pinocchio.log(data.oMf[frame].actInv(target)).vector))


def clik(model: Any, data: Any, frame: int, target: Any, q0: np.ndarray, dt: float) -> Any:
    """Pinocchio's inverse kinematics as its documentation's example writes it, for a frame:
    the error is the log of the frame's pose in the target's, the step a damped pseudo-inverse
    through the log's Jacobian, ``integrate`` applies it. Returns (q, iterations, converged)."""
    import pinocchio

    q = q0.copy()
    eye = np.eye(6)
    for i in range(CLIK_IT_MAX):
        pinocchio.framesForwardKinematics(model, data, q)
        iMd = data.oMf[frame].actInv(target)
        err = pinocchio.log(iMd).vector
        if np.linalg.norm(err) < TOL:
            return q, i, True
        J = pinocchio.computeFrameJacobian(model, data, q, frame)  # in the frame, LOCAL
        J = -pinocchio.Jlog6(iMd.inverse()) @ J
        v = -J.T @ np.linalg.solve(J @ J.T + CLIK_DAMP * eye, err)
        q = pinocchio.integrate(model, q, v * dt)
    return q, CLIK_IT_MAX, False


def ikpy_chain(path: Path, base: str) -> Any:
    """ikpy's chain of the description from ``base``, its moving joints active."""
    from ikpy.chain import Chain

    with warnings.catch_warnings():  # its warning that fixed links are active by default
        warnings.simplefilter("ignore")
        probe = Chain.from_urdf_file(str(path), base_elements=[base])
    mask = [link.joint_type != "fixed" for link in probe.links]
    return Chain.from_urdf_file(str(path), base_elements=[base], active_links_mask=mask)


def ikpy_solve(chain: Any, T: np.ndarray, q0: np.ndarray, error: Any) -> Any:
    """ikpy's ``inverse_kinematics_frame`` (position and orientation, SciPy's least_squares)
    from q0 with its tolerance at TOL and SciPy's gradient test off (at its default it may stop
    short of TOL), again from its answer while ``error`` of that is not within TOL. Returns (q,
    rounds, converged)."""
    active = np.array(chain.active_links_mask)
    full = np.zeros(len(active))
    full[active] = q0
    for rounds in range(1, IKPY_ROUNDS + 1):
        full = chain.inverse_kinematics_frame(
            T, initial_position=full, orientation_mode="all", tol=TOL,
            optimizer_kwargs={"gtol": 1e-15},
        )  # fmt: skip
        q = np.asarray(full)[active]
        if error(q) < TOL:
            return q, rounds, True
    return q, IKPY_ROUNDS, False


def _poses(robot: Robot, n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """n configurations uniform within the limits, their tool poses, and the seeds (each
    configuration moved by up to SEED_SPREAD per joint, within the limits)."""
    lim = kernel.limits(robot)
    rng = np.random.default_rng(seed)
    q = rng.uniform(lim["q_min"], lim["q_max"], (n, 6))
    seeds = np.clip(q + rng.uniform(-SEED_SPREAD, SEED_SPREAD, (n, 6)), lim["q_min"], lim["q_max"])
    return q, kernel.forward(robot, q), seeds


def _ik_solvers(path: Path, robot: Robot, base: str, tip: str) -> tuple[dict[str, Any], Any]:
    """name -> solve(T, seed) -> (q, count, converged), each solver's own call (the count as
    COUNTED says); and the pose error of a q at a target (``_pose_error`` with Pinocchio's model
    of the file)."""
    import pinocchio

    model = pinocchio.buildModelFromUrdf(str(path))
    data = model.createData()
    frame = model.getFrameId(tip)
    chain = ikpy_chain(path, base)

    def lsvd(T: np.ndarray, seed: np.ndarray) -> tuple[np.ndarray, int, bool]:
        q, _, count, status = kernel.ik_batch(robot, T, seed)
        return q[0, 0], int(count[0]), bool(status[0] == 0 and count[0] > 0)

    def clik_at(dt: float) -> Any:
        def solve(T: np.ndarray, seed: np.ndarray) -> tuple[np.ndarray, int, bool]:
            return clik(model, data, frame, pinocchio.SE3(T), seed, dt)

        return solve

    def error(q: np.ndarray, T: np.ndarray) -> float:
        return _pose_error(model, data, frame, q, pinocchio.SE3(T))

    def ikpy(T: np.ndarray, seed: np.ndarray) -> tuple[np.ndarray, int, bool]:
        return ikpy_solve(chain, T, seed, lambda q: error(q, T))

    solvers: dict[str, Any] = {"lsvd_ik": lsvd}
    for dt in CLIK_STEPS:
        solvers[f"pin_clik_dt{dt:g}"] = clik_at(dt)
    solvers["ikpy"] = ikpy
    return solvers, error


COUNTED = {"lsvd_ik": "solutions", "ikpy": "rounds"}
"""What each IK row's count is: the closed form's solutions, ikpy's runs, else CLIK's steps."""

Found = tuple[np.ndarray, int, bool]


def _in_turn(solvers: dict[str, Any], T: np.ndarray, seeds: np.ndarray) -> Any:
    """Every solver on every pose, pose by pose, the order rotating from pose to pose, each call
    timed alone: (ns, solvers x poses; name -> each pose's (q, count, converged))."""
    names = list(solvers)
    ns = np.zeros((len(names), len(T)))
    found: dict[str, list[Found]] = {name: [] for name in names}
    clock = time.perf_counter_ns
    for k in range(len(T)):
        for turn in range(len(names)):
            i = (k + turn) % len(names)
            t0 = clock()
            answer = solvers[names[i]](T[k], seeds[k])
            ns[i, k] = clock() - t0
            found[names[i]].append(answer)
    return ns, found


def _ik_row(name: str, ns: np.ndarray, base: np.ndarray, found: list[Found], err: np.ndarray,
            nearest: np.ndarray) -> dict[str, Any]:  # fmt: skip
    q = np.array([f[0] for f in found])
    ok = np.array([f[2] for f in found])
    counts = np.array([f[1] for f in found])
    label = COUNTED.get(name, "iterations")
    return {
        "ns_median": float(np.median(ns)),
        "ns_p90": float(np.percentile(ns, 90)),
        "ns_max": float(ns.max()),
        "ratio_to_lsvd": float(np.median(ns / base)),
        "converged": float(ok.mean()),
        "error_max": float(err[ok].max()) if ok.any() else None,
        "count": label,
        "count_median": float(np.median(counts)),
        "count_max": int(counts.max()),
        "same_as_lsvd_nearest": float(np.mean(np.abs(q - nearest).max(axis=1) < 1e-6)),
    }


def ik(path: Path, poses: int, seed: int = 5) -> dict[str, Any]:
    """Every IK solver on the same poses (``_in_turn``: ``lsvd_ik`` is one ``ik_batch`` call
    per pose, the solution nearest the seed first), then ``ik_batch`` on all poses at once, nine
    runs. Each answer's pose error is measured afterwards, with Pinocchio; a row's ratio is the
    median over the poses of its time over ``lsvd_ik``'s on the same pose."""
    robot, base, tip = arm(path)
    _, T, seeds = _poses(robot, poses, seed)
    solvers, error = _ik_solvers(path, robot, base, tip)
    ns, found = _in_turn(solvers, T, seeds)
    batched = []
    for _ in range(9):
        t0 = time.perf_counter_ns()
        q_all, _, count, status = kernel.ik_batch(robot, T, seeds)
        batched.append((time.perf_counter_ns() - t0) / poses)
    nearest = np.array([f[0] for f in found["lsvd_ik"]])
    rows = {}
    for i, name in enumerate(solvers):
        err = np.array([error(f[0], T[k]) for k, f in enumerate(found[name])])
        rows[name] = _ik_row(name, ns[i], ns[0], found[name], err, nearest)
    every = [error(q_all[k, j], T[k]) for k in range(poses) for j in range(count[k])]
    return {
        "source": _source(path),
        "robot": robot.name,
        "tip": tip,
        "poses": poses,
        "tol": TOL,
        "seed_spread": SEED_SPREAD,
        "clik": {"steps": list(CLIK_STEPS), "damp": CLIK_DAMP, "it_max": CLIK_IT_MAX},
        "ikpy_rounds_max": IKPY_ROUNDS,
        "versions": _versions(),
        "solvers": rows,
        "batched_ns_per_pose": float(np.median(batched)),
        "batched_status_ok": float(np.mean(status == 0)),
        "lsvd_solutions_mean": float(count.mean()),
        "lsvd_every_solution_error_max": float(max(every)),
    }


def _versions() -> dict[str, str]:
    from importlib.metadata import PackageNotFoundError, version

    out = {}
    for name in ("pin", "ikpy", "scipy", "numpy"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "not installed"
    return out


def _run_line(sec: dict[str, Any]) -> str:
    m = sec["machine"]
    return (
        f"Run of {m['date']} on {m['cpu']}, {m['cores']} cores (shared), at "
        f"{describe(sec.get('revision'))}"
    )


VELOCITY_ROWS = {
    "lsvd_from_q": "`lsvd_solve`: the structured kinematics and the local SVD inverse",
    "pin_frame_jacobian": "`computeFrameJacobian` (`LOCAL_WORLD_ALIGNED`), `PartialPivLU` 6x6",
    "pin_joint_jacobians": "`computeJointJacobians`, `getFrameJacobian`, `PartialPivLU` 6x6",
}


def markdown(sec: dict[str, Any]) -> str:
    """The velocity inverse's table for docs/benchmarks.md (block "bench-pinocchio")."""
    rows = [
        f"{_run_line(sec)}: {sec['source']} (`{sec['robot']}`, tip `{sec['tip']}`), "
        f"{sec['n']} configurations ({sec['outside_fraction']:.0%} outside every region), "
        f"{sec['block']} calls a sample, the counter resolving "
        f"{sec['counter_resolution_cycles']:.0f} cycles ({sec['counter_hz'] / 1e9:.2f} GHz); "
        f"Pinocchio {sec['versions']['pin']}.",
        "",
        "| row | per configuration | median ns | p99 ns | x lsvd (p10, p90) | "
        "max rel. difference from lsvd outside |",
        "|---|---|---|---|---|---|",
    ]
    for name, st in sec["solvers"].items():
        pair = sec["pairs"].get(name)
        ratio = (
            f"{pair['ratio']:.2f} ({pair['ratio_p10']:.2f}, {pair['ratio_p90']:.2f})"
            if pair
            else "1"
        )
        diff = sec["checks"].get(f"{name}_vs_lsvd_max_rel")
        rows.append(
            f"| `{name}` | {VELOCITY_ROWS.get(name, '')} | {st['ns_median']:.1f} | "
            f"{st['ns_p99']:.0f} | {ratio} | {'-' if diff is None else format(diff, '.1e')} |"
        )
    rows += [
        "",
        f"The ratios are the medians over {sec['pairs']['groups']} groups of "
        f"{sec['pairs']['chunk']} configurations, each row's chunk in turn; `lsvd_from_q`'s joint "
        "rates are `kernel.lsvd_solve`'s on the same inputs to "
        f"{sec['checks']['lsvd_vs_kernel_max_abs']:.1e} (the largest difference).",
    ]
    return "\n".join(rows) + "\n"


IK_ROWS = {
    "lsvd_ik": "`kernel.ik_batch` of the one pose: every solution, the seed's nearest first",
    "pin_clik_dt1": "Pinocchio's CLIK, whole steps (DT = 1)",
    "pin_clik_dt0.1": "Pinocchio's CLIK, its documentation's DT = 0.1",
    "ikpy": "ikpy's `inverse_kinematics_frame`, orientation `all`",
}


def ik_markdown(sec: dict[str, Any]) -> str:
    """The IK comparison's table for docs/benchmarks.md (block "bench-ik")."""
    v = sec["versions"]
    rows = [
        f"{_run_line(sec)}: {sec['source']} (`{sec['robot']}`), {sec['poses']} poses, to "
        f"{sec['tol']:g}, seeds {sec['seed_spread']:g} rad off; Pinocchio {v['pin']}, ikpy "
        f"{v['ikpy']}, SciPy {v['scipy']}, numpy {v['numpy']}.",
        "",
        "| solver | per pose | median µs | p90 µs | x `lsvd_ik` | x batched | converged | "
        "largest error | count: median (max) | same as lsvd's nearest |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    base = sec["batched_ns_per_pose"]
    for name, r in sec["solvers"].items():
        err = "-" if r["error_max"] is None else format(r["error_max"], ".2e")
        rows.append(
            f"| `{name}` | {IK_ROWS.get(name, '')} | {r['ns_median'] / 1e3:.1f} | "
            f"{r['ns_p90'] / 1e3:.1f} | {r['ratio_to_lsvd']:.1f} | "
            f"{r['ns_median'] / base:.0f} | {r['converged']:.1%} | {err} | "
            f"{r['count']}: {r['count_median']:g} ({r['count_max']}) | "
            f"{r['same_as_lsvd_nearest']:.1%} |"
        )
    rows += [
        "",
        f"`kernel.ik_batch` of all {sec['poses']} poses in one call: "
        f'{base / 1e3:.2f} µs per pose (the median of nine runs; the "x batched" column divides '
        f"by it), {sec['lsvd_solutions_mean']:.1f} solutions per pose on average, every one "
        f"within {sec['lsvd_every_solution_error_max']:.1e} of its pose.",
    ]
    return "\n".join(rows) + "\n"
