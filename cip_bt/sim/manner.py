"""How a person demonstrates: :class:`Manner` (one person's habits) and :class:`Style`
(one demonstration's draws), and the hand tremor a person adds to the path.

A :class:`Manner` holds what stays the same across one person's demonstrations: their
speed, how long they pause, how far their via points scatter, from which direction and
height they approach the object, how deep and where along it they grasp, when they turn
the object (while lifting, while carrying or just before placing), whether they carry it
straight to its goal or by way of another target, and the amplitude of their tremor.
The default manner is the scripted demonstrator's own way; with it, a demonstration is
bit for bit what it was before manners existed (the box-sorting demo's transcript does
not change).

A :class:`Style` is one demonstration: the manner and the generator of its per-segment
draws. Draws that only a non-default manner needs (its tremor, the scatter of its
approach direction) come from a second generator, so the first one's sequence, and so
every default demonstration, is unchanged.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.signal import butter, sosfilt, sosfilt_zi

from cip_bt.state import CONTROL_RATE_HZ

APPROACH_HEIGHT = 0.10
"""How high above the grasp [m] the demonstrator's approach starts, by default."""
GRASP_DEPTH = 0.025
"""How far below an object's top [m] the fingers grasp it, by default."""
TURNS = ("lift", "carry", "place")
"""When the hand turns the object: while lifting, while carrying, just before placing."""
PATHS = ("direct", "via-other")
"""The place path: straight to the goal, or by way of another target of the scene."""
TREMOR_BAND_HZ = (8.0, 12.0)
"""Physiological hand tremor lies in this band (Elble and Koller, Tremor, 1990)."""
APPROACH_SCATTER = math.radians(10.0)
"""Standard deviation of one person's approach direction between demonstrations."""
TURN_RATE = 1.0
"""The hand turns at most this fast [rad/s] at speed factor 1."""
MIN_DURATION = 0.6
"""No segment of a demonstration is shorter than this [s] at speed factor 1."""


@dataclass(frozen=True)
class Manner:
    """One person's way of demonstrating; the defaults are the demonstrator's own.

    Attributes:
        speed: factor on the speed of every demonstration (1 is the demonstrator's).
        pauses: the range [s] a pause between phases is drawn from, uniformly.
        via_scale: factor on the scatter of via points (approach, carry, return home).
        approach_azimuth: the direction [rad, from the world x axis] from which the
            hand comes down onto the object.
        approach_offset: how far [m] sideways, in that direction, the descent starts;
            0 is straight down.
        approach_height: how high [m] above the grasp the descent starts.
        grasp_depth: how far [m] below the object's top the fingers grasp it (never
            closer to the surface below than the fingertips allow).
        grasp_along: where along the object the fingers grasp it, as a fraction of half
            its extent along the finger pads (0 is the centre).
        turn: when the object is turned, one of :data:`TURNS`.
        path: the place path, one of :data:`PATHS`.
        tremor: RMS amplitude [m] of band-limited tremor on the commanded position.
    """

    speed: float = 1.0
    pauses: tuple[float, float] = (0.05, 0.3)
    via_scale: float = 1.0
    approach_azimuth: float = 0.0
    approach_offset: float = 0.0
    approach_height: float = APPROACH_HEIGHT
    grasp_depth: float = GRASP_DEPTH
    grasp_along: float = 0.0
    turn: str = "carry"
    path: str = "direct"
    tremor: float = 0.0

    def __post_init__(self) -> None:
        positive = {
            "speed": self.speed,
            "via_scale": self.via_scale,
            "approach_height": self.approach_height,
            "grasp_depth": self.grasp_depth,
        }
        for name, value in positive.items():
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"Manner.{name} must be a finite number > 0, got {value}")
        for name in ("approach_offset", "tremor"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"Manner.{name} must be a finite number >= 0, got {value}")
        low, high = self.pauses
        if not 0 <= low <= high:
            raise ValueError(f"Manner.pauses must be 0 <= low <= high, got {self.pauses}")
        if not -1.0 <= self.grasp_along <= 1.0:
            raise ValueError(f"Manner.grasp_along must be in [-1, 1], got {self.grasp_along}")
        if self.turn not in TURNS:
            raise ValueError(f"Manner.turn must be one of {TURNS}, got {self.turn!r}")
        if self.path not in PATHS:
            raise ValueError(f"Manner.path must be one of {PATHS}, got {self.path!r}")

    @property
    def is_default(self) -> bool:
        """The demonstrator's own way (no extra draws)."""
        return self == Manner()

    def to_dict(self) -> dict:
        """Plain values for JSON."""
        out = asdict(self)
        out["pauses"] = list(self.pauses)
        return out


