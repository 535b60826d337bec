"""``lsvd.runplot``: the plot of a run, its joint commands and tracking error over time.

matplotlib comes with the tools extra (``pip install 'lsvd[tools]'``) and is imported only when
a plot is drawn; :func:`require` tells before a run whether it can be. :class:`Decimated` keeps
the run's points for the plot in bounded memory, however long the run."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .errors import PlotUnavailable

PLOT_POINTS = 20_000


def available() -> bool:
    """Whether matplotlib is installed, without importing it."""
    return importlib.util.find_spec("matplotlib") is not None


def require() -> None:
    """Raise :class:`PlotUnavailable` (exit status 1) when a plot cannot be drawn."""
    if not available():
        raise PlotUnavailable()


class Decimated:
    """At most `cap` points (t, q1..q6, pos_err) for the plot, evenly spread over the run: when
    full, every other point is dropped and from then on only every second (fourth, ...) one is
    kept. 64 bytes a point; nothing is kept when there is no plot to draw."""

    def __init__(self, cap: int = PLOT_POINTS, enabled: bool = True) -> None:
        self.enabled = enabled
        self.stride = 1
        self.seen = 0
        self.n = 0
        self.points = np.empty((cap if enabled else 0, 8))

    def add(self, t: float, q: npt.NDArray[np.float64], err: float) -> None:
        if not self.enabled:
            return
        if self.seen % self.stride == 0:
            self.points[self.n, 0] = t
            self.points[self.n, 1:7] = q
            self.points[self.n, 7] = err
            self.n += 1
            if self.n == len(self.points):
                half = self.points[::2].copy()
                self.n = len(half)
                self.points[: self.n] = half
                self.stride *= 2
        self.seen += 1

    @property
    def rows(self) -> npt.NDArray[np.float64]:
        return self.points[: self.n]


def draw(path: Path, rows: npt.NDArray[np.float64]) -> None:
    """The PNG at ``path`` of rows (t, q1..q6, pos_err) per point. Raises
    :class:`PlotUnavailable` when matplotlib is not installed."""
    try:
        import matplotlib
    except ImportError:
        raise PlotUnavailable() from None

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = rows[:, 0]
    fig, (a, b) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for j in range(6):
        a.plot(t, rows[:, 1 + j], label=f"q{j + 1}")
    a.set_ylabel("joint command (rad)")
    a.legend(ncol=6, fontsize=8)
    a.set_title("lsvd-host: joint commands received over CAN")
    b.plot(t, 1e3 * rows[:, 7], "k")
    b.set_ylabel("|p_d + v_d dt - p(q_cmd)| (mm)")
    b.set_xlabel("t (s)")
    for ax in (a, b):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
