# Manual check that Blender imports a facecap GLB and plays it like facecap's forward model.
#   blender -b --factory-startup --python tools/blender_check_gltf.py -- FILE.glb FRAME REF.obj ...
# FRAME is a Blender frame (24 fps by default), REF.obj the matching `facecap-cli deform` output
# (model units, mm for the default head). Prints the worst vertex distance per frame in mm.
import sys

import numpy

if not hasattr(numpy, "bool"):
    numpy.bool = bool  # Blender 3.4's importer (Debian 12) still uses the alias numpy 1.24 removed

import bpy  # noqa: E402

args = sys.argv[sys.argv.index("--") + 1:]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=args[0])
for o in bpy.data.objects:
    keys = o.data.shape_keys.key_blocks if o.type == "MESH" and o.data.shape_keys else []
    print("object", o.name, o.type, "shape keys", len(keys))
for a in bpy.data.actions:
    print("action", a.name, "frames", tuple(a.frame_range))
face = [o for o in bpy.data.objects if o.type == "MESH" and o.data.shape_keys][0]
scene = bpy.context.scene
for frame, ref_path in zip(args[1::2], args[2::2]):
    scene.frame_set(int(frame))
    evaluated = face.evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = evaluated.to_mesh()
    ref = [tuple(map(float, line.split()[1:4])) for line in open(ref_path) if line.startswith("v ")]
    worst = 0.0
    for v, r in zip(mesh.vertices, ref):
        co = face.matrix_world @ v.co  # Blender is Z-up: (x, -z, y) of glTF
        p = (co.x * 1000.0, co.z * 1000.0, -co.y * 1000.0)
        worst = max(worst, sum((a - b) ** 2 for a, b in zip(p, r)) ** 0.5)
    print("frame", frame, ref_path, "vertices", len(mesh.vertices), len(ref), "worst_mm", round(worst, 3))
    evaluated.to_mesh_clear()
