"""The documentation: every public module has a reference page, and the notebook runs."""

from __future__ import annotations

import pkgutil
import re
from pathlib import Path

import pytest

import slowfast

DOCS = Path(__file__).resolve().parents[1] / "docs"

#: Packages still being written by their owners, whose reference page comes with them.
NOT_YET: set[str] = set()


def documented() -> set[str]:
    """Objects named by a ``::: dotted.name`` directive anywhere in docs/, and whether the
    directive renders submodules too."""
    found = set()
    for page in DOCS.rglob("*.md"):
        text = page.read_text()
        for m in re.finditer(r"^::: ([\w.]+)\n((?:    .*\n)*)", text, flags=re.M):
            found.add(m.group(1) + ("/*" if "show_submodules: true" in m.group(2) else ""))
    return found


def test_every_public_module_has_a_reference_page():
    refs = documented()
    names = {r.removesuffix("/*") for r in refs}
    trees = {r.removesuffix("/*") for r in refs if r.endswith("/*")}
    missing = []
    for mod in pkgutil.walk_packages(slowfast.__path__, "slowfast."):
        name = mod.name
        parts = name.split(".")
        if name == "slowfast.__main__" or parts[1] == "cli":  # the CLI page is generated
            continue
        if any(name == p or name.startswith(p + ".") for p in NOT_YET):
            continue
        if any(p.startswith("_") for p in parts[1:]) and name not in names:
            continue  # private, unless a page documents it (the direct kernel toolkit)
        covered = (name in names or any(n.startswith(name + ".") for n in names)
                   or any(name.startswith(t + ".") for t in trees))
        if not covered:
            missing.append(name)
    assert not missing, f"no reference page documents {missing} (add a ::: line in docs/)"


def test_the_docs_notebook_executes_and_draws(monkeypatch):
    # the kernel draws inline whatever backend this process was told to use
    monkeypatch.delenv("MPLBACKEND", raising=False)
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    for path in sorted((DOCS / "notebooks").glob("*.ipynb")):
        nb = nbformat.read(path, as_version=4)
        nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                                resources={"metadata": {"path": str(path.parent)}}).execute()
        outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
        errors = [f"{o.ename}: {o.evalue}" for o in outputs if o.output_type == "error"]
        assert not errors, (path.name, errors)
        assert any("image/png" in o.get("data", {}) for o in outputs), f"{path.name}: no figure"
