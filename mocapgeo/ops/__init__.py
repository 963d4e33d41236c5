"""Operations on motions built on the manifold core: loopify, blend, distance, cluster."""
