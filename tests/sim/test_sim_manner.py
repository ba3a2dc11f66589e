"""A person's manner of demonstrating: the default is the demonstrator's own, bit for bit;
a manner changes when the block is turned, the path and the tremor."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cip_bt.sim import demonstrate_with_plan, make_world
from cip_bt.sim.manner import TREMOR_BAND_HZ, Manner, Style, Tremor
from cip_bt.state import ORIENTATION, POSITION, quat_angle


def test_the_default_manner_draws_exactly_what_the_demonstrator_drew_before():
    style = Style.draw(7)
    rng = np.random.default_rng(7)
    assert style.speed == rng.uniform(0.85, 1.2)  # the first draw, as before manners
    assert style.variation is None and style.tremor() is None
    assert style.pause() == rng.uniform(0.05, 0.3)
    assert np.array_equal(style.via(0.004), rng.uniform(-0.004, 0.004, 3) * [1, 1, 0.5])
    slow = Style.draw(7, Manner(speed=0.5))
    assert slow.speed == pytest.approx(0.5 * Style.draw(7).speed)
    assert slow.variation is not None


def test_a_manner_refuses_impossible_habits():
    with pytest.raises(ValueError, match="Manner.speed must be a finite number > 0"):
        Manner(speed=0.0)
    with pytest.raises(ValueError, match="Manner.pauses must be 0 <= low <= high"):
        Manner(pauses=(0.5, 0.1))
    with pytest.raises(ValueError, match="Manner.path must be one of"):
        Manner(path="around")
    with pytest.raises(ValueError, match=r"Manner.grasp_along must be in \[-1, 1\]"):
        Manner(grasp_along=2.0)


def test_tremor_has_its_amplitude_in_the_8_to_12_hz_band():
    tremor = Tremor(0.0005, np.random.default_rng(3))
    samples = np.array([tremor.sample() for _ in range(5000)])
    assert np.sqrt(np.mean(samples**2, axis=0)) == pytest.approx([0.0005] * 3, rel=0.15)
    spectrum = np.abs(np.fft.rfft(samples[:, 0])) ** 2
    frequencies = np.fft.rfftfreq(len(samples), d=1 / 50)
    band = (frequencies >= TREMOR_BAND_HZ[0] - 1) & (frequencies <= TREMOR_BAND_HZ[1] + 1)
    assert spectrum[band].sum() / spectrum.sum() > 0.6


def _turned_when_carried(measured: np.ndarray) -> float:
    """How far [deg] the hand has turned since the grasp when it is 5 cm from the start."""
    start = measured[np.argmin(measured[:, 2]), POSITION]  # the grasp is the lowest point
    grasp = int(np.argmin(measured[:, 2]))
    away = next(
        k for k in range(grasp, len(measured)) if np.linalg.norm(measured[k, :2] - start[:2]) > 0.05
    )
    return math.degrees(
        float(quat_angle(measured[away, ORIENTATION], measured[grasp, ORIENTATION]))
    )


@pytest.mark.slow
@pytest.mark.parametrize(
    ("turn", "low", "high"), [("lift", 80, 95), ("carry", 0, 30), ("place", 0, 3)]
)
def test_the_block_is_turned_when_the_manner_says(turn, low, high):
    with make_world("reorientation", condition="rotated", seed=2) as world:
        measured, _ = demonstrate_with_plan(world, seed=4, manner=Manner(turn=turn))
        assert world.success()
    assert low <= _turned_when_carried(measured) <= high


@pytest.mark.slow
def test_by_way_of_the_other_target_the_hand_passes_over_it():
    with make_world("contact-sorting", condition="free", seed=2) as world:
        measured, _ = demonstrate_with_plan(world, seed=4, manner=Manner(path="via-other"))
        assert world.success()
        other = world.task().others[0]
    assert np.min(np.linalg.norm(measured[:, :2] - other[:2], axis=1)) < 0.02
