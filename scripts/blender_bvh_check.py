# Opens a BVH written by `forcecap export --bvh` in Blender and compares each bone's head with the
# joint centre forcecap writes for the same frame in the `.trc` of the same export (docs/export.md,
# "Opened in Blender"). Blender is not a dependency of forcecap and this check is not in CI:
#
#   forcecap export SESSION --bvh m.bvh --trc m.trc
#   blender -b --python scripts/blender_bvh_check.py -- m.bvh m.trc
#
# Prints the scene's frame rate and range, the bones, and per frame checked the largest distance
# between a bone head and its joint centre; exits 1 when one is over 0.1 mm (or a bone is missing).
import builtins
import sys

import bpy

# Debian 12's Blender 3.4.1 BVH importer opens the file with mode 'rU', which its Python 3.11
# refuses ("invalid mode: 'rU'"): a packaging bug of that Blender, not of the file. Drop the U.
_open = builtins.open


def _open_without_u(file, mode="r", *args, **kwargs):
    return _open(file, mode.replace("U", ""), *args, **kwargs)


builtins.open = _open_without_u

# bone (the humanoid's body) -> the TRC marker at the joint where that body starts (the hands'
# markers are the hands' centres, not the wrists where the hand bones start: not compared)
BONE_MARKER = {
    "lupperarm": "LSHOULDER", "rupperarm": "RSHOULDER", "lforearm": "LELBOW", "rforearm": "RELBOW",
    "lthigh": "LHIP", "rthigh": "RHIP",
    "lshank": "LKNEE", "rshank": "RKNEE", "lfoot": "LFOOT", "rfoot": "RFOOT",
}


def read_trc(path):
    """The markers of a TRC (mm, Y up) per frame: {frame: {name: (x, y, z) in m, Y up}}."""
    with _open(path) as f:
        lines = f.read().splitlines()
    names = [n for n in lines[3].split("\t")[2:] if n]
    frames = {}
    for row in lines[5:]:
        cells = row.split("\t")
        if len(cells) < 2 + 3 * len(names):
            continue
        values = [float(c) / 1000.0 for c in cells[2:2 + 3 * len(names)]]
        frames[int(cells[0])] = {n: tuple(values[3 * i:3 * i + 3]) for i, n in enumerate(names)}
    return frames


def main():
    args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    if len(args) != 2:
        print("usage: blender -b --python scripts/blender_bvh_check.py -- FILE.bvh FILE.trc")
        sys.exit(2)
    bvh, trc = args
    markers = read_trc(trc)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    # the importer's defaults: scale 1 (metres), forward -Z, up Y, native rotation order
    bpy.ops.import_anim.bvh(filepath=bvh, global_scale=1.0, frame_start=1, use_fps_scale=False,
                            rotate_mode="NATIVE", axis_forward="-Z", axis_up="Y", update_scene_fps=True,
                            update_scene_duration=True)
    arm = [o for o in bpy.data.objects if o.type == "ARMATURE"][0]
    scene = bpy.context.scene
    bones = [b.name for b in arm.pose.bones]
    print("blender_bvh_check: fps", scene.render.fps, "frames", scene.frame_start, "..", scene.frame_end,
          "bones", len(bones), bones)
    with _open(bvh) as f:
        frame_time = float([l for l in f if l.startswith("Frame Time:")][0].split(":")[1])
    fps = scene.render.fps / scene.render.fps_base
    if abs(fps * frame_time - 1.0) > 1e-6:
        print("blender_bvh_check: the scene runs at %g frames/s, the file's frame time is %g s" % (fps, frame_time))
        sys.exit(1)
    missing = [b for b in BONE_MARKER if b not in bones]
    if missing:
        print("blender_bvh_check: bones missing:", missing)
        sys.exit(1)
    last = max(markers)
    worst_all = 0.0
    for frame in sorted({1, (last + 1) // 2, last}):
        scene.frame_set(frame)
        worst, where = 0.0, ""
        for bone, marker in BONE_MARKER.items():
            head = arm.matrix_world @ arm.pose.bones[bone].head  # Blender: Z up, the file's Y up
            x, y, z = markers[frame][marker]
            # the file's (x, y, z) Y up is Blender's (x, -z, y)
            d = ((head.x - x) ** 2 + (head.y + z) ** 2 + (head.z - y) ** 2) ** 0.5
            if d > worst:
                worst, where = d, bone
        print("blender_bvh_check: frame %d: largest bone head to joint centre %.4f mm (%s)" % (frame, worst * 1000, where))
        worst_all = max(worst_all, worst)
    sys.exit(0 if worst_all <= 1e-4 else 1)


main()
