"""What a UIP user sees while watching the robot, and when they press the button.

The paper's participants watched the robot execute the task (Sect. 6.2, 6.6.1). They
could see the condition (the turned block, the occupied target) and the robot's motion,
but not what the robot senses; they were told that no vision is used. A simulated UIP
user does the same: at every tick they look at what a person can see in the simulated
execution, a :class:`View` (the hand's position, the opening of the fingers, the
object's position), never at the robot's wrench, its grasp status, its thresholds or
when it could first sense anything. From the views a :class:`CueDetector` finds the
visible events of a pick and place, the cues (:data:`CUES`, in the order they happen):

* ``reach``: the hand arrives at the object: it is within :data:`REACH_DISTANCE` of the
  object's centre and slower than :data:`REST_SPEED` (the descent to the grasp ends);
* ``close``: the fingers start closing: :data:`FINGER_MOTION` narrower than they were;
* ``lift``: the object leaves the table: :data:`LIFT_HEIGHT` above where it lay;
* ``carry``: the arm heads for the target: the hand :data:`CARRY_DISTANCE` sideways
  from where it was when the object left the table;
* ``lower``: the arm starts lowering onto the target: the hand :data:`LOWER_DEPTH` below
  the highest point since the carry began;
* ``set-down`` (only for a retrying user, below): the object comes to rest on something
  after the lowering began: slower than :data:`REST_SPEED` / 4 vertically for
  :data:`REST_TICKS` ticks.

A user presses at their cue (a user parameter, :mod:`~cip_bt.study.users`) plus a reaction
time drawn per press from :data:`REACTION_TIME`: pressing a button at a recognised visual
event is a choice reaction, whose times lie around 350-500 ms (Hick 1952; Luce,
*Response Times*, 1986) and are right-skewed, well described by a lognormal (Ulrich and
Miller 1993); the median of 0.45 s and sigma 0.3 give a 90 % range of 0.27-0.74 s.

The first press of a user is at one of the five cues before the set-down: the user was
asked to press where the robot must start to behave differently, which is before it puts
the object down. A user whose program then fails a check presses again, in the next
execution of the failing condition, at the next later cue (:func:`later_cue`: they judge
that they pressed too early); after ``lower`` comes ``set-down``, which they keep.

Whether a press comes before or after the robot could sense the condition (t_sense,
measured in the scene by an unseen monitored execution) is not known to the user and is
recorded only to report it: early and late presses emerge from where the cues lie in
time against t_sense.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from cip_bt.state import CONTROL_RATE_HZ, GRIPPER_WIDTH, POSITION
from cip_bt.study.distributions import LogNormal

if TYPE_CHECKING:
    from cip_bt.sim import World

CUES = ("reach", "close", "lift", "carry", "lower")
"""The visible events a first press is made at, in the order they happen."""
RETRY_CUES = (*CUES, "set-down")
"""The events a retrying user goes through, one later each time."""
REACTION_TIME = LogNormal(median=0.45, sigma=0.3, low=0.15, high=2.0)
"""Seconds from a cue to the press (a choice reaction to a visual event)."""

REACH_DISTANCE = 0.03
"""The hand is at the object when its centre point is this close [m] to the object's."""
REST_SPEED = 0.02
"""Slower than this [m/s] a hand (or an object) looks at rest."""
FINGER_MOTION = 0.003
"""Fingers this much [m] narrower than their widest are seen to close."""
LIFT_HEIGHT = 0.005
"""An object this much [m] above where it lay has left the table."""
CARRY_DISTANCE = 0.03
"""A hand this far [m] sideways from where it lifted is heading for the target."""
LOWER_DEPTH = 0.01
"""A hand this much [m] below its highest point since the carry is lowering."""
REST_TICKS = 5
"""Ticks (0.1 s) an object must stay still to look set down."""


def later_cue(cue: str) -> str:
    """The cue a retrying user waits for after pressing at ``cue``."""
    index = RETRY_CUES.index(cue)
    return RETRY_CUES[min(index + 1, len(RETRY_CUES) - 1)]


@dataclass(frozen=True)
class View:
    """What a person sees at one tick.

    Attributes:
        tick: the tick of the execution, from 0.
        hand: the hand's centre point (3,) [m].
        fingers: the opening of the fingers [m].
        object: the object's centre (3,) [m].
    """

    tick: int
    hand: np.ndarray
    fingers: float
    object: np.ndarray


