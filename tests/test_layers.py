"""The package's layers import only downward, with no cycles, and load no module by string.

Layers, top to bottom (a module may import its own layer or any below it):

    3  fps_mj.cli
    2  fps_mj.studies, viz
    1  fps_mj.engines, reference_solver
    0  fps_mj.core

``reference_solver`` is the independent check of MuJoCo: besides fps_mj.core it imports
nothing of fps-mj, and never MuJoCo. Every ``import`` statement counts, those inside functions
too (a lazy import is still a dependency).
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("fps_mj", "reference_solver", "viz")
LAYERS = (("fps_mj.core", 0), ("fps_mj.engines", 1), ("reference_solver", 1),
          ("fps_mj.studies", 2), ("viz", 2), ("fps_mj.cli", 3))


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            rel = path.relative_to(ROOT).with_suffix("")
            parts = list(rel.parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


def _layer(module: str) -> int | None:
    best = None
    for prefix, layer in LAYERS:
        if module == prefix or module.startswith(prefix + "."):
            best = layer
    return best


def _imports(module: str, path: Path) -> list[tuple[str, int]]:
    """(imported module, line) of every import statement, relative imports resolved."""
    tree = ast.parse(path.read_text(), filename=str(path))
    is_pkg = path.name == "__init__.py"
    base = module.split(".") if is_pkg else module.split(".")[:-1]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.extend((a.name, node.lineno) for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parent = base[:len(base) - node.level + 1]
                target = ".".join(parent + ([node.module] if node.module else []))
            else:
                target = node.module
            out.append((target, node.lineno))
            # "from package import module" imports the submodule
            out.extend((f"{target}.{a.name}", node.lineno) for a in node.names)
    return out


def _internal_graph() -> dict[str, set[str]]:
    mods = _modules()
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for m, path in mods.items():
        for target, _ in _imports(m, path):
            if target in mods and target != m:
                graph[m].add(target)
    return graph


def test_every_module_has_a_layer():
    unplaced = [m for m in _modules() if _layer(m) is None and m not in PACKAGES[:1]]
    assert not unplaced, f"modules outside every layer: {unplaced}"


def test_imports_only_go_down():
    mods = _modules()
    upward = []
    for m, path in mods.items():
        lm = _layer(m)
        if lm is None:
            continue
        for target, line in _imports(m, path):
            lt = _layer(target)
            if lt is not None and lt > lm:
                upward.append(f"{path.relative_to(ROOT)}:{line}: {m} (layer {lm}) imports "
                              f"{target} (layer {lt})")
    assert not upward, "upward imports:\n" + "\n".join(upward)


def test_reference_solver_is_independent_of_mujoco_and_the_engines():
    bad = []
    for m, path in _modules().items():
        if not m.startswith("reference_solver"):
            continue
        for target, line in _imports(m, path):
            top = target.split(".")[0]
            if top == "mujoco" or (top in PACKAGES and not (
                    target.startswith("fps_mj.core") or target.startswith("reference_solver")
                    or target == "fps_mj")):
                bad.append(f"{path.relative_to(ROOT)}:{line}: {target}")
    assert not bad, "reference_solver must use only fps_mj.core:\n" + "\n".join(bad)


def test_core_imports_no_engine_library():
    bad = [f"{path.relative_to(ROOT)}:{line}: {t}"
           for m, path in _modules().items() if m.startswith("fps_mj.core")
           for t, line in _imports(m, path)
           if t.split(".")[0] in ("mujoco", "numba", "rerun", "matplotlib", "distributed")]
    assert not bad, "fps_mj.core is numpy only:\n" + "\n".join(bad)


def test_no_import_cycles_between_modules():
    graph = _internal_graph()
    # a package importing its own submodules (its __init__) is not a cycle of the design
    for m in graph:
        graph[m] = {t for t in graph[m] if not t.startswith(m + ".")}
    state: dict[str, int] = {}
    stack: list[str] = []
    cycles = []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for t in sorted(graph[n]):
            if state.get(t) == 1:
                cycles.append(stack[stack.index(t):] + [t])
            elif t not in state:
                visit(t)
        stack.pop()
        state[n] = 2

    for n in sorted(graph):
        if n not in state:
            visit(n)
    assert not cycles, "import cycles:\n" + "\n".join(" -> ".join(c) for c in cycles)


def test_no_module_is_loaded_by_string():
    bad = []
    for path in _modules().values():
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Call):
                f = node.func
                name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
                if name in ("import_module", "__import__"):
                    bad.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert not bad, "modules loaded by string:\n" + "\n".join(bad)