class Tremor:
    """Band-limited noise (:data:`TREMOR_BAND_HZ`) on a 3-D position, one sample a tick.

    White noise through a second-order Butterworth band-pass, scaled so that each axis
    has the RMS ``amplitude`` in steady state; the filter starts in its steady state.
    """

    def __init__(
        self, amplitude: float, rng: np.random.Generator, *, rate_hz: float = CONTROL_RATE_HZ
    ):
        self.amplitude = float(amplitude)
        self.rng = rng
        self.sos = butter(2, TREMOR_BAND_HZ, btype="bandpass", fs=rate_hz, output="sos")
        impulse = np.zeros(4096)
        impulse[0] = 1.0
        self.gain = float(np.sqrt(np.sum(sosfilt(self.sos, impulse) ** 2)))
        zi = sosfilt_zi(self.sos)
        start = rng.standard_normal(3)
        self.state = zi[:, :, None] * start[None, None, :]

    def sample(self) -> np.ndarray:
        """The next offset (3,) [m]."""
        if self.amplitude == 0.0:
            return np.zeros(3)
        white = self.rng.standard_normal((1, 3))
        out, self.state = sosfilt(self.sos, white, axis=0, zi=self.state)
        return out[0] * (self.amplitude / self.gain)


@dataclass(frozen=True)
class Style:
    """How one demonstration varies: the person's manner and the per-segment draws.

    Attributes:
        speed: the speed factor of this demonstration.
        rng: the generator of per-segment draws (durations, pauses, via points).
        manner: the person's habits.
        variation: the generator of draws only a non-default manner needs, or None.
    """

    speed: float
    rng: np.random.Generator
    manner: Manner = field(default_factory=Manner)
    variation: np.random.Generator | None = None

    @classmethod
    def draw(cls, seed: int, manner: Manner | None = None) -> Style:
        """The style of the demonstration with ``seed`` by a person of ``manner``."""
        manner = manner or Manner()
        rng = np.random.default_rng(seed)
        speed = float(rng.uniform(0.85, 1.2)) * manner.speed
        variation = None
        if not manner.is_default:
            variation = np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])
        return cls(speed=speed, rng=rng, manner=manner, variation=variation)

    def duration(self, *, distance: float, speed: float, angle: float = 0.0) -> float:
        """Time for a segment of ``distance`` [m] and ``angle`` [rad]."""
        nominal = max(distance / speed, angle / TURN_RATE, MIN_DURATION)
        return nominal / (self.speed * float(self.rng.uniform(0.9, 1.1)))

    def pause(self) -> float:
        """A pause between phases [s]."""
        return float(self.rng.uniform(*self.manner.pauses))

    def settle(self) -> float:
        """The wait after setting an object down, before letting go of it [s].

        A person waits until the object rests; an action learned from it keeps the object
        pressed there as long, which is what lets the robot feel an occupied target.
        """
        return float(self.rng.uniform(0.4, 0.8))

    def offset(self, scale: float) -> np.ndarray:
        """A placement offset (3,), uniform within +-``scale`` [m] (z halved)."""
        return self.rng.uniform(-scale, scale, size=3) * np.array([1.0, 1.0, 0.5])

    def via(self, scale: float) -> np.ndarray:
        """A via-point offset (3,): :meth:`offset` scaled by the manner's ``via_scale``."""
        return self.offset(scale * self.manner.via_scale)

    def approach_direction(self) -> float:
        """This demonstration's approach azimuth [rad]: the manner's, scattered."""
        azimuth = self.manner.approach_azimuth
        if self.variation is not None and self.manner.approach_offset > 0:
            azimuth += float(self.variation.normal(0.0, APPROACH_SCATTER))
        return azimuth

    def tremor(self) -> Tremor | None:
        """The tremor generator of this demonstration, or None without tremor."""
        if self.variation is None or self.manner.tremor == 0.0:
            return None
        return Tremor(self.manner.tremor, self.variation)
