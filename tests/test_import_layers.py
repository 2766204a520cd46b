"""Every import in slowfast/ runs downward through the layers of docs/architecture.md,
no modules import each other (directly or round a longer loop), and the core imports no
plugin package.

The source is parsed, never imported: module-level and function-level imports,
``TYPE_CHECKING`` blocks and ``importlib.import_module("literal")`` all count, since each
is a dependency whichever line runs it. The layer table is read from the documentation,
so the page a reader sees and the rule the tests hold are the same table.
"""

from __future__ import annotations

import ast
import re
from collections.abc import Iterable, Mapping
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "slowfast"
ARCHITECTURE = ROOT / "docs" / "architecture.md"

#: Top-level packages that are plugins: the core reaches them through entry points only.
PLUGIN_PREFIX = "slowfast_"


def layer_table(text: str) -> dict[str, int]:
    """``{module or package prefix: rank}`` from the ``## Layers`` table of the
    architecture page: rows ``| rank | `slowfast.x`, `slowfast.y` | what it holds |``."""
    section = re.search(r"^## Layers\n(.*?)(?=^## |\Z)", text, flags=re.M | re.S)
    assert section, "docs/architecture.md has no '## Layers' section"
    table: dict[str, int] = {}
    for line in section.group(1).splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 2 or not cells[0].isdigit():
            continue
        for name in re.findall(r"`(slowfast(?:\.[\w.]+)?)`", cells[1]):
            assert name not in table, f"{name} is in two rows of the layer table"
            table[name] = int(cells[0])
    assert table, "the '## Layers' table of docs/architecture.md has no rows"
    return table


def modules(package: Path) -> dict[str, tuple[Path, bool]]:
    """``{dotted name: (file, is a package)}`` for every module under ``package``."""
    found = {}
    for path in sorted(package.rglob("*.py")):
        parts = list(path.relative_to(package.parent).with_suffix("").parts)
        is_package = parts[-1] == "__init__"
        if is_package:
            parts.pop()
        found[".".join(parts)] = (path, is_package)
    return found


def _absolute(module: str, is_package: bool, level: int, name: str | None) -> str:
    if level == 0:
        return name or ""
    base = module.split(".")[: len(module.split(".")) - (level - (1 if is_package else 0))]
    return ".".join(base + ([name] if name else []))


def imported_names(module: str, path: Path, is_package: bool) -> Iterable[tuple[str, int]]:
    """``(dotted name, line)`` for every import the module's source can run."""
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, node.lineno
        elif isinstance(node, ast.ImportFrom):
            base = _absolute(module, is_package, node.level, node.module)
            for alias in node.names:
                # `from pkg import sub` imports pkg.sub when that is a module; the
                # caller keeps whichever of the two names exists
                yield f"{base}.{alias.name}\0{base}", node.lineno
        elif (isinstance(node, ast.Call) and node.args
              and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)
              and (getattr(node.func, "attr", None) == "import_module"
                   or getattr(node.func, "id", None) == "import_module")):
            yield node.args[0].value, node.lineno


def import_graph(package: Path) -> tuple[dict[str, dict[str, int]], list[tuple[str, str, int]]]:
    """The edges ``{importer: {imported module: line}}`` between modules of ``package``
    (an import names its longest existing module), and every import of a plugin package
    as ``(importer, plugin package, line)``."""
    mods = modules(package)

    def known(name: str) -> str | None:
        parts = name.split(".")
        while parts:
            if ".".join(parts) in mods:
                return ".".join(parts)
            parts.pop()
        return None

    edges: dict[str, dict[str, int]] = {m: {} for m in mods}
    plugins: dict[tuple[str, str], int] = {}
    for mod, (path, is_package) in mods.items():
        for name, line in imported_names(mod, path, is_package):
            submodule, _, base = name.partition("\0")
            top = submodule.split(".")[0]
            if top.startswith(PLUGIN_PREFIX):
                plugins.setdefault((mod, top), line)
                continue
            if top != package.name:
                continue
            target = submodule if submodule in mods else known(base or submodule)
            if target and target != mod:
                edges[mod].setdefault(target, line)
    return edges, sorted((mod, top, line) for (mod, top), line in plugins.items())


def rank_of(module: str, table: Mapping[str, int]) -> int | None:
    """The rank of the longest table entry that is ``module`` or a package above it; the
    top package's row holds only its ``__init__``, so a new package needs a row."""
    parts = module.split(".")
    while len(parts) > 1:
        name = ".".join(parts)
        if name in table:
            return table[name]
        parts.pop()
    return table.get(module)


