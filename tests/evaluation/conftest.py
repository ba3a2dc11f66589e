"""Models fitted on synthetic demonstrations (fitted once per test session)."""

from __future__ import annotations

import numpy as np
import pytest

from cip_bt.learning import ActionModel, synthetic


@pytest.fixture(scope="session")
def lift_trials() -> tuple[np.ndarray, np.ndarray]:
    """A grasp-and-lift demonstration (0.5 kg) and its robot repetition."""
    return synthetic.demonstration_and_repetition(synthetic.grasp_and_lift, seed=0)


@pytest.fixture(scope="session")
def lift_model(lift_trials) -> ActionModel:
    """The model of the grasp-and-lift action; tests must not modify it."""
    return ActionModel.fit(list(lift_trials))


@pytest.fixture(scope="session")
def coarse_model(lift_trials) -> ActionModel:
    """The same action as one Gaussian (one component per five seconds of a six-second
    action): the mean is a straight line in time through the grasp, so the trials set
    the gripper threshold rather than its floor."""
    return ActionModel.fit(list(lift_trials), components_per_second=1 / 5)
