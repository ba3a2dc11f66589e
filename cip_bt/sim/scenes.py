"""The scenes a world can be built with, by name: the paper's and those beyond it.

:mod:`cip_bt.sim.scene_base` holds what every scene is made of (:class:`Scene`,
:class:`Task`, :class:`Pose`); :mod:`cip_bt.sim.paper_scenes` the paper's scenes;
:mod:`cip_bt.sim.beyond_scenes` the scenes beyond its limits; and
:mod:`cip_bt.sim.vision_scenes` the scene only a camera can tell apart.
"""

from __future__ import annotations

from cip_bt.sim.beyond_scenes import BoxSortingThree, LatePart
from cip_bt.sim.paper_scenes import BoxSorting, ContactSorting, Reorientation
from cip_bt.sim.scene_base import (
    ALUMINIUM_DENSITY,
    HOME_POSITION,
    OBJECT_FRICTION,
    TABLE_FRICTION,
    Pose,
    Scene,
    Task,
    object_pose,
    yaw_difference,
)
from cip_bt.sim.vision_scenes import ColourSorting

__all__ = [
    "ALUMINIUM_DENSITY",
    "HOME_POSITION",
    "OBJECT_FRICTION",
    "SCENES",
    "TABLE_FRICTION",
    "BoxSorting",
    "BoxSortingThree",
    "ColourSorting",
    "ContactSorting",
    "LatePart",
    "Pose",
    "Reorientation",
    "Scene",
    "Task",
    "object_pose",
    "yaw_difference",
]

SCENES: dict[str, type[Scene]] = {
    cls.name: cls
    for cls in (BoxSorting, Reorientation, ContactSorting, BoxSortingThree, LatePart, ColourSorting)
}
"""Scene names and their classes."""
