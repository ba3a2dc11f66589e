"""What a UIP user sees while watching the robot, and when they press the button.

The paper's participants watched the robot execute the task (Sect. 6.2, 6.6.1). They
could see the condition (the turned block, the occupied target) and the robot's motion,
but not what the robot senses; they were told that no vision is used. A simulated UIP
user does the same: at every tick they look at what a person can see in the simulated
execution, a :class:`View` (the hand's position, the opening of the fingers, the
object's position, whether what tells the conditions apart is in sight or touched:
:mod:`~cip_bt.study.sight`), never at the robot's wrench, its grasp status, its
thresholds or when it could first sense anything. From the views a :class:`CueDetector`
finds the visible events of the execution, the cues:

* ``seen``: what tells the conditions apart is in the user's sight (from the start, for
  most viewpoints; later when the arm hides it at first);
* ``reach``: the hand arrives at the object: it is within :data:`REACH_DISTANCE` of the
  object's centre and slower than :data:`REST_SPEED` (the descent to the grasp ends);
* ``close``: the fingers start closing: :data:`FINGER_MOTION` narrower than they were;
* ``touch``: the robot, or the object it holds, touches what tells the conditions apart
  (the fingers on the turned block; the carried block on the one lying on target I);
* ``lift``: the object leaves the table: :data:`LIFT_HEIGHT` above where it lay;
* ``carry``: the arm heads for the target: the hand :data:`CARRY_DISTANCE` sideways
  from where it was when the object left the table;
* ``lower``: the arm starts lowering onto the target: the hand :data:`LOWER_DEPTH` below
  the highest point since the carry began;
* ``set-down``: the object comes to rest on something after the lowering began: slower
  than :data:`REST_SPEED` / 4 vertically for :data:`REST_TICKS` ticks.

The user was asked to press where the robot must start to behave differently, which it
can do only once it can tell the conditions apart. When that is, the user does not
know: they believe it (a user parameter, :data:`BELIEFS`), and press at the cue of
their belief (:data:`BELIEF_CUES`):

* ``sight``: the robot can tell as soon as the user can see the difference;
* ``touch``: when the robot touches what differs;
* ``lift``: when it lifts the object (and feels how it holds it);
* ``place``: when it comes to put the object down (and feels where it goes).

The press comes a reaction time after the cue, drawn per press from
:data:`REACTION_TIME`: pressing a button at a recognised visual event is a choice
reaction, whose times lie around 350-500 ms (Hick 1952; Luce, *Response Times*, 1986)
and are right-skewed, well described by a lognormal (Ulrich and Miller 1993); the median
of 0.45 s and sigma 0.3 give a 90 % range of 0.27-0.74 s.

A user whose program then fails a check judges that they pressed too early: in the next
execution of the failing condition they press at the next cue after theirs, in the
order the cues came in the check they watched (:func:`later_cue`); after ``set-down``
they keep it.

Whether a press comes before or after the robot could sense the condition (t_sense,
measured in the scene by an unseen monitored execution) is not known to the user and is
recorded only to report it: early and late presses emerge from the beliefs and from
where the cues lie in time against t_sense.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from cip_bt.state import CONTROL_RATE_HZ, GRIPPER_WIDTH, POSITION
from cip_bt.study.distributions import LogNormal

if TYPE_CHECKING:
    from cip_bt.sim import World

CUES = ("seen", "reach", "close", "touch", "lift", "carry", "lower", "set-down")
"""The visible events of an execution, in the order they usually come (``seen`` and
``touch`` depend on the task and the viewpoint)."""
BELIEFS = ("sight", "touch", "lift", "place")
"""When a user believes the robot can tell the conditions apart (module docs)."""
BELIEF_CUES = {"sight": "seen", "touch": "touch", "lift": "lift", "place": "lower"}
"""The cue a user of each belief presses at."""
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


def later_cue(cue: str, seen: Mapping[str, int] | None = None) -> str:
    """The cue a retrying user waits for after pressing at ``cue``.

    The first cue after ``cue`` among those ``seen`` (cue -> tick, in the check the user
    watched), ties in the order of :data:`CUES`; without ``cue`` among them, the next
    one in that order. ``set-down`` stays.
    """
    if seen and cue in seen:
        after = sorted((t, CUES.index(c), c) for c, t in seen.items() if t > seen[cue])
        return after[0][2] if after else cue
    return CUES[min(CUES.index(cue) + 1, len(CUES) - 1)]


@dataclass(frozen=True)
class View:
    """What a person sees at one tick.

    Attributes:
        tick: the tick of the execution, from 0.
        hand: the hand's centre point (3,) [m].
        fingers: the opening of the fingers [m].
        object: the object's centre (3,) [m].
        sees: what tells the conditions apart is in the user's sight.
        touching: the robot, or what it holds, touches what tells them apart.
    """

    tick: int
    hand: np.ndarray
    fingers: float
    object: np.ndarray
    sees: bool = False
    touching: bool = False


def look(
    world: World,
    tick: int,
    object_id: int,
    *,
    eye: np.ndarray | None = None,
    differing: Sequence[int] = (),
) -> View:
    """The view of ``world`` at ``tick`` from ``eye``, with the ``differing`` bodies."""
    from cip_bt.sim.scenes import object_pose
    from cip_bt.study.sight import in_sight, touched

    sample = world.robot.measure()
    position = object_pose(world.client, object_id).position
    sees = eye is not None and any(in_sight(world, eye, body) for body in differing)
    touching = any(touched(world, body, object_id) for body in differing)
    hand, fingers = sample[POSITION].copy(), float(sample[GRIPPER_WIDTH])
    return View(tick, hand, fingers, position, sees=sees, touching=touching)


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
        if view.sees and "seen" not in times:
            times["seen"] = view.tick
        if view.touching and "touch" not in times:
            times["touch"] = view.tick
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
class Watch:
    """A user watching one execution from ``eye``: the cues they see.

    Call it after every tick with the world; it never stops the execution. The bodies of
    the ``differing`` objects (:func:`~cip_bt.study.sight.differing`) are looked up at
    the first call, after the reset that made them.

    Attributes:
        eye: the user's eye (:class:`~cip_bt.study.sight.Viewpoint`), or None for a user
            who sees nothing of the difference.
        differing: the objects that tell the conditions apart, by name.
        detector: the cues seen so far.
    """

    eye: np.ndarray | None = None
    differing: tuple[str, ...] = ()
    detector: CueDetector = field(default_factory=CueDetector)
    _tick: int = 0
    _object: int | None = None
    _bodies: list[int] = field(default_factory=list)

    def __call__(self, world: World) -> bool:
        """Look at ``world`` after this tick; False (the execution goes on)."""
        self.detector.see(self.look(world))
        return False

    def look(self, world: World) -> View:
        """The view of ``world`` after this tick."""
        from cip_bt.study.sight import bodies

        if self._object is None:
            self._object = world.task().object_id
            self._bodies = bodies(world, self.differing)
        view = look(world, self._tick, self._object, eye=self.eye, differing=self._bodies)
        self._tick += 1
        return view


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
        watch: what the user sees (their eye, the differing objects, the cues so far).
        press_tick: the tick of the press, or None while not pressed.
    """

    cue: str
    reaction_s: float
    at_tick: int | None = None
    rate_hz: float = CONTROL_RATE_HZ
    watch: Watch = field(default_factory=Watch)
    press_tick: int | None = None

    @property
    def detector(self) -> CueDetector:
        """The cues seen so far."""
        return self.watch.detector

    def __call__(self, world: World) -> bool:
        """Look at ``world`` after this tick; True if the user presses now."""
        return self.observe(self.watch.look(world))

    def observe(self, view: View) -> bool:
        """Take in the view of the next tick; True if the user presses at it."""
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
