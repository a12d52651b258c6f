"""The folders show the data flow config -> cells -> engine -> analysis -> report, and no
module imports against it (function-level imports included)."""

from __future__ import annotations

import ast
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "stratbench"

#: the layers, earliest first: a module may import only modules of its own layer or earlier
#: ones (the longest matching prefix decides a module's layer). This list is the one place the
#: order is written.
LAYERS = [
    ("stratbench.core",),
    ("stratbench.samplers", "stratbench.integrands", "stratbench.warps", "stratbench.techniques"),
    ("stratbench.engine",),
    ("stratbench.analysis", "stratbench.quality"),
    ("stratbench.experiment",),
    ("stratbench.report",),
    ("stratbench.site",),
    ("stratbench.pipeline",),
    ("stratbench.bench",),
    ("stratbench.conformance", "stratbench.testing", "stratbench.selfcheck",
     "stratbench.adapters"),
    ("stratbench.points", "stratbench.regenerate", "stratbench.compare", "stratbench.catalog",
     "stratbench.catalog_index"),
    ("stratbench.cli", "stratbench.__main__"),
    ("stratbench",),
]
STAGES = {prefix: layer for layer, prefixes in enumerate(LAYERS) for prefix in prefixes}
#: stages a folder must not import although they come earlier (validation is the layouts' and
#: registries' business, not the engine's or the analysis')
FORBIDDEN = {"stratbench.experiment.config": ("stratbench.engine", "stratbench.analysis")}


def stage(module: str) -> int:
    best = max((p for p in STAGES if module == p or module.startswith(p + ".")), key=len)
    return STAGES[best]


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(path: Path) -> list[tuple[int, str]]:
    """(line, absolute module) of every stratbench import in ``path``."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            targets = [target] if node.module else [f"{target}.{a.name}" for a in node.names]
            found += [(node.lineno, t) for t in targets]
        elif isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
    return [(line, t) for line, t in found if t == "stratbench" or t.startswith("stratbench.")]


def test_no_module_imports_against_the_flow():
    """A package's ``__init__`` may re-export its own modules (its public face)."""
    against = []
    for path in sorted(PACKAGE.rglob("*.py")):
        name = module_name(path)
        for line, target in imports(path):
            own = path.name == "__init__.py" and target.startswith(name + ".")
            if stage(target) > stage(name) and not own:
                against.append(f"{path.relative_to(PACKAGE.parent)}:{line} imports {target}")
            for folder, banned in FORBIDDEN.items():
                if name.startswith(folder) and target.startswith(banned):
                    against.append(f"{path.relative_to(PACKAGE.parent)}:{line} imports {target}")
    assert not against, "imports against the data flow:\n" + "\n".join(against)


def _module_of(target: str, modules: set[str]) -> str:
    """The module an import names: ``pkg.mod.name`` -> ``pkg.mod`` when ``name`` is not a
    module itself."""
    while target not in modules and "." in target:
        target = target.rpartition(".")[0]
    return target


def import_graph() -> dict[str, set[str]]:
    """Module -> the stratbench modules it imports (function-level imports included)."""
    paths = sorted(PACKAGE.rglob("*.py"))
    modules = {module_name(p) for p in paths}
    graph = {}
    for path in paths:
        name = module_name(path)
        graph[name] = {_module_of(t, modules) for _, t in imports(path)} - {name}
    return graph


def test_no_import_cycles():
    """No module reaches itself through imports, across stages or within one."""
    graph = import_graph()
    cycles = []
    state: dict[str, int] = {}

    def visit(node: str, trail: list[str]) -> None:
        state[node] = 1
        for target in sorted(graph.get(node, ())):
            if state.get(target) == 1:
                cycles.append(" -> ".join(trail[trail.index(target):] + [target]))
            elif target not in state:
                visit(target, trail + [target])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    assert not cycles, "import cycles:\n" + "\n".join(cycles)


def test_the_cycle_check_can_fail(monkeypatch):
    """Two modules that import each other are reported."""
    monkeypatch.setattr(sys.modules[__name__], "import_graph",
                        lambda: {"a": {"b"}, "b": {"a"}})
    try:
        test_no_import_cycles()
    except AssertionError as exc:
        assert "a -> b -> a" in str(exc)
    else:
        raise AssertionError("a two-module cycle was not reported")


def test_every_folder_has_a_stage():
    folders = {module_name(p / "__init__.py") for p in PACKAGE.iterdir()
               if (p / "__init__.py").exists()}
    assert all(any(f == s or f.startswith(s + ".") for s in STAGES) for f in folders)
    assert {"stratbench.core", "stratbench.engine", "stratbench.analysis",
            "stratbench.experiment", "stratbench.report"} <= folders


def test_the_docs_list_the_layers_in_order():
    """The docs' package table (docs/architecture.md) names every layer's modules, in the
    order of LAYERS."""
    page = (PACKAGE.parent / "docs" / "architecture.md").read_text(encoding="utf-8")
    section = page.split("# The package, layer by layer", 1)[1].split("\n## ", 1)[0]
    rows = [line.split("|")[1:3] for line in section.splitlines()
            if line.startswith("| ") and line.split("|")[1].strip().isdigit()]
    listed = {}
    for layer, modules in rows:
        for module in modules.replace("`", "").split(","):
            module = module.strip().removesuffix("/").removesuffix(".py")
            listed["stratbench" if module == "__init__" else f"stratbench.{module}"] = int(layer)
    assert listed == STAGES


def test_one_name_per_idea():
    """No two modules or packages share a name, but for ``__init__``, ``__main__`` and
    ``base`` (each package's own)."""
    names: dict[str, list[str]] = {}
    for path in PACKAGE.rglob("*.py"):
        if path.stem not in ("__init__", "__main__", "base"):
            names.setdefault(path.stem.lstrip("_"), []).append(module_name(path))
    for path in PACKAGE.rglob("__init__.py"):
        if path.parent != PACKAGE:
            names.setdefault(path.parent.name, []).append(module_name(path))
    shared = {name: where for name, where in names.items() if len(where) > 1}
    assert not shared, f"one name, several modules: {shared}"


def test_every_large_constant_is_written_once():
    """An integer literal of 2^20 or more (hash multipliers, masks, seeds) appears in one place
    of the package's code; the algorithms' bit patterns all live in core.hash_constants."""
    places: dict[int, list[str]] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Constant) and type(node.value) is int and \
                    node.value >= 2**20:
                places.setdefault(node.value, []).append(
                    f"{path.relative_to(PACKAGE.parent)}:{node.lineno}")
    repeated = {hex(v): where for v, where in places.items() if len(where) > 1}
    assert not repeated, f"constants written more than once: {repeated}"
    outside = {hex(v): where for v, where in places.items()
               if v >= 2**24 and "hash_constants" not in where[0]}
    assert set(outside) <= {hex(20261219)}, outside  # the conformance battery's seed
