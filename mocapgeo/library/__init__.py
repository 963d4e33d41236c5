"""Motion libraries: curve sets, distance matrices and nearest neighbours, executors, clustering and its evaluation."""
