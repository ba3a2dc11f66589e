"""What ``cip-bt evaluate`` runs: trees, numbers of runs, seed, detectors compared."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from cip_bt.data import shipped_trees
from cip_bt.evaluation.variants import BASELINE
from cip_bt.learning.thresholds import DEFAULT_CONSECUTIVE, DEFAULT_THRESHOLD_RULE, THRESHOLD_RULES
from cip_bt.sim.faults import FAULT_KINDS
from cip_bt.validation import check_scalar

__all__ = ["CONSECUTIVE", "DEFAULT_VARIANT", "EvaluationConfig"]

CONSECUTIVE = (10, 20, DEFAULT_CONSECUTIVE, 45)
"""The run lengths e of the learning curve."""

DEFAULT_VARIANT = "shipped"
"""The models of the detection table: the graph's own."""


@dataclass(frozen=True)
class EvaluationConfig:
    """The runs of one evaluation and the detectors compared on them.

    Attributes:
        trees: shipped graphs' names or graph folders.
        runs: faulted runs per tree, fault kind and magnitude.
        nominal: nominal robot executions per tree (the scene's conditions in turn).
        held_out: held-out demonstrations per tree, one per user of the study's population.
        refinements: the learning curve's largest k (fit on two trials, k refinements).
        seed: every placement, onset and user comes from it.
        workers: processes (None: one per core).
        kinds: the fault kinds injected.
        rules: the threshold rules compared, and the baseline.
        consecutive: the run lengths e compared.
    """

    trees: tuple[str, ...] = field(default_factory=lambda: tuple(shipped_trees()))
    runs: int = 3
    nominal: int = 50
    held_out: int = 12
    refinements: int = 4
    seed: int = 0
    workers: int | None = None
    kinds: tuple[str, ...] = FAULT_KINDS
    rules: tuple[str, ...] = (*THRESHOLD_RULES, BASELINE)
    consecutive: tuple[int, ...] = CONSECUTIVE

    def __post_init__(self) -> None:
        for name in ("runs", "nominal", "held_out", "refinements", "seed"):
            check_scalar(getattr(self, name), name, int, min_val=0)
        if self.nominal < 1:
            raise ValueError(f"nominal must be >= 1, got {self.nominal}")
        if self.workers is not None:
            check_scalar(self.workers, "workers", int, min_val=1)
        if not self.trees:
            raise ValueError("trees must name at least one graph")
        unknown = sorted(set(self.kinds) - set(FAULT_KINDS))
        if unknown:
            raise ValueError(f"kinds: unknown {unknown}; kinds are {', '.join(FAULT_KINDS)}")
        known = (*THRESHOLD_RULES, BASELINE)
        strange = sorted(set(self.rules) - set(known))
        if strange:
            raise ValueError(f"rules: unknown {strange}; rules are {', '.join(known)}")
        if DEFAULT_THRESHOLD_RULE not in self.rules or DEFAULT_CONSECUTIVE not in self.consecutive:
            raise ValueError(
                f"rules must hold {DEFAULT_THRESHOLD_RULE!r} and consecutive "
                f"{DEFAULT_CONSECUTIVE}: the detection table uses them"
            )

    def to_dict(self) -> dict[str, Any]:
        """Plain values for JSON."""
        out = asdict(self)
        return {
            key: list(value) if isinstance(value, tuple) else value for key, value in out.items()
        }