def look(world: World, tick: int, object_id: int) -> View:
    """The view of ``world`` at ``tick``: the hand, the fingers, the object."""
    from cip_bt.sim.scenes import object_pose

    sample = world.robot.measure()
    position = object_pose(world.client, object_id).position
    return View(tick, sample[POSITION].copy(), float(sample[GRIPPER_WIDTH]), position)


class CueDetector:
    """Finds the cues in a stream of views, each at the first tick its rule holds.

    Causal: a cue's tick depends only on the views up to it. The rules are in the
    module docs; each cue after ``close`` needs the one before it.

    Attributes:
        times: the tick of every cue seen so far, by name.
    """

    def __init__(self) -> None:
        self.times: dict[str, int] = {}
        self._last: View | None = None
        self._rest_z = 0.0
        self._widest = 0.0
        self._lifted_at = np.zeros(3)
        self._highest = -np.inf
        self._still = 0

    def see(self, view: View) -> None:
        """Take in the next view."""
        last, times = self._last, self.times
        self._last = view
        if last is None:
            self._rest_z = float(view.object[2])
            self._widest = view.fingers
            return
        speed = float(np.linalg.norm(view.hand - last.hand)) * CONTROL_RATE_HZ
        self._widest = max(self._widest, view.fingers)
        if "reach" not in times and speed < REST_SPEED:
            if np.linalg.norm(view.hand - view.object) < REACH_DISTANCE:
                times["reach"] = view.tick
        if "close" not in times and view.fingers < self._widest - FINGER_MOTION:
            times["close"] = view.tick
        if "lift" not in times and "close" in times:
            if view.object[2] > self._rest_z + LIFT_HEIGHT:
                times["lift"] = view.tick
                self._lifted_at = view.hand.copy()
        elif "carry" not in times and "lift" in times:
            if np.linalg.norm(view.hand[:2] - self._lifted_at[:2]) > CARRY_DISTANCE:
                times["carry"] = view.tick
        if "carry" in times and "lower" not in times:
            self._highest = max(self._highest, float(view.hand[2]))
            if view.hand[2] < self._highest - LOWER_DEPTH:
                times["lower"] = view.tick
        elif "lower" in times and "set-down" not in times:
            falling = abs(float(view.object[2] - last.object[2])) * CONTROL_RATE_HZ
            self._still = self._still + 1 if falling < REST_SPEED / 4 else 0
            if self._still >= REST_TICKS:
                times["set-down"] = view.tick - REST_TICKS + 1


@dataclass
class ButtonPress:
    """A UIP user watching one execution and pressing the button.

    Call it after every tick with the world (the session does); it returns True at the
    tick the user presses. The press is at ``cue`` plus ``reaction_s``, or at
    ``at_tick`` when that is given (a press imposed from outside, for the uip-press
    sweep; the cues are still recorded).

    Attributes:
        cue: the cue the user waits for.
        reaction_s: the reaction time of this press [s].
        at_tick: an imposed press tick, or None.
        detector: the cues seen so far.
        press_tick: the tick of the press, or None while not pressed.
    """

    cue: str
    reaction_s: float
    at_tick: int | None = None
    rate_hz: float = CONTROL_RATE_HZ
    detector: CueDetector = field(default_factory=CueDetector)
    press_tick: int | None = None
    _tick: int = 0
    _object: int | None = None

    def __call__(self, world: World) -> bool:
        """Look at ``world`` after this tick; True if the user presses now."""
        if self._object is None:
            self._object = world.task().object_id
        return self.observe(look(world, self._tick, self._object))

    def observe(self, view: View) -> bool:
        """Take in the view of the next tick; True if the user presses at it."""
        self._tick = view.tick + 1
        self.detector.see(view)
        if self.at_tick is not None:
            due = self.at_tick
        elif self.cue in self.detector.times:
            due = self.detector.times[self.cue] + int(round(self.reaction_s * self.rate_hz))
        else:
            return False
        if view.tick >= due:
            self.press_tick = view.tick
            return True
        return False

    def record(self) -> dict[str, Any]:
        """The press as results.json keeps it: cue, reaction, cue tick, press tick, cues."""
        return {
            "cue": self.cue,
            "reaction_s": self.reaction_s,
            "imposed_tick": self.at_tick,
            "cue_tick": self.detector.times.get(self.cue),
            "press_tick": self.press_tick,
            "cue_ticks": dict(self.detector.times),
        }
