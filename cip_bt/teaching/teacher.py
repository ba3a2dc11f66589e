"""Teachers: who demonstrates, and who answers the robot's question at an anomaly.

At an anomaly the robot stops and asks (Sect. 4.3):

* ``extend``: a new action for this situation (graph extension; a decision state is
  inserted where the anomaly was sensed);
* ``refine_user``: the user demonstrates the rest of the current action, and the action
  is re-encoded with it (user-refine);
* ``refine_auto``: the robot finishes the action with monitoring off, and the action is
  re-encoded with that (auto-refine);
* ``abort``: stop teaching.

After a new action is taught, the robot may find that its end matches a state of
another action (:meth:`~cip_bt.graph.TaskGraph.merge_match`) and asks whether the task
should go on from there (``merge``): a loop back to try again, or a rest of the task
shared with another branch.

:class:`ScriptedTeacher` stands in for a person in simulation; :class:`TerminalTeacher`
asks a person on the terminal.
"""

from __future__ import annotations

import enum
import math
import sys
from typing import TYPE_CHECKING, Protocol, TextIO

import numpy as np

from cip_bt.graph import DEFAULT_RETRIES, MERGE_THRESHOLD
from cip_bt.records import AnomalyRecord
from cip_bt.state import (
    CONTROL_RATE_HZ,
    GRASP_STATUS,
    ORIENTATION,
    POSITION,
    held_steps,
    quat_to_matrix,
)

if TYPE_CHECKING:
    from cip_bt.graph import MergeMatch, TaskGraph
    from cip_bt.learning import ActionModel
    from cip_bt.sim import World
    from cip_bt.sim.manner import Manner

PLACE_TOLERANCE = 0.03
"""How close to its goal [m] a person accepts an action to put the object."""
YAW_TOLERANCE = math.radians(20.0)
"""How close to the goal's yaw a person accepts an action to turn the object."""


class Choice(str, enum.Enum):
    """The answers to "new action for this situation, or refine the current one?"."""

    EXTEND = "extend"
    REFINE_USER = "refine_user"
    REFINE_AUTO = "refine_auto"
    ABORT = "abort"


class Teacher(Protocol):
    """What a teaching session needs of its user."""

    def demonstrate(self, world: World) -> np.ndarray:
        """Demonstrate the rest of the task from the robot's current state; (N, 15)."""
        ...

    def choose(self, anomaly: AnomalyRecord, *, world: World, graph: TaskGraph) -> Choice:
        """Answer the robot's question at ``anomaly`` (``graph`` is the task so far)."""
        ...

    def restore(self, world: World) -> None:
        """Put the scene back as it was at the start of the run."""
        ...

    def merge(self, match: MergeMatch, *, world: World, graph: TaskGraph) -> bool:
        """Should the new action end at the state it matched, the task going on there?"""
        ...


def solution_key(world: World) -> tuple:
    """What a person sees of the situation that decides how the task is solved.

    The object's size, where it must go, and how far it must be turned to get there;
    not what a person cannot see, such as its weight. Two conditions with the same key
    are solved by the same motion.
    """
    from cip_bt.sim.scenes import object_pose

    task = world.task()
    turn = None
    if task.goal_yaw is not None:
        yaw = object_pose(world.client, task.object_id).yaw
        turn = round(math.degrees((task.goal_yaw - yaw) % math.pi) / 45.0) % 4
    size = tuple(sorted(round(float(v), 3) for v in task.size))
    goal = tuple(round(float(v), 2) for v in task.goal)
    return size, goal, turn


def release_step(model: ActionModel) -> int | None:
    """The step at which an action lets go of what it holds, or None if it never does."""
    h = model.mean[:, GRASP_STATUS]
    held = held_steps(model.mean)
    if len(held) == 0:
        return None
    after = np.flatnonzero(h[held[0] :] < 0.0)
    return int(held[0] + after[0]) if len(after) else None


def places_at_goal(model: ActionModel, world: World) -> bool | None:
    """Would this action, carried on, put the held object where the task wants it?

    What a person judges by watching: where the action releases the object, and how far
    it has turned the hand by then compared with the turn the object still needs. None
    if the action releases nothing (it ends before a decision state).
    """
    from cip_bt.sim.scenes import object_pose, yaw_difference

    release = release_step(model)
    if release is None:
        return None
    task = world.task()
    pose = object_pose(world.client, task.object_id)
    hand_now = world.robot.measure()
    offset = pose.position[:2] - hand_now[POSITION][:2]
    released = model.mean[release]
    if np.hypot(*(released[POSITION][:2] + offset - task.goal[:2])) > PLACE_TOLERANCE:
        return False
    if task.goal_yaw is None:
        return True
    turned = _yaw(released[ORIENTATION]) - _yaw(hand_now[ORIENTATION])
    return yaw_difference(pose.yaw + turned, task.goal_yaw) <= YAW_TOLERANCE


