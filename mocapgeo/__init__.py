"""mocapgeo: character animations as points on infinite-dimensional manifolds.

Layout (data flows one way: file -> Motion -> curve -> geometry -> curve -> Motion -> file):

- ``mocapgeo.io``        file formats (ASF/AMC, BVH) and atomic output
- ``mocapgeo.body``      Skeleton / Motion data model, forward kinematics, skeleton conversion
- ``mocapgeo.manifold``  SRV curves, open curves (sphere), closed curves, geodesics, reparametrization
- ``mocapgeo.loop``      loops: window, root motion, closure, seam
- ``mocapgeo.blending``  blends and means
- ``mocapgeo.library``   curve sets, distances, executors, clustering
- ``mocapgeo.cli``       the thin command-line layer

Sub-packages are imported lazily so that ``mocapgeo --help`` stays instant.
"""

__version__ = "0.3.1"

from mocapgeo.errors import MocapError

__all__ = ["MocapError", "__version__"]
