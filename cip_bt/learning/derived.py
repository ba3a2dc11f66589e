"""What a model's saved values must agree with: the values its own data derive again.

Of an :class:`~cip_bt.learning.ActionModel`'s arrays some are learned (the encoding:
``mean`` and ``cov``; the ``trials``) and some derived from those: the thresholds, by the
action's rule (:func:`~cip_bt.learning.thresholds.rule_thresholds`), Eq. 4's raw values
(``raw_thresholds``) and the whitening factors (never saved: computed again from
``cov`` whenever a model is read). :func:`derived_disagreement` computes the derived
values again from the saved encoding and trials and names the first that differs by
more than :data:`DERIVED_RTOL`: a file whose thresholds were raised to 1e300 (its
checksums recomputed, which anyone can do) would otherwise load, and its monitor would
never fire.

Why refuse rather than derive again: a disagreement means the file was changed after
it was saved (or damaged), and the person loading it should know; deriving silently
would also make the loaded graph differ from its own files. Why a tolerance: the
distances are sums of products whose order BLAS may choose per machine, so a value
derived elsewhere can differ in its last bits (measured: at most 2e-16 relative on the
shipped graphs; the tolerance is 1e-9).

Why not the encoding too: ``mean`` and ``cov`` cannot be derived again from what is
saved. A split action's mean and covariances are slices of its parent's encoding, fitted
on trials of which only the slices are kept, and refitting an action that was fitted
whole reproduces it only within about 1e-12 (EM's sums) at a cost of 0.05 to 1.3 s per
action, against 1 to 5 ms for the thresholds; loading the shipped graphs would take
seconds instead of 80 ms. So a file's encoding is taken as saved, checked for shape,
finiteness and positive definiteness: what the robot tracks is what the file says, as
its trials are.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from cip_bt.learning.action_model import ActionModel
from cip_bt.learning.thresholds import rule_thresholds

__all__ = ["DERIVED_RTOL", "derived_disagreement"]

DERIVED_RTOL = 1e-9
"""How far (relative) a saved derived value may be from the value derived again."""


def derived_disagreement(model: ActionModel) -> str | None:
    """The first derived value of ``model`` that is not what its encoding and trials
    give, as ``"<field>.<modality> is <saved>, but ... give <derived>"``; None if all agree.
    """
    mean, whitening, trials = model.mean, model.whitening, model.trials
    derived = {
        "thresholds": rule_thresholds(model.threshold_rule, mean, whitening, trials),
        "raw_thresholds": rule_thresholds("eq4", mean, whitening, trials),
    }
    saved: dict[str, Mapping[str, float]] = {
        "thresholds": model.thresholds,
        "raw_thresholds": model.raw_thresholds,
    }
    for field, values in derived.items():
        rule = model.threshold_rule if field == "thresholds" else "eq4"
        for modality, value in values.items():
            given = saved[field][modality]
            if not math.isclose(given, value, rel_tol=DERIVED_RTOL, abs_tol=1e-300):
                return (
                    f"{field}.{modality} is {given!r}, but its trials and encoding give "
                    f"{value!r} by the rule {rule!r}"
                )
    return None