def hover_state(measured: np.ndarray) -> np.ndarray | None:
    """Where the hand hovered before it came down, as a person watching saw it: of the
    samples ``measured`` (N, 15) of an execution, the slowest one before the lowest,
    within 1 cm beside it and at least 5 cm above it (the hand at rest above the spot,
    between the move there and the descent). None if the hand never was there."""
    position = measured[:, POSITION]
    bottom = int(np.argmin(position[:, 2]))
    beside = np.hypot(*(position[:, :2] - position[bottom, :2]).T) < 0.01
    above = position[:, 2] > position[bottom, 2] + 0.05
    candidates = np.flatnonzero(beside & above)
    candidates = candidates[(candidates > 0) & (candidates < bottom)]
    if len(candidates) == 0:
        return None
    speed = np.linalg.norm(position[candidates + 1] - position[candidates - 1], axis=1)
    return np.array(measured[candidates[int(np.argmin(speed))]])


def _yaw(quaternion: np.ndarray) -> float:
    rotation = quat_to_matrix(quaternion)
    return math.atan2(rotation[1, 0], rotation[0, 0])


class ScriptedTeacher:
    """A simulated user: the scripted demonstrator and the paper's rule for choosing.

    The rule, as the paper's user decides (Sect. 5.2): refine when the robot is doing
    the right thing and only senses something that does not matter (a box of a known
    geometry, heavier than before), extend when the situation needs another motion.
    "The right thing" is judged as a person watching would: the action being executed
    would put the object where it belongs (:func:`places_at_goal`); for an action that
    ends before a decision state, the situation must be one this user has taught.
    ``refine`` says which refinement (auto-refine, as in the paper's experiment).

    When the object is not there yet (``Task.arriving``: the fingers closed on nothing),
    the situation needs another motion: it extends, and its demonstration backs the
    hand off to where it hovered before it came down (:func:`hover_state` of the
    anomalous execution), to try again from there. Asked to merge, it accepts a loop
    back to an earlier state after such a back-off, the state it meant to return to;
    it declines any other offer, since every other demonstration of it finishes the
    task (nothing to rejoin).

    Args:
        seed: varies this user's demonstrations; each one draws the next seed.
        refine: the refinement this user picks, ``refine_auto`` or ``refine_user``.
        manner: how this user demonstrates (a :class:`~cip_bt.sim.manner.Manner`); the
            scripted demonstrator's own way by default.
    """

    def __init__(
        self, *, seed: int = 0, refine: Choice = Choice.REFINE_AUTO, manner: Manner | None = None
    ) -> None:
        if refine not in (Choice.REFINE_AUTO, Choice.REFINE_USER):
            raise ValueError(f"refine must be refine_auto or refine_user, got {refine!r}")
        self.seed = int(seed)
        self.refine = Choice(refine)
        self.manner = manner
        self.demonstrations = 0
        self._taught: set[tuple] = set()
        self._back_to: np.ndarray | None = None
        self._backed_off = False

    def demonstrate(self, world: World) -> np.ndarray:
        """Demonstrate from the current state with this user's next variation."""
        from cip_bt.sim import demonstrate

        self.demonstrations += 1
        seed = self.seed * 1000 + self.demonstrations
        self._backed_off = world.task().arriving
        if self._backed_off:
            return demonstrate(world, seed=seed, back_to=self._back_to, manner=self.manner)
        self._taught.add(solution_key(world))
        return demonstrate(world, seed=seed, manner=self.manner)

    def choose(self, anomaly: AnomalyRecord, *, world: World, graph: TaskGraph) -> Choice:
        """Refine when the current action suits the situation, else extend."""
        if world.task().arriving:
            self._back_to = hover_state(anomaly.measurements)
            return Choice.EXTEND
        right = places_at_goal(graph.action(anomaly.action).model, world)
        if right is None:
            right = solution_key(world) in self._taught
        return self.refine if right else Choice.EXTEND

    def restore(self, world: World) -> None:
        """Set the objects back as they were (the same condition and placement)."""
        world.reset(world.condition, world.seed)

    def merge(self, match: MergeMatch, *, world: World, graph: TaskGraph) -> bool:
        """Yes to a loop back after a back-off, no to anything else (see the class)."""
        return self._backed_off and match.loop and match.distance <= MERGE_THRESHOLD


