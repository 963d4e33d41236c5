"""Test fixtures: where the samples and the shared real data are; skips when shared is absent."""

from __future__ import annotations

import functools
import os
import sys
from pathlib import Path

# one BLAS thread, as the command line uses (mocapgeo.cli.main); set before numpy loads
from mocapgeo.threads import single_blas_thread

single_blas_thread()

import pytest
from hypothesis import settings

# CI replays the same examples on every run (reproducible verdicts); locally they are random,
# which is how new failures are found.
settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")

ROOT = Path(__file__).resolve().parent.parent
SAMPLES = ROOT / "data" / "samples"
SHARED = Path(os.environ.get("MOCAPGEO_SHARED", ROOT.parent / "shared")) / "data"
SUBJECT16 = SHARED / "cmu" / "subject16"



def _console_command() -> list[str]:
    """The command a user runs: the ``mocapgeo`` console script installed beside this
    interpreter (the venv's ``bin/mocapgeo``, as pip writes it), else ``python -m mocapgeo``."""
    script = Path(sys.executable).with_name("mocapgeo")
    if script.is_file() and os.access(script, os.X_OK):
        return [str(script)]
    return [sys.executable, "-m", "mocapgeo"]


#: argv prefix of the installed command line, for subprocess tests
MOCAPGEO = _console_command()

needs_shared = pytest.mark.skipif(
    not SUBJECT16.is_dir(),
    reason=f"the shared data set is not beside the clone ({SHARED} is missing); "
           "set MOCAPGEO_SHARED to its folder to run these tests",
)


@functools.cache
def sample(name: str):
    """The shipped sample take ``data/samples/<name>.amc`` as a Motion (read once)."""
    from mocapgeo.io import load

    return load(str(SAMPLES / f"{name}.amc"))


@functools.cache
def sample_bvh(name: str):
    """:func:`sample` converted to BVH conventions (root YXZ), converted once."""
    from mocapgeo.body.convert import to_bvh

    return to_bvh(sample(name))


@pytest.fixture(scope="session")
def samples() -> Path:
    return SAMPLES


@pytest.fixture(scope="session")
def shared() -> Path:
    if not SUBJECT16.is_dir():
        pytest.skip(f"the shared data set is not beside the clone ({SHARED} is missing)")
    return SHARED


@pytest.fixture(scope="module")
def cluster():
    """A dask.distributed LocalCluster of 2 single-threaded worker processes on 127.0.0.1, for
    one test module: (scheduler address, client)."""
    distributed = pytest.importorskip(
        "distributed", reason="dask.distributed is not installed (pip install "
        "'mocapgeo[distributed]')")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as c, \
            distributed.Client(c.scheduler_address, set_as_default=False) as client:
        yield c.scheduler_address, client