def upward(edges: Mapping[str, Mapping[str, int]], table: Mapping[str, int]
           ) -> list[tuple[str, str, int]]:
    """``(importer, imported, line)`` for each import from a lower layer to a higher one."""
    out = []
    for a, targets in edges.items():
        for b, line in targets.items():
            ra, rb = rank_of(a, table), rank_of(b, table)
            if ra is not None and rb is not None and rb > ra:
                out.append((a, b, line))
    return sorted(out)


def cycles(edges: Mapping[str, Mapping[str, int]]) -> list[frozenset[str]]:
    """Strongly connected components of more than one module (Tarjan's algorithm,
    iterative: the graph is a few hundred modules)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    found = []
    counter = 0
    for start in edges:
        if start in index:
            continue
        work = [(start, iter(edges[start]))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            node, children = work[-1]
            for child in children:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(edges.get(child, ()))))
                    break
                if child in on_stack:
                    low[node] = min(low[node], index[child])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    component = set()
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        component.add(member)
                        if member == node:
                            break
                    if len(component) > 1:
                        found.append(frozenset(component))
    return found


@pytest.fixture(scope="module")
def graph():
    return import_graph(PACKAGE)


@pytest.fixture(scope="module")
def table():
    return layer_table(ARCHITECTURE.read_text())


def test_every_module_has_a_layer(graph, table):
    edges, _ = graph
    missing = sorted(m for m in edges if rank_of(m, table) is None)
    assert not missing, (f"{missing} belong to no row of the '## Layers' table in "
                         "docs/architecture.md: add each to the layer it serves")
    stale = sorted(name for name in table if name not in edges)
    assert not stale, f"the layer table names {stale}, which do not exist"


def test_every_import_runs_downward(graph, table):
    edges, _ = graph
    bad = [f"{a} (line {line}) imports {b}: layer {rank_of(a, table)} -> {rank_of(b, table)}"
           for a, b, line in upward(edges, table)]
    assert not bad, "imports from a lower layer to a higher one:\n  " + "\n  ".join(bad)


def test_no_modules_import_each_other(graph):
    edges, _ = graph
    bad = [" <-> ".join(sorted(c)) for c in cycles(edges)]
    assert not bad, "modules that import each other (round a loop):\n  " + "\n  ".join(bad)


def test_the_core_imports_no_plugin(graph):
    _, plugins = graph
    bad = [f"{mod} (line {line}) imports {plugin}" for mod, plugin, line in plugins]
    assert not bad, ("the core names a plugin (plugins come in through entry points):\n  "
                     + "\n  ".join(bad))


def _plant(tmp_path: Path, files: Mapping[str, str]) -> Path:
    for name, source in files.items():
        path = tmp_path / "slowfast" / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(source)
    return tmp_path / "slowfast"


def test_the_walk_finds_a_planted_upward_import_cycle_and_plugin(tmp_path):
    package = _plant(tmp_path, {
        "__init__.py": "",
        "errors.py": "def f():\n    from .api import run\n",  # function level, relative
        "spec/__init__.py": "",
        "spec/system.py": "import importlib\nimportlib.import_module('slowfast.api.runs')\n",
        "api/__init__.py": "from .runs import run\n",
        "api/runs.py": "from .. import spec\nimport slowfast_rob.kernel\nimport slowfast_rob\n",
        "cli.py": "from slowfast.api import runs\n",
        "a.py": "from . import b\n",
        "b.py": "from .a import x\n",
    })
    table = layer_table("## Layers\n| 0 | `slowfast`, `slowfast.errors` | base |\n"
                        "| 1 | `slowfast.spec` | d |\n| 2 | `slowfast.api` | a |\n"
                        "| 3 | `slowfast.cli` | c |\n")
    edges, plugins = import_graph(package)
    assert {(a, b) for a, b, _ in upward(edges, table)} == {
        ("slowfast.errors", "slowfast.api"),
        ("slowfast.spec.system", "slowfast.api.runs")}
    assert set(cycles(edges)) == {frozenset({"slowfast.a", "slowfast.b"})}
    assert plugins == [("slowfast.api.runs", "slowfast_rob", 2)]
    assert rank_of("slowfast.spec.system", table) == 1
    assert rank_of("slowfast.a", table) is None  # the top package's row is its __init__ only
