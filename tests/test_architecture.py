"""The layering of docs/architecture.md: imports point down only."""

from __future__ import annotations

import ast
from pathlib import Path

import sloshlab

SRC = Path(sloshlab.__file__).parent
BASE = {
    "errors",
    "_validation",
    "frames",
    "units",
    "_optional",
    "_signals",
    "_figures",
    "_progress",
    "_liquid",
    "_fastmath",
    "_plausible",
    "joint_trajectory",
    "tables",
    "data",
    "__init__",
}
#: What each domain package may import besides the base (docs/architecture.md).
ALLOWED: dict[str, set[str]] = {
    "robots": set(),
    "trajectory": {"robots"},
    "sloshing": {"robots", "trajectory"},
    "vision": set(),
    "analysis": {"sloshing", "robots"},
    "execution": {"robots", "trajectory"},
    "simulation": {"robots", "trajectory", "execution"},
    "design": {"robots", "trajectory", "sloshing"},
}


def _imported_packages(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found: set[str] = set()
    for node in ast.walk(
        tree
    ):  # inside functions too: a lazy import is still a dependency
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module]
        for name in names:
            parts = name.split(".")
            if parts[0] == "sloshlab" and len(parts) > 1:
                found.add(parts[1])
    return found


def test_domain_packages_import_only_downwards() -> None:
    offenders = []
    for package, allowed in ALLOWED.items():
        for path in sorted((SRC / package).rglob("*.py")):
            bad = _imported_packages(path) - BASE - allowed - {package}
            if bad:
                offenders.append(f"{path.relative_to(SRC)} imports {sorted(bad)}")
    assert offenders == []


def test_base_modules_import_no_domain_package() -> None:
    domains = set(ALLOWED) | {"cli", "campaign", "experiment"}
    offenders = []
    for name in sorted(BASE):
        path = SRC / f"{name}.py"
        if path.is_file():
            bad = _imported_packages(path) & domains
            if bad:
                offenders.append(f"{name}.py imports {sorted(bad)}")
    assert offenders == []


def test_nothing_but_the_cli_imports_the_cli_or_the_campaign_layer() -> None:
    offenders = []
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC)
        if rel.parts[0] in {"cli", "__main__.py"}:  # python -m sloshlab runs the CLI
            continue
        top = (
            {"campaign", "experiment"}
            if rel.parts[0] not in {"campaign", "experiment.py"}
            else set()
        )
        bad = _imported_packages(path) & ({"cli"} | top)
        if bad:
            offenders.append(f"{rel} imports {sorted(bad)}")
    assert offenders == []


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _runtime_imports(path: Path, modules: set[str]) -> set[str]:
    """Modules of sloshlab that ``path`` imports at run time (not under TYPE_CHECKING)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    typing_only = {
        id(sub)
        for node in ast.walk(tree)
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)
        for sub in ast.walk(node)
    }
    found: set[str] = set()
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
            found.update(f"{node.module}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
    return found & modules


def test_no_import_cycles_between_modules() -> None:
    paths = {_module_name(p): p for p in SRC.rglob("*.py")}
    packages = {n for n, p in paths.items() if p.name == "__init__.py"}
    modules = (
        set(paths) - packages
    )  # a package's __init__ re-exports; modules must not loop
    graph = {n: _runtime_imports(paths[n], modules) - {n} for n in modules}
    # Tarjan's strongly connected components: any component of two or more is a cycle
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    assert cycles == []
