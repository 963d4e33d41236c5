"""Skeletons, motions and forward kinematics."""

from mocapgeo.body.model import Channel, Joint, Motion, Skeleton

__all__ = ["Channel", "Joint", "Motion", "Skeleton"]
