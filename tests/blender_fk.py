"""Run inside Blender: import BVH files and dump pose-bone head/tail world positions as JSON.

    blender -b --factory-startup --python tests/blender_fk.py -- OUT.json FRAMES FILE.bvh...

FRAMES: comma-separated 0-based frame indices.  Each file is imported with Blender's own BVH
importer (``axis_forward='-Z', axis_up='Y'``: BVH y-up becomes Blender z-up, i.e. a BVH point
(x, y, z) lands at (x, -z, y); ``global_scale=1``), frame i of the file is scene frame 1 + i.
Output: {file: {"frames": [...], "heads": {bone: [[x, y, z], ...]}, "tails": {...}}}.
"""

import builtins
import json
import sys

_open = builtins.open


def _open_without_u(file, mode="r", *args, **kwargs):
    # Blender 3.4's importer opens with mode 'rU', which Python 3.11 refuses
    if isinstance(mode, str) and "U" in mode:
        mode = mode.replace("U", "") or "r"
    return _open(file, mode, *args, **kwargs)


builtins.open = _open_without_u

import bpy

FIRST_SCENE_FRAME = 1


def _clear():
    for ob in list(bpy.data.objects):
        bpy.data.objects.remove(ob, do_unlink=True)
    for arm in list(bpy.data.armatures):
        bpy.data.armatures.remove(arm)


def _dump(path, frames):
    _clear()
    bpy.ops.import_anim.bvh(filepath=path, global_scale=1.0, axis_forward="-Z", axis_up="Y",
                            rotate_mode="QUATERNION", frame_start=FIRST_SCENE_FRAME,
                            use_fps_scale=False, update_scene_fps=False,
                            update_scene_duration=True)
    arm = next(ob for ob in bpy.context.scene.objects if ob.type == "ARMATURE")
    scene = bpy.context.scene
    heads = {pb.name: [] for pb in arm.pose.bones}
    tails = {pb.name: [] for pb in arm.pose.bones}
    for f in frames:
        scene.frame_set(FIRST_SCENE_FRAME + f)
        for pb in arm.pose.bones:
            heads[pb.name].append(list(arm.matrix_world @ pb.head))
            tails[pb.name].append(list(arm.matrix_world @ pb.tail))
    return {"frames": frames, "heads": heads, "tails": tails}


def main():
    args = sys.argv[sys.argv.index("--") + 1:]
    out, frames, files = args[0], [int(x) for x in args[1].split(",")], args[2:]
    result = {f: _dump(f, frames) for f in files}
    with _open(out, "w") as fh:
        json.dump(result, fh)


main()
