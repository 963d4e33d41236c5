"""Import BVH files into Blender at their own frame rate, y-up to Blender's z-up.

Run by Blender, not by Python::

    blender --python "$(python -m mocapgeo.blender_import --path)" -- walk_loop.bvh [...]
        [--cyclic] [--save scene.blend] [--summary summary.json]

Each file becomes an armature (Blender's own BVH importer, rotations as quaternions, scale 1).
The scene's frame rate is set to the first file's (a 120 fps capture in Blender's default
24 fps scene would otherwise play 5 times too slowly) and its frame range to the frames of
the longest file (the file's frame 0 is scene frame 1).  ``--cyclic`` makes the animation repeat (for loops from ``mocapgeo loopify``).
Blender 3.x's importer opens files with mode ``'rU'``, which Python 3.11 refuses; the mode
is corrected while the files are imported.  ``--summary`` writes the scene's fps, frame range
and armatures as JSON.  Outside Blender, ``python -m mocapgeo.blender_import --path`` prints
this file's path.
"""

import builtins
import json
import os
import sys


def _arguments(argv):
    """(files, cyclic, save, summary) from the arguments after '--'."""
    args = argv[argv.index("--") + 1:] if "--" in argv else []
    files, cyclic, save, summary = [], False, None, None
    i = 0
    while i < len(args):
        if args[i] == "--cyclic":
            cyclic = True
        elif args[i] in ("--save", "--summary") and i + 1 < len(args):
            if args[i] == "--save":
                save = args[i + 1]
            else:
                summary = args[i + 1]
            i += 1
        else:
            files.append(args[i])
        i += 1
    return files, cyclic, save, summary


def _open_without_u(opener):
    def open_(file, mode="r", *args, **kwargs):
        if isinstance(mode, str) and "U" in mode:
            mode = mode.replace("U", "") or "r"
        return opener(file, mode, *args, **kwargs)
    return open_


def import_files(files, cyclic=False):
    """Import each BVH into the current scene; returns the scene summary (a dict)."""
    import bpy

    scene = bpy.context.scene
    original_open = builtins.open
    builtins.open = _open_without_u(original_open)
    try:
        for n, path in enumerate(files):
            bpy.ops.import_anim.bvh(filepath=os.path.abspath(path), global_scale=1.0,
                                    axis_forward="-Z", axis_up="Y", rotate_mode="QUATERNION",
                                    frame_start=1, use_fps_scale=False,
                                    update_scene_fps=(n == 0), update_scene_duration=True,
                                    use_cyclic=cyclic)
    finally:
        builtins.open = original_open
    armatures = [ob for ob in scene.objects if ob.type == "ARMATURE"]
    ends = [ob.animation_data.action.frame_range[1] for ob in armatures
            if ob.animation_data and ob.animation_data.action]
    if ends:  # the importer only ever extends the default range (1..250)
        scene.frame_start, scene.frame_end = 1, round(max(ends))
    armatures = [ob.name for ob in armatures]
    return {"fps": scene.render.fps / scene.render.fps_base,
            "frame_start": scene.frame_start, "frame_end": scene.frame_end,
            "armatures": sorted(armatures)}


def main(argv):
    files, cyclic, save, summary = _arguments(argv)
    if not files:
        sys.stderr.write("mocapgeo.blender_import: give BVH files after '--'\n")
        sys.exit(2)
    info = import_files(files, cyclic)
    if summary:
        with open(summary, "w", encoding="utf-8") as fh:
            json.dump(info, fh, indent=1, sort_keys=True)
    if save:
        import bpy

        bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(save))
    print(f"mocapgeo: imported {len(files)} file(s) at {info['fps']:g} fps, frames "
          f"{info['frame_start']}..{info['frame_end']}")


def _in_blender() -> bool:
    try:
        import bpy  # noqa: F401
    except ImportError:
        return False
    return True


if __name__ == "__main__":
    if _in_blender():
        main(sys.argv)
    elif sys.argv[1:] == ["--path"]:
        print(os.path.abspath(__file__))
    else:
        sys.stderr.write(__doc__)
        sys.exit(2)
