"""The picture matches the code: no import cycle among the project's modules, and docs/architecture.md's "knows
about" column lists what each vs_gym module really imports."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("vs_gym", "baselines", "agents")


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules(packages: tuple[str, ...]) -> dict[str, Path]:
    return {_module_name(p): p for pkg in packages for p in sorted((ROOT / pkg).rglob("*.py"))}


def imports_of(path: Path, known: set[str]) -> set[str]:
    """Project modules a module imports anywhere (module level or inside functions). ``from pkg import name``
    imports ``pkg`` (its ``__init__`` for a package) and, where ``pkg.name`` is a module, that module too."""
    tree = ast.parse(path.read_text())
    me = _module_name(path)
    is_pkg = path.name == "__init__.py"
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name in known)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = me.split(".") if is_pkg else me.split(".")[:-1]
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod in known:
                out.add(mod)
            for a in node.names:
                if f"{mod}.{a.name}" in known:
                    out.add(f"{mod}.{a.name}")
    out.discard(me)
    return out


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def import_graph(packages: tuple[str, ...]) -> dict[str, set[str]]:
    mods = _modules(packages)
    known = set(mods)
    return {m: imports_of(p, known) for m, p in mods.items()}


@pytest.mark.parametrize("packages", [("vs_gym",), ("vs_gym", "baselines"), PACKAGES])
def test_no_import_cycle(packages: tuple[str, ...]) -> None:
    cycles = _cycles(import_graph(packages))
    assert not cycles, f"import cycles: {cycles}"


def test_the_cycle_finder_finds_a_cycle() -> None:
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def _architecture_rows() -> dict[str, set[str]]:
    """``module -> knows about`` of the vs_gym rows of docs/architecture.md's module table (backticked names)."""
    rows: dict[str, set[str]] = {}
    for line in (ROOT / "docs" / "architecture.md").read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 3 or not cells[0].startswith("`vs_gym"):
            continue
        name = cells[0].strip("`").rstrip("/").removesuffix(".py").removesuffix("/__init__").replace("/", ".")
        rows[name] = set(re.findall(r"`(vs_gym[\w.]*)`", cells[2]))
    return rows


def _unit(module: str, units: set[str]) -> str | None:
    """The table row (module or package) a module belongs to: the longest row name that prefixes it."""
    best = None
    for u in units:
        if (module == u or module.startswith(u + ".")) and (best is None or len(u) > len(best)):
            best = u
    return best


def test_architecture_table_lists_what_each_module_imports() -> None:
    rows = _architecture_rows()
    assert "vs_gym.core" in rows and len(rows) >= 12
    graph = import_graph(("vs_gym",))
    units = set(rows)
    real: dict[str, set[str]] = {u: set() for u in units}
    for mod, deps in graph.items():
        u = _unit(mod, units)
        assert u is not None, f"{mod} has no row in docs/architecture.md's module table"
        for d in deps:
            du = _unit(d, units)
            if du is not None and du != u:
                real[u].add(du)
    wrong = {u: (sorted(rows[u]), sorted(real[u])) for u in units if rows[u] != real[u]}
    assert not wrong, "docs/architecture.md 'knows about' (listed, real): " + repr(wrong)
