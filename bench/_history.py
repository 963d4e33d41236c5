"""A mocapgeo module as it was at an earlier commit, for benchmarks that time the previous
version against the current one in the same run.

    module_at(commit, path, name, replace=()) -> module

The file is read with ``git show`` into ``build/baseline-<commit>/<name>.py`` (rewritten only
when its text changes, so a numba cache beside it stays valid) and imported as ``name``.
Raises RuntimeError without git or without that commit (e.g. in a tarball).
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys

from _paths import ROOT


def module_at(commit: str, path: str, name: str, replace=()):
    """``path`` (relative to the repository) at ``commit``, imported as module ``name``;
    replace: (old, new) text substitutions first (e.g. to import another baseline module)."""
    if name in sys.modules:
        return sys.modules[name]
    try:
        text = subprocess.run(["git", "show", f"{commit}:{path}"], cwd=ROOT, check=True,
                              capture_output=True, text=True).stdout
    except (OSError, subprocess.CalledProcessError) as e:
        raise RuntimeError(f"the baseline needs git and commit {commit}: {e}") from e
    for old, new in replace:
        text = text.replace(old, new)
    folder = ROOT / "build" / f"baseline-{commit[:7]}"
    folder.mkdir(parents=True, exist_ok=True)
    target = folder / f"{name}.py"
    if not target.exists() or target.read_text() != text:
        target.write_text(text)
    spec = importlib.util.spec_from_file_location(name, target)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module                 # dataclasses look their module up
    spec.loader.exec_module(module)
    return module
