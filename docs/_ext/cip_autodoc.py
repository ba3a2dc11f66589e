"""Sphinx additions for cip_bt's API reference: references resolved as Python resolves them.

The reference documents every object once, in the module that defines it
(``cip_bt.graph.task_graph.TaskGraph``), while docstrings and annotations name objects
the way the code does: where users import them from (``cip_bt.graph.TaskGraph``), by a
name the module imported (``TaskGraph``, ``np.ndarray``, a name imported only under
``TYPE_CHECKING``), or as an attribute of the class they stand in. Before Sphinx resolves
a reference it cannot find as written, :class:`CanonicalTargets` follows the name through
the module's namespace to the object and points the reference at the object's own module
and qualified name. A name that leads nowhere is left as it is, so the strict build still
fails on it; a name that leads outside cip_bt becomes the external object's own name,
which ``nitpick_ignore`` in ``conf.py`` lists.

Two more corrections of what autodoc and napoleon make of cip_bt's docstrings:
:func:`keep_as_written` / :func:`no_inline_type` and :func:`factory_defaults`.
"""

from __future__ import annotations

import ast
import dataclasses
import importlib
import inspect
import sys
import types
from functools import cache
from typing import Any

from sphinx.addnodes import pending_xref
from sphinx.application import Sphinx
from sphinx.transforms.post_transforms import SphinxPostTransform

PACKAGE = "cip_bt"


def _dotted(name: object) -> bool:
    """Whether ``name`` is a dotted Python name (``Class.method``, not ``<lambda>``)."""
    return isinstance(name, str) and all(part.isidentifier() for part in name.split("."))


_MISSING = object()


def _owner(cls: Any, part: str) -> type | None:
    """The class in ``cls``'s MRO that defines or annotates ``part``, if ``cls`` is a class."""
    for c in getattr(cls, "__mro__", ()):
        if part in vars(c) or part in vars(c).get("__annotations__", {}):
            return c
    return None


def _follow(obj: Any, name: str, path: list[str]) -> tuple[str, Any] | None:
    """The canonical name of ``obj`` (named ``name``) followed along the attributes ``path``.

    Returns the name and the object it names (``_MISSING`` for an attribute a class
    only annotates), or None if the path leads nowhere.
    """
    for part in path:
        # an inherited attribute is documented with the class that defines it
        owner = _owner(obj, part)
        if owner is not None:
            name = f"{owner.__module__}.{owner.__qualname__}"
        try:
            obj = getattr(obj, part)
        except Exception:  # any failure to get it: only an annotated attribute remains
            if owner is None or part not in vars(owner).get("__annotations__", {}):
                return None
            obj = _MISSING
        module, qualname = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
        if isinstance(obj, types.ModuleType):
            name = obj.__name__
        elif isinstance(module, str) and _dotted(qualname):
            name = f"{module}.{qualname}"
        else:
            name = f"{name}.{part}"
    return name, obj


def _absolute(parts: list[str]) -> tuple[str, Any] | None:
    """``parts`` followed from the deepest module their leading parts import."""
    if any(part == "__main__" or not part.isidentifier() for part in parts):
        return None
    for n in range(len(parts), 0, -1):
        try:
            module = importlib.import_module(".".join(parts[:n]))
        except Exception:  # not a module (or one that fails to import): try a shorter one
            continue
        return _follow(module, module.__name__, parts[n:])
    return None


