"""What each demo teaches: its scene, the conditions, the order they come in.

``box-sorting`` is the experiment of Sect. 5. The others go beyond the paper:

* ``box-sorting-3`` adds a medium box with its own spot. The small box makes a decision
  state at the grasp (as in ``box-sorting``, but placed later, alpha 0.9: see
  :class:`~cip_bt.sim.scenes.BoxSortingThree`); the medium one is sensed in a branch
  of it at once, before that branch moved on from the state, and becomes its third
  branch;
* ``late-part``: a part that is not there yet when the robot first reaches for it. The
  fingers close on nothing; the user backs the hand off to where it hovered before it
  came down, and that state of the first action matches the back-off's end: merged
  there, the back-off leads back to it in a loop, and the next try finds the part.
* ``colour-sorting``: boxes alike but for their colour, sorted by it. Only the camera
  tells them apart: the blue box stops the robot with a vision anomaly within e steps
  of the start, the decision state inserted there decides on vision. The demo also runs
  the first action unmonitored in every condition and reports how far each modality
  went from the taught one (``tells_apart``).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class DemoPlan:
    """One demo.

    Attributes:
        scene: the scene's name.
        conditions: the conditions of the final evaluation; the first is that of the
            first demonstration.
        teaching_order: the order conditions come in while teaching, after the first
            demonstration.
        thing: what arrives, for the transcript ("box").
        things: its plural ("boxes").
        done: what the final line says of every condition done right ("boxes sorted").
        parameters: the graph's parameters (e, alpha), None for the defaults.
        dimensions: the state dimensions the action plots show.
        tells_apart: run the first action, as first encoded, unmonitored in every
            condition and report each modality's D / epsilon through the run: which
            sensor can tell the conditions apart.
    """

    scene: str
    conditions: tuple[str, ...]
    teaching_order: tuple[str, ...]
    thing: str
    things: str
    done: str
    parameters: dict[str, float] | None = None
    dimensions: tuple[str, ...] = ("z", "fz", "g")
    tells_apart: bool = False


PLANS = {
    plan.scene: plan
    for plan in (
        DemoPlan(
            "box-sorting",
            ("wide-light", "wide-heavy", "small-light", "small-heavy"),
            ("wide-heavy", "small-light", "small-heavy", "wide-light"),
            "box",
            "boxes",
            "boxes sorted",
        ),
        DemoPlan(
            "box-sorting-3",
            ("wide-light", "wide-heavy", "medium-light", "medium-heavy", "small-light")
            + ("small-heavy",),
            ("wide-heavy", "small-light", "medium-light", "small-heavy", "medium-heavy")
            + ("wide-light",),
            "box",
            "boxes",
            "boxes sorted",
            parameters={"alpha": 0.9},
        ),
        DemoPlan(
            "late-part", ("on-time", "late"), ("late", "on-time"), "part", "parts", "parts placed"
        ),
        DemoPlan(
            "colour-sorting",
            ("red", "blue"),
            ("blue", "red"),
            "box",
            "boxes",
            "boxes sorted",
            dimensions=("z", "g", "cr", "cg"),
            tells_apart=True,
        ),
    )
}
"""The demos by scene name (``cip-bt demo --scene NAME``)."""
