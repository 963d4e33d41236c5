"""Loops: the loop window, its root motion, the seamless closure and seam measures."""