class TerminalTeacher:
    """A person on the terminal: shows the anomaly, asks for the choice.

    Demonstrations come from the GUI teach mode when the world has a window and the
    person wants it, else from the scripted demonstrator.

    Args:
        input: where answers are read from (standard input by default).
        output: where questions are written (standard output by default).
        seed: seeds the scripted demonstrations.
    """

    PROMPT = "[e]xtend, refine by [u]ser, refine [a]utomatically, or [q]uit? "

    def __init__(
        self, *, input: TextIO | None = None, output: TextIO | None = None, seed: int = 0
    ) -> None:
        self.input = input if input is not None else sys.stdin
        self.output = output if output is not None else sys.stdout
        self.seed = int(seed)
        self.demonstrations = 0

    def say(self, text: str) -> None:
        """Write a line for the person."""
        print(text, file=self.output, flush=True)

    def ask(self, prompt: str) -> str:
        """Ask and return the answer, stripped and lower-case.

        Raises:
            EOFError: the input ended or is closed (there is no answer to wait for).
        """
        print(prompt, end="", file=self.output, flush=True)
        # a program started with its standard input closed has sys.stdin None
        if self.input is None or self.input.closed:
            raise EOFError("no answer: the input is closed")
        line = self.input.readline()
        if not line:
            raise EOFError("no answer: the input ended")
        return line.strip().lower()

    def demonstrate(self, world: World) -> np.ndarray:
        """A demonstration in the GUI teach mode, or by the scripted demonstrator."""
        from cip_bt.sim import demonstrate, teach

        self.demonstrations += 1
        if world.gui:
            answer = self.ask("demonstrate in the [g]ui or by [s]cript? ")
            if answer.startswith("g"):
                self.say("guide the arm with the mouse; 'g' toggles the gripper, 'q' ends")
                return teach(world)
        self.say("the scripted demonstrator shows the rest of the task")
        return demonstrate(world, seed=self.seed * 1000 + self.demonstrations)

    def choose(self, anomaly: AnomalyRecord, *, world: World, graph: TaskGraph) -> Choice:
        """Show the anomaly and ask until the answer is one of the choices."""
        seconds = anomaly.t_anomaly / CONTROL_RATE_HZ
        self.say(f"\n{graph.summary()}")
        self.say(
            f"\nThe robot stopped: anomaly in action {anomaly.action} at step "
            f"{anomaly.t_anomaly} ({seconds:.2f} s), caused by the {anomaly.modality} "
            f"(over threshold since step {anomaly.t_thresh})."
        )
        for name, ratio in anomaly.ratios.items():
            mark = "  <- over" if ratio > 1.0 else ""
            self.say(f"  D/epsilon {name:8s} {ratio:7.2f}{mark}")
        self.say("New action for this situation, or refine the current one?")
        answers = {
            "e": Choice.EXTEND,
            "u": Choice.REFINE_USER,
            "a": Choice.REFINE_AUTO,
            "q": Choice.ABORT,
        }
        while True:
            answer = self.ask(self.PROMPT)
            if answer[:1] in answers:
                return answers[answer[:1]]
            self.say(f"please answer e, u, a or q (got {answer!r})")

    def restore(self, world: World) -> None:
        """Ask the person to set the scene back (in simulation it is reset for them)."""
        self.say("restoring the scene to how it was at the start of the run")
        world.reset(world.condition, world.seed)

    def merge(self, match: MergeMatch, *, world: World, graph: TaskGraph) -> bool:
        """Show the matched state and its distance; ask until the answer is y or n."""
        where = f"{match.into} at step {match.step}"
        self.say(f"\nThe new action {match.action} ends where {where} is:")
        for name, ratio in match.ratios.items():
            self.say(f"  D/epsilon {name:8s} {ratio:7.2f}")
        made = (
            "a loop back to it (it comes before the new action), tried again at most "
            f"{DEFAULT_RETRIES} times per run"
            if match.loop
            else "the rest of the task shared with it"
        )
        self.say(
            f"Largest D/epsilon {match.distance:.2f} (at most {MERGE_THRESHOLD:g}). "
            f"Merging makes {made}."
        )
        while True:
            answer = self.ask("Should the task go on from there? [y]es or [n]o? ")
            if answer[:1] in ("y", "n"):
                return answer[:1] == "y"
            self.say(f"please answer y or n (got {answer!r})")