@cache
def _type_checking_imports(module_name: str) -> dict[str, str]:
    """The names a module imports under ``if TYPE_CHECKING:``, each with its full name."""
    module = sys.modules.get(module_name)
    try:
        tree = ast.parse(inspect.getsource(module)) if module else None
    except (OSError, TypeError):
        tree = None
    names: dict[str, str] = {}
    for node in tree.body if tree else []:
        test = node.test if isinstance(node, ast.If) else None
        if not (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING"):
            continue
        for stmt in node.body:
            if isinstance(stmt, ast.ImportFrom) and stmt.module and not stmt.level:
                for alias in stmt.names:
                    names[alias.asname or alias.name] = f"{stmt.module}.{alias.name}"
    return names


def canonical(
    target: str, module_name: str | None, class_name: str | None
) -> tuple[str, Any] | None:
    """What ``target`` names, seen from its class, its module, or as an absolute name."""
    parts = target.split(".")
    module = sys.modules.get(module_name) if module_name else None
    if module is not None:
        if class_name and (found := _follow(module, module_name, [*class_name.split("."), *parts])):
            return found
        if hasattr(module, parts[0]):
            return _follow(module, module_name, parts)
        imported = _type_checking_imports(module_name).get(parts[0])
        if imported:
            return _absolute([*imported.split("."), *parts[1:]])
    return _absolute(parts)


def _defined_as(objects: Any, name: str, obj: Any) -> str | None:
    """The documented name of a constant ``obj`` another module imported as ``name``.

    A constant carries no module of its own, so the documented objects of the same last
    name are looked up and the one that is the very same object is taken.
    """
    if obj is _MISSING:
        return None
    last = name.rpartition(".")[2]
    for other in objects:
        if other.rpartition(".")[2] == last and other.startswith(PACKAGE + "."):
            found = _absolute(other.split("."))
            if found is not None and found[1] is obj:
                return other
    return None


class CanonicalTargets(SphinxPostTransform):
    """Point Python references Sphinx would not find (or find twice) at their objects."""

    default_priority = 5  # before Sphinx's ReferencesResolver (10)

    def run(self, **kwargs: Any) -> None:
        domain: Any = self.env.get_domain("py")
        for node in self.document.findall(pending_xref):
            if node.get("refdomain") != "py":
                continue
            target, module, cls = node["reftarget"], node.get("py:module"), node.get("py:class")
            mode = 1 if node.hasattr("refspecific") else 0
            if len(domain.find_obj(self.env, module, cls, target, node["reftype"], mode)) == 1:
                continue
            found = canonical(target, module, cls)
            if found is None:
                continue
            name, obj = found
            if name.startswith(PACKAGE + ".") and name not in domain.objects:
                name = _defined_as(domain.objects, name, obj) or name
            if name == target:
                continue
            if name in domain.objects or not name.startswith(PACKAGE + "."):
                node["reftarget"] = name
                if "refspecific" in node:
                    del node["refspecific"]


_ATTRIBUTE_KINDS = ("attribute", "data", "property")
_AS_WRITTEN: dict[int, list[str]] = {}


def keep_as_written(app: Sphinx, what: str, name: str, obj: Any, options: Any, lines: list[str]):
    """Before napoleon: remember an attribute's docstring whose first line has a colon."""
    if what in _ATTRIBUTE_KINDS and lines and ":" in lines[0]:
        _AS_WRITTEN[id(lines)] = list(lines)


def no_inline_type(app: Sphinx, what: str, name: str, obj: Any, options: Any, lines: list[str]):
    """After napoleon: undo its reading of an attribute docstring's first words as a type.

    Napoleon takes ``Words: more words`` on the first line of an attribute's, a
    constant's or a property's docstring for the type ``Words``. cip_bt's types are in
    the annotations and its first lines are sentences, so such a docstring is kept as
    written.
    """
    written = _AS_WRITTEN.pop(id(lines), None)
    if written is not None and lines and lines[-1].startswith(":type: "):
        lines[:] = written


def factory_defaults(
    app: Sphinx, what: str, name: str, obj: Any, options: Any, signature: str | None, ret: Any
) -> tuple[str | None, Any] | None:
    """A dataclass's ``= <factory>`` defaults as the call of their factory (``= list()``).

    ``<factory>``, which :mod:`inspect` shows, is no Python, so Sphinx would split the
    signature at its commas and link the pieces of its annotations.
    """
    if what != "class" or not signature or "<factory>" not in signature:
        return None
    if not dataclasses.is_dataclass(obj):
        return None
    for field in dataclasses.fields(obj):
        factory = field.default_factory
        if field.init and factory is not dataclasses.MISSING:
            name = getattr(factory, "__qualname__", None)
            call = f"{name}()" if _dotted(name) else "..."
            signature = signature.replace("<factory>", call, 1)
    return signature, ret


def setup(app: Sphinx) -> dict[str, Any]:
    app.add_post_transform(CanonicalTargets)
    # around napoleon's handler (priority 500)
    app.connect("autodoc-process-docstring", keep_as_written, priority=400)
    app.connect("autodoc-process-docstring", no_inline_type, priority=600)
    app.connect("autodoc-process-signature", factory_defaults)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
