"""Figures (matplotlib, imported lazily; extra ``plot``): stick-figure strips and seam plots."""
