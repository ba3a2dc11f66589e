"""A stand-in for a simulated world around a :class:`~cip_bt.testing.FakeRobot`."""

from __future__ import annotations

from cip_bt.testing import FakeRobot


class FakeWorld:
    """What ``execute`` needs of a world, around a fake robot; ``step()`` may blow up."""

    def __init__(self, robot: FakeRobot, *, blow_up_at: int | None = None) -> None:
        self.robot = robot
        self.blow_up_at = blow_up_at
        self.condition = "wide"
        self.seed = 0

    def step(self) -> None:
        if self.robot.t == self.blow_up_at:
            raise RuntimeError("the simulation blew up")
        self.robot.step()

    def success(self) -> bool:
        return True
