"""No import cycles in qc_mujoco and linear_ref, function-level imports included, and the layers
(LAYERS_BELOW: which layer may import which; only sim/ imports mujoco, only recording/ rerun).

The imports are read from the source with ``ast``, not by importing it: every ``import X``
and ``from X import Y`` anywhere in a module (at module level, inside functions, methods,
``try`` blocks), relative ones resolved against the module's package, ``from X import Y``
taken as an import of the submodule ``X.Y`` where there is one, else of ``X`` itself (its
``__init__.py`` for a package). Two kinds of edges are not counted, and the graph would
not be a module graph with them:
  - imports under ``if TYPE_CHECKING:``, which never run (none exist today);
  - the implicit import of a module's parent packages (``import a.b.c`` runs ``a/b/__init__``):
    a package's ``__init__`` that re-exports its submodules would otherwise be a cycle with
    each of them. A submodule that imports its own package's ``__init__`` explicitly
    (``from qc_mujoco.recording import save`` inside ``recording/``) is counted.
Imports by string (``importlib.import_module``, the package's lazy ``__getattr__``) are
not seen.
"""

from __future__ import annotations

import ast
import importlib.util
from pathlib import Path

PACKAGES = ("qc_mujoco", "linear_ref")
# Where the packages imported here live (found, not run): this checkout, or another on PYTHONPATH.
ROOT = Path(importlib.util.find_spec(PACKAGES[0]).origin).resolve().parents[1]


def module_files(root: Path = ROOT, packages=PACKAGES) -> dict[str, Path]:
    """Dotted module name -> its file, for every ``.py`` under the packages in ``root`` (a
    package is its ``__init__.py``)."""
    out = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            parts = path.relative_to(root).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


def _type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _import_nodes(tree: ast.AST):
    """Every Import and ImportFrom node of ``tree``, but those under ``if TYPE_CHECKING:``."""
    stack = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.If) and _type_checking(node.test):
            stack.extend(node.orelse)
            continue
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        stack.extend(ast.iter_child_nodes(node))


