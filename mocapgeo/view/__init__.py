"""Self-contained HTML pages that play motions in 3D (no server, no network, one file).

- ``clips``   Motion -> :class:`Clip` (world positions by forward kinematics, bones, feet)
- ``pages``   the pages of ``view``, ``loopify``, ``blend``, ``mean`` and ``cluster``
- ``html``    the document: page data as JSON with float32 base64 positions, the renderer inlined
"""
