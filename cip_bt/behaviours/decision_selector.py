"""``DecisionSelector``: a decision state picking its outgoing action (Sect. 4.4, Eq. 6)."""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np
import py_trees
from py_trees.common import Status

from cip_bt.behaviours.board import TaskBoard
from cip_bt.behaviours.robot_io import RobotFault, RobotIO
from cip_bt.behaviours.stopping import StopOnShutdown
from cip_bt.behaviours.walk import FlatIterate
from cip_bt.records import DecisionRecord, FaultRecord
from cip_bt.robot import Robot
from cip_bt.state import ORIENTATION, StateLayout, layout_of_width, quat_align


class DecisionSelector(StopOnShutdown, FlatIterate, py_trees.composites.Selector):
    """Pick the branch whose first mean sample is nearest on its modalities; tick only it.

    On entry the state is measured and, for each child, the Euclidean distance between
    the measured modality values and the child's first action's ``mean[0]`` on that
    modality is computed (orientations are first put on the same hemisphere). The
    nearest child, over all children (the argmin of Eq. 6 however many branches the
    state has), is ticked until it finishes; the others stay INVALID. The choice and
    the distances are in its ``feedback_message`` and appended to the board's trace.

    A decision state may decide on several modalities, when its branches differ in
    more than one (a branch added for an anomaly of another modality). Each modality's
    distance d_m is taken as above, in units of the sensors' resolution, and the
    decision distance is ``sqrt(sum_m d_m**2)``: the Euclidean distance over the union of
    the modalities' dimensions, each divided by its resolution, so no modality counts
    more for having more dimensions or larger units. With one modality this is exactly
    the single-modality distance, and so Eq. 6 with each dimension divided by the
    sensor resolution; with ``scale`` all ones, Eq. 6 itself.

    Each dimension is divided by ``scale`` before the distance is taken. Eq. 6 of the
    paper compares raw values; within one modality those mix units (metres of finger
    distance with the unitless grasp status, metres with quaternion components), and
    the smoothed mean of h alone can then outweigh a two-centimetre difference of
    finger distance. Compiled trees pass the sensor resolution (the models' noise
    floor): a fixed property of the sensors, not a learned variance, so the choice does
    not favour uncertain actions, which is why the paper avoids the Mahalanobis
    distance here. With ``scale`` all ones this is exactly Eq. 6.

    A robot that raises or measures a bad sample at entry holds the robot and fails
    the decision with a :class:`~cip_bt.records.FaultRecord` (step -1) on the board.

    It is a py_trees ``Selector`` so renderings and visitors treat it as one, but it
    overrides ``tick()``, which py_trees asks subclasses not to do, because no
    life-cycle method decides which children a composite ticks: a ``Selector`` ticks
    its children in order until one does not fail, so when the chosen branch fails
    (an anomaly, the user's cue to teach) it would start the next branch from a state
    that branch was never meant for. A decision state must run exactly one branch, the
    one Eq. 6 chose, and fail when it fails. So the choice is made in ``initialise()``
    and ``tick()`` ticks the chosen child only; the selector takes that child's status.
    The other children are not ticked: a run starts with every child INVALID, and only
    the chosen one leaves INVALID. Stopping the selector (preemption, ``shutdown()``)
    stops the chosen child through ``Selector.stop``.

    Args:
        name: the behaviour's name (the decision state's id in compiled trees).
        modality: the modality compared ("pose", "wrench", "gripper", or "vision" in
            the vision layout), or several joined by "+" ("pose+gripper"); :attr:`modality`
            is that label and :attr:`modalities` the tuple.
        robot: what is measured.
        references: for each child, the full first mean sample of its first action, all
            of one layout (15-D, or 17-D with vision).
        labels: for each child, the name reported for it (its first action's name).
        scale: per-dimension divisor, shape (D,); ones (raw Eq. 6) by default.
        board: where decisions and faults are recorded.
        children: the branches, one per outgoing action.

    Attributes:
        modality: the modality label, as given ("pose+gripper").
        modalities: the modalities of the label, as a tuple (``("pose", "gripper")``).
    """

    def __init__(
        self,
        name: str,
        *,
        modality: str,
        robot: Robot,
        references: Sequence[np.ndarray],
        labels: Sequence[str],
        board: TaskBoard,
        children: Sequence[py_trees.behaviour.Behaviour],
        scale: np.ndarray | None = None,
    ) -> None:
        super().__init__(name=name, memory=True, children=list(children))
        if not (len(references) == len(labels) == len(self.children)) or not self.children:
            raise ValueError(
                f"{name}: need one reference and one label per child, got "
                f"{len(references)} references, {len(labels)} labels, "
                f"{len(self.children)} children"
            )
        self._references = np.array([np.asarray(r, dtype=np.float64) for r in references])
        layout = _layout(self._references, name)
        self.modalities = tuple(modality.split("+"))
        known = layout.modalities
        unknown = [m for m in self.modalities if m not in known]
        if unknown or len(set(self.modalities)) != len(self.modalities):
            raise ValueError(
                f"{name}: modality must name distinct modalities of {list(known)} "
                f"joined by '+', got {modality!r}"
            )
        self.modality = modality
        self.robot = robot
        self.io = RobotIO(robot, node=name, board=board, layout=layout)
        self.board = board
        self.labels = list(labels)
        every = np.arange(layout.dim)
        self._part = np.concatenate([every[known[m]] for m in self.modalities])
        dim = layout.dim
        self.scale = np.ones(dim) if scale is None else np.asarray(scale, dtype=np.float64)
        if self.scale.shape != (dim,) or not (self.scale > 0).all():
            raise ValueError(f"{name}: scale must be {dim} positive numbers")
        self.chosen: int | None = None
        self.decision: DecisionRecord | None = None
        self.fault: FaultRecord | None = None

    def initialise(self) -> None:
        """Measure and choose (Eq. 6)."""
        self.chosen = None
        self.decision = None
        self.fault = None
        try:
            x = self.io.measure(-1)
        except RobotFault as fault:
            self.fault = fault.record
            self.feedback_message = fault.record.reason
            return
        distances = self.distances(x)
        self.chosen = int(np.argmin(distances))
        self.decision = DecisionRecord(
            decision=self.name,
            modality=self.modality,
            chosen=self.labels[self.chosen],
            distances=dict(zip(self.labels, (float(d) for d in distances), strict=True)),
            measured=tuple(float(v) for v in x[self._part]),
        )
        self.board.record_decision(self.decision)
        shown = ", ".join(f"{k} {v:.4g}" for k, v in self.decision.distances.items())
        self.feedback_message = f"chose {self.decision.chosen} on {self.modality} ({shown})"

    def distances(self, x: np.ndarray) -> np.ndarray:
        """Scaled Euclidean distance of ``x`` to each child's reference over the
        modalities' dimensions (see the class documentation)."""
        measured = np.broadcast_to(x, self._references.shape).copy()
        measured[:, ORIENTATION] = quat_align(
            measured[:, ORIENTATION], self._references[:, ORIENTATION]
        )
        part = self._part
        difference = (measured[:, part] - self._references[:, part]) / self.scale[part]
        return np.linalg.norm(difference, axis=1)

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        """Choose on entry, then tick the chosen child only (see the class docstring)."""
        if self.status != Status.RUNNING:
            self.current_child = None
            for child in self.children:  # a new run: no branch has run in it yet
                if child.status != Status.INVALID:
                    child.stop(Status.INVALID)
            self.initialise()
        if self.chosen is None:
            self.stop(Status.FAILURE)
            yield self
            return
        child = self.children[self.chosen]
        self.current_child = child
        yield from child.tick()
        if child.status == Status.RUNNING:
            self.status = Status.RUNNING
        else:
            self.stop(child.status)
        yield self


def _layout(references: np.ndarray, name: str) -> StateLayout:
    """The layout of the references' width; ValueError naming the selector otherwise."""
    if references.ndim != 2:
        raise ValueError(f"{name}: references must be state samples of one layout")
    try:
        return layout_of_width(references.shape[1], where=f"{name}: each reference")
    except ValueError as exc:
        raise ValueError(f"{exc} (references must be full state samples)") from None
