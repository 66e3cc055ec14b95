# Imports each file into its own empty Blender scene, through the importer a user would pick for
# its extension (glTF, Wavefront OBJ, Stanford PLY; each with its default axis settings), and
# prints, on one line starting with CCGS_BOXES, the world-space box of the mesh objects it made
# (vertex positions through each object's matrix_world), per file. Run headless:
#   blender -b --factory-startup --python-exit-code 1 --python blender_world_box.py -- A.ply B.glb C.obj
import json
import sys

import numpy as np

# Debian's Blender 3.4 glTF importer uses np.bool, which numpy >= 1.24 removed.
if not hasattr(np, "bool"):
    np.bool = bool

import bpy  # noqa: E402


def import_file(path):
    lower = path.lower()
    if lower.endswith(".glb") or lower.endswith(".gltf"):
        bpy.ops.import_scene.gltf(filepath=path)
    elif lower.endswith(".obj"):
        if hasattr(bpy.ops.wm, "obj_import"):
            bpy.ops.wm.obj_import(filepath=path)
        else:
            bpy.ops.import_scene.obj(filepath=path)
    elif lower.endswith(".ply"):
        bpy.ops.import_mesh.ply(filepath=path)
    else:
        raise SystemExit("blender_world_box.py: no importer for " + path)


boxes = {}
for path in sys.argv[sys.argv.index("--") + 1:]:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    import_file(path)
    lo = [float("inf")] * 3
    hi = [float("-inf")] * 3
    vertices = 0
    for obj in bpy.context.scene.objects:
        if obj.type != "MESH":
            continue
        world = obj.matrix_world
        for v in obj.data.vertices:
            p = world @ v.co
            for a in range(3):
                lo[a] = min(lo[a], p[a])
                hi[a] = max(hi[a], p[a])
            vertices += 1
    boxes[path] = {"min": lo, "max": hi, "vertices": vertices}
print("CCGS_BOXES " + json.dumps(boxes))
