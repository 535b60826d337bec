"""``lsvd.errors``: the host's expected errors, one hierarchy rooted at :class:`HostError`.

Each carries ``exit_code``, the status ``lsvd-host`` exits with when it ends the command::

    HostError                       1  an error (a file, the plot, the simulator process, ...)
    ├── UsageError                  2  bad arguments
    │   └── PathError               2  a path file that cannot be used (also a ValueError)
    ├── RobotRefused                2  the node refused a robot download (lsvd.geometry)
    ├── SimulatorUnreachable        3  nothing answers at the bus address, or no first cycle
    ├── HeartbeatLost               4  no heartbeat for three periods
    ├── DeadlineOverrun             5  EMCY 0x6100 confirmed by the node: the controller aborted
    ├── SdoError                    1  an SDO transfer that did not give the object's value
    │   ├── SdoAbortedError            the server (or the client) aborted it
    │   └── SdoTimeoutError            no answer within the client's timeout
    ├── SimulatorError              1  lsvd-sim exited before it was ready (also a RuntimeError)
    └── PlotUnavailable             1  a plot is asked for and matplotlib is not installed

The SDO errors are defined with their client (``lsvd.sdo``), the others here; every module that
raises one re-exports it, so ``lsvd.host.HeartbeatLost`` and ``lsvd.errors.HeartbeatLost`` are
the same class.
"""

from __future__ import annotations


class HostError(Exception):
    """Base of the host's expected errors; ``exit_code`` is what lsvd-host exits with, ``node``
    the node whose host raised it, where several share the bus (``Host.errors_named``), else
    None."""

    exit_code = 1
    node: int | None = None


class UsageError(HostError):
    """Bad arguments: an unknown robot, a bus configuration python-can refuses, a bad port."""

    exit_code = 2


class PathError(UsageError, ValueError):
    """A path file that cannot be used (the message says which line and why)."""


class RobotRefused(HostError):
    """The node refused a robot download: it is not pre-operational, or it aborted a write or
    the commit (the message names the abort code and the firmware's reason)."""

    exit_code = 2


class SimulatorUnreachable(HostError):
    """Nothing answers at the bus address, or the node sends no cycle or SDO answer."""

    exit_code = 3


class HeartbeatLost(HostError):
    """No heartbeat from the node for three periods: the link or the node died."""

    exit_code = 4


class DeadlineOverrun(HostError):
    """EMCY 0x6100 confirmed by the node's Status or heartbeat: the controller aborted."""

    exit_code = 5


class SimulatorError(HostError, RuntimeError):
    """The simulator exited, or said something else, before its ready line."""


class PlotUnavailable(HostError):
    """A plot is asked for and matplotlib, of the tools extra, is not installed."""

    def __init__(self) -> None:
        super().__init__("plotting needs the tools extra: pip install 'lsvd[tools]'")
