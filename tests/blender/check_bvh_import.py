"""Import an icmpg BVH export into Blender and compare it with the NPZ export.

Run by tests/io/blender.rs, or by hand:
    blender -b --python tests/blender/check_bvh_import.py -- clip.bvh clip.npz [scale] [rig]

`scale` is Blender's import scale: 1 for a metres export, 0.01 for `cm`;
`rig` (smpl, mixamo, ue5) names the bones, smpl by default.

Checks: 22 bones, the frame count, and every joint position on every frame
against `joints` in the NPZ (Blender's importer turns Y-up into Z-up:
(x, y, z) in the file is (x, -z, y) in Blender).
"""
import builtins
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from npz_read import RIGS, load_npy_f32  # noqa: E402

# Blender 3.4's BVH importer opens files with mode 'rU', which Python 3.11 removed.
_open = builtins.open


def _open_without_u(file, mode="r", *args, **kwargs):
    return _open(file, mode.replace("U", "") or "r", *args, **kwargs)


builtins.open = _open_without_u

args = sys.argv[sys.argv.index("--") + 1:]
bvh_path, npz_path = args[:2]
scale = float(args[2]) if len(args) > 2 else 1.0
rig = args[3] if len(args) > 3 else "smpl"
shape, flat = load_npy_f32(npz_path, "joints")
frames = shape[0]


def joint(f, j):
    i = (f * 22 + j) * 3
    return flat[i:i + 3]


bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_anim.bvh(
    filepath=bvh_path,
    global_scale=scale,
    frame_start=1,
    update_scene_fps=True,
    update_scene_duration=True,
)
arm = next(o for o in bpy.context.scene.objects if o.type == "ARMATURE")
scene = bpy.context.scene
bones = arm.pose.bones
names = [b.name for b in arm.data.bones]
order = RIGS[rig]
# The importer never shortens the scene, so count the action's keyed frames.
first, last = arm.animation_data.action.frame_range
blender_frames = int(round(last - first)) + 1
worst = 0.0
for f in range(frames):
    scene.frame_set(scene.frame_start + f)
    for j, name in enumerate(order):
        p = arm.matrix_world @ bones[name].head
        x, y, z = joint(f, j)
        worst = max(worst, abs(p.x - x), abs(p.y + z), abs(p.z - y))
print(f"BLENDER-CHECK bones={len(names)} frames={blender_frames} npz_frames={frames} "
      f"fps={scene.render.fps / scene.render.fps_base:g} worst_mm={worst * 1000:.4f}")
ok = len(names) == 22 and blender_frames == frames and worst < 1e-3
print("BLENDER-CHECK", "ok" if ok else "FAILED")
sys.exit(0 if ok else 1)
