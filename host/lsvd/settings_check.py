"""``lsvd.settings_check``: the node's settings read by SDO before the host starts the node, and
again after the run. Any master on the bus may change them meanwhile (NMT pre-operational, an
SDO write, NMT start), and a run during which they changed did not run with the limits it
reports: each difference, the node's counter of changes included, is a problem of the run."""

from __future__ import annotations

from typing import TYPE_CHECKING

from . import protocol, settings
from .errors import HostError, SimulatorUnreachable
from .outcome import Outcome
from .sdo import SdoError, SdoTimeoutError

if TYPE_CHECKING:
    from .host import Host

PRE_OPERATIONAL_WAIT = 0.2  # s: for the node's pre-operational heartbeat


class SettingsCheck:
    """The settings of the node of ``host``, before and after, written into ``out``."""

    def __init__(self, host: Host, out: Outcome) -> None:
        self.host = host
        self.out = out

    def before(self) -> settings.NodeSettings:
        """The node's settings before NMT start. A stopped node answers no SDO (CiA 301): when
        the reading gets no answer and the heartbeat says stopped, the node is sent to
        pre-operational (the host starts it next in any case) and read again."""
        try:
            self.out.settings_before = self._read()
        except SimulatorUnreachable:
            if self.host.heartbeat_state != protocol.NMT_STATE_STOPPED:
                raise
            self.host.nmt(protocol.NMT_PREOPERATIONAL)
            self.host.poll(PRE_OPERATIONAL_WAIT)  # its answer, the pre-operational heartbeat
            self.out.settings_before = self._read()
        return self.out.settings_before

    def _read(self) -> settings.NodeSettings:
        """settings.read; no answer is SimulatorUnreachable (exit 3), a refusal HostError
        (exit 1), each with what to do."""
        node = self.host.node
        try:
            return settings.read(self.host.sdo)
        except SdoTimeoutError as exc:
            raise SimulatorUnreachable(
                f"node {node} does not answer SDO ({exc}): is the simulator running with --can, "
                "and is the node id right? A node without an SDO server needs --no-settings"
            ) from None
        except SdoError as exc:
            raise HostError(
                f"node {node}'s settings cannot be read ({exc}); a node without these objects "
                "needs --no-settings"
            ) from None

    def after(self) -> None:
        """The settings after the run, compared with those before: any difference (the counter
        of changes included) is a problem of the run, and so is a reading that failed."""
        before, out = self.out.settings_before, self.out
        assert before is not None, "after() follows before()"
        try:
            out.settings_after = settings.read(self.host.sdo)
        except SdoError as exc:
            out.problems.append(
                f"the node's settings could not be read after the run ({exc}): whether they "
                "changed is unknown"
            )
            return
        out.settings_changed = settings.changes(before, out.settings_after)
        if out.settings_changed:
            out.problems.append(
                "the node's settings changed during the run: " + ", ".join(out.settings_changed)
            )
