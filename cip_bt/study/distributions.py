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


@dataclass(frozen=True)
class Weighted:
    """One of ``options`` with the probabilities ``weights`` (summing to 1).

    Drawn by stick-breaking: the first option with its probability, else the second with
    its share of the rest, and so on, each step with a uniform of its own. Changing the
    first weight then changes only who holds the first option: every other user keeps
    the option they would hold among the rest.
    """

    options: tuple[Any, ...]
    weights: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.weights) != len(self.options):
            raise ValueError(f"{len(self.options)} options need as many weights")
        if min(self.weights) < 0 or not math.isclose(sum(self.weights), 1.0, abs_tol=1e-9):
            raise ValueError(f"weights must be >= 0 and sum to 1, got {self.weights}")

    def draw(self, rng: np.random.Generator) -> Any:
        """One option."""
        uniforms = rng.random(len(self.options) - 1)
        rest = 1.0
        for option, weight, u in zip(self.options, self.weights, uniforms, strict=False):
            if rest > 0 and u < weight / rest:
                return option
            rest -= weight
        return self.options[-1]

    def describe(self) -> str:
        """The distribution in words."""
        return ", ".join(f"{o} {w:.2g}" for o, w in zip(self.options, self.weights, strict=True))


Distribution = Uniform | LogNormal | Choice | Weighted
"""Any of the named distributions."""
