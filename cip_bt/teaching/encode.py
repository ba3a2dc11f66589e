"""From a demonstration to an action model (Sect. 4.1): the steps CIP, UIP and SBP share.

The teacher demonstrates; the robot repeats the demonstration in the world (so the
action is encoded from what the robot itself measures as well); both trials are encoded
as an :class:`~cip_bt.learning.ActionModel`. Each step goes to the session's log, with
the same lines for every method.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from cip_bt.learning import ActionModel
from cip_bt.state import CONTROL_RATE_HZ
from cip_bt.teaching.log import SessionLog
from cip_bt.teaching.teacher import Teacher

if TYPE_CHECKING:
    from cip_bt.sim import World


def demonstrate(
    world: World, teacher: Teacher, log: SessionLog, text: str, **data: Any
) -> np.ndarray:
    """The teacher's demonstration from the robot's current state, logged.

    Args:
        world: where the teacher demonstrates.
        teacher: who demonstrates.
        log: the session's log; the entry reads ``  {text} ({seconds} s)``.
        text: what was demonstrated, e.g. "the user gives the initial demonstration".
        **data: the entry's figures; ``n_steps`` (the demonstration's length) follows.
    """
    series = teacher.demonstrate(world)
    log.add(
        "demonstration",
        f"  {text} ({len(series) / CONTROL_RATE_HZ:.1f} s)",
        **data,
        n_steps=len(series),
    )
    return series


def repeat_and_fit(
    world: World,
    demonstration: np.ndarray,
    log: SessionLog,
    *,
    seed: int,
    components_per_second: float,
    more: Sequence[np.ndarray] = (),
    **fit_options: Any,
) -> ActionModel:
    """The robot repeats ``demonstration`` from where it is; both trials are encoded,
    with the further demonstrations ``more`` of the same action after them.

    The caller puts the robot where the repetition starts (the scene restored, or the
    robot brought back to t_alpha) and logs the encoding its own way. ``fit_options``
    go to :meth:`ActionModel.fit` (a noise floor, ``threshold_rule``).
    """
    from cip_bt.sim import replay

    repetition = replay(world, demonstration)
    log.add(
        "repetition",
        f"  the robot repeats it ({len(repetition) / CONTROL_RATE_HZ:.1f} s)",
        n_steps=len(repetition),
    )
    return ActionModel.fit(
        [demonstration, repetition, *more],
        seed=seed,
        components_per_second=components_per_second,
        **fit_options,
    )
