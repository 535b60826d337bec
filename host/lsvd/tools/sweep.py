"""``lsvd-sweep``: accuracy of the firmware's solvers against numpy over random configurations.

Outside the singular regions it reports the relative error of each solver against
``numpy.linalg.solve(J, xdot)``; inside them, the relative residual ``|J qdot - xdot| / |xdot|``
and the largest joint rate, for the local SVD inverse beside DLSI and the pseudo-inverse.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from .. import kernel
from ..robot import PRESETS

REGION_NAMES = {0: "none", 1: "S", 2: "E", 3: "S+E", 4: "W", 5: "S+W", 6: "E+W", 7: "S+E+W"}


def sweep(robot: str, n: int, precision: str, eps: float, seed: int) -> list[dict[str, object]]:
    """One robot's rows of the sweep, one per set of regions met, in mask order.

    ``robot`` is a preset name; ``n`` configurations are drawn from ``seed``: q uniform in
    [-pi, pi) rad (the SCARA's prismatic q3 in [-0.21, 0) m), half of them with the elbow joint
    (q3; the SCARA's q2) and q5 within 0.3 rad of 0 or pi, and xdot standard normal. The
    solvers run in ``precision`` with the bound ``eps``; the reference J and the region masks
    come from the float64 build. Each row holds ``robot``, ``regions`` (a name of
    ``REGION_NAMES``), ``n`` (its count) and, for ``lsvd``, ``dlsi`` and ``pinv``, the largest
    relative error against numpy.linalg.solve (no region) or relative residual
    |J qdot - xdot| / |xdot| (inside), and ``<solver>_rate``, the largest |qdot_i| (rad/s; m/s
    for the SCARA's prismatic joint).
    Raises ValueError for an unknown robot or precision, or ``eps`` not finite and > 0.
    """
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (n, 6))
    if robot == "scara":
        q[:, 2] = rng.uniform(-0.21, 0.0, n)
    # half of them pushed into the elbow and wrist regions
    elbow = 1 if robot == "scara" else 2
    pushed = rng.random(n) < 0.5
    q[pushed, elbow] = rng.choice([0.0, np.pi], pushed.sum()) + rng.uniform(-0.3, 0.3, pushed.sum())
    q[pushed, 4] = rng.choice([0.0, np.pi], pushed.sum()) + rng.uniform(-0.3, 0.3, pushed.sum())
    xdot = rng.normal(size=(n, 6))
    J = kernel.jacobian(robot, q)  # float64 reference Jacobian
    results = {
        "lsvd": kernel.lsvd_solve(robot, q, xdot, eps, precision=precision)[0],
        "dlsi": kernel.dlsi_solve(robot, q, xdot, eps, precision=precision),
        "pinv": kernel.pinv_solve(robot, q, xdot, precision=precision),
    }
    _, regions = kernel.lsvd_solve(robot, q, xdot, eps)
    rows: list[dict[str, object]] = []
    for mask in sorted(set(regions.tolist())):
        sel = regions == mask
        row: dict[str, object] = {
            "robot": robot,
            "regions": REGION_NAMES[mask],
            "n": int(sel.sum()),
        }
        for name, qdot in results.items():
            if mask == 0:
                exact = np.linalg.solve(J[sel], xdot[sel][..., None])[..., 0]
                err = np.linalg.norm(qdot[sel] - exact, axis=1) / np.linalg.norm(exact, axis=1)
            else:
                res = np.einsum("nij,nj->ni", J[sel], qdot[sel]) - xdot[sel]
                err = np.linalg.norm(res, axis=1) / np.linalg.norm(xdot[sel], axis=1)
            row[name] = float(err.max())
            row[name + "_rate"] = float(np.abs(qdot[sel]).max())
        rows.append(row)
    return rows


def main(argv: list[str] | None = None) -> int:
    """The ``lsvd-sweep`` command: prints the table of ``sweep`` for each ``--robot`` (all
    presets by default). ``argv`` defaults to ``sys.argv[1:]``. Returns 0; bad options exit
    through argparse (SystemExit 2)."""
    parser = argparse.ArgumentParser(
        prog="lsvd-sweep",
        description=(
            "Accuracy of the firmware's local SVD inverse, DLSI and pseudo-inverse against numpy "
            "over random configurations, half of them in the elbow and wrist regions."
        ),
    )
    parser.add_argument("--robot", choices=PRESETS, action="append", help="preset (repeatable)")
    parser.add_argument("--samples", type=int, default=20_000, help="configurations per robot")
    parser.add_argument(
        "--precision",
        choices=kernel.PRECISIONS,
        default="float32",
        help="firmware build to sweep (default: float32, the MCU build)",
    )
    parser.add_argument(
        "--eps",
        type=float,
        default=kernel.defaults().eps,
        help="singular-region bound (the firmware's default)",
    )
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    if args.samples < 1:
        parser.error("--samples must be at least 1")
    if not (np.isfinite(args.eps) and args.eps > 0):
        parser.error("--eps must be finite and > 0")
    robots = args.robot or list(PRESETS)
    print(
        f"accuracy sweep: {args.samples} configurations per robot, {args.precision} firmware, "
        f"eps = {args.eps}"
    )
    print("  outside the regions: max relative error against numpy.linalg.solve(J, xdot)")
    print("  inside: max relative residual |J qdot - xdot| / |xdot|; rate = max |qdot_i| (rad/s)")
    print(
        f"{'robot':8} {'regions':8} {'n':>6}  {'lsvd':>9} {'dlsi':>9} {'pinv':>9}   "
        f"{'lsvd rate':>9} {'dlsi rate':>9} {'pinv rate':>9}"
    )
    for robot in robots:
        t0 = time.perf_counter()
        for row in sweep(robot, args.samples, args.precision, args.eps, args.seed):
            print(
                f"{row['robot']:8} {row['regions']:8} {row['n']:>6}  "
                f"{row['lsvd']:9.2e} {row['dlsi']:9.2e} {row['pinv']:9.2e}   "
                f"{row['lsvd_rate']:9.3g} {row['dlsi_rate']:9.3g} {row['pinv_rate']:9.3g}"
            )
        print(f"  ({robot}: {time.perf_counter() - t0:.1f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
