"""What the paper observed, for the report's comparison alone: nothing that runs a study
reads this module (tests/test_layering.py keeps it so)."""

from __future__ import annotations

PAPER_MCNEMAR = {
    "reorientation": {"CIP vs SBP": (0.05, "CIP"), "CIP vs UIP": (0.001, "CIP")},
    "contact-sorting": {"CIP vs UIP": (0.001, "CIP"), "SBP vs UIP": (0.001, "SBP")},
}
"""The paper's significant McNemar post hocs (Sect. 6.5.1): per task and pair, the bound
its p-value lies below and the better method; a pair not listed was not reported
significant."""
PAPER_PARTICIPANTS = 21
"""The participants of the paper's study (Sect. 6.3), each of whom used every method."""
PAPER_EARLY = {
    "reorientation": (13, 21, "close", "pressed before the gripper closed"),
    "contact-sorting": (
        16,
        21,
        "t_sense",
        "pressed before the robot could sense the occupied target",
    ),
}
"""The paper's observation of its participants (Sect. 6.6.1): (count, of, what our
figure is measured against, the paper's words)."""
SIGNIFICANCE = 0.05
"""A Holm-adjusted p below this counts as a significant difference."""
