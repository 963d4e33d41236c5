"""Skeletons, motions and forward kinematics."""

from mocapgeo.skeleton.model import Channel, Joint, Motion, Skeleton

__all__ = ["Channel", "Joint", "Motion", "Skeleton"]
