"""The documentation builds strictly and says what the code does.

The site (``docs/``, Sphinx with MyST and autodoc) is built with warnings as errors and
every cross-reference resolved, into a temporary folder. The README's example runs and
prints what the README says it prints, and every file it links to is there; every
public module has its page in the API reference; no page names a folder of the machine
that wrote it. The transcripts and pictures the pages show are checked by
``tests/test_docs_facts.py``.
"""

from __future__ import annotations

import ast
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(ROOT)}


@pytest.mark.slow
def test_the_site_builds_with_no_warning_and_every_reference_resolved(tmp_path):
    pytest.importorskip("sphinx", reason="the docs need the dev extra (scripts/setup-env.sh)")
    pytest.importorskip("myst_parser")
    pytest.importorskip("furo")
    command = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-n", "-q", "-b", "html"]
    command += ["-d", str(tmp_path / "doctrees"), str(DOCS), str(tmp_path / "html")]
    done = subprocess.run(command, cwd=ROOT, env=_env(), capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    html = tmp_path / "html"
    pages = {p.relative_to(html).as_posix() for p in html.rglob("*.html")}
    assert {"index.html", "getting-started.html", "api/cip_bt.graph.task_graph.html"} <= pages


def test_every_public_module_has_a_page_of_the_api_reference():
    sys.path.insert(0, str(DOCS / "_ext"))
    try:
        from cip_api import public_modules
    finally:
        sys.path.remove(str(DOCS / "_ext"))
    names = {name for name, _ in public_modules()}
    files = {
        ".".join(p.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
        for p in (ROOT / "cip_bt").rglob("*.py")
    }
    assert names == {name for name in files if not name.endswith("__main__")}


def _readme_example() -> tuple[str, str]:
    """The README's Python example and the output the README says it prints."""
    text = (ROOT / "README.md").read_text()
    (code,) = re.findall(r"```python\n(.*?)```", text, re.S)
    (printed,) = re.findall(r"It prints `([^`]*)`", text)
    return code, printed


def test_the_readme_example_prints_what_the_readme_says():
    code, printed = _readme_example()
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=tempfile.gettempdir(), env=_env(),
        capture_output=True, text=True,
    )
    assert done.returncode == 0, done.stderr
    lines = [line for line in done.stdout.splitlines() if not line.startswith("pybullet build")]
    assert lines == [printed]


def test_every_file_the_readme_links_to_is_there():
    text = (ROOT / "README.md").read_text()
    targets = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text)
    local = [t for t in targets if "://" not in t]
    assert local and not [t for t in local if not (ROOT / t).exists()]


def test_the_readme_starts_with_the_two_commands_for_a_fresh_machine():
    lines = (ROOT / "README.md").read_text().splitlines()
    block = lines[lines.index("```bash") + 1 : lines.index("```bash") + 3]
    assert [line.split()[0] for line in block] == ["scripts/demo.sh", "scripts/test.sh"]


def _docstring_after(source: str, name: str) -> str:
    """The string literal right after the module-level assignment of ``name``."""
    body = ast.parse(source).body
    for statement, following in zip(body, body[1:], strict=False):
        targets = getattr(statement, "targets", None) or [getattr(statement, "target", None)]
        if any(getattr(t, "id", None) == name for t in targets):
            return ast.literal_eval(following.value)
    raise AssertionError(f"no docstring after {name}")


def test_the_floor_the_thresholds_docstring_gives_is_the_one_computed():
    from cip_bt.learning import thresholds

    doc = _docstring_after(Path(thresholds.__file__).read_text(), "MIN_THRESHOLDS")
    (stated,) = re.findall(r"\(pose ([\d.]+), wrench ([\d.]+), gripper ([\d.]+)\)", doc)
    computed = [thresholds.MIN_THRESHOLDS[m] for m in ("pose", "wrench", "gripper")]
    assert list(stated) == [f"{value:.2f}" for value in computed]


def _written_files() -> list[Path]:
    """The files whose text a reader of the docs reads."""
    pages = [p for p in DOCS.rglob("*.md") if "_build" not in p.parts]
    generated = sorted((DOCS / "_generated").glob("*"))
    top = [ROOT / name for name in ("README.md", "CONTRIBUTING.md", "CHANGELOG.md")]
    return [*pages, *generated, *top, *sorted((ROOT / "examples").glob("*.py"))]


def test_no_page_names_a_folder_of_the_machine_that_wrote_it():
    here = [str(ROOT), tempfile.gettempdir() + "/"]
    found = [
        f"{path.relative_to(ROOT)}: {folder}"
        for path in _written_files()
        for folder in here
        if folder in path.read_text(errors="replace")
    ]
    assert not found