def imports_of(name: str, path: Path, modules) -> set[str]:
    """The modules of ``modules`` that module ``name`` (file ``path``) imports."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in _import_nodes(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names if alias.name in modules)
            continue
        if node.level:
            base = package.split(".")
            base = base[:len(base) - (node.level - 1)]
            target = ".".join(base + ([node.module] if node.module else []))
        else:
            target = node.module
        for alias in node.names:
            sub = f"{target}.{alias.name}"
            if sub in modules:
                out.add(sub)
            elif target in modules:
                out.add(target)
    out.discard(name)  # a module naming itself (`from . import x` in its own __init__) is no cycle
    return out


def import_graph(root: Path = ROOT, packages=PACKAGES) -> dict[str, set[str]]:
    """Module -> the modules it imports (see the module docstring)."""
    modules = module_files(root, packages)
    return {name: imports_of(name, path, modules) for name, path in modules.items()}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle per strongly connected component of more than one module (Tarjan), as the
    list of modules around it, first one repeated at the end; sorted."""
    index, low, on_stack, stack, comps = {}, {}, set(), [], []

    def visit(v):  # recursion depth is bounded by the number of modules (~200)
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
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
                comps.append(set(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(_cycle_in(graph, comp) for comp in comps)


def _cycle_in(graph, comp: set[str]) -> list[str]:
    """A shortest cycle through the first module of ``comp`` (breadth-first, inside it)."""
    start = min(comp)
    parent, queue = {start: None}, [start]
    for v in queue:
        for w in sorted(graph[v] & comp):
            if w == start:
                path = [v]
                while parent[path[-1]] is not None:
                    path.append(parent[path[-1]])
                return [*reversed(path), start]
            if w not in parent:
                parent[w] = v
                queue.append(w)
    raise AssertionError(f"no cycle in component {sorted(comp)}")


def test_no_import_cycles():
    found = cycles(import_graph())
    assert not found, "import cycles:\n" + "\n".join("  " + " -> ".join(c) for c in found)


def test_the_walk_sees_every_kind_of_import(tmp_path):
    # The detector itself, on a made-up package: a function-level import, a relative one,
    # `from package import submodule`, and an import of a name the package's __init__
    # defines each close a cycle; one under `if TYPE_CHECKING:` does not.
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    files = {
        "__init__.py": "VERSION = 1\n",
        "a.py": "import pkg.b\n",
        "b.py": "def f():\n    from pkg import a\n",  # a <-> b, b's import inside a function
        "c.py": "from . import d\n",
        "d.py": "from .c import thing\n",  # c <-> d, relative
        "e.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg import f\n",
        "f.py": "import pkg.e\n",  # e -> f only under TYPE_CHECKING: no cycle
        "sub/__init__.py": "from pkg.sub.g import G\n",
        "sub/g.py": "from pkg.sub import H\nG = 1\n",  # imports its package's __init__ by name: a cycle
        "h.py": "from pkg import VERSION\n",  # pkg's __init__ imports nothing: no cycle
    }
    for name, text in files.items():
        (pkg / name).write_text(text)
    graph = import_graph(tmp_path, ("pkg",))
    assert graph["pkg.b"] == {"pkg.a"} and graph["pkg.e"] == set() and graph["pkg.h"] == {"pkg"}
    assert cycles(graph) == [["pkg.a", "pkg.b", "pkg.a"], ["pkg.c", "pkg.d", "pkg.c"],
                             ["pkg.sub", "pkg.sub.g", "pkg.sub"]]


# --- Layers ------------------------------------------------------------------------------------
# The layer of a module: its subpackage of qc_mujoco (qc_mujoco.analyses.X counts as "analyses"),
# a top-level module's own name (api, arguments, errors, version, cli), or "linear_ref";
# fileio.summary, the renderer of a RunResult, is its own layer "reports", above pipeline (the
# rest of fileio, files and formatting, is below everything that reads or writes them).
# LAYERS_BELOW[layer]: the only layers of the two packages it may import (besides itself).
_BASE = {"linear_ref", "errors", "arguments", "version"}
LAYERS_BELOW = {
    "linear_ref": set(),
    "errors": {"linear_ref"},
    "arguments": {"errors"},
    "version": set(),
    "standards": set(),
    "fileio": _BASE,
    "scenario": _BASE | {"standards", "fileio"},
    "grading": _BASE | {"standards", "scenario", "fileio"},
    "sim": _BASE | {"scenario"},
    "pipeline": _BASE | {"sim", "scenario", "grading", "standards", "fileio"},
    "reports": _BASE | {"grading", "fileio", "pipeline"},
    "recording": _BASE | {"sim", "scenario", "grading", "fileio", "pipeline", "reports"},
    "analyses": _BASE | {"sim", "scenario", "grading", "standards", "fileio", "pipeline", "reports", "recording"},
    "api": _BASE | {"sim", "scenario", "grading", "standards", "fileio", "pipeline", "reports", "recording",
                    "analyses"},
}
LAYER_OF_MODULE = {"qc_mujoco.fileio.summary": "reports"}
# Third-party libraries one layer owns: only it imports them (rerun_cli is rerun-sdk's viewer).
OWNED = {"mujoco": "sim", "rerun": "recording", "rerun_cli": "recording"}


def layer_of(module: str) -> str:
    if module in LAYER_OF_MODULE:
        return LAYER_OF_MODULE[module]
    parts = module.split(".")
    if parts[0] != "qc_mujoco":
        return parts[0]
    return parts[1] if len(parts) > 1 else "qc_mujoco"


def external_imports(path: Path) -> set[str]:
    """The top-level names of every module ``path`` imports absolutely, function-level included."""
    out = set()
    for node in _import_nodes(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            out.update(alias.name.split(".")[0] for alias in node.names)
        elif not node.level and node.module:
            out.add(node.module.split(".")[0])
    return out


def layer_violations(graph: dict[str, set[str]], files: dict[str, Path]) -> list[str]:
    """'a -> b (layer -> layer)' for each import across layers that LAYERS_BELOW does not
    allow, and 'a imports lib' for each library of OWNED imported outside its layer. The
    command line (cli, __main__) and the package's lazy __init__ may import anything."""
    bad = []
    for module in sorted(graph):
        here = layer_of(module)
        if here not in LAYERS_BELOW:
            continue
        for target in sorted(graph[module]):
            there = layer_of(target)
            if there != here and there not in LAYERS_BELOW[here]:
                bad.append(f"{module} -> {target} ({here} -> {there})")
    for module, path in sorted(files.items()):
        for lib in sorted(external_imports(path) & set(OWNED)):
            if layer_of(module) != OWNED[lib]:
                bad.append(f"{module} imports {lib} (only {OWNED[lib]}/ may)")
    return bad


def test_layers_import_only_the_layers_below_them():
    found = layer_violations(import_graph(), module_files())
    assert not found, "imports against the layering:\n" + "\n".join("  " + line for line in found)


def test_the_layer_check_sees_a_function_level_import(tmp_path):
    # The check itself: grading importing sim inside a function, and mujoco imported by a
    # scenario module, are both reported; sim importing mujoco and scenario is not.
    pkg = tmp_path / "qc_mujoco"
    for sub in ("grading", "sim", "scenario"):
        (pkg / sub).mkdir(parents=True)
        (pkg / sub / "__init__.py").write_text("")
    (pkg / "__init__.py").write_text("")
    (pkg / "sim" / "engine.py").write_text("import mujoco\nfrom qc_mujoco.scenario import base\n")
    (pkg / "scenario" / "base.py").write_text("def f():\n    import mujoco.rollout\n")
    (pkg / "grading" / "compare.py").write_text("def f():\n    from qc_mujoco.sim import engine\n")
    files = module_files(tmp_path, ("qc_mujoco",))
    assert layer_violations(import_graph(tmp_path, ("qc_mujoco",)), files) == [
        "qc_mujoco.grading.compare -> qc_mujoco.sim.engine (grading -> sim)",
        "qc_mujoco.scenario.base imports mujoco (only sim/ may)"]
