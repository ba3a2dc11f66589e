"""Named distributions the simulated users' parameters are drawn from."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Uniform:
    """Uniform on [low, high]."""

    low: float
    high: float

    def draw(self, rng: np.random.Generator) -> float:
        """One value."""
        return float(rng.uniform(self.low, self.high))

    def describe(self) -> str:
        """The distribution in words."""
        return f"uniform {self.low:g}..{self.high:g}"


@dataclass(frozen=True)
class LogNormal:
    """Lognormal with ``median`` and log-space ``sigma``, redrawn outside [low, high]."""

    median: float
    sigma: float
    low: float = 0.0
    high: float = math.inf

    def draw(self, rng: np.random.Generator) -> float:
        """One value (rejection sampling keeps the shape inside the bounds)."""
        while True:
            value = float(self.median * math.exp(self.sigma * rng.standard_normal()))
            if self.low <= value <= self.high:
                return value

    def describe(self) -> str:
        """The distribution in words."""
        bounds = f" within [{self.low:g}, {self.high:g}]" if self.high < math.inf else ""
        return f"lognormal, median {self.median:g}, sigma {self.sigma:g}{bounds}"


@dataclass(frozen=True)
class Choice:
    """One of ``options``, uniformly."""

    options: tuple[Any, ...]

    def draw(self, rng: np.random.Generator) -> Any:
        """One option."""
        return self.options[int(rng.integers(len(self.options)))]

    def describe(self) -> str:
        """The distribution in words."""
        return "uniform over " + ", ".join(str(o) for o in self.options)


Distribution = Uniform | LogNormal | Choice
"""Any of the named distributions."""
