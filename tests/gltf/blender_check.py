# Imports a marionette .glb with Blender's bundled glTF importer and checks it numerically
# (tests/gltf_export.rs runs it; docs/gltf.md). Blender imports broken files without complaint,
# so this is a cross-check of the numbers, not a validator.
#
#   blender -b --factory-startup --python-exit-code 1 --python blender_check.py -- \
#       FILE.glb FPS BONES KEYFRAMES FRAME POSED.obj TOLERANCE
#
# FRAME is the output frame (0-based) whose evaluated mesh must match POSED.obj (written by
# `marionette skin` at that frame) within TOLERANCE, in glTF units.
import sys

# Blender 3.4's importer uses numpy.bool, which Debian 12's numpy 1.24 no longer has.
import numpy

numpy.bool = bool

import bpy
from mathutils import Vector
from mathutils.kdtree import KDTree

args = sys.argv[sys.argv.index("--") + 1:]
path, fps, bones, keyframes, frame, posed, tolerance = args
fps, bones, keyframes, frame, tolerance = int(fps), int(bones), int(keyframes), int(frame), float(tolerance)

# The importer places keys at time * scene fps: at the export's rate, key i is frame i.
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.context.scene.render.fps = fps
bpy.ops.import_scene.gltf(filepath=path)

armatures = [o for o in bpy.context.scene.objects if o.type == "ARMATURE"]
meshes = [o for o in bpy.context.scene.objects if o.type == "MESH"]
assert len(armatures) == 1, f"expected one armature, found {len(armatures)}"
assert len(meshes) == 1, f"expected one mesh, found {len(meshes)}"
armature, mesh = armatures[0], meshes[0]
assert len(armature.data.bones) == bones, f"expected {bones} bones, found {len(armature.data.bones)}"

actions = list(bpy.data.actions)
assert len(actions) >= 1, "no action was imported"
action = armature.animation_data.action if armature.animation_data else None
assert action is not None, "the armature has no action"
start, end = action.frame_range
assert (round(start), round(end)) == (0, keyframes - 1), f"frame range {start}..{end}, expected 0..{keyframes - 1}"

# glTF is +Y up, Blender +Z up: the importer maps (x, y, z) to (x, -z, y).
expected = []
with open(posed) as f:
    for line in f:
        if line.startswith("v "):
            x, y, z = map(float, line.split()[1:4])
            expected.append(Vector((x, -z, y)))
tree = KDTree(len(expected))
for i, p in enumerate(expected):
    tree.insert(p, i)
tree.balance()

bpy.context.scene.frame_set(frame)
depsgraph = bpy.context.evaluated_depsgraph_get()
evaluated = mesh.evaluated_get(depsgraph)
data = evaluated.to_mesh()
world = evaluated.matrix_world
worst = 0.0
for v in data.vertices:
    _, _, distance = tree.find(world @ v.co)
    worst = max(worst, distance)
count = len(data.vertices)
evaluated.to_mesh_clear()
assert worst <= tolerance, f"largest vertex distance {worst} exceeds {tolerance}"
print(f"blender check: {bones} bones, frames 0..{keyframes - 1}, {count} vertices at frame {frame} within {worst:.3g} (tolerance {tolerance:.3g})")
