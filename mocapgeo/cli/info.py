"""``mocapgeo info``: joints, channels, frames, fps, duration and body roles of motion files."""

from __future__ import annotations

import json
import os

import click

from mocapgeo.cli.common import (
    asf_option,
    examples,
    expand_inputs,
    joint_map_option,
    keep_going_option,
    reporter,
    run_batch,
    verbosity_options,
)
from mocapgeo.cli.convert import load_input
from mocapgeo.errors import MocapError, printable


def describe(motion, path: str, skeleton_path: str | None, joint_map=None) -> dict:
    """Plain-data summary of a motion (what ``--json`` prints for one file); ``roles`` maps
    each body role found to its joint (:mod:`mocapgeo.body.roles`), ``missing_roles`` lists
    the required roles not found."""
    from mocapgeo.body.roles import find_roles

    sk = motion.skeleton
    roles = find_roles(sk, joint_map)
    joints = []
    for j in sk.joints:
        chans = [f"{sk.channels[c].axis.upper()}{sk.channels[c].kind}" for c in j.channels]
        joints.append({"name": j.name,
                       "parent": None if j.parent < 0 else sk.joints[j.parent].name,
                       "channels": chans, "end_site": j.end_site is not None})
    return {
        "path": path,
        "format": "amc" if sk.source_format == "asf" else sk.source_format,
        "skeleton": skeleton_path,
        "n_joints": len(sk.joints),
        "n_channels": sk.n_channels,
        "frames": motion.n_frames,
        "frame_time": motion.frame_time,
        "fps": motion.fps,
        "duration": motion.duration,
        "angle_unit": sk.angle_unit,
        "joints": joints,
        "roles": dict(roles.names),
        "missing_roles": roles.missing(),
    }


def _text(d: dict, verbose: bool) -> str:
    skel = f" (skeleton {d['skeleton']})" if d["skeleton"] else ""
    lines = [printable(d["path"]),
             f"  format    {d['format']}{skel}",
             f"  joints    {d['n_joints']}",
             f"  channels  {d['n_channels']}",
             f"  frames    {d['frames']}",
             f"  fps       {d['fps']:.6g} (frame time {d['frame_time']:.6g} s)",
             f"  duration  {d['duration']:.3f} s",
             "  roles     " + (" ".join(f"{r}={j}" for r, j in d["roles"].items()) or "-")]
    if d["missing_roles"]:
        lines.append(f"  missing   {' '.join(d['missing_roles'])} (name them with --joint-map)")
    if verbose:
        names = {j["name"]: printable(j["name"]) for j in d["joints"]}
        width = max(len(v) for v in names.values())
        for j in d["joints"]:
            end = "  +end site" if j["end_site"] else ""
            parent = names[j["parent"]] if j["parent"] else "-"
            lines.append(f"    {names[j['name']]:<{width}}  <- {parent:<{width}}  "
                         f"{' '.join(j['channels']) or '(no channels)'}{end}")
    return "\n".join(lines)


@click.command(context_settings={"help_option_names": ["-h", "--help"]}, epilog=examples(
    "mocapgeo info walk.bvh",
    "mocapgeo info mocap/ --json > takes.json   # every .amc and .bvh in a folder",
    "mocapgeo info 16_15.amc -v                 # and each joint's channels"))
@click.argument("inputs", nargs=-1, required=True)
@click.option("--json", "as_json", is_flag=True, help="Print a JSON list, one object per file.")
@joint_map_option
@asf_option
@keep_going_option
@verbosity_options
def info(inputs, as_json, joint_map, asf, keep_going, quiet, verbose):
    """Joints, channels, frames, fps, duration and the joints found for each body role
    (pelvis, spine, neck, head, left/right hip, knee, ankle, toe, shoulder, elbow, wrist) of
    motion files (.amc, .bvh; '-' = BVH on stdin). -v lists the joints and their channels."""
    from mocapgeo.body.roles import load_joint_map
    from mocapgeo.io import find_asf

    rep = reporter(quiet, verbose)
    roles_map = load_joint_map(joint_map)
    paths = expand_inputs(inputs)
    described: list[dict] = []

    def work(path: str) -> None:
        motion = load_input(path, asf)
        skel = None
        if path != "-" and os.path.splitext(path)[1].lower() == ".amc":
            skel = asf or find_asf(path)
        d = describe(motion, path, skel, roles_map)
        described.append(d)
        if not as_json:
            click.echo(_text(d, verbose > 0))

    status = run_batch(paths, work, rep, keep_going)
    if as_json:
        try:
            text = json.dumps(described, indent=2, allow_nan=False)
        except ValueError as e:               # strict JSON only: never Infinity or NaN
            raise MocapError(f"cannot write JSON: {e}") from None
        click.echo(text)
    return status
