"""Sphinx configuration of the cip_bt documentation.

``scripts/docs.sh`` builds it strictly (``-W --keep-going -n``: warnings are errors and
every cross-reference must resolve) into ``docs/_build/html``; ``tests/test_docs.py``
does the same into a temporary folder.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path[:0] = [str(ROOT), str(DOCS / "_ext")]

import cip_bt  # noqa: E402
from cip_bt.graph import SCHEMA_VERSION  # noqa: E402
from cip_bt.sim.config import DEFAULT_ROBOT, load_robot_config  # noqa: E402

project = "cip_bt"
author = "the cip_bt authors"
copyright = "the cip_bt authors"
release = version = cip_bt.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "cip_api",  # the API reference's pages, one per module (docs/_ext/cip_api.py)
    "cip_autodoc",  # references resolved as Python resolves them (docs/_ext/cip_autodoc.py)
]

source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
exclude_patterns = [
    "_build",
    # included into study.md, not pages of their own
    "study/sweeps/*/sweep.md",
]
html_theme = "furo"
html_title = f"cip_bt {release}"

myst_enable_extensions = ["substitution"]
myst_heading_anchors = 3
# facts the pages state, taken from the code: {{ schema_version }} in a page
_PANDA = load_robot_config(DEFAULT_ROBOT)
myst_substitutions = {
    "schema_version": SCHEMA_VERSION,
    "version": release,
    "k_trans": f"{_PANDA.impedance.translational_stiffness:g}",
    "k_rot": f"{_PANDA.impedance.rotational_stiffness:g}",
    "physics_hz": f"{1 / _PANDA.time_step:g}",
}

# every object once, where it is defined (docs/_ext/cip_autodoc.py resolves the names
# it is imported under)
autodoc_default_options = {"ignore-module-all": True}
autodoc_member_order = "bysource"
napoleon_numpy_docstring = False

# Files outside docs/ that are pages of the site: a page's link to one of them (as
# GitHub resolves it) goes to the page.
ROOT_PAGES = {"CONTRIBUTING.md": "contributing.md", "CHANGELOG.md": "changelog.md"}


def root_links(app, docname: str, source: list[str]) -> None:
    """Point links such as ``](../CONTRIBUTING.md)`` at the site's page of that file."""
    for name, page in ROOT_PAGES.items():
        pattern = r"\]\((?:\.\./)+" + re.escape(name) + r"([#)])"
        source[0] = re.sub(pattern, rf"](/{page}\1", source[0])


def setup(app) -> None:
    app.connect("source-read", root_links)


nitpicky = True
# References to other projects' objects. Their inventories (intersphinx) cannot be
# fetched where the docs are built offline, so these names are shown without a link.
# Each is the object's own module path, as the references reach it.
nitpick_ignore = [
    # the standard library
    ("py:class", "abc.ABC"),
    ("py:class", "argparse.ArgumentParser"),
    ("py:class", "argparse.Namespace"),
    ("py:class", "collections.Counter"),
    ("py:class", "collections.abc.Callable"),
    ("py:class", "collections.abc.Iterable"),
    ("py:class", "collections.abc.Iterator"),
    ("py:class", "collections.abc.Mapping"),
    ("py:class", "collections.abc.Sequence"),
    ("py:class", "concurrent.futures._base.Future"),
    ("py:class", "contextlib.AbstractContextManager"),
    ("py:class", "enum.Enum"),
    ("py:class", "pathlib.Path"),
    ("py:func", "tempfile.mkstemp"),
    ("py:class", "xml.etree.ElementTree.Element"),
    # matplotlib (the experiments' figures)
    ("py:class", "matplotlib.figure.Figure"),
    # numpy (numpy.typing.ArrayLike unfolds into the private classes)
    ("py:class", "numpy.dtype"),
    ("py:class", "numpy.ndarray"),
    ("py:class", "numpy.random._generator.Generator"),
    ("py:class", "numpy._typing._array_like._Buffer"),
    ("py:class", "numpy._typing._array_like._SupportsArray"),
    ("py:class", "numpy._typing._nested_sequence._NestedSequence"),
    # py_trees
    ("py:class", "py_trees.behaviour.Behaviour"),
    ("py:class", "py_trees.common.Status"),
    ("py:class", "py_trees.composites.Selector"),
    ("py:class", "py_trees.composites.Sequence"),
    ("py:class", "py_trees.decorators.Decorator"),
    ("py:class", "py_trees.trees.BehaviourTree"),
    # aiohttp (the web app's server)
    ("py:class", "aiohttp.web_app.Application"),
    ("py:class", "aiohttp.web_request.Request"),
    ("py:class", "aiohttp.web_response.Response"),
    ("py:class", "aiohttp.web_response.StreamResponse"),
    ("py:exc", "aiohttp.web_exceptions.HTTPException"),
    # BehaviorTree.CPP's Python bindings, graphviz, pinocchio
    ("py:class", "behaviortreepy._behaviortreepy.BehaviorTreeFactory"),
    ("py:class", "behaviortreepy._behaviortreepy.NodeStatus"),
    ("py:class", "behaviortreepy._behaviortreepy.TreeNode"),
    ("py:class", "graphviz.graphs.Digraph"),
    ("py:class", "pinocchio.pinocchio_pywrap_default.Model"),
    # cip_bt's own private names that public signatures show; private names are not
    # documented
    ("py:class", "cip_bt.dataset.layout._Source"),
    ("py:class", "cip_bt.sim.paper_scenes._BlockScene"),
    ("py:class", "cip_bt.study.backends._Call"),
    ("py:class", "cip_bt.validation.T"),  # the TypeVar of check_scalar
    ("py:class", "cip_bt.behaviours.line.T"),  # the TypeVar of RobotLine.call
]
