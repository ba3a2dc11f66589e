"""Regenerate every transcript and picture the documentation shows, from real runs.

Each fact runs the real command (``cip-bt`` as a user types it, an example, a module's
``python -m``) with its seed in a scratch folder, and writes what it printed to
``docs/_generated/`` and the pictures it drew to ``docs/images/`` (the PNG and, for
graphviz pictures, the ``.dot`` source it was drawn from). The pages include these files;
``tests/test_docs_facts.py`` runs the facts again and compares (wall times and the
install location masked), so a transcript in the docs cannot go stale silently.

    python scripts/docs_facts.py                   # every fact; the demos take minutes
    python scripts/docs_facts.py trees run-json    # some of them
    python scripts/docs_facts.py --list            # their names

The demos run ``cip-bt demo`` with its default seed (0); the same seed gives the same
transcript and pictures.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GENERATED = ROOT / "docs" / "_generated"
IMAGES = ROOT / "docs" / "images"
BANNER = re.compile(r"^pybullet build time: .*\n?", re.MULTILINE)
"""PyBullet's own line on importing it (the date its wheel was built): not cip_bt's."""


@dataclass
class Output:
    """What a fact produced: texts for ``docs/_generated``, files for ``docs/images``."""

    texts: dict[str, str] = field(default_factory=dict)
    pictures: dict[str, Path] = field(default_factory=dict)


def run(args: list[str], cwd: Path) -> str:
    """Run ``python args...`` with this checkout's cip_bt in ``cwd``; its standard output."""
    # argparse wraps help at the terminal's width: one width for every run
    env = {**os.environ, "PYTHONPATH": str(ROOT), "COLUMNS": "88"}
    done = subprocess.run(
        [sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True
    )
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(args)} exited {done.returncode}:\n{done.stderr}")
    return BANNER.sub("", done.stdout)


def cip_bt(args: list[str], cwd: Path) -> str:
    """``cip-bt args...`` (as ``python -m cip_bt.cli``) in ``cwd``."""
    return run(["-m", "cip_bt.cli", *args], cwd)


# -- the facts ---------------------------------------------------------------------------


def help_text(tmp: Path) -> Output:
    """``cip-bt --help``: the subcommands."""
    return Output(texts={"cli_help.txt": cip_bt(["--help"], tmp)})


def trees(tmp: Path) -> Output:
    """``cip-bt trees``: the shipped task graphs."""
    return Output(texts={"trees.txt": cip_bt(["trees"], tmp)})


def run_json(tmp: Path) -> Output:
    """``cip-bt run ... --json``: its one JSON object, indented for reading."""
    out = cip_bt(
        ["run", "box-sorting", "--scene", "box-sorting", "--condition", "small-heavy", "--json"],
        tmp,
    )
    record, _ = json.JSONDecoder().raw_decode(out)
    return Output(texts={"run_json.txt": json.dumps(record, indent=2) + "\n"})


def btcpp_compare(tmp: Path) -> Output:
    """``python -m cip_bt.btcpp.compare``: py_trees, BT.CPP and from_xml tick for tick."""
    return Output(texts={"btcpp_compare.txt": run(["-m", "cip_bt.btcpp.compare"], tmp)})


def btcpp_xml(tmp: Path) -> Output:
    """``cip-bt export box-sorting --btcpp box-sorting.xml``: the XML it writes."""
    cip_bt(["export", "box-sorting", "--btcpp", "box-sorting.xml"], tmp)
    return Output(texts={"box_sorting.xml": (tmp / "box-sorting.xml").read_text()})


def dataset(tmp: Path) -> Output:
    """``cip-bt dataset export`` and ``dataset import``: a shipped graph to HDF5 and back."""
    commands = [
        ["dataset", "export", "box-sorting", "out/box.h5"],
        ["dataset", "import", "out/box.h5", "--out", "out/box-graph"],
    ]
    out = "".join(f"$ cip-bt {' '.join(args)}\n{cip_bt(args, tmp)}" for args in commands)
    return Output(texts={"dataset.txt": out})


def example(tmp: Path) -> Output:
    """``python examples/learned_task_in_your_tree.py``: a shipped task in a host tree."""
    out = run([str(ROOT / "examples" / "learned_task_in_your_tree.py")], tmp)
    return Output(texts={"learned_task_in_your_tree.txt": out})


