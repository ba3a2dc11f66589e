"""The robot of the status-transition tests: at s1's start, following every command."""

from __future__ import annotations

import pytest

from cip_bt.testing import FakeRobot


@pytest.fixture()
def robot(s1_model):
    """A fresh :class:`FakeRobot` at the first mean sample of s1, for each test."""
    return FakeRobot(initial=s1_model.mean[0])
