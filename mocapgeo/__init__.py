"""mocapgeo: character animations as points on infinite-dimensional manifolds.

The Python API (:mod:`mocapgeo.api`, see docs/api.md) is at the top level::

    import mocapgeo as mg
    a, b = mg.load("walk.bvh"), mg.load("run.bvh")
    print(mg.distance(a, b))

Layout (data flows one way: file -> Motion -> curve -> geometry -> curve -> Motion -> file):

- ``mocapgeo.io``        file formats (ASF/AMC, BVH) and atomic output
- ``mocapgeo.body``      Skeleton / Motion data model, forward kinematics, skeleton conversion
- ``mocapgeo.manifold``  SRV curves, open curves (sphere), closed curves, geodesics, reparametrization
- ``mocapgeo.loop``      loops: window, root motion, closure, seam
- ``mocapgeo.blending``  blends and means
- ``mocapgeo.library``   curve sets, distances, executors, clustering
- ``mocapgeo.cli``       the thin command-line layer

The API and the sub-packages are imported on first use, so that ``import mocapgeo`` and
``mocapgeo --help`` stay instant.
"""

__version__ = "0.5.0"

from mocapgeo.errors import MocapError

#: the API's functions, imported from :mod:`mocapgeo.api` on first use
API = ("load", "save", "loopify", "blend", "mean", "distance", "distance_matrix", "nearest",
       "cluster")

__all__ = [
    "MocapError",
    "Motion",
    "__version__",
    "blend",
    "cluster",
    "distance",
    "distance_matrix",
    "load",
    "loopify",
    "mean",
    "nearest",
    "save",
]


def __getattr__(name: str):
    if name in API:
        from mocapgeo import api

        return getattr(api, name)
    if name == "Motion":
        from mocapgeo.body.model import Motion

        return Motion
    raise AttributeError(f"module 'mocapgeo' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
