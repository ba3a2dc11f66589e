"""Where an action came from: the splits of the edit log.

A split (an extension at t_alpha, a merge node in the middle of an action) replaces an
action ``s1`` by its head ``s1A`` (steps [0, t)) and its tail ``s1B`` (steps [t, N)).
Whatever was said of ``s1`` (a policy for its anomalies, a question about its step
200) is then said of one of its parts; the edit log keeps which.
"""

from __future__ import annotations

from collections.abc import Iterable

from cip_bt.graph.parts import Edit


def split_parents(edits: Iterable[Edit]) -> dict[str, tuple[str, int]]:
    """Each part of a split action: the action it was split from and its first step
    there (0 for a head, t for a tail)."""
    parents: dict[str, tuple[str, int]] = {}
    for edit in edits:
        details = edit.details
        if "split" in details and "head" in details and "tail" in details:
            parent, t = str(details["split"]), int(details["t"])
            parents[str(details["head"])] = (parent, 0)
            parents[str(details["tail"])] = (parent, t)
    return parents


def ancestry(edits: Iterable[Edit], action: str) -> list[str]:
    """``action``, the action it was split from, that one's, and so on."""
    parents = split_parents(edits)
    chain = [action]
    while chain[-1] in parents and len(chain) <= len(parents):
        chain.append(parents[chain[-1]][0])
    return chain

