"""The simulated sensor and the firmware's force reading together: the
controller is told the tool the sensor carries, so that at rest its compensated wrench is the
bias; its guard stops the arm in the first cycle a contact exceeds the limit, and a sensor fault
injected in the simulator is the firmware's sensor fault from that cycle on."""

from __future__ import annotations

import numpy as np
import pytest
from lsvd import controller
from test_contact import HOLD, column, run, start_point


def test_the_guard_stops_the_arm_in_the_first_cycle_above_its_limit(tmp_path):
    """The paper's path rises into a plane 2 cm above the start (solid above it): the guard
    (--force-max 50 N) trips in the first cycle the push on the tool (the compensated reading:
    weight and bias known to the controller) exceeds 50 N, and every cycle before is fault-free;
    the stop is the controlled one, so the arm decelerates over its stopping distance and the
    peak force is what the table's stiffness gives for that depth."""
    z = start_point()[2] + 0.02
    args = ["--scenario", "paper", "--duration", "1", "--force-max", "50"]
    args += ["--contact", f"plane:p=0,0,{z},n=0,0,-1", "--ft-noise", "0,0"]
    summary, rows = run(tmp_path, *args)
    status = column(rows, "status")[:, 0]
    push = np.linalg.norm(column(rows, "cfx", "cfy", "cfz"), axis=1)
    first = int(np.argmax(status == controller.ERR_FORCE_LIMIT))
    assert status[first] == controller.ERR_FORCE_LIMIT and (status[:first] == 0).all()
    # the reading of cycle k is the contact of the pose the command of cycle k - 1 reached
    assert push[first] > 50.0 and (push[:first] <= 50.0).all()
    depth = column(rows, "depth")[:, 0]
    assert summary["contact_force_max"] == pytest.approx(push.max())
    assert push.max() <= 5e4 * depth.max() + 2 * (5e4) ** 0.5 * 0.5  # k d + c v at most


@pytest.mark.parametrize("kind", ["nan", "saturate", "freeze", "step"])
def test_a_faulty_sensor_is_the_firmwares_sensor_fault(tmp_path, kind):
    """A sensor fault injected at 0.5 s (the arm holding still, the sensor noisy as by default,
    the guard off): FORCE_SENSOR within the cycles the fault takes to be seen (a frozen reading
    after five equal ones; a saturated one or the 1 kN step at the range's end at once), none
    before: the simulator tells the controller the sensor's range and that it is noisy."""
    _, rows = run(tmp_path, *HOLD, "--duration", "1", "--ft-fault", f"{kind}@0.5")
    t = column(rows, "t")[:, 0]
    status = column(rows, "status")[:, 0]
    assert (status[t < 0.5 - 1e-9] == 0).all(), kind
    seen = t >= 0.5 + 5.5 / 140
    assert (status[seen] == controller.ERR_FORCE_SENSOR).all(), kind
