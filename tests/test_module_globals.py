"""Settings are values: no module global of mocapgeo is assigned from outside its module.

Every Python file of the repository is parsed; a name bound to a mocapgeo module (``import
mocapgeo.x as m``, ``from mocapgeo.x import y``, ``from mocapgeo import io``) must never be
the target of an assignment (``m.NAME = ...``, ``m.NAME += ...``, ``del m.NAME``) nor of
``setattr`` / ``delattr`` / ``monkeypatch.setattr``: a setting is an option value passed to
the function that uses it.
"""

from __future__ import annotations

import ast
import pkgutil
from pathlib import Path

import mocapgeo

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("mocapgeo", "bench", "studies", "tests")
#: the places that still do it, each with its reason; nothing may be added here
KNOWN = {
    # studies that swap an internal of the library for the length of their own run: the
    # variant they try is not an option of the library
    "studies/blend_warp/blend_warp.py": ("bl.smooth_warp", "reparam.align"),
}


def _modules() -> set[str]:
    names = {"mocapgeo"}
    for info in pkgutil.walk_packages(mocapgeo.__path__, "mocapgeo."):
        names.add(info.name)
    return names


def _module_aliases(tree: ast.AST, modules: set[str]) -> set[str]:
    """Local names that refer to a mocapgeo module anywhere in the file."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name in modules:
                    out.add(a.asname or a.name.split(".")[0])
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            for a in node.names:
                if f"{node.module}.{a.name}" in modules:
                    out.add(a.asname or a.name)
    return out


def _root_name(node: ast.AST) -> str | None:
    while isinstance(node, ast.Attribute):
        node = node.value
    return node.id if isinstance(node, ast.Name) else None


def offences(path: Path, modules: set[str], root: Path = ROOT) -> list[str]:
    """'path:line: what' for each assignment to a mocapgeo module's attribute in the file."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    aliases = _module_aliases(tree, modules)
    if not aliases:
        return []
    rel = path.relative_to(root)
    out = []
    for node in ast.walk(tree):
        targets = []
        if isinstance(node, (ast.Assign, ast.Delete)):
            targets = node.targets
        elif isinstance(node, (ast.AugAssign, ast.AnnAssign)):
            targets = [node.target]
        while targets:
            t = targets.pop()
            if isinstance(t, (ast.Tuple, ast.List)):
                targets += t.elts
            elif isinstance(t, ast.Attribute) and _root_name(t.value) in aliases:
                out.append(f"{rel}:{node.lineno}: assigns {ast.unparse(t)}")
        if isinstance(node, ast.Call) and node.args:
            f = node.func
            name = f.id if isinstance(f, ast.Name) else f.attr if isinstance(
                f, ast.Attribute) else None
            if name in ("setattr", "delattr") and _root_name(node.args[0]) in aliases:
                out.append(f"{rel}:{node.lineno}: {ast.unparse(node)}")
    return sorted(out, key=lambda x: int(x.split(":")[1]))


def test_the_check_sees_assignments(tmp_path):
    """The check itself: each form of outside assignment is found, a local one is not."""
    p = tmp_path / "x.py"
    p.write_text("from mocapgeo.blending import blend as bl\nimport mocapgeo.loop.window\n"
                 "from mocapgeo import io\n"
                 "bl.WIDTH = 1\nmocapgeo.loop.window.X += 2\nsetattr(io, 'Y', 3)\n"
                 "mp.setattr(bl, 'Z', 4)\ndel bl.W\nlocal = bl.blend\nlocal.attr = 5\n")
    found = offences(p, _modules(), tmp_path)
    assert [f.split(":")[1] for f in found] == ["4", "5", "6", "7", "8"], found


def _known(offence: str) -> bool:
    path = offence.split(":", 1)[0]
    return any(name in offence for name in KNOWN.get(path, ()))


def test_no_module_global_is_assigned_from_outside():
    modules = _modules()
    found = []
    for folder in FOLDERS:
        for path in sorted((ROOT / folder).rglob("*.py")):
            found += [f for f in offences(path, modules) if not _known(f)]
    assert not found, "module globals assigned from outside:\n" + "\n".join(found)
