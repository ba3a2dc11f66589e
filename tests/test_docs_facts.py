"""Every transcript and picture the docs show is what its command gives today.

Each fact of ``scripts/docs_facts.py`` runs again here, as the script runs it, and what
it prints must equal the file the pages include (``docs/_generated/``), wall times and
the install location masked; a picture drawn by graphviz must come from the same
``.dot`` source as the one in ``docs/images/``. A fact that fails is brought up to date
with ``python scripts/docs_facts.py NAME``. The demos run as slow tests.
"""

from __future__ import annotations

import importlib.util
import shutil
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("docs_facts", ROOT / "scripts" / "docs_facts.py")
assert _spec is not None and _spec.loader is not None
facts = sys.modules["docs_facts"] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(facts)

NEEDS = {"btcpp-compare": "behaviortreepy", "dataset": "h5py"}
"""The module of the optional extra a fact needs (btcpp, hdf5)."""
DRAWS = {"shared-rest", *facts.SLOW}
"""The facts that draw with graphviz."""


def _check(name: str) -> None:
    if name in NEEDS:
        pytest.importorskip(NEEDS[name])
    if name in DRAWS and shutil.which("dot") is None:
        pytest.skip("the pictures need graphviz's dot binary")
    texts, pictures = facts.produce(name)
    assert texts or pictures, f"fact {name} produced nothing"
    for file, text in texts.items():
        shown = (facts.GENERATED / file).read_text()
        assert facts.masked(text) == facts.masked(shown), (
            f"docs/_generated/{file} is not what `{name}` prints now: "
            f"run python scripts/docs_facts.py {name}"
        )
    for file, data in pictures.items():
        shown = facts.IMAGES / file
        assert shown.is_file(), f"docs/images/{file} is missing"
        if file.endswith(".dot"):
            assert data.decode() == shown.read_text(), (
                f"docs/images/{file} was drawn from another graph than `{name}` draws now"
            )


@pytest.mark.parametrize("name", [n for n in facts.FACTS if n not in facts.SLOW])
def test_the_docs_show_what_the_command_prints(name):
    _check(name)


@pytest.mark.slow
@pytest.mark.parametrize("name", facts.SLOW)
def test_the_docs_show_what_the_demo_prints_and_draws(name):
    _check(name)


def test_the_masks_hide_wall_times_and_the_install_location_only():
    demo = "== all boxes sorted in the final evaluation; 2 demonstrations asked; 54 s\n"
    assert facts.masked(demo) == facts.masked(demo.replace("54 s", "73 s"))
    assert facts.masked(demo) != facts.masked(demo.replace("2 demonstrations", "3 demonstrations"))
    record = '"ticks": 623,\n  "duration": {"simulated_s": 12.46, "wall_s": 7.001}'
    assert facts.masked(record) == facts.masked(record.replace("7.001", "1.27"))
    assert facts.masked(record) != facts.masked(record.replace("623", "625"))
    trees = "box-sorting      /opt/site-packages/cip_bt/data/trees/box-sorting\n"
    assert facts.published(trees) == "box-sorting      .../cip_bt/data/trees/box-sorting\n"