def shared_rest(tmp: Path) -> Output:
    """The pictures of the synthetic graph with a shared rest (``tests/shapes.py``)."""
    script = (
        "import sys; sys.path.insert(0, 'tests')\n"
        "from shapes import merge_graph\n"
        "from cip_bt.render import render_task_graph, render_tree\n"
        "from cip_bt.testing import grasp_task\n"
        "t = grasp_task(seed=0)\n"
        "graph = merge_graph(t.first, t.anomaly, t.new)\n"
        f"render_task_graph(graph, {str(tmp / 'graph')!r})\n"
        f"render_tree(graph, {str(tmp / 'tree')!r})\n"
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    subprocess.run([sys.executable, "-c", script], cwd=ROOT, env=env, check=True)
    return Output(pictures=_drawings(tmp, {"graph": "shared_rest_task_graph",
                                           "tree": "shared_rest_behaviour_tree"}))


def _drawings(folder: Path, names: dict[str, str]) -> dict[str, Path]:
    """The ``.png`` and ``.dot`` of each drawing ``folder/<stem>``, by their docs name."""
    return {
        f"{name}{suffix}": folder / f"{stem}{suffix}"
        for stem, name in names.items()
        for suffix in (".png", ".dot")
    }


def demo(scene: str, prefix: str) -> Callable[[Path], Output]:
    """The fact of ``cip-bt demo --scene scene``: its transcript and its pictures."""

    def fact(tmp: Path) -> Output:
        out = f"out/{scene}" if scene != "box-sorting" else "out/demo"
        transcript = cip_bt(["demo", "--scene", scene, "--out", out], tmp)
        folder = tmp / out
        pictures = _drawings(folder, {"task_graph": f"{prefix}_task_graph",
                                      "behaviour_tree": f"{prefix}_behaviour_tree"})
        if scene == "box-sorting":
            (anomaly,) = (folder / "plots").glob("anomaly_*_gripper.png")
            pictures[f"{prefix}_gripper_anomaly.png"] = anomaly
            pictures[f"{prefix}_s1B.png"] = folder / "plots" / "action_s1B.png"
        return Output(texts={f"demo_{prefix}.txt": transcript}, pictures=pictures)

    fact.__doc__ = f"``cip-bt demo --scene {scene}``: the transcript, the graph and its tree."
    return fact


FACTS: dict[str, Callable[[Path], Output]] = {
    "help": help_text,
    "trees": trees,
    "run-json": run_json,
    "btcpp-compare": btcpp_compare,
    "btcpp-xml": btcpp_xml,
    "dataset": dataset,
    "example": example,
    "shared-rest": shared_rest,
    "demo": demo("box-sorting", "box_sorting"),
    "demo-box-sorting-3": demo("box-sorting-3", "box_sorting_3"),
    "demo-late-part": demo("late-part", "late_part"),
}
"""Every fact by name, the cheap ones first."""
SLOW = ("demo", "demo-box-sorting-3", "demo-late-part")
"""The facts that run a whole demo (half a minute to a minute each)."""


# -- comparing ---------------------------------------------------------------------------

_INSTALL = (re.compile(r"^(\S+ +)\S*?((?:cip_bt/data/)?trees/)", re.MULTILINE), r"\1.../\2")
"""Where the shipped trees are, in ``cip-bt trees``: the docs show ``.../trees/...`` (a
checkout's top) or ``.../cip_bt/data/trees/...`` (an installed wheel)."""
_WALL_TIMES = [
    # the demo's, in its last line
    (re.compile(r"(demonstrations? asked; )\d+ s$", re.MULTILINE), r"\1<wall> s"),
    # run --json's
    (re.compile(r'("wall_s": )[0-9.]+'), r"\1<wall>"),
]


def published(text: str) -> str:
    """``text`` as the docs show it: the install location, which is the reader's own, cut."""
    pattern, replacement = _INSTALL
    return pattern.sub(replacement, text)


def masked(text: str) -> str:
    """``text`` as two runs agree on it: published, and wall times masked."""
    text = published(text)
    for pattern, replacement in _WALL_TIMES:
        text = pattern.sub(replacement, text)
    return text


def produce(name: str) -> tuple[dict[str, str], dict[str, bytes]]:
    """Run fact ``name``: its texts, and its pictures' bytes, by file name."""
    with tempfile.TemporaryDirectory(prefix="cip-bt-docs-") as tmp:
        output = FACTS[name](Path(tmp))
        pictures = {target: path.read_bytes() for target, path in output.pictures.items()}
    return output.texts, pictures


def write(name: str) -> list[Path]:
    """Run fact ``name`` and write what it produced into the docs; the files written."""
    texts, pictures = produce(name)
    GENERATED.mkdir(exist_ok=True)
    written = []
    for file, text in texts.items():
        (GENERATED / file).write_text(published(text))
        written.append(GENERATED / file)
    for file, data in pictures.items():
        (IMAGES / file).write_bytes(data)
        written.append(IMAGES / file)
    return written


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("facts", nargs="*", help=f"which facts (default all: {', '.join(FACTS)})")
    parser.add_argument("--list", action="store_true", help="list the facts and stop")
    args = parser.parse_args(argv)
    if args.list:
        for name, fact in FACTS.items():
            print(f"{name:20s} {(fact.__doc__ or '').splitlines()[0]}")
        return 0
    unknown = sorted(set(args.facts) - set(FACTS))
    if unknown:
        parser.error(f"unknown facts: {', '.join(unknown)}")
    for name in args.facts or FACTS:
        for path in write(name):
            print(f"{name}: wrote {path.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    if shutil.which("dot") is None:
        sys.exit("docs_facts: the pictures need graphviz's dot binary")
    sys.exit(main())
