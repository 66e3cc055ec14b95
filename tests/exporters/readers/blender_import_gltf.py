# Imports a glTF file into an empty Blender scene and prints, on one line starting with
# CCGS_BLENDER, the meshes Blender made: name, vertex and polygon counts, attribute names and the
# object's "id" custom property (from the node's extras). Run headless:
#   blender -b --factory-startup --python-exit-code 1 --python blender_import_gltf.py -- FILE.glb
import json
import sys

import numpy as np

# Debian's Blender 3.4 glTF importer uses np.bool, which numpy >= 1.24 removed.
if not hasattr(np, "bool"):
    np.bool = bool

import bpy  # noqa: E402

path = sys.argv[sys.argv.index("--") + 1]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=path)
meshes = []
for obj in sorted(bpy.context.scene.objects, key=lambda o: o.name):
    if obj.type != "MESH":
        continue
    mesh = obj.data
    meshes.append({"name": obj.name, "vertices": len(mesh.vertices), "polygons": len(mesh.polygons),
                   "attributes": sorted(a.name for a in mesh.attributes), "id": obj.get("id")})
print("CCGS_BLENDER " + json.dumps(meshes))
