"""The folders show the data flow config -> cells -> engine -> analysis -> report, and no
module imports against it (function-level imports included)."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "stratbench"

#: module prefix -> stage; a module may import only modules of its own stage or earlier ones
#: (the longest matching prefix decides)
STAGES = {
    "stratbench.core": 0,
    "stratbench.samplers": 1, "stratbench.integrands": 1, "stratbench.warps": 1,
    "stratbench.engine": 2,
    "stratbench.analysis": 3, "stratbench.quality": 3,
    "stratbench.experiment": 4,
    "stratbench.report": 5,
    "stratbench.experiment.run": 6, "stratbench.experiment.executors": 6,
    "stratbench.bench": 7,
    "stratbench.conformance": 8, "stratbench.testing": 8, "stratbench.selfcheck": 8,
    "stratbench.cli": 8, "stratbench.regenerate": 8, "stratbench": 8,
}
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


def test_every_folder_has_a_stage():
    folders = {module_name(p / "__init__.py") for p in PACKAGE.iterdir()
               if (p / "__init__.py").exists()}
    assert all(any(f == s or f.startswith(s + ".") for s in STAGES) for f in folders)
    assert {"stratbench.core", "stratbench.engine", "stratbench.analysis",
            "stratbench.experiment", "stratbench.report"} <= folders
