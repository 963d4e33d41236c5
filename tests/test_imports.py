"""The import structure: every module imports on its own, no module imports in a cycle, and
``mocapgeo --help`` loads none of the numerical stack."""

from __future__ import annotations

import ast
import subprocess
import sys

import pytest
from conftest import ROOT

PACKAGE = ROOT / "mocapgeo"
#: what ``mocapgeo --help`` must not load (they cost seconds, the help a few milliseconds)
HEAVY = ("numpy", "numba", "scipy", "matplotlib", "dask", "distributed")
#: imports allowed inside functions: the optional or slow-starting libraries
LAZY = ("numba", "matplotlib", "dask", "distributed")
#: the packages and modules whose imports all sit at module top (but for LAZY)
TOP_IMPORTS = ("mocapgeo.io", "mocapgeo.manifold", "mocapgeo.plot", "mocapgeo.api",
               "mocapgeo.threads", "mocapgeo.errors", "mocapgeo.body.model",
               "mocapgeo.body.kinematics", "mocapgeo.body.features", "mocapgeo.body.convert",
               "mocapgeo.library", "mocapgeo.blending", "mocapgeo.loop", "mocapgeo.view")
#: what a command module may import inside its functions besides LAZY: the package's modules
#: outside cli/ (they load numpy; the commands' --help must not), and rich and the process
#: pool (multiprocessing), slow to import for output and work that --help never makes
CLI_LAZY = ("rich", "concurrent")


def module_names() -> list[str]:
    """Every module of the package, dotted (packages by their ``__init__``)."""
    out = []
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out.append(".".join(parts))
    return out


MODULES = module_names()


def _path(module: str):
    base = ROOT.joinpath(*module.split("."))
    return base / "__init__.py" if base.is_dir() else base.with_suffix(".py")


def _resolve(name: str) -> str | None:
    """The package module ``name`` refers to (a module, else its package), or None outside."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def imports_of(module: str) -> set[str]:
    """The package modules ``module`` imports, at its top or inside its functions.

    The package's own ``__getattr__`` (the API's lazy export) is left out: it runs only after
    ``mocapgeo`` has finished importing, so it cannot close a cycle at import time.
    """
    tree = ast.parse(_path(module).read_text(), str(_path(module)))
    if module == "mocapgeo":
        tree.body = [n for n in tree.body
                     if not (isinstance(n, ast.FunctionDef) and n.name == "__getattr__")]
    package = module if _path(module).name == "__init__.py" else module.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[:len(package.split(".")) - node.level + 1]
                                + ([base] if base else []))
            names = [f"{base}.{a.name}" for a in node.names] + [base]
        else:
            continue
        out.update(r for r in map(_resolve, names) if r is not None and r != module)
    return out


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """A cycle of ``graph`` (a list of nodes, the first repeated at the end), or None."""
    state: dict[str, int] = {}       # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return None


def test_the_cycle_finder_finds_cycles():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"a"}}) == ["a", "a"]


def test_the_import_graph_is_acyclic():
    graph = {m: imports_of(m) for m in MODULES}
    assert sum(map(len, graph.values())) > len(MODULES)  # the graph was read
    assert find_cycle(graph) is None, " -> ".join(find_cycle(graph))


def test_every_module_imports_alone_in_a_fresh_interpreter():
    code = ("import importlib, sys\n"
            "for name in sys.argv[1:]:\n"
            "    importlib.import_module(name)\n")
    # __main__ is the program itself (it runs the command line); plot needs matplotlib
    importable = [m for m in MODULES
                  if not m.startswith("mocapgeo.plot") and m != "mocapgeo.__main__"]
    r = subprocess.run([sys.executable, "-c", code, *importable], cwd=ROOT,
                       capture_output=True, text=True, check=False, timeout=600)
    assert r.returncode == 0, r.stderr
    # each on its own: a module that works only after another was imported fails here
    for name in importable:
        r = subprocess.run([sys.executable, "-c", f"import {name}"], cwd=ROOT,
                           capture_output=True, text=True, check=False, timeout=300)
        assert r.returncode == 0, f"{name}: {r.stderr.strip().splitlines()[-1:]}"


def test_plot_modules_import_alone_when_matplotlib_is_there():
    pytest.importorskip("matplotlib")
    for name in (m for m in MODULES if m.startswith("mocapgeo.plot")):
        r = subprocess.run([sys.executable, "-c", f"import {name}"], cwd=ROOT,
                           capture_output=True, text=True, check=False, timeout=300)
        assert r.returncode == 0, f"{name}: {r.stderr.strip().splitlines()[-1:]}"


@pytest.mark.parametrize("argv", [["--help"], ["--version"], ["distance", "--help"]])
def test_help_loads_no_numerical_library(argv):
    code = ("import sys\n"
            "from mocapgeo.cli.main import main\n"
            "try:\n"
            f"    main({argv!r})\n"
            "except SystemExit as e:\n"
            "    assert e.code == 0, e.code\n"
            f"print('loaded:', *[m for m in {HEAVY!r} if m in sys.modules])\n")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                       check=False, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[-1] == "loaded:", r.stdout


def top_imports(module: str) -> set[str]:
    """The root names of what ``module`` imports at its top (outside functions)."""
    out = set()
    for node in ast.parse(_path(module).read_text()).body:
        if isinstance(node, ast.Import):
            out.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            out.add(node.module.split(".")[0])
    return out


def imports_inside_functions(module: str) -> list[tuple[str, str]]:
    """(function, imported name) of each import inside a function of ``module``."""
    out = []
    for fn in ast.walk(ast.parse(_path(module).read_text())):
        if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        for node in ast.walk(fn):
            if isinstance(node, ast.Import):
                out += [(fn.name, a.name) for a in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level:
                out += [(fn.name, _resolve(f"{node.module}.{a.name}") or node.module)
                        for a in node.names]
    return out


def _lazy_modules() -> set[str]:
    lazy = {m for m in MODULES if top_imports(m) & set(LAZY)}
    assert "mocapgeo.manifold._dp" in lazy
    return lazy


def test_imports_sit_at_module_top_except_the_lazy_libraries():
    """Inside a function only numba, matplotlib and dask, and the package's modules that load
    them at their top, may be imported; everything else at the module's top."""
    lazy_modules = _lazy_modules()
    inside = [f"{module}.{fn}: {n}"
              for module in MODULES if module.startswith(TOP_IMPORTS)
              for fn, n in imports_inside_functions(module)
              if n.split(".")[0] not in LAZY and n not in lazy_modules
              and not (module == "mocapgeo" and fn == "__getattr__")]
    assert not inside, f"{len(inside)} imports inside functions, e.g. " + "; ".join(inside[:8])


def test_command_modules_import_only_the_library_inside_functions():
    """cli/ imports the standard library, click, mocapgeo.errors and its own modules at the
    top; inside its functions only the rest of the package, rich and the lazy libraries."""
    lazy_modules = _lazy_modules()
    inside = [f"{module}.{fn}: {n}"
              for module in MODULES if module.startswith("mocapgeo.cli.")
              for fn, n in imports_inside_functions(module)
              if n.split(".")[0] not in LAZY + CLI_LAZY and n not in lazy_modules
              and not (n.startswith("mocapgeo.") and not n.startswith("mocapgeo.cli")
                       and n != "mocapgeo.errors")]
    assert not inside, f"{len(inside)} imports inside functions, e.g. " + "; ".join(inside[:8])
