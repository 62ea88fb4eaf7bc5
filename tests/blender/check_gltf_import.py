"""Import an icmpg glTF export into Blender and compare it with the NPZ export.

Run by tests/io/blender.rs, or by hand with the .glb and .npz written from the same motion:
    icmpg convert clip.bvh clip.npz && icmpg convert clip.npz clip.glb [--rig R]
    blender -b --python tests/blender/check_gltf_import.py -- clip.glb clip.npz [rig]

`rig` (smpl, mixamo, ue5) names the bones; smpl by default. Blender's glTF
importer needs numpy in Blender's Python: `apt-get install python3-numpy`, or
`PYTHONPATH=<site-packages with numpy> blender --python-use-system-env -b ...`.

Checks: one armature of 22 bones, an action covering every frame, and every
joint position at the first, middle and last frames against `joints` in the
NPZ, within 2 cm (Blender's importer turns Y-up into Z-up: (x, y, z) in the
file is (x, -z, y) in Blender).
"""
import os
import sys

import bpy
import numpy as np

# Blender 3.4's glTF importer (Debian 12) uses np.bool, which NumPy 1.24 removed.
if "bool" not in np.__dict__:
    np.bool = bool

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from npz_read import RIGS, load_npy_f32, load_scalar_f64  # noqa: E402

args = sys.argv[sys.argv.index("--") + 1:]
glb_path, npz_path = args[:2]
rig = args[2] if len(args) > 2 else "smpl"
shape, flat = load_npy_f32(npz_path, "joints")
fps = load_scalar_f64(npz_path, "mocap_framerate")
frames = shape[0]


def joint(f, j):
    i = (f * 22 + j) * 3
    return flat[i:i + 3]


bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
# The importer turns glTF seconds into frames at the scene's rate.
scene.render.fps = int(round(fps))
scene.render.fps_base = scene.render.fps / fps
bpy.ops.import_scene.gltf(filepath=glb_path)
armatures = [o for o in scene.objects if o.type == "ARMATURE"]
assert len(armatures) == 1, f"{len(armatures)} armatures"
arm = armatures[0]
bones = arm.pose.bones
names = [b.name for b in arm.data.bones]
action = arm.animation_data.action
first, last = action.frame_range
blender_frames = int(round(last - first)) + 1
meshes = [o.name for o in scene.objects if o.type == "MESH"]
worst = 0.0
checked = sorted({0, frames // 2, frames - 1})
for f in checked:
    scene.frame_set(int(round(first)) + f)
    for j, name in enumerate(RIGS[rig]):
        p = arm.matrix_world @ bones[name].head
        x, y, z = joint(f, j)
        gap = ((p.x - x) ** 2 + (p.y + z) ** 2 + (p.z - y) ** 2) ** 0.5
        worst = max(worst, gap)
print(f"BLENDER-GLTF bones={len(names)} frames={blender_frames} npz_frames={frames} "
      f"meshes={meshes} checked_frames={checked} worst_mm={worst * 1000:.3f}")
ok = len(names) == 22 and blender_frames == frames and worst < 0.02
print("BLENDER-GLTF", "ok" if ok else "FAILED")
sys.exit(0 if ok else 1)
