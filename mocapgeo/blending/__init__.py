"""Blends and means of motions along geodesics, with their root motion and quality measures."""
