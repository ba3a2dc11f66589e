"""The API reference's pages, one per public module of cip_bt, written at each build.

The modules are found by walking the package as it is (:func:`pkgutil.walk_packages`), so
a module that is added, moved or removed changes the reference with nothing to edit
here. Each page is an ``automodule`` of its module; a package's page lists its
submodules. The pages go to ``docs/api/`` (ignored by git), rewritten only when their
text changes, and pages of modules that no longer exist are removed.

Sphinx's autosummary could generate such pages too, but it finds a module by attribute
first: ``cip_bt.learning.align`` is the function ``align`` the package re-exports (as
``cip_bt.sim.teach`` and ``cip_bt.study.report`` are functions), and it would document
that function in the module's place.
"""

from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path
from typing import Any

from sphinx.application import Sphinx

PACKAGE = "cip_bt"
FOLDER = "api"


def public_modules(package: str = PACKAGE) -> list[tuple[str, bool]]:
    """Every public module of ``package`` with whether it is a package, in name order."""
    root = importlib.import_module(package)
    found = [(package, True)]
    for info in pkgutil.walk_packages(root.__path__, prefix=f"{package}."):
        if not any(part.startswith("_") for part in info.name.split(".")):
            found.append((info.name, info.ispkg))
    return sorted(found)


def page(name: str, children: list[str]) -> str:
    """The reST page of module ``name``, whose direct submodules are ``children``."""
    title = name.replace("_", r"\_")
    lines = [title, "=" * len(title), "", f".. automodule:: {name}", "   :members:"]
    lines += ["   :show-inheritance:", ""]
    if children:
        lines += [".. toctree::", "   :maxdepth: 1", "   :caption: Modules", ""]
        lines += [f"   {child}" for child in children] + [""]
    return "\n".join(lines)


def write_pages(app: Sphinx) -> None:
    """Write ``docs/api/<module>.rst`` for every public module; drop those of others."""
    folder = Path(app.srcdir) / FOLDER
    folder.mkdir(exist_ok=True)
    modules = public_modules()
    names = [name for name, _ in modules]
    wanted: dict[Path, str] = {}
    for name, is_package in modules:
        children = [n for n in names if n.rpartition(".")[0] == name] if is_package else []
        wanted[folder / f"{name}.rst"] = page(name, children)
    for path, text in wanted.items():
        if not path.exists() or path.read_text(encoding="utf-8") != text:
            path.write_text(text, encoding="utf-8")
    for path in folder.glob("*.rst"):
        if path not in wanted:
            path.unlink()


def setup(app: Sphinx) -> dict[str, Any]:
    app.connect("builder-inited", write_pages)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
