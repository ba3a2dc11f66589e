"""Shared fixtures of the simulation tests."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from cip_bt.sim import demonstrate_with_plan, make_world


@cache
def _recorded(scene: str, condition: str, seed: int) -> tuple[np.ndarray, np.ndarray, bool]:
    with make_world(scene, condition=condition, seed=seed) as world:
        measured, targets = demonstrate_with_plan(world, seed=seed)
        return measured, targets, world.success()


@pytest.fixture(scope="session")
def demo():
    """``demo(scene, condition, seed) -> (measured, targets, success)``.

    A demonstration from the home configuration, with world and demonstrator seeded
    alike; computed once per test process.
    """
    return _recorded
